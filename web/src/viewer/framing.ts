// How far the viewer's camera stands: the default framings and the zoom limits, from the field of
// view, the canvas's size and the size of one texel of the map in mm.

const DEG = Math.PI / 180;

/** Closest zoom: this many texels of the map across the view's height (each ~15–20 CSS pixels). */
export const CLOSEST_TEXELS = 20;
/** Farthest zoom: this many times the distance that frames the whole model. */
export const FARTHEST_FRAMINGS = 4;

/** The distance at which a model of bounding radius `radiusMm` fills the view with a small margin. */
export function framingDistance( radiusMm: number, fovDeg: number ): number {

	return 1.08 * radiusMm / Math.sin( 0.5 * fovDeg * DEG );

}

/**
 * The distance at which one texel of the map is one CSS pixel on a flat surface facing the camera.
 *
 * A perspective camera of vertical field of view φ at distance d sees a height of 2 d tan(φ/2) mm at
 * the origin, spread over the canvas's `viewHeightCss` CSS pixels; one CSS pixel then covers
 * 2 d tan(φ/2) / viewHeightCss mm. Setting that to the texel's size t (the repeat's size in mm over the
 * map's width in texels — the capture's pixel size in mm for the whole capture at full resolution)
 * gives d = t · viewHeightCss / (2 tan(φ/2)).
 */
export function oneToOneDistance( texelMm: number, viewHeightCss: number, fovDeg: number ): number {

	return texelMm * viewHeightCss / ( 2 * Math.tan( 0.5 * fovDeg * DEG ) );

}

/** mm per CSS pixel at `distanceMm` in front of the camera. */
export function mmPerCssPixel( distanceMm: number, viewHeightCss: number, fovDeg: number ): number {

	return 2 * distanceMm * Math.tan( 0.5 * fovDeg * DEG ) / Math.max( viewHeightCss, 1 );

}

/**
 * The camera's zoom range: from `CLOSEST_TEXELS` texels across the view (single yarns: a thread is a
 * few texels of a capture, and closer than this the map is only magnified, showing nothing more)
 * out to `FARTHEST_FRAMINGS` × the whole model's framing (the garment small in the view, far enough to
 * judge a fabric from afar). Unknown texel size: the closest is 20 mm.
 */
export function zoomLimits( texelMm: number, fovDeg: number, radiusMm: number ): { min: number; max: number } {

	const framing = framingDistance( radiusMm, fovDeg );
	// CLOSEST_TEXELS texels over the view's height: 2 d tan(φ/2) = CLOSEST_TEXELS · t.
	const closest = texelMm > 0 ? CLOSEST_TEXELS * texelMm / ( 2 * Math.tan( 0.5 * fovDeg * DEG ) ) : 20;
	return { min: Math.min( closest, framing ), max: FARTHEST_FRAMINGS * framing };

}
