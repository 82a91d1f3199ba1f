import { Vector3 } from 'three';

/** A point of a surface of revolution's profile: height y and the ring's half-widths along x and z (mm). */
export interface ProfilePoint {
	y: number;
	rx: number;
	rz: number;
}

/** Handle length of a cubic Bézier quarter circle (midpoint exactly on the circle; radial error < 0.03 %). */
export const QUARTER_CIRCLE_KAPPA = ( 4 / 3 ) * Math.tan( Math.PI / 8 );

/**
 * A control net (for `PatchSurface.fromControlNet`) of a smooth parametric surface f(s, t), s, t ∈ [0, 1],
 * as a grid of bicubic Hermite patches converted to Bézier form: at each patch corner the net holds
 * f, f ± f_s Δs / 3, f ± f_t Δt / 3 and the twist f_st Δs Δt / 9 (derivatives by central differences,
 * so f is sampled slightly outside [0, 1]). Neighbouring patches use the same corner data, so the
 * surface is C¹ across patch boundaries. With `closedU`, f must be periodic in s and the net omits
 * its last column.
 */
export function hermiteNet(
	rows: number,
	cols: number,
	f: ( s: number, t: number, target: Vector3 ) => void,
	closedU = false,
): Vector3[] {

	const width = 3 * cols + ( closedU ? 0 : 1 );
	const height = 3 * rows + 1;
	const ds = 1 / cols, dt = 1 / rows;
	const h = 1e-5;

	const p = new Vector3(), a = new Vector3(), b = new Vector3(), c = new Vector3(), d = new Vector3();
	const fs = new Vector3(), ft = new Vector3(), fst = new Vector3();
	const net: Vector3[] = [];

	for ( let B = 0; B < height; B ++ ) {

		const nr = Math.round( B / 3 ), db = B - 3 * nr;
		const t = nr * dt;

		for ( let A = 0; A < width; A ++ ) {

			const nc = Math.round( A / 3 ), da = A - 3 * nc;
			const s = nc * ds;

			f( s, t, p );
			f( s + h, t, a ); f( s - h, t, b );
			fs.subVectors( a, b ).divideScalar( 2 * h );
			f( s, t + h, a ); f( s, t - h, b );
			ft.subVectors( a, b ).divideScalar( 2 * h );
			f( s + h, t + h, a ); f( s - h, t + h, b ); f( s + h, t - h, c ); f( s - h, t - h, d );
			fst.copy( a ).sub( b ).sub( c ).add( d ).divideScalar( 4 * h * h );

			net.push( p.clone()
				.addScaledVector( fs, da * ds / 3 )
				.addScaledVector( ft, db * dt / 3 )
				.addScaledVector( fst, da * db * ds * dt / 9 ) );

		}

	}

	return net;

}

/**
 * A control net (closed in u, for `PatchSurface.fromControlNet` with `closedU: true`) of a surface of
 * revolution around +y: each profile point becomes a ring of `arcs` cubic arcs (an ellipse with
 * half-widths rx, rz), each row of the net one profile point. The profile is itself a Bézier control
 * polygon along v (3 · rows + 1 points). The seam (u = 0) is at the back (−z); u runs so that the
 * front (+z) has u → +x, v → +y and the normal outward, like the flat swatch. A profile point with
 * rx = rz = 0 collapses its ring to a point (a pole).
 */
export function revolutionNet( profile: ProfilePoint[], arcs = 4 ): Vector3[] {

	const kappa = ( 4 / 3 ) * Math.tan( Math.PI / ( 2 * arcs ) );
	const net: Vector3[] = [];

	for ( let B = 0; B < profile.length; B ++ ) {

		const { y, rx, rz } = profile[ B ];

		for ( let A = 0; A < 3 * arcs; A ++ ) {

			const node = Math.round( A / 3 ), da = A - 3 * node;
			const phi = - Math.PI + ( 2 * Math.PI * node ) / arcs;
			// Ring point (sin φ, cos φ) and its unit tangent (cos φ, −sin φ), scaled to the ellipse.
			const cx = Math.sin( phi ) + da * kappa * Math.cos( phi );
			const cz = Math.cos( phi ) - da * kappa * Math.sin( phi );
			net.push( new Vector3( rx * cx, y, rz * cz ) );

		}

	}

	return net;

}

/**
 * The 3 · (nodes − 1) + 1 Bézier control points of a C¹ piecewise-cubic profile through `nodes`, each
 * with its tangent (the derivative with respect to the segment's parameter): node ± tangent / 3.
 */
export function hermiteProfile( nodes: Array<{ point: ProfilePoint; tangent: ProfilePoint }> ): ProfilePoint[] {

	const out: ProfilePoint[] = [];

	for ( let k = 0; k < nodes.length; k ++ ) {

		const { point, tangent } = nodes[ k ];

		if ( k > 0 ) out.push( offset( point, tangent, - 1 / 3 ) );
		out.push( { ...point } );
		if ( k < nodes.length - 1 ) out.push( offset( point, tangent, 1 / 3 ) );

	}

	return out;

}

function offset( p: ProfilePoint, d: ProfilePoint, k: number ): ProfilePoint {

	return { y: p.y + k * d.y, rx: p.rx + k * d.rx, rz: p.rz + k * d.rz };

}

/**
 * The angle (radians, from 0 at s = 0 to 2π at s = 1) to use around a ring that `hermiteNet` turns into
 * `arcs` cubic arcs. Hermite interpolation with the true derivative of a uniform angle makes each arc's
 * handles Δφ/3 of the radius long, which dents a quarter circle by 1.5 % at its middle; the optimal
 * handle is (4/3) tan(Δφ/4). This angle equals the uniform one at the arc ends, but its derivative
 * there is larger by the ratio of the two, so the arcs come out as the best cubic circles (0.03 %).
 */
export function ringAngle( s: number, arcs: number ): number {

	const dphi = ( 2 * Math.PI ) / arcs;
	const ratio = ( 4 * Math.tan( dphi / 4 ) ) / dphi;
	return 2 * Math.PI * s + ( ( ratio - 1 ) / arcs ) * Math.sin( 2 * Math.PI * arcs * s );

}

/**
 * The net with every group of exactly coincident points replaced by one `Vector3` (the first). A
 * collapsed ring (a pole) is then one point, so a motion of the control points (Flex) moves it as one
 * and the pole cannot open into a hole.
 */
export function weldCoincident( net: Vector3[] ): Vector3[] {

	const first = new Map<string, Vector3>();
	return net.map( ( p ) => {

		const key = `${ p.x },${ p.y },${ p.z }`;
		const q = first.get( key );
		if ( q ) return q;
		first.set( key, p );
		return p;

	} );

}
