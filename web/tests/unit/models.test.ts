import { Box3, Vector3 } from 'three';
import { describe, expect, it } from 'vitest';

import { PatchGeometry } from '../../src/viewer/geometry/PatchGeometry.js';
import { PatchModel } from '../../src/viewer/geometry/PatchModel.js';
import type { PatchSurface } from '../../src/viewer/geometry/PatchSurface.js';
import { createCatalogueModel, MODEL_NAMES } from '../../src/viewer/models/catalogueModels.js';
import { drape } from '../../src/viewer/models/drape.js';
import { DRAPE_NET } from '../../src/viewer/models/drapeNet.generated.js';
import { flatSwatch } from '../../src/viewer/models/flatSwatch.js';
import { Flex } from '../../src/viewer/models/Flex.js';
import { mannequin } from '../../src/viewer/models/mannequin.js';
import { sleeve } from '../../src/viewer/models/sleeve.js';
import { attr, random, vec3 } from './helpers.js';

function size( geometry: PatchGeometry ): Vector3 {

	geometry.computeBoundingBox();
	return geometry.boundingBox!.getSize( new Vector3() );

}

/** Length of the surface's row at V, U = 0 → cols (numerically, fine steps). */
function rowLength( surface: PatchSurface, V: number, steps = 2000 ): number {

	const a = new Vector3(), b = new Vector3();
	let length = 0;
	surface.evaluate( 0, V, a );
	for ( let k = 1; k <= steps; k ++ ) {

		surface.evaluate( ( k / steps ) * surface.cols, V, b );
		length += a.distanceTo( b );
		a.copy( b );

	}

	return length;

}

/** The centroid of each row of a grid's vertices. */
function rowCentroids( geometry: PatchGeometry, grid: number ): Vector3[] {

	const pos = attr( geometry, 'position' );
	const { verticesU: nu, verticesV: nv } = geometry.grids[ grid ];
	const out: Vector3[] = [];
	for ( let j = 0; j < nv; j ++ ) {

		const c = new Vector3();
		for ( let i = 0; i < nu - 1; i ++ ) c.add( vec3( pos, geometry.vertexIndex( i, j, grid ) ) ); // the last repeats the first
		out.push( c.divideScalar( nu - 1 ) );

	}

	return out;

}

/**
 * Per grid: Σ over its triangles of (centroid − origin) · (area vector by winding). For a grid whose
 * triangles wind counter-clockwise seen from outside, this flux of the position field is positive
 * (3 × the volume it closes off with the origin), and negative if the grid were turned inside out.
 */
function outwardFlux( geometry: PatchGeometry, grid: number, origin: Vector3 ): number {

	const pos = attr( geometry, 'position' );
	const index = geometry.getIndex()!;
	const { verticesU: nu, verticesV: nv } = geometry.grids[ grid ];
	const first = 6 * geometry.grids.slice( 0, grid ).reduce( ( s, g ) => s + ( g.verticesU - 1 ) * ( g.verticesV - 1 ), 0 );
	let flux = 0;
	const a = new Vector3(), b = new Vector3(), c = new Vector3(), m = new Vector3();

	for ( let f = first; f < first + 6 * ( nu - 1 ) * ( nv - 1 ); f += 3 ) {

		a.copy( vec3( pos, index.getX( f ) ) ); b.copy( vec3( pos, index.getX( f + 1 ) ) ); c.copy( vec3( pos, index.getX( f + 2 ) ) );
		m.copy( a ).add( b ).add( c ).divideScalar( 3 ).sub( origin );
		flux += m.dot( b.sub( a ).cross( c.sub( a ) ) ) / 2;

	}

	return flux;

}

/** Every triangle's winding agrees with its vertex normals (the front face is the normal's side). */
function expectWindingMatchesNormals( geometry: PatchGeometry ): void {

	const index = geometry.getIndex()!;
	const pos = attr( geometry, 'position' ), nor = attr( geometry, 'normal' );
	let disagree = 0;

	for ( let f = 0; f < index.count; f += 3 ) {

		const [ a, b, c ] = [ index.getX( f ), index.getX( f + 1 ), index.getX( f + 2 ) ];
		const pa = vec3( pos, a ), face = vec3( pos, b ).sub( pa ).cross( vec3( pos, c ).sub( pa ) );
		if ( face.length() < 1e-6 ) continue; // collapsed triangles at a pole
		const n = vec3( nor, a ).add( vec3( nor, b ) ).add( vec3( nor, c ) );
		if ( face.dot( n ) <= 0 ) disagree ++;

	}

	expect( disagree, geometry.name ).toBe( 0 );

}

/**
 * Edges (by their end positions) used by exactly one triangle: the mesh's open boundary. A crack between
 * grids would show up here; zero-length edges of collapsed pole triangles are skipped.
 */
function openEdges( geometry: PatchGeometry ): number {

	const pos = attr( geometry, 'position' );
	const index = geometry.getIndex()!;
	const key = ( k: number ) => `${ pos.getX( k ) },${ pos.getY( k ) },${ pos.getZ( k ) }`;
	const uses = new Map<string, number>();

	for ( let f = 0; f < index.count; f += 3 ) {

		for ( let e = 0; e < 3; e ++ ) {

			const a = key( index.getX( f + e ) ), b = key( index.getX( f + ( e + 1 ) % 3 ) );
			if ( a === b ) continue;
			const edge = a < b ? `${ a }|${ b }` : `${ b }|${ a }`;
			uses.set( edge, ( uses.get( edge ) ?? 0 ) + 1 );

		}

	}

	let open = 0;
	for ( const n of uses.values() ) if ( n === 1 ) open ++;
	return open;

}

describe( 'models', () => {

	it( 'flatSwatch: 2 × 2 patches, centred, in the x–y plane', () => {

		const surface = flatSwatch( { widthMm: 300, heightMm: 120 } );
		expect( [ surface.rows, surface.cols, surface.name ] ).toEqual( [ 2, 2, 'flat swatch' ] );
		const box = surface.computeBoundingBox( new Box3() );
		expect( box.min.toArray() ).toEqual( [ - 150, - 60, 0 ] );
		expect( box.max.toArray() ).toEqual( [ 150, 60, 0 ] );

	} );

	it( 'every catalogue model: 30–60k triangles (the swatch 4.6k), one geometry, radius framing its box', () => {

		const triangles: Record<string, number> = {};
		for ( const name of MODEL_NAMES ) {

			const model = createCatalogueModel( name );
			triangles[ name ] = model.geometry.getIndex()!.count / 3;
			expect( model.patches ).toBeInstanceOf( PatchModel );
			expect( model.geometry.model ).toBe( model.patches );
			model.geometry.computeBoundingBox();
			const box = model.geometry.boundingBox!;
			expect( model.radiusMm ).toBeGreaterThanOrEqual( Math.max( box.max.length(), box.min.length() ) - 1e-6 );

		}

		expect( triangles.swatch ).toBe( 4608 );
		for ( const name of [ 'drape', 'sleeve', 'mannequin' ] ) {

			expect( triangles[ name ], name ).toBeGreaterThan( 30000 );
			expect( triangles[ name ], name ).toBeLessThan( 60000 );

		}

	} );

	it( 'analytic tangents ∂P/∂u, ∂P/∂v agree with finite differences on every grid of every model', () => {

		const rnd = random( 5 );
		const p = new Vector3(), du = new Vector3(), dv = new Vector3(), a = new Vector3(), b = new Vector3();
		const h = 1e-5;

		for ( const name of MODEL_NAMES ) {

			for ( const surface of createCatalogueModel( name ).patches.surfaces ) {

				for ( const patch of surface.patches ) {

					const u = 0.05 + 0.9 * rnd(), v = 0.05 + 0.9 * rnd();
					patch.derivatives( u, v, p, du, dv );
					const scale = Math.max( du.length(), dv.length() );
					const fu = patch.evaluate( u + h, v, a ).sub( patch.evaluate( u - h, v, b ) ).divideScalar( 2 * h );
					expect( fu.distanceTo( du ) / scale, surface.name ).toBeLessThan( 1e-6 );
					const fv = patch.evaluate( u, v + h, a ).sub( patch.evaluate( u, v - h, b ) ).divideScalar( 2 * h );
					expect( fv.distanceTo( dv ) / scale, surface.name ).toBeLessThan( 1e-6 );

				}

			}

		}

	} );

	it( 'drape: the simulated curtain as a C² grid, about 320 × 470 mm, facing +z, in irregular folds', () => {

		const surface = drape();
		expect( [ surface.rows, surface.cols ] ).toEqual( [ DRAPE_NET.rows, DRAPE_NET.cols ] );
		expect( DRAPE_NET.fitMaxMm ).toBeLessThan( 4 ); // the fit's error to the simulation (see drape_fit.py)
		const geometry = new PatchGeometry( surface, { segmentsU: 8, segmentsV: 8 } );
		const s = size( geometry );
		expect( s.x ).toBeGreaterThan( 280 ); expect( s.x ).toBeLessThan( 360 );
		expect( s.y ).toBeGreaterThan( 440 ); expect( s.y ).toBeLessThan( 500 );
		expect( s.z ).toBeGreaterThan( 30 ); // folds front to back
		// The cloth (420 mm at rest) is gathered: its rows are longer than the hanging width.
		expect( geometry.uvMax.x ).toBeGreaterThan( 380 );
		expect( geometry.uvMax.x ).toBeLessThan( 460 );

		// C²: across every patch edge the handles either side are collinear and equally long.
		const net = surface.patches;
		for ( let r = 0; r < surface.rows; r ++ ) {

			for ( let c = 0; c + 1 < surface.cols; c ++ ) {

				const left = net[ r * surface.cols + c ], right = net[ r * surface.cols + c + 1 ];
				for ( let j = 0; j < 4; j ++ ) {

					const edge = left.getControlPoint( 3, j );
					const before = edge.clone().sub( left.getControlPoint( 2, j ) ), after = right.getControlPoint( 1, j ).clone().sub( edge );
					expect( before.distanceTo( after ) ).toBeLessThan( 1e-9 );

				}

			}

		}

		// Outward (toward the viewer) and consistently oriented.
		expect( outwardFlux( geometry, 0, new Vector3( 0, 0, - 1000 ) ) ).toBeGreaterThan( 0 );
		expectWindingMatchesNormals( geometry );
		const nor = attr( geometry, 'normal' );
		let nz = 0;
		for ( let k = 0; k < nor.count; k ++ ) nz += nor.getZ( k ) / nor.count;
		expect( nz ).toBeGreaterThan( 0.6 );

		// Irregular folds, not a formula's pleats: folds (where the normal turns from facing left to facing
		// right) merge and split down the drop, so their number changes with height, and their depths differ.
		const p = new Vector3(), n = new Vector3();
		const folds = ( V: number ) => {

			let count = 0, previous = 0;
			for ( let k = 0; k <= 800; k ++ ) {

				surface.normalAt( ( k / 800 ) * surface.cols, V, n );
				if ( k > 0 && Math.sign( n.x ) !== Math.sign( previous ) ) count ++;
				previous = n.x;

			}

			return count;

		};

		const counts = [ 0, 1.5, 3, 4.5 ].map( folds );
		expect( Math.min( ...counts ) ).toBeGreaterThanOrEqual( 3 );
		expect( Math.max( ...counts ) ).toBeGreaterThan( Math.min( ...counts ) );
		const zs: number[] = [];
		for ( let k = 0; k <= 400; k ++ ) zs.push( surface.evaluate( ( k / 400 ) * surface.cols, 0, p ).z );
		const crests: number[] = [], troughs: number[] = [];
		for ( let k = 1; k < 400; k ++ ) {

			if ( zs[ k ] > zs[ k - 1 ] && zs[ k ] >= zs[ k + 1 ] ) crests.push( zs[ k ] );
			if ( zs[ k ] < zs[ k - 1 ] && zs[ k ] <= zs[ k + 1 ] ) troughs.push( zs[ k ] );

		}

		expect( crests.length + troughs.length ).toBeGreaterThanOrEqual( 3 );
		const depths = [ ...crests, ...troughs ].map( Math.abs );
		expect( Math.max( ...depths ) / Math.min( ...depths ) ).toBeGreaterThan( 1.3 );

	} );

	it( 'sleeve: a closed tube along a bent arm, 560 mm, wide at the head, tapering to the cuff, outward', () => {

		const surface = sleeve();
		expect( [ surface.rows, surface.cols, surface.closedU ] ).toEqual( [ 8, 4, true ] );
		const geometry = new PatchGeometry( surface, { segmentsU: 16, segmentsV: 8 } );
		const pos = attr( geometry, 'position' ), nor = attr( geometry, 'normal' );
		const centres = rowCentroids( geometry, 0 );
		const nu = geometry.verticesU;

		// Outward: away from the ring's centre (on the arm's axis), everywhere.
		for ( let k = 0; k < pos.count; k ++ ) {

			const p = vec3( pos, k ), n = vec3( nor, k );
			expect( n.dot( p.sub( centres[ Math.floor( k / nu ) ] ) ) ).toBeGreaterThan( 0 );

		}

		expect( outwardFlux( geometry, 0, centres[ Math.floor( centres.length / 2 ) ] ) ).toBeGreaterThan( 0 );
		expectWindingMatchesNormals( geometry );

		// Length along the axis (through the rings' centres): 560 mm within 0.5 %.
		let length = 0;
		for ( let j = 1; j < centres.length; j ++ ) length += centres[ j ].distanceTo( centres[ j - 1 ] );
		expect( Math.abs( length / 560 - 1 ) ).toBeLessThan( 0.005 );

		// The bend: the forearm's line turns 28° (± 2°) from the upper arm's.
		const last = centres.length - 1;
		const forearm = centres[ Math.round( last * 0.3 ) ].clone().sub( centres[ 0 ] ).normalize();
		const upper = centres[ last ].clone().sub( centres[ Math.round( last * 0.7 ) ] ).normalize();
		expect( Math.acos( forearm.dot( upper ) ) * 180 / Math.PI ).toBeCloseTo( 28, - 0.5 );
		expect( forearm.x ).toBeLessThan( 0 ); // up from the cuff the forearm leans back: it points forward (+x)

		// Circumferences: 2π · 60 under the head, 2π · 48 at the elbow, 2π · 40 at the cuff (0.1 %).
		const V = ( s: number ) => ( 1 - s / 560 ) * surface.rows;
		expect( rowLength( surface, V( 0 ) ) / ( 2 * Math.PI * 60 ) ).toBeCloseTo( 1, 2 );
		expect( rowLength( surface, V( 560 ) ) / ( 2 * Math.PI * 40 ) ).toBeCloseTo( 1, 2 );
		const elbow = rowLength( surface, V( 310 ) ) / ( 2 * Math.PI * 48 );
		expect( Math.abs( elbow - 1 ) ).toBeLessThan( 0.01 );

		// At the front (+z) the capture frame's orientation, as on the swatch.
		expect( surface.normalAt( 2, 7.5, new Vector3() ).z ).toBeGreaterThan( 0.99 );

	} );

	it( 'mannequin: seven grids sharing their edges, hip to neck 560 mm, bust 880 mm, shoulders and arms', () => {

		const model = mannequin();
		expect( model.surfaces.length ).toBe( 7 );
		// Shared points are one point: fewer distinct points than the grids hold between them.
		const total = model.surfaces.reduce( ( s, g ) => s + g.controlPoints.length, 0 );
		// At least the armhole band's two cut rows (26 points each), its back seam (2) and both armhole rings.
		expect( total - model.controlPoints.length ).toBeGreaterThanOrEqual( 26 + 26 + 2 + 2 * 12 );
		const [ lower, front, backRight, backLeft, upper, right, left ] = model.surfaces;
		for ( const arm of [ right, left ] ) {

			// The arm's first ring is the armhole's boundary: every point of it belongs to the torso's grids.
			const torso = new Set( [ lower, front, backRight, backLeft, upper ].flatMap( ( g ) => g.controlPoints ) );
			for ( let k = 0; k < 12; k ++ ) expect( torso.has( arm.patches[ Math.floor( k / 3 ) ].controlPoints[ k % 3 ] ) ).toBe( true );

		}

		const p = new Vector3(), q = new Vector3();
		// Hip line (the lower grid's row 1) to the neck base (the upper grid's row 1): 560 mm.
		lower.evaluate( 0.3, 1, p ); upper.evaluate( 0.3, 1, q );
		expect( q.y - p.y ).toBeCloseTo( 560, 6 );
		// Bust (the lower grid's row 5, a level ring): 880 mm round within 2 %.
		const bust = rowLength( lower, 5 );
		expect( Math.abs( bust / 880 - 1 ) ).toBeLessThan( 0.02 );

		const geometry = new PatchGeometry( model, { segmentsU: 10, segmentsV: 10 } );
		const pos = attr( geometry, 'position' );
		const s = size( geometry );
		expect( s.y ).toBeGreaterThan( 600 ); expect( s.y ).toBeLessThan( 680 ); // base to the neck's cap
		expect( s.x ).toBeGreaterThan( 420 ); expect( s.x ).toBeLessThan( 500 ); // across the arms
		expect( s.z ).toBeLessThan( 300 );

		// The outline seen from the front: the shoulders (just under the neck base) are much wider than
		// the neck; below the armpits there are arms beside the torso, with a gap between.
		const box = geometry.boundingBox!;
		const widthAt = ( y0: number, y1: number ) => {

			let w = 0;
			for ( let k = 0; k < pos.count; k ++ ) if ( pos.getY( k ) > y0 && pos.getY( k ) < y1 ) w = Math.max( w, Math.abs( pos.getX( k ) ) );
			return 2 * w;

		};

		const hip = box.min.y + 8; // the base's cap is 8 mm under the hip line
		expect( widthAt( hip + 600, hip + 615 ) ).toBeLessThan( 120 ); // neck
		expect( widthAt( hip + 470, hip + 490 ) ).toBeGreaterThan( 360 ); // shoulders
		const armY = hip + 300;
		const xs: number[] = [];
		for ( let k = 0; k < pos.count; k ++ ) if ( Math.abs( pos.getY( k ) - armY ) < 4 && pos.getX( k ) > 0 ) xs.push( pos.getX( k ) );
		xs.sort( ( a, b ) => a - b );
		const widest = xs.slice( 1 ).map( ( x, k ) => [ x - xs[ k ], xs[ k ] ] ).sort( ( a, b ) => b[ 0 ] - a[ 0 ] )[ 0 ];
		expect( widest[ 0 ] ).toBeGreaterThan( 5 ); // a gap between torso and arm…
		expect( xs[ xs.length - 1 ] ).toBeGreaterThan( 200 ); // …and the arm beyond it

		// Normals outward on every grid (flux about the form's centre, or the arm's own middle) and
		// consistently wound everywhere.
		for ( let g = 0; g < 7; g ++ ) {

			const centre = g < 5 ? new Vector3( 0, 0, 0 ) : rowCentroids( geometry, g )[ 20 ];
			expect( outwardFlux( geometry, g, centre ), model.surfaces[ g ].name ).toBeGreaterThan( 0 );

		}

		expectWindingMatchesNormals( geometry );

	} );

	it( 'a model the viewer draws front faces only of is watertight as tessellated', () => {

		for ( const name of MODEL_NAMES ) {

			const model = createCatalogueModel( name );
			if ( model.closed ) expect( openEdges( model.geometry ), name ).toBe( 0 );
			else expect( openEdges( model.geometry ), name ).toBeGreaterThan( 0 );

		}

	} );

	it( 'multi-grid tessellation: watertight (no open edge), before and after a wave across every grid', () => {

		const model = mannequin();
		const geometry = new PatchGeometry( model, { segmentsU: 8, segmentsV: 8 } );
		expect( geometry.seams.length ).toBeGreaterThan( 0 );
		expect( openEdges( geometry ) ).toBe( 0 );

		const flex = new Flex( model, { mode: 'wave', amplitudeMm: 12, wavelengthMm: 120 } );
		const pos = attr( geometry, 'position' );
		const a = new Vector3(), b = new Vector3();

		for ( const t of [ 0.4, 1.7 ] ) {

			flex.update( t );
			geometry.update();
			// Each seam pair: the two grids' own patches put the vertex at the same point (shared edge
			// control points), and the geometry gives them one position.
			for ( let s = 0; s < geometry.seams.length; s += 2 ) {

				const to = geometry.seams[ s ], from = geometry.seams[ s + 1 ];
				expect( geometry.evaluateVertex( to, a ).distanceTo( geometry.evaluateVertex( from, b ) ) ).toBeLessThan( 1e-6 );
				expect( vec3( pos, to ).equals( vec3( pos, from ) ) ).toBe( true );

			}

			expect( openEdges( geometry ) ).toBe( 0 );

		}

		// The viewer's own wave (5 mm, 160 mm) folds nothing over: every triangle still faces its normals.
		flex.amplitudeMm = 5; flex.wavelengthMm = 160;
		flex.update( 0.9 );
		geometry.update();
		expectWindingMatchesNormals( geometry );

		// The wave really moved the shared points (it is not trivially watertight).
		flex.reset();
		geometry.update();
		const rest = Float32Array.from( pos.array as Float32Array );
		flex.update( 0.4 );
		geometry.update();
		let moved = 0;
		for ( let k = 0; k < rest.length; k ++ ) moved = Math.max( moved, Math.abs( ( pos.array as Float32Array )[ k ] - rest[ k ] ) );
		expect( moved ).toBeGreaterThan( 3 );

	} );

	it( 'seams join smoothly where the grids meet smoothly: one normal either side', () => {

		const geometry = new PatchGeometry( mannequin(), { segmentsU: 8, segmentsV: 8 } );
		const nor = attr( geometry, 'normal' );
		let smooth = 0;
		for ( let s = 0; s < geometry.seams.length; s += 2 ) {

			const to = vec3( nor, geometry.seams[ s ] ), from = vec3( nor, geometry.seams[ s + 1 ] );
			if ( to.distanceTo( from ) < 1e-6 ) smooth ++;

		}

		// The torso's own cuts are C¹ (all of them); the armholes are G¹ but for their corners.
		expect( smooth / ( geometry.seams.length / 2 ) ).toBeGreaterThan( 0.9 );

	} );

	it( 'mannequin uv: mm from the centre front, one print across the torso\'s cuts, each arm its own', () => {

		const geometry = new PatchGeometry( mannequin(), { segmentsU: 8, segmentsV: 8 } );
		const pos = attr( geometry, 'position' ), uv = attr( geometry, 'uv' );

		// The centre front (x = 0, well in front: not the back of the caps' tiny rings) is uv.x = 0 on every torso grid that reaches it.
		let onCentre = 0;
		for ( let g = 0; g < 5; g ++ ) {

			const { vertexOffset: o, verticesU: nu, verticesV: nv } = geometry.grids[ g ];
			for ( let k = o; k < o + nu * nv; k ++ ) {

				if ( Math.abs( pos.getX( k ) ) < 1e-3 && pos.getZ( k ) > 20 ) { expect( Math.abs( uv.getX( k ) ) ).toBeLessThan( 0.01 ); onCentre ++; }

			}

		}

		expect( onCentre ).toBeGreaterThan( 50 );

		// Seam vertices between torso grids carry the same uv (one print); the arms' differ (a sleeve seam).
		const gridOf = ( k: number ) => geometry.grids.findIndex( ( g ) => k >= g.vertexOffset && k < g.vertexOffset + g.verticesU * g.verticesV );
		let torsoPairs = 0;
		for ( let s = 0; s < geometry.seams.length; s += 2 ) {

			const a = geometry.seams[ s ], b = geometry.seams[ s + 1 ];
			if ( gridOf( a ) >= 5 || gridOf( b ) >= 5 ) continue;
			// …but at the centre back, where the closed grids' seam is, uv.x jumps by the circumference.
			if ( pos.getZ( a ) < 0 && Math.abs( pos.getX( a ) ) < 1e-3 ) continue;
			torsoPairs ++;
			expect( Math.abs( uv.getX( a ) - uv.getX( b ) ) ).toBeLessThan( 0.01 );
			expect( Math.abs( uv.getY( a ) - uv.getY( b ) ) ).toBeLessThan( 0.01 );

		}

		expect( torsoPairs ).toBeGreaterThan( 50 );

	} );

	it( 'names can be set', () => {

		expect( sleeve( { name: 'left sleeve' } ).name ).toBe( 'left sleeve' );
		expect( mannequin( { name: 'torso' } ).name ).toBe( 'torso' );
		expect( drape( { name: 'curtain' } ).name ).toBe( 'curtain' );

	} );

} );
