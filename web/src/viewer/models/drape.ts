import { Vector3 } from 'three';

import { PatchSurface } from '../geometry/PatchSurface.js';
import { DRAPE_NET } from './drapeNet.generated.js';

export interface DrapeOptions {
	name?: string;
}

/**
 * A curtain hanging in irregular folds from rings on a rod: the shape of a cloth simulation
 * (web/tools/drape_fit.py: position-based dynamics of a gathered sheet, seeded), fitted by least squares
 * with a uniform bicubic B-spline surface (DRAPE_NET; fit error in its header), whose spans are the
 * rows × cols Bézier patches, C² across every edge. About 320 × 470 mm, centred on the origin, facing
 * +z: u → +x along the rod, v → +y up the drop. The cloth is 420 mm wide at rest, so its uv (arc length,
 * mm) runs further across than the hanging width.
 */
export function drape( options: DrapeOptions = {} ): PatchSurface {

	const { name = 'drape' } = options;
	const { rows, cols, points } = DRAPE_NET;
	const width = cols + 3;
	const control = ( r: number, c: number, target: Vector3 ) => {

		const k = 3 * ( r * width + c );
		return target.set( points[ k ], points[ k + 1 ], points[ k + 2 ] );

	};

	// B-spline → Bézier along u for every control row, then along v for every column of the result.
	const across: Vector3[][] = [];
	for ( let r = 0; r < rows + 3; r ++ ) across.push( bezierFromBSpline( cols, ( c, t ) => control( r, c, t ) ) );
	const columns = [];
	for ( let c = 0; c < 3 * cols + 1; c ++ ) columns.push( bezierFromBSpline( rows, ( r, t ) => t.copy( across[ r ][ c ] ) ) );

	const net: Vector3[] = [];
	for ( let r = 0; r < 3 * rows + 1; r ++ ) for ( let c = 0; c < 3 * cols + 1; c ++ ) net.push( columns[ c ][ r ] );
	return PatchSurface.fromControlNet( net, { name, rows, cols } );

}

/**
 * The 3 · spans + 1 Bézier points of a uniform cubic B-spline with spans + 3 control points d: per span,
 * (d0 + 4 d1 + d2) / 6, (2 d1 + d2) / 3, (d1 + 2 d2) / 3, and the next span's first point. Neighbouring
 * spans share their end point and its handles are collinear and equal: C² by construction.
 */
function bezierFromBSpline( spans: number, point: ( k: number, target: Vector3 ) => Vector3 ): Vector3[] {

	const d = [];
	for ( let k = 0; k < spans + 3; k ++ ) d.push( point( k, new Vector3() ) );
	const out: Vector3[] = [];

	for ( let i = 0; i < spans; i ++ ) {

		out.push( new Vector3().addScaledVector( d[ i ], 1 / 6 ).addScaledVector( d[ i + 1 ], 4 / 6 ).addScaledVector( d[ i + 2 ], 1 / 6 ) );
		out.push( new Vector3().addScaledVector( d[ i + 1 ], 2 / 3 ).addScaledVector( d[ i + 2 ], 1 / 3 ) );
		out.push( new Vector3().addScaledVector( d[ i + 1 ], 1 / 3 ).addScaledVector( d[ i + 2 ], 2 / 3 ) );

	}

	out.push( new Vector3().addScaledVector( d[ spans ], 1 / 6 ).addScaledVector( d[ spans + 1 ], 4 / 6 ).addScaledVector( d[ spans + 2 ], 1 / 6 ) );
	return out;

}
