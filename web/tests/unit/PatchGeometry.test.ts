import { Vector3 } from 'three';
import { describe, expect, it } from 'vitest';

import { BezierPatch } from '../../src/viewer/geometry/BezierPatch.js';
import { PatchGeometry } from '../../src/viewer/geometry/PatchGeometry.js';
import { PatchModel } from '../../src/viewer/geometry/PatchModel.js';
import { PatchSurface } from '../../src/viewer/geometry/PatchSurface.js';
import { drape } from '../../src/viewer/models/drape.js';
import { Flex } from '../../src/viewer/models/Flex.js';
import { flatSwatch } from '../../src/viewer/models/flatSwatch.js';
import { mannequin } from '../../src/viewer/models/mannequin.js';
import { sleeve } from '../../src/viewer/models/sleeve.js';
import { attr, bitangent, vec3 } from './helpers.js';

const MODELS = {
	flatSwatch: () => flatSwatch(),
	drape: () => drape(),
	sleeve: () => sleeve(),
	// One grid of the mannequin's six: closed around, with a collapsed pole row (its base).
	mannequin: () => mannequin().surfaces[ 0 ],
};

/** A straight tube of radius 50 mm: the sleeve with no bend, taper or sloped head. */
const TUBE = { bendDegrees: 0, capRadiusMm: 50, elbowRadiusMm: 50, cuffRadiusMm: 50 };

describe( 'PatchGeometry layout', () => {

	it( 'has a vertex grid of (cols · segmentsU + 1) × (rows · segmentsV + 1) and two triangles per quad', () => {

		const geometry = new PatchGeometry( drape(), { segmentsU: 5, segmentsV: 7 } );
		const { rows, cols } = geometry.surface;
		expect( geometry.verticesU ).toBe( cols * 5 + 1 );
		expect( geometry.verticesV ).toBe( rows * 7 + 1 );
		const count = geometry.verticesU * geometry.verticesV;
		for ( const name of [ 'position', 'normal', 'uv' ] ) expect( attr( geometry, name ).count ).toBe( count );
		expect( attr( geometry, 'tangent' ).itemSize ).toBe( 4 );
		expect( geometry.getIndex()!.count ).toBe( 6 * ( geometry.verticesU - 1 ) * ( geometry.verticesV - 1 ) );
		expect( geometry.getIndex()!.array ).toBeInstanceOf( Uint16Array );
		expect( geometry.name ).toBe( 'drape' );
		expect( geometry.boundingSphere ).not.toBeNull();

	} );

	it( 'rejects bad segment counts', () => {

		expect( () => new PatchGeometry( flatSwatch(), { segmentsU: 0 } ) ).toThrow( RangeError );
		expect( () => new PatchGeometry( flatSwatch(), { segmentsV: 2.5 } ) ).toThrow( RangeError );

	} );

	it( 'triangles wind counter-clockwise seen from the normal side', () => {

		for ( const make of Object.values( MODELS ) ) {

			const geometry = new PatchGeometry( make(), { segmentsU: 6, segmentsV: 6 } );
			const index = geometry.getIndex()!;
			const pos = attr( geometry, 'position' ), nor = attr( geometry, 'normal' );
			let agree = 0, total = 0;

			for ( let f = 0; f < index.count; f += 3 ) {

				const [ a, b, c ] = [ index.getX( f ), index.getX( f + 1 ), index.getX( f + 2 ) ];
				const pa = vec3( pos, a ), e1 = vec3( pos, b ).sub( pa ), e2 = vec3( pos, c ).sub( pa );
				const face = e1.cross( e2 );
				if ( face.length() < 1e-6 ) continue; // degenerate triangles at a pole
				const n = vec3( nor, a ).add( vec3( nor, b ) ).add( vec3( nor, c ) );
				total ++;
				if ( face.dot( n ) > 0 ) agree ++;

			}

			expect( agree ).toBe( total );

		}

	} );

	it( 'clone() builds the same geometry from the same surface', () => {

		const geometry = new PatchGeometry( sleeve(), { segmentsU: 4, segmentsV: 3 } );
		const copy = geometry.clone();
		expect( copy ).toBeInstanceOf( PatchGeometry );
		expect( copy.surface ).toBe( geometry.surface );
		expect( attr( copy, 'position' ).array ).toEqual( attr( geometry, 'position' ).array );
		expect( attr( copy, 'uv' ).array ).toEqual( attr( geometry, 'uv' ).array );

	} );

} );

describe( 'PatchGeometry tangent frame', () => {

	it( 'the flat swatch: tangent +x, bitangent +y, normal +z exactly (the capture frame)', () => {

		const geometry = new PatchGeometry( flatSwatch(), { segmentsU: 8, segmentsV: 8 } );
		const nor = attr( geometry, 'normal' ), tan = attr( geometry, 'tangent' );

		for ( let k = 0; k < nor.count; k ++ ) {

			expect( [ nor.getX( k ), nor.getY( k ), nor.getZ( k ) ] ).toEqual( [ 0, 0, 1 ] );
			expect( [ tan.getX( k ), tan.getY( k ), tan.getZ( k ), tan.getW( k ) ] ).toEqual( [ 1, 0, 0, 1 ] );
			const b = bitangent( geometry, k );
			expect( [ b.x, b.y, b.z ] ).toEqual( [ 0, 1, 0 ] );

		}

	} );

	it( 'is orthonormal everywhere, with tangent along +u and bitangent along +v, on every model', () => {

		for ( const [ name, make ] of Object.entries( MODELS ) ) {

			const geometry = new PatchGeometry( make(), { segmentsU: 8, segmentsV: 8 } );
			const pos = attr( geometry, 'position' ), nor = attr( geometry, 'normal' ), tan = attr( geometry, 'tangent' );
			const nu = geometry.verticesU, nv = geometry.verticesV;

			for ( let j = 0; j < nv; j ++ ) {

				for ( let i = 0; i < nu; i ++ ) {

					const k = j * nu + i;
					const n = vec3( nor, k ), t = vec3( tan, k ), b = bitangent( geometry, k );
					expect( Number.isFinite( n.x + n.y + n.z + t.x + t.y + t.z ), name ).toBe( true );
					expect( n.length(), name ).toBeCloseTo( 1, 6 );
					expect( t.length(), name ).toBeCloseTo( 1, 6 );
					expect( Math.abs( n.dot( t ) ), name ).toBeLessThan( 1e-6 );
					expect( Math.abs( tan.getW( k ) ), name ).toBe( 1 );

					// Directions of +u and +v from the neighbouring vertices (skipping a collapsed pole row).
					const du = vec3( pos, j * nu + Math.min( i + 1, nu - 1 ) ).sub( vec3( pos, j * nu + Math.max( i - 1, 0 ) ) );
					const dv = vec3( pos, Math.min( j + 1, nv - 1 ) * nu + i ).sub( vec3( pos, Math.max( j - 1, 0 ) * nu + i ) );
					if ( du.length() > 1e-6 ) expect( t.dot( du ), name ).toBeGreaterThan( 0 );
					if ( dv.length() > 1e-6 ) expect( b.dot( dv ), name ).toBeGreaterThan( 0 );

				}

			}

		}

	} );

	it( 'a tangent-space normal tilted to image-left faces the surface\'s left (−u side)', () => {

		// The TBN three.js builds: world = t · m.x + b · m.y + n · m.z, b = w · (n × t).
		const tilt = new Vector3( - 0.6, 0, 0.8 ); // relief facing image-left in an OpenGL (+Y) normal map
		for ( const make of [ () => flatSwatch(), () => sleeve( TUBE ) ] ) {

			const geometry = new PatchGeometry( make(), { segmentsU: 4, segmentsV: 4 } );
			// The middle vertex: the swatch centre / the sleeve's front (+z).
			const k = geometry.vertexIndex( ( geometry.verticesU - 1 ) / 2, ( geometry.verticesV - 1 ) / 2 );
			const n = vec3( attr( geometry, 'normal' ), k ), t = vec3( attr( geometry, 'tangent' ), k );
			const world = t.multiplyScalar( tilt.x ).add( bitangent( geometry, k ).multiplyScalar( tilt.y ) ).add( n.multiplyScalar( tilt.z ) );
			expect( world.x ).toBeCloseTo( - 0.6, 6 ); // leans towards −x: lit by a light on the left
			expect( world.z ).toBeCloseTo( 0.8, 6 );

		}

	} );

} );

describe( 'PatchGeometry arc-length uv (mm)', () => {

	it( 'on the flat swatch uv is (x, y) from the bottom-left corner', () => {

		const geometry = new PatchGeometry( flatSwatch( { widthMm: 240, heightMm: 160 } ), { segmentsU: 8, segmentsV: 8 } );
		const pos = attr( geometry, 'position' ), uv = attr( geometry, 'uv' );

		for ( let k = 0; k < pos.count; k ++ ) {

			expect( uv.getX( k ) ).toBeCloseTo( pos.getX( k ) + 120, 3 );
			expect( uv.getY( k ) ).toBeCloseTo( pos.getY( k ) + 80, 3 );

		}

		expect( geometry.uvMax.x ).toBeCloseTo( 240, 3 );
		expect( geometry.uvMax.y ).toBeCloseTo( 160, 3 );

	} );

	it( 'is arc length, not the patch parameter: unevenly spaced control points still give uv = distance', () => {

		// A straight strip whose control points bunch up at one end, so x(u) is far from linear.
		const xs = [ 0, 2, 10, 100 ];
		const cp: Vector3[] = [];
		for ( let j = 0; j < 4; j ++ ) for ( const x of xs ) cp.push( new Vector3( x, 10 * j, 0 ) );
		const geometry = new PatchGeometry( new PatchSurface( [ new BezierPatch( cp ) ] ), { segmentsU: 20, segmentsV: 2 } );
		const pos = attr( geometry, 'position' ), uv = attr( geometry, 'uv' );
		expect( pos.getX( 1 ) ).toBeLessThan( 1 ); // the parameter really is uneven

		for ( let k = 0; k < pos.count; k ++ ) expect( uv.getX( k ) ).toBeCloseTo( pos.getX( k ), 3 );

	} );

	it( 'on curved surfaces the uv distance between neighbours matches the 3D distance within 3 %', () => {

		// The drape: in every direction. The bent sleeve: along rows in uv.x and along columns in uv.y (its
		// outer columns are longer than the inner ones through the bend, so its uv leans there).
		for ( const [ name, make, sheared ] of [ [ 'drape', MODELS.drape, false ], [ 'sleeve', MODELS.sleeve, true ] ] as const ) {

			const geometry = new PatchGeometry( make(), { segmentsU: 12, segmentsV: 12 } );
			const pos = attr( geometry, 'position' ), uv = attr( geometry, 'uv' );
			const nu = geometry.verticesU, nv = geometry.verticesV;
			let worst = 0;

			for ( let j = 0; j < nv; j ++ ) {

				for ( let i = 0; i < nu; i ++ ) {

					const k = j * nu + i;
					for ( const [ m, along ] of [ [ i + 1 < nu ? k + 1 : - 1, 'x' ], [ j + 1 < nv ? k + nu : - 1, 'y' ] ] as const ) {

						if ( m < 0 ) continue;
						const d3 = vec3( pos, k ).distanceTo( vec3( pos, m ) );
						const dx = uv.getX( k ) - uv.getX( m ), dy = uv.getY( k ) - uv.getY( m );
						const d2 = sheared ? Math.abs( along === 'x' ? dx : dy ) : Math.hypot( dx, dy );
						worst = Math.max( worst, Math.abs( d2 / d3 - 1 ) );

					}

				}

			}

			expect( worst, name ).toBeLessThan( 0.03 );

		}

	} );

	it( 'the sleeve\'s rows measure its circumference, its columns its length', () => {

		const geometry = new PatchGeometry( sleeve( { ...TUBE, lengthMm: 400, capRadiusMm: 60, cuffRadiusMm: 40 } ), { segmentsU: 16, segmentsV: 4 } );
		const uv = attr( geometry, 'uv' );
		const nu = geometry.verticesU, nv = geometry.verticesV;
		// Bottom row (cuff, r = 40), top row (head, r = 60): cubic quarter circles are within 0.03 % of round.
		expect( uv.getX( nu - 1 ) / ( 2 * Math.PI * 40 ) ).toBeCloseTo( 1, 3 );
		expect( uv.getX( nv * nu - 1 ) / ( 2 * Math.PI * 60 ) ).toBeCloseTo( 1, 3 );
		// A straight tube of radius 50: its columns are its length.
		const tube = new PatchGeometry( sleeve( { ...TUBE, lengthMm: 400 } ), { segmentsU: 16, segmentsV: 4 } );
		expect( attr( tube, 'uv' ).getY( ( tube.verticesV - 1 ) * tube.verticesU ) ).toBeCloseTo( 400, 2 );

	} );

} );

describe( 'PatchGeometry seams', () => {

	it( 'neighbouring patches share the Vector3s of their common edge', () => {

		const surface = drape();
		for ( let r = 0; r < surface.rows; r ++ ) {

			for ( let c = 0; c + 1 < surface.cols; c ++ ) {

				const a = surface.getPatch( r, c ), b = surface.getPatch( r, c + 1 );
				for ( let j = 0; j < 4; j ++ ) expect( a.getControlPoint( 3, j ) ).toBe( b.getControlPoint( 0, j ) );

			}

		}

		for ( let r = 0; r + 1 < surface.rows; r ++ ) {

			const a = surface.getPatch( r, 0 ), b = surface.getPatch( r + 1, 0 );
			for ( let i = 0; i < 4; i ++ ) expect( a.getControlPoint( i, 3 ) ).toBe( b.getControlPoint( i, 0 ) );

		}

	} );

	it( 'patch edges meet exactly and seam vertices are single vertices (no cracks)', () => {

		const surface = drape();
		const geometry = new PatchGeometry( surface, { segmentsU: 6, segmentsV: 6 } );
		const pos = attr( geometry, 'position' );
		const a = new Vector3(), b = new Vector3();

		for ( let r = 0; r < surface.rows; r ++ ) {

			for ( let c = 0; c + 1 < surface.cols; c ++ ) {

				for ( let s = 0; s <= 6; s ++ ) {

					const v = s / 6;
					surface.getPatch( r, c ).evaluate( 1, v, a );
					surface.getPatch( r, c + 1 ).evaluate( 0, v, b );
					expect( a.equals( b ) ).toBe( true );
					const k = geometry.vertexIndex( 6 * ( c + 1 ), 6 * r + s );
					expect( [ pos.getX( k ), pos.getY( k ), pos.getZ( k ) ] ).toEqual( a.toArray().map( Math.fround ) );

				}

			}

		}

		// No duplicated vertices on an open surface: every position is distinct, and every interior
		// vertex (seam vertices included) is used by the six triangles around it.
		const keys = new Set<string>();
		for ( let k = 0; k < pos.count; k ++ ) keys.add( `${ pos.getX( k ) },${ pos.getY( k ) },${ pos.getZ( k ) }` );
		expect( keys.size ).toBe( pos.count );

		const uses = new Uint32Array( pos.count );
		const index = geometry.getIndex()!;
		for ( let f = 0; f < index.count; f ++ ) uses[ index.getX( f ) ] ++;
		for ( let j = 1; j < geometry.verticesV - 1; j ++ ) {

			for ( let i = 1; i < geometry.verticesU - 1; i ++ ) expect( uses[ geometry.vertexIndex( i, j ) ] ).toBe( 6 );

		}

	} );

	it( 'normals and uv are continuous across patch seams', () => {

		const geometry = new PatchGeometry( drape(), { segmentsU: 16, segmentsV: 16 } );
		const nor = attr( geometry, 'normal' ), uv = attr( geometry, 'uv' );
		const surface = geometry.surface;
		const n = new Vector3();

		for ( let c = 1; c < surface.cols; c ++ ) {

			for ( let j = 0; j < geometry.verticesV; j ++ ) {

				const i = 16 * c;
				const k = geometry.vertexIndex( i, j );
				// The patch on the left gives the same normal at its u = 1 edge (C¹ surface).
				const r = Math.min( Math.floor( j / 16 ), surface.rows - 1 );
				surface.getPatch( r, c - 1 ).normalAt( 1, j / 16 - r, n );
				expect( n.distanceTo( vec3( nor, k ) ) ).toBeLessThan( 1e-5 );
				// uv steps evenly through the seam: no jump.
				const left = uv.getX( k ) - uv.getX( k - 1 ), right = uv.getX( k + 1 ) - uv.getX( k );
				expect( left / right ).toBeGreaterThan( 0.8 );
				expect( left / right ).toBeLessThan( 1.25 );
				expect( Math.abs( uv.getY( k + 1 ) - uv.getY( k - 1 ) ) ).toBeLessThan( 0.5 );

			}

		}

	} );

	it( 'the sleeve is closed: the seam columns coincide, with the uv running on around', () => {

		const surface = sleeve();
		expect( surface.closedU ).toBe( true );
		const a = new Vector3(), b = new Vector3(), na = new Vector3(), nb = new Vector3();

		for ( let r = 0; r < surface.rows; r ++ ) {

			for ( let s = 0; s <= 8; s ++ ) {

				surface.getPatch( r, surface.cols - 1 ).evaluate( 1, s / 8, a );
				surface.getPatch( r, 0 ).evaluate( 0, s / 8, b );
				expect( a.equals( b ) ).toBe( true );
				surface.getPatch( r, surface.cols - 1 ).normalAt( 1, s / 8, na );
				surface.getPatch( r, 0 ).normalAt( 0, s / 8, nb );
				expect( na.distanceTo( nb ) ).toBeLessThan( 1e-9 );

			}

		}

		const geometry = new PatchGeometry( surface, { segmentsU: 8, segmentsV: 8 } );
		const pos = attr( geometry, 'position' ), nor = attr( geometry, 'normal' ), tan = attr( geometry, 'tangent' ), uv = attr( geometry, 'uv' );
		const nu = geometry.verticesU;

		for ( let j = 0; j < geometry.verticesV; j ++ ) {

			const first = j * nu, last = j * nu + nu - 1;
			for ( const x of [ pos, nor, tan ] ) {

				for ( let c = 0; c < x.itemSize; c ++ ) expect( x.getComponent( last, c ) ).toBe( x.getComponent( first, c ) );

			}

			expect( uv.getX( first ) ).toBe( 0 );
			expect( uv.getX( last ) ).toBeGreaterThan( 2 * Math.PI * 39 ); // the cuff's radius is 40 mm
			expect( uv.getY( last ) ).toBeCloseTo( uv.getY( first ), 3 );

		}

	} );

} );

describe( 'PatchGeometry of several grids (PatchModel)', () => {

	/** Two flat 100 mm squares side by side; the second's v = 0 edge is the first's u = 1 edge, reversed. */
	function twoGrids(): PatchModel {

		const a: Vector3[] = [];
		for ( let j = 0; j < 4; j ++ ) for ( let i = 0; i < 4; i ++ ) a.push( new Vector3( 100 * i / 3, 100 * j / 3, 0 ) );
		const b: Vector3[] = [];
		for ( let j = 0; j < 4; j ++ ) {

			for ( let i = 0; i < 4; i ++ ) {

				// B(u, v) = (100 + 100 v, 100 (1 − u)): ∂u × ∂v = +z. Its v = 0 row is A's u = 1 column, top down.
				b.push( j === 0 ? a[ 4 * ( 3 - i ) + 3 ] : new Vector3( 100 + 100 * j / 3, 100 * ( 1 - i / 3 ), 0 ) );

			}

		}

		return new PatchModel( [ new PatchSurface( [ new BezierPatch( a ) ], { name: 'a' } ), new PatchSurface( [ new BezierPatch( b ) ], { name: 'b' } ) ] );

	}

	it( 'lists shared control points once and tessellates every grid into one geometry', () => {

		const model = twoGrids();
		expect( model.controlPoints.length ).toBe( 16 + 16 - 4 );
		expect( model.patchCount ).toBe( 2 );
		const geometry = new PatchGeometry( model, { segmentsU: 4, segmentsV: 4 } );
		expect( geometry.name ).toBe( 'a' );
		expect( geometry.grids.map( ( g ) => g.vertexOffset ) ).toEqual( [ 0, 25 ] );
		expect( attr( geometry, 'position' ).count ).toBe( 50 );
		expect( geometry.getIndex()!.count ).toBe( 2 * 6 * 16 );
		// The shared edge: 5 vertices of b, each paired with a's vertex at the same point.
		expect( geometry.seams.length ).toBe( 2 * 5 );
		for ( let s = 0; s < geometry.seams.length; s += 2 ) {

			expect( geometry.seams[ s ] ).toBeGreaterThanOrEqual( 25 );
			expect( geometry.seams[ s + 1 ] ).toBeLessThan( 25 );

		}

		// Each grid keeps its own uv, in mm.
		expect( geometry.grids[ 1 ].uvMax.x ).toBeCloseTo( 100, 3 );
		expect( geometry.uvMax.y ).toBeCloseTo( 100, 3 );

	} );

	it( 'keeps the seam closed through a flex of both grids: one position, one normal either side', () => {

		const model = twoGrids();
		const geometry = new PatchGeometry( model, { segmentsU: 4, segmentsV: 4 } );
		const flex = new Flex( model, { amplitudeMm: 10, wavelengthMm: 90, direction: new Vector3( 1, 0.3, 0 ) } );
		const pos = attr( geometry, 'position' ), nor = attr( geometry, 'normal' ), tan = attr( geometry, 'tangent' );
		const a = new Vector3(), b = new Vector3();
		flex.update( 0.8 );
		geometry.update();
		let lifted = 0;

		for ( let s = 0; s < geometry.seams.length; s += 2 ) {

			const to = geometry.seams[ s ], from = geometry.seams[ s + 1 ];
			// The two patches evaluate the shared edge at the same points (same control points, reversed).
			expect( geometry.evaluateVertex( to, a ).distanceTo( geometry.evaluateVertex( from, b ) ) ).toBeLessThan( 1e-9 );
			expect( vec3( pos, to ).equals( vec3( pos, from ) ) ).toBe( true );
			expect( vec3( nor, to ).distanceTo( vec3( nor, from ) ) ).toBeLessThan( 1e-6 );
			expect( Math.abs( vec3( nor, to ).dot( vec3( tan, to ) ) ) ).toBeLessThan( 1e-6 );
			lifted = Math.max( lifted, Math.abs( pos.getZ( to ) ) );

		}

		expect( lifted ).toBeGreaterThan( 1 );

	} );

} );
