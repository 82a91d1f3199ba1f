import { PatchSurface } from '../geometry/PatchSurface.js';
import { hermiteProfile, revolutionNet } from './controlNets.js';

export interface MannequinOptions {
	/** Hip to neck. Default 560 mm. */
	heightMm?: number;
	/** Half-widths (along x) at the hip, waist and chest. Defaults 150, 118, 172 mm. */
	hipRadiusMm?: number;
	waistRadiusMm?: number;
	chestRadiusMm?: number;
	/** Depth (z) over width (x) of the cross-sections. Default 0.66. */
	depthRatio?: number;
	/** Shoulder flatness: 0 a round dome, 1 flat shoulders. Default 0.9. */
	shoulders?: number;
	name?: string;
}

/**
 * A simple dress-form torso, centred on the origin around the y axis: a surface of revolution with
 * elliptical cross-sections, 4 patches around × 3 bands up (hip → waist, waist → chest, chest →
 * shoulders → neck), C¹ everywhere, open at the hip. The top ring collapses to a point at the neck
 * (a pole), where ∂P/∂u vanishes: the normals there are the limit, +y. u runs around (seam at the
 * back), v up; at the front u → +x, v → +y, normal +z.
 */
export function mannequin( options: MannequinOptions = {} ): PatchSurface {

	const {
		heightMm = 560,
		hipRadiusMm = 150,
		waistRadiusMm = 118,
		chestRadiusMm = 172,
		depthRatio = 0.66,
		shoulders = 0.9,
		name = 'mannequin',
	} = options;

	const H = heightMm;
	const yWaist = 0.38 * H, yChest = 0.78 * H;
	const ring = ( y: number, r: number ) => ( { y: y - H / 2, rx: r, rz: r * depthRatio } );
	const dir = ( dy: number, dr: number ) => ( { y: dy, rx: dr, rz: dr * depthRatio } );

	const profile = hermiteProfile( [
		{ point: ring( 0, hipRadiusMm ), tangent: dir( yWaist, 0.5 * ( waistRadiusMm - hipRadiusMm ) ) },
		{ point: ring( yWaist, waistRadiusMm ), tangent: dir( yWaist, 0 ) },
		{ point: ring( yChest, chestRadiusMm ), tangent: dir( 1.4 * ( H - yChest ), 0 ) },
		// The neck: radius 0, horizontal tangent (a smooth pole); the last handle sets the shoulders.
		{ point: ring( H, 0 ), tangent: dir( 0, - 3 * ( 0.55 + 0.4 * shoulders ) * chestRadiusMm ) },
	] );

	return PatchSurface.fromControlNet( revolutionNet( profile, 4 ), { name, rows: 3, cols: 4, closedU: true } );

}
