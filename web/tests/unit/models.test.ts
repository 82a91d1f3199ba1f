import { Box3, Vector3 } from 'three';
import { describe, expect, it } from 'vitest';

import { PatchGeometry } from '../../src/viewer/geometry/PatchGeometry.js';
import { drape } from '../../src/viewer/models/drape.js';
import { flatSwatch } from '../../src/viewer/models/flatSwatch.js';
import { mannequin } from '../../src/viewer/models/mannequin.js';
import { sleeve } from '../../src/viewer/models/sleeve.js';
import { attr, vec3 } from './helpers.js';

function size( geometry: PatchGeometry ): Vector3 {

	geometry.computeBoundingBox();
	return geometry.boundingBox!.getSize( new Vector3() );

}

describe( 'models', () => {

	it( 'flatSwatch: 2 × 2 patches, centred, in the x–y plane', () => {

		const surface = flatSwatch( { widthMm: 300, heightMm: 120 } );
		expect( [ surface.rows, surface.cols, surface.name ] ).toEqual( [ 2, 2, 'flat swatch' ] );
		const box = surface.computeBoundingBox( new Box3() );
		expect( box.min.toArray() ).toEqual( [ - 150, - 60, 0 ] );
		expect( box.max.toArray() ).toEqual( [ 150, 60, 0 ] );

	} );

	it( 'drape: hangs in folds along z, deeper at the hem, drooping in the middle', () => {

		const surface = drape( { widthMm: 300, heightMm: 400, folds: 3, foldDepthMm: 20, droopMm: 10 } );
		expect( [ surface.rows, surface.cols ] ).toEqual( [ 3, 6 ] );
		const geometry = new PatchGeometry( surface, { segmentsU: 16, segmentsV: 8 } );
		const s = size( geometry );
		expect( s.x ).toBeCloseTo( 300, 0 );
		expect( s.z ).toBeGreaterThan( 20 ); // folds front to back
		expect( s.z ).toBeLessThan( 42 );

		const p = new Vector3();
		// Top corners vs top middle: the droop.
		const corner = surface.evaluate( 0, surface.rows, new Vector3() );
		surface.evaluate( surface.cols / 2, surface.rows, p );
		expect( corner.y - p.y ).toBeCloseTo( 10, 3 );
		// Folds deepen downwards: the hem's z range is larger than the top's.
		const range = ( V: number ) => {

			let lo = Infinity, hi = - Infinity;
			for ( let U = 0; U <= surface.cols; U += 1 / 8 ) {

				surface.evaluate( U, V, p );
				lo = Math.min( lo, p.z ); hi = Math.max( hi, p.z );

			}

			return hi - lo;

		};

		expect( range( 0 ) ).toBeGreaterThan( 2 * range( surface.rows ) );
		// The cloth is longer across than its hanging width.
		expect( geometry.uvMax.x ).toBeGreaterThan( 310 );

	} );

	it( 'sleeve: a closed tapered tube of 4 × 2 patches with outward normals', () => {

		const surface = sleeve( { lengthMm: 420, radiusMm: 55, cuffRadiusMm: 42 } );
		expect( [ surface.rows, surface.cols, surface.closedU ] ).toEqual( [ 2, 4, true ] );
		const geometry = new PatchGeometry( surface, { segmentsU: 8, segmentsV: 8 } );
		const pos = attr( geometry, 'position' ), nor = attr( geometry, 'normal' );

		for ( let k = 0; k < pos.count; k ++ ) {

			const p = vec3( pos, k ), n = vec3( nor, k );
			const radius = Math.hypot( p.x, p.z );
			const expected = 42 + ( 55 - 42 ) * ( p.y + 210 ) / 420;
			expect( Math.abs( radius / expected - 1 ) ).toBeLessThan( 3e-4 );
			expect( n.x * p.x + n.z * p.z ).toBeGreaterThan( 0 );

		}

		// The front (U = 2, +z) has the capture frame's orientation.
		const n = surface.normalAt( 2, 1, new Vector3() );
		expect( n.z ).toBeGreaterThan( 0.99 );

	} );

	it( 'mannequin: 4 × 3 patches, neck pole with finite normals along +y, outward everywhere', () => {

		const surface = mannequin();
		expect( [ surface.rows, surface.cols, surface.closedU ] ).toEqual( [ 3, 4, true ] );
		const geometry = new PatchGeometry( surface, { segmentsU: 12, segmentsV: 12 } );
		const pos = attr( geometry, 'position' ), nor = attr( geometry, 'normal' ), tan = attr( geometry, 'tangent' );
		const nu = geometry.verticesU, nv = geometry.verticesV;

		const s = size( geometry );
		expect( s.y ).toBeCloseTo( 560, 3 );
		expect( s.x ).toBeGreaterThan( s.z ); // wider than deep

		// The top row is the pole: one point, normal +y, tangents finite and unit.
		const pole = vec3( pos, ( nv - 1 ) * nu );
		for ( let i = 0; i < nu; i ++ ) {

			const k = ( nv - 1 ) * nu + i;
			expect( vec3( pos, k ).distanceTo( pole ) ).toBeLessThan( 1e-4 );
			expect( vec3( nor, k ).distanceTo( new Vector3( 0, 1, 0 ) ) ).toBeLessThan( 1e-6 );
			expect( vec3( tan, k ).length() ).toBeCloseTo( 1, 6 );
			// The limit of the normals just below the pole.
			const inside = surface.normalAt( i / 12, surface.rows - 1e-4, new Vector3() );
			expect( inside.distanceTo( vec3( nor, k ) ) ).toBeLessThan( 1e-3 );

		}

		// Outward: the normal points away from the axis (or up, near the flat shoulders).
		for ( let k = 0; k < pos.count; k ++ ) {

			const p = vec3( pos, k ), n = vec3( nor, k );
			expect( n.x * p.x + n.z * p.z + n.y * Math.max( p.y, 0 ) ).toBeGreaterThanOrEqual( 0 );

		}

	} );

	it( 'names can be set', () => {

		expect( sleeve( { name: 'left sleeve' } ).name ).toBe( 'left sleeve' );
		expect( mannequin( { name: 'torso' } ).name ).toBe( 'torso' );

	} );

} );
