import { Vector3 } from 'three';
import { describe, expect, it } from 'vitest';

import { BezierPatch } from '../../src/viewer/geometry/BezierPatch.js';
import { QUARTER_CIRCLE_KAPPA } from '../../src/viewer/models/controlNets.js';
import { deCasteljau, parameterGrid, randomPatch } from './helpers.js';

const PARAMS = parameterGrid( 8 ); // 0, 0.125, …, 1: corners and edges included

function expectVecClose( actual: Vector3, expected: Vector3, tolerance: number ): void {

	expect( actual.distanceTo( expected ), `${ actual.toArray() } vs ${ expected.toArray() }` ).toBeLessThanOrEqual( tolerance );

}

/** A quarter dome (a patch of a sphere-like cap): its v = 1 row collapses to the pole (0, 100, 0). */
function domePatch(): BezierPatch {

	const k = QUARTER_CIRCLE_KAPPA;
	const ring = [ [ 0, 1 ], [ k, 1 ], [ 1, k ], [ 1, 0 ] ]; // (x, z) of a quarter circle, from +z to +x
	const profile = [ [ 100, 0 ], [ 100, 100 * k ], [ 100 * k, 100 ], [ 0, 100 ] ]; // (radius, y), v from equator to pole
	const cp: Vector3[] = [];
	for ( const [ r, y ] of profile ) for ( const [ x, z ] of ring ) cp.push( new Vector3( r * x, y, r * z ) );
	return new BezierPatch( cp );

}

/** A quarter cone: rows linear from a ring of radius 80 at y = 0 to the apex (0, 120, 0) at v = 1. */
function conePatch(): BezierPatch {

	const k = QUARTER_CIRCLE_KAPPA;
	const ring = [ [ 0, 1 ], [ k, 1 ], [ 1, k ], [ 1, 0 ] ];
	const apex = new Vector3( 0, 120, 0 );
	const cp: Vector3[] = [];
	for ( let j = 0; j < 4; j ++ ) {

		for ( const [ x, z ] of ring ) cp.push( new Vector3( 80 * x, 0, 80 * z ).lerp( apex, j / 3 ) );

	}

	return new BezierPatch( cp );

}

describe( 'BezierPatch evaluation', () => {

	it( 'needs 16 control points', () => {

		expect( () => new BezierPatch( [ new Vector3() ] ) ).toThrow( RangeError );

	} );

	it( 'matches the de Casteljau construction', () => {

		for ( const seed of [ 1, 2, 3 ] ) {

			const patch = randomPatch( seed );
			const p = new Vector3();
			for ( const u of PARAMS ) for ( const v of PARAMS ) {

				expectVecClose( patch.evaluate( u, v, p ), deCasteljau( patch.controlPoints, u, v ), 1e-10 );

			}

		}

	} );

	it( 'interpolates the corner control points exactly', () => {

		const patch = randomPatch( 4 );
		const p = new Vector3();
		expect( patch.evaluate( 0, 0, p ).equals( patch.getControlPoint( 0, 0 ) ) ).toBe( true );
		expect( patch.evaluate( 1, 0, p ).equals( patch.getControlPoint( 3, 0 ) ) ).toBe( true );
		expect( patch.evaluate( 0, 1, p ).equals( patch.getControlPoint( 0, 3 ) ) ).toBe( true );
		expect( patch.evaluate( 1, 1, p ).equals( patch.getControlPoint( 3, 3 ) ) ).toBe( true );

	} );

	it( 'derivatives() also returns the position', () => {

		const patch = randomPatch( 5 );
		const p = new Vector3(), q = new Vector3(), du = new Vector3(), dv = new Vector3();
		patch.derivatives( 0.3, 0.7, p, du, dv );
		expect( p.equals( patch.evaluate( 0.3, 0.7, q ) ) ).toBe( true );

	} );

} );

describe( 'BezierPatch derivatives', () => {

	const h = 1e-5;

	it( 'first derivatives match central finite differences (1e-5 relative), corners included', () => {

		for ( const seed of [ 6, 7, 8 ] ) {

			const patch = randomPatch( seed );
			const du = new Vector3(), dv = new Vector3(), a = new Vector3(), b = new Vector3();

			for ( const u of PARAMS ) for ( const v of PARAMS ) {

				patch.derivatives( u, v, null, du, dv );
				const fdu = patch.evaluate( u + h, v, a ).sub( patch.evaluate( u - h, v, b ) ).divideScalar( 2 * h ).clone();
				const fdv = patch.evaluate( u, v + h, a ).sub( patch.evaluate( u, v - h, b ) ).divideScalar( 2 * h );
				expectVecClose( du, fdu, 1e-5 * du.length() );
				expectVecClose( dv, fdv, 1e-5 * dv.length() );

			}

		}

	} );

	it( 'second derivatives match finite differences of the first', () => {

		const patch = randomPatch( 9 );
		const uu = new Vector3(), uv = new Vector3(), vv = new Vector3();
		const a = new Vector3(), b = new Vector3(), c = new Vector3(), d = new Vector3();

		for ( const u of PARAMS ) for ( const v of PARAMS ) {

			patch.secondDerivatives( u, v, uu, uv, vv );
			patch.derivatives( u + h, v, null, a, c );
			patch.derivatives( u - h, v, null, b, d );
			const fduu = a.clone().sub( b ).divideScalar( 2 * h );
			const fduv = c.clone().sub( d ).divideScalar( 2 * h );
			patch.derivatives( u, v + h, null, a, c );
			patch.derivatives( u, v - h, null, b, d );
			const fdvv = c.clone().sub( d ).divideScalar( 2 * h );
			const fdvu = a.clone().sub( b ).divideScalar( 2 * h );
			const scale = Math.max( uu.length(), uv.length(), vv.length() );
			expectVecClose( uu, fduu, 1e-5 * scale );
			expectVecClose( uv, fduv, 1e-5 * scale );
			expectVecClose( uv, fdvu, 1e-5 * scale );
			expectVecClose( vv, fdvv, 1e-5 * scale );

		}

	} );

	it( 'normalAt is the normalised cross product of the derivatives', () => {

		const patch = randomPatch( 10 );
		const du = new Vector3(), dv = new Vector3(), n = new Vector3();

		for ( const u of PARAMS ) for ( const v of PARAMS ) {

			patch.derivatives( u, v, null, du, dv );
			const expected = du.clone().cross( dv ).normalize();
			patch.normalAt( u, v, n );
			expectVecClose( n, expected, 1e-12 );
			expect( n.length() ).toBeCloseTo( 1, 14 );

		}

	} );

	it( 'a patch with u → +x, v → +y faces +z exactly', () => {

		const cp: Vector3[] = [];
		for ( let j = 0; j < 4; j ++ ) for ( let i = 0; i < 4; i ++ ) cp.push( new Vector3( 7 * i, 11 * j, 0 ) );
		const patch = new BezierPatch( cp );
		const n = new Vector3();

		for ( const u of PARAMS ) for ( const v of PARAMS ) {

			expect( patch.normalAt( u, v, n ).toArray() ).toEqual( [ 0, 0, 1 ] );

		}

	} );

} );

describe( 'BezierPatch degenerate edges', () => {

	it( 'a collapsed row (dome pole): finite unit normals, equal to the limit from inside', () => {

		const patch = domePatch();
		const du = new Vector3(), dv = new Vector3();

		for ( const u of PARAMS ) {

			// ∂P/∂u really vanishes on the pole row.
			patch.derivatives( u, 1, null, du, dv );
			expect( du.length() ).toBeLessThan( 1e-12 );

			const n = patch.normalAt( u, 1, new Vector3() );
			expect( Number.isFinite( n.x + n.y + n.z ) ).toBe( true );
			expect( n.length() ).toBeCloseTo( 1, 12 );
			// The dome's pole normal is the axis, whatever u.
			expectVecClose( n, new Vector3( 0, 1, 0 ), 1e-9 );

			// Continuity: the normals just inside converge to it.
			let previous = Infinity;
			for ( const d of [ 1e-2, 1e-3, 1e-4, 1e-5 ] ) {

				const inside = patch.normalAt( u, 1 - d, new Vector3() );
				const gap = inside.distanceTo( n );
				expect( gap ).toBeLessThan( previous );
				previous = gap;

			}

			expect( previous ).toBeLessThan( 1e-4 );

		}

	} );

	it( 'a collapsed row: the regularised ∂P/∂u is the limit direction of the tangent', () => {

		const patch = domePatch();
		const du = new Vector3(), dv = new Vector3(), n = new Vector3();
		const du2 = new Vector3(), dv2 = new Vector3();

		for ( const u of PARAMS ) {

			patch.frame( u, 1, null, du, dv, n );
			patch.derivatives( u, 1 - 1e-6, null, du2, dv2 );
			expectVecClose( du.clone().normalize(), du2.normalize(), 1e-5 );
			expectVecClose( dv.clone().normalize(), dv2.normalize(), 1e-5 );

		}

	} );

	it( 'a cone apex: the normal at the apex equals the (constant) normal along the generator', () => {

		const patch = conePatch();

		for ( const u of PARAMS ) {

			const apex = patch.normalAt( u, 1, new Vector3() );
			expect( apex.length() ).toBeCloseTo( 1, 12 );
			// A ruled cone's normal is constant along each generator line u = const.
			expectVecClose( apex, patch.normalAt( u, 0.4, new Vector3() ), 1e-12 );
			expectVecClose( apex, patch.normalAt( u, 0, new Vector3() ), 1e-12 );

		}

	} );

	it( 'collapsed rows and columns on every side', () => {

		const base = domePatch();
		// Transpose (pole at u = 1) and reverse (pole at v = 0 and u = 0), flipping one axis to keep the orientation.
		const at = ( i: number, j: number ) => base.getControlPoint( i, j );
		const variants: Array<{ patch: BezierPatch; pole: ( t: number ) => [ number, number ] }> = [
			{ patch: base, pole: ( t ) => [ t, 1 ] },
			{ patch: new BezierPatch( build( ( i, j ) => at( 3 - i, 3 - j ) ) ), pole: ( t ) => [ t, 0 ] },
			{ patch: new BezierPatch( build( ( i, j ) => at( j, i ) ) ), pole: ( t ) => [ 1, t ] },
			{ patch: new BezierPatch( build( ( i, j ) => at( 3 - j, 3 - i ) ) ), pole: ( t ) => [ 0, t ] },
		];

		for ( const { patch, pole } of variants ) {

			for ( const t of PARAMS ) {

				const [ u, v ] = pole( t );
				const n = patch.normalAt( u, v, new Vector3() );
				expect( n.length() ).toBeCloseTo( 1, 12 );
				const iu = u === 0 ? 1e-5 : u === 1 ? 1 - 1e-5 : u;
				const iv = v === 0 ? 1e-5 : v === 1 ? 1 - 1e-5 : v;
				const inside = patch.normalAt( iu, iv, new Vector3() );
				expectVecClose( n, inside, 1e-4 );
				expect( Math.abs( n.y ) ).toBeCloseTo( 1, 9 );

			}

		}

	} );

	it( 'a doubly collapsed row (both derivatives vanish) still gives the limit', () => {

		const base = domePatch();
		// Rows 2 and 3 both at the pole: ∂P/∂u and ∂P/∂v both vanish at v = 1.
		const cp = build( ( i, j ) => ( j >= 2 ? base.getControlPoint( 0, 3 ) : base.getControlPoint( i, j ) ) );
		const patch = new BezierPatch( cp );

		for ( const u of PARAMS ) {

			const n = patch.normalAt( u, 1, new Vector3() );
			expect( n.length() ).toBeCloseTo( 1, 12 );
			expectVecClose( n, patch.normalAt( u, 1 - 1e-4, new Vector3() ), 1e-3 );

		}

	} );

	it( 'a fully collapsed patch gives a finite fallback frame', () => {

		const patch = new BezierPatch( build( () => new Vector3( 1, 2, 3 ) ) );
		const du = new Vector3(), dv = new Vector3(), n = new Vector3();
		patch.frame( 0.5, 0.5, null, du, dv, n );
		expect( n.toArray() ).toEqual( [ 0, 0, 1 ] );
		expect( du.toArray() ).toEqual( [ 1, 0, 0 ] );
		expect( dv.toArray() ).toEqual( [ 0, 1, 0 ] );

	} );

} );

function build( f: ( i: number, j: number ) => Vector3 ): Vector3[] {

	const cp: Vector3[] = [];
	for ( let j = 0; j < 4; j ++ ) for ( let i = 0; i < 4; i ++ ) cp.push( f( i, j ).clone() );
	return cp;

}
