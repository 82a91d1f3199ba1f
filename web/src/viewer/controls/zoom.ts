import { zoomDistance } from './cameraOrbit.js';
import type { ControlTarget, Pose } from './Pose.js';

/** What a zoom changes: the camera's distance or the light's. */
export type ZoomTarget = 'camera' | 'light';

/** The distance clamps, mm. */
export interface ZoomLimits {
	readonly minDistance: number;
	readonly maxDistance: number;
	readonly minLightDistance: number;
	readonly maxLightDistance: number;
}

/** Wheel deltas in lines or pages, in pixels. */
export const LINE_PIXELS = 16;
export const PAGE_PIXELS = 800;

/** What the zoom keys and a pinch change while `target` is what drags move: the light's distance for the light, else the camera's. */
export function zoomTargetFor( target: ControlTarget ): ZoomTarget {

	return target === 'light' ? 'light' : 'camera';

}

/**
 * Zooms the camera or the light exponentially (`zoomDistance`), clamped to the limits for it.
 *
 * Parameters
 * ----------
 * pose
 *     Its camera's or light's distance changes in place.
 * what
 *     Which distance.
 * logScale
 *     Natural log of the factor: + moves away, − closer.
 * limits
 *     The clamps.
 */
export function zoomPose( pose: Pose, what: ZoomTarget, logScale: number, limits: ZoomLimits ): void {

	if ( what === 'light' ) {

		const l = pose.light;
		l.distance = zoomDistance( l.distance, logScale, limits.minLightDistance, limits.maxLightDistance );

	} else {

		const c = pose.camera;
		c.distance = zoomDistance( c.distance, logScale, limits.minDistance, limits.maxDistance );

	}

}

/**
 * A wheel event's vertical travel in pixels, whatever unit it came in.
 *
 * Parameters
 * ----------
 * deltaY
 *     The event's `deltaY` (+ is wheel down).
 * deltaMode
 *     Its `deltaMode`: 0 pixels, 1 lines (`LINE_PIXELS` each), 2 pages (`PAGE_PIXELS` each).
 */
export function wheelPixels( deltaY: number, deltaMode: number ): number {

	return deltaY * ( deltaMode === 1 ? LINE_PIXELS : deltaMode === 2 ? PAGE_PIXELS : 1 );

}
