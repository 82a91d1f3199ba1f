import type { EventDispatcher, PerspectiveCamera } from 'three';

import type { ViewControlsEventMap } from './controlEvents.js';
import type { ControlTarget, Pose } from './Pose.js';
import type { ZoomLimits } from './zoom.js';

/**
 * What the pieces of `ViewControls` (its pointer gestures, its light drag) read of it. They read it
 * at each event, not once: its option fields may change at any time.
 */
export interface ControlSettings extends ZoomLimits {
	/** The element the input comes from. */
	readonly element: HTMLElement;
	/** The camera drags are seen through (its orientation gives the screen axes). */
	readonly camera: PerspectiveCamera;
	/** What the input moves, in place. */
	readonly pose: Pose;
	/** False: user input is ignored. */
	readonly enabled: boolean;
	/** What a primary drag and the arrow keys move. */
	readonly target: ControlTarget;
	/** After a drag: true, the motion glides on; false, it stops at once. */
	readonly inertia: boolean;
	/** Degrees of rotation per pixel of drag. */
	readonly rotateSpeed: number;
	/** True when the pointer, in normalised device coordinates, is on the light's marker. */
	readonly hitLight: ( ( ndcX: number, ndcY: number ) => boolean ) | null;
	/** The radius, mm, of the light's hemisphere (null: the light turns by the drag as a trackball). */
	readonly lightRadius: ( () => number ) | null;
	/** Highest light slant, degrees. */
	readonly maxLightSlant: number;
}

/** The controls the pieces belong to: their settings, and where the pieces report start, change and end. */
export interface ControlHost extends ControlSettings, EventDispatcher<ViewControlsEventMap> {}
