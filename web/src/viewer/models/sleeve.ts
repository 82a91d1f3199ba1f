import { Box3, Vector3 } from 'three';

import { PatchSurface } from '../geometry/PatchSurface.js';
import { hermiteNet, ringAngle } from './controlNets.js';

export interface SleeveOptions {
	/** Along the arm, from the top of the sleeve head to the cuff. Default 560 mm (a long sleeve, size 38). */
	lengthMm?: number;
	/** From the top of the sleeve head to the elbow, along the arm. Default 310 mm. */
	elbowMm?: number;
	/** How far the forearm turns from the upper arm's line at the elbow. Default 28°. */
	bendDegrees?: number;
	/** Radius just below the sleeve head, at the elbow and at the cuff. Defaults 60, 48, 40 mm. */
	capRadiusMm?: number;
	elbowRadiusMm?: number;
	cuffRadiusMm?: number;
	/** Patch rows along the arm. Default 8. */
	rows?: number;
	name?: string;
}

/**
 * A sleeve on a slightly bent arm, seen from the side: the arm hangs along −y with the forearm turned
 * forward (+x) at the elbow, the arm's outside toward the viewer (+z). Wide under the sleeve head,
 * tapering through the elbow to the cuff. One closed grid: 4 patches around
 * (seam behind, at −z) × `rows` along, C¹, built from the arm's axis (straight, a circular bend, straight)
 * by Hermite interpolation. At the front u → +x, v → +y and the normal points out, as on the flat
 * swatch; uv.x runs around (the circumference in mm), uv.y along the arm. Centred on the origin.
 *
 * The rings stay square to the arm (the head's edge too: a sloped head would shear the print, since uv.y
 * is each column's own length). Through the bend the outer columns are longer than the inner ones, so
 * the print keeps its size along every row and column but leans a little there — as the cloth of a real
 * sleeve gathers inside the elbow.
 */
export function sleeve( options: SleeveOptions = {} ): PatchSurface {

	const {
		lengthMm: L = 560,
		elbowMm = 310,
		bendDegrees = 28,
		capRadiusMm = 60,
		elbowRadiusMm = 48,
		cuffRadiusMm = 40,
		rows = 8,
		name = 'sleeve',
	} = options;

	const bend = bendDegrees * Math.PI / 180;
	// The bend is a circular arc of this length centred on the elbow, so the axis is C¹ (and its
	// frame turns smoothly, unlike a kinked polyline).
	const arc = 120;
	const radius = arc / Math.max( bend, 1e-9 );
	const s0 = elbowMm - arc / 2, s1 = elbowMm + arc / 2;

	/** Axis point (x, y) at arc length s from the top, and the angle its direction has turned. */
	const axis = ( s: number, out: { x: number; y: number; theta: number } ) => {

		if ( s <= s0 ) { out.x = 0; out.y = - s; out.theta = 0; return; }
		if ( s <= s1 || bend === 0 ) {

			const theta = bend === 0 ? 0 : ( s - s0 ) / radius;
			out.x = bend === 0 ? 0 : radius * ( 1 - Math.cos( theta ) );
			out.y = - s0 - ( bend === 0 ? s - s0 : radius * Math.sin( theta ) );
			out.theta = theta;
			return;

		}

		const xe = radius * ( 1 - Math.cos( bend ) ), ye = - s0 - radius * Math.sin( bend );
		out.x = xe + ( s - s1 ) * Math.sin( bend );
		out.y = ye - ( s - s1 ) * Math.cos( bend );
		out.theta = bend;

	};

	/** Radius along the arm: easing from the head to the elbow, then on to the cuff. */
	const radiusAt = ( s: number ) => {

		if ( s <= elbowMm ) {

			const a = s / elbowMm;
			return capRadiusMm + ( elbowRadiusMm - capRadiusMm ) * a * ( 2 - a );

		}

		const a = ( s - elbowMm ) / ( L - elbowMm );
		return elbowRadiusMm + ( cuffRadiusMm - elbowRadiusMm ) * a;

	};

	const point = { x: 0, y: 0, theta: 0 };

	const net = hermiteNet( rows, 4, ( u, t, target ) => {

		// Around: φ = 0 at the front (+z), growing toward +x; along: t = 0 at the cuff, 1 at the head.
		const phi = - Math.PI + ringAngle( u, 4 );
		const s = L * ( 1 - t );
		axis( s, point );
		const r = radiusAt( s );
		// Ring in the plane across the axis: its x direction (cos θ, sin θ, 0) turns with the arm.
		const c = Math.cos( point.theta ), sn = Math.sin( point.theta );
		const along = r * Math.sin( phi );
		target.set( point.x + along * c, point.y + along * sn, r * Math.cos( phi ) );

	}, true );

	// Centre the control net's box on the origin (the surface lies within it).
	const centre = new Box3().setFromPoints( net ).getCenter( new Vector3() );
	for ( const p of net ) p.sub( centre );

	return PatchSurface.fromControlNet( net, { name, rows, cols: 4, closedU: true } );

}
