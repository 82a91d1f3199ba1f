import { describe, expect, it } from 'vitest';

import { MODEL_NAMES } from '../../src/viewer/models/catalogueModels.js';
import {
	FLEX_NAMES, LIGHT_KINDS, MATERIAL_SOURCES, SHADINGS, SPIN_TARGETS, defaultViewState, parseViewState, serializeViewState,
	type ViewState,
} from '../../src/viewer/state/ViewState.js';
import { random } from './helpers.js';

function pick<T>( rnd: () => number, values: readonly T[] ): T {

	return values[ Math.floor( rnd() * values.length ) ];

}

/** A random valid state; `sparse` leaves each field at its default half the time. */
function randomState( rnd: () => number, sparse: boolean ): ViewState {

	const d = defaultViewState();
	const maybe = <T>( value: T, fallback: T ): T => ( sparse && rnd() < 0.5 ? fallback : value );
	const q = [ rnd() - 0.5, rnd() - 0.5, rnd() - 0.5, rnd() - 0.5 ];
	const n = Math.hypot( ...q );
	const hex = Math.floor( rnd() * 0x1000000 ).toString( 16 ).padStart( 6, '0' );

	return {
		model: maybe( pick( rnd, MODEL_NAMES ), d.model ),
		shading: maybe( pick( rnd, SHADINGS ), d.shading ),
		light: maybe( pick( rnd, LIGHT_KINDS ), d.light ),
		tilt: maybe( rnd() * 360, d.tilt ),
		slant: maybe( rnd() * 180, d.slant ),
		lightDistance: maybe( 1 + rnd() * 3000, d.lightDistance ),
		intensity: maybe( rnd() * 20, d.intensity ),
		ambient: maybe( rnd(), d.ambient ),
		color: maybe( '#' + hex, d.color ),
		power: maybe( 1 + rnd() * 999, d.power ),
		material: maybe( pick( rnd, MATERIAL_SOURCES ), d.material ),
		camera: maybe( { azimuth: rnd() * 360 - 180, elevation: rnd() * 178 - 89, distance: 1 + rnd() * 5000 }, d.camera ),
		rotation: maybe( [ q[ 0 ] / n, q[ 1 ] / n, q[ 2 ] / n, q[ 3 ] / n ] as [ number, number, number, number ], d.rotation ),
		spin: maybe( pick( rnd, SPIN_TARGETS ), d.spin ),
		inertia: maybe( rnd() < 0.5, d.inertia ),
		flex: maybe( pick( rnd, FLEX_NAMES ), d.flex ),
	};

}

/** Angular difference, degrees, in [0, 180]. */
function angleBetween( a: number, b: number ): number {

	const d = Math.abs( ( ( a - b ) % 360 + 360 ) % 360 );
	return Math.min( d, 360 - d );

}

function expectSameUpToRounding( actual: ViewState, expected: ViewState ): void {

	expect( actual.model ).toBe( expected.model );
	expect( actual.shading ).toBe( expected.shading );
	expect( actual.light ).toBe( expected.light );
	expect( actual.spin ).toBe( expected.spin );
	expect( actual.inertia ).toBe( expected.inertia );
	expect( actual.flex ).toBe( expected.flex );
	expect( actual.material ).toBe( expected.material );
	expect( actual.color ).toBe( expected.color );
	expect( actual.tilt ).toBeGreaterThanOrEqual( 0 );
	expect( actual.tilt ).toBeLessThan( 360 );
	expect( angleBetween( actual.tilt, expected.tilt ) ).toBeLessThanOrEqual( 0.05 + 1e-9 );
	expect( Math.abs( actual.slant - expected.slant ) ).toBeLessThanOrEqual( 0.05 + 1e-9 );
	expect( Math.abs( actual.lightDistance - expected.lightDistance ) ).toBeLessThanOrEqual( 0.5 + 1e-9 );
	expect( Math.abs( actual.intensity - expected.intensity ) ).toBeLessThanOrEqual( 0.005 + 1e-9 );
	expect( Math.abs( actual.ambient - expected.ambient ) ).toBeLessThanOrEqual( 0.005 + 1e-9 );
	expect( Math.abs( actual.power - expected.power ) ).toBeLessThanOrEqual( 0.05 + 1e-9 );

	if ( expected.camera === null ) {

		expect( actual.camera ).toBeNull();

	} else {

		expect( actual.camera ).not.toBeNull();
		expect( angleBetween( actual.camera!.azimuth, expected.camera.azimuth ) ).toBeLessThanOrEqual( 0.05 + 1e-9 );
		expect( Math.abs( actual.camera!.elevation - expected.camera.elevation ) ).toBeLessThanOrEqual( 0.05 + 1e-9 );
		expect( Math.abs( actual.camera!.distance - expected.camera.distance ) ).toBeLessThanOrEqual( 0.5 + 1e-9 );

	}

	// Each component rounded by ≤ 5e-5, then renormalised: a few 1e-4 at most.
	expect( Math.hypot( ...actual.rotation ) ).toBeCloseTo( 1, 12 );
	for ( let k = 0; k < 4; k ++ ) expect( Math.abs( actual.rotation[ k ] - expected.rotation[ k ] ) ).toBeLessThan( 3e-4 );

}

describe( 'ViewState', () => {

	it( 'has the documented defaults, and an empty query gives them without problems', () => {

		const d = defaultViewState();
		expect( d ).toEqual( {
			model: 'swatch', shading: 'classic', light: 'dir', tilt: 0, slant: 45, lightDistance: 600,
			intensity: 1, ambient: 0.15, color: '#ffffff', power: 40, material: 'fitted', camera: null, rotation: [ 0, 0, 0, 1 ],
			spin: 'none', inertia: true, flex: 'none',
		} );
		expect( parseViewState( '' ) ).toEqual( { state: d, problems: [] } );
		expect( parseViewState( '?' ) ).toEqual( { state: d, problems: [] } );
		// A fresh object each time: changing one doesn't change the next.
		d.rotation[ 0 ] = 1;
		expect( defaultViewState().rotation ).toEqual( [ 0, 0, 0, 1 ] );

	} );

	it( 'serialises the default state to an empty query', () => {

		expect( serializeViewState( defaultViewState() ).toString() ).toBe( '' );

	} );

	it( 'reads every parameter', () => {

		const { state, problems } = parseViewState(
			'?model=drape&shading=cloth&light=point&tilt=-30&slant=60.5&dist=800&intensity=2.5&ambient=0.3'
			+ '&color=FF8800&power=120&material=fixed&cam=30,-10,450&rot=0,2,0,0&spin=camera&inertia=off&flex=sway',
		);
		expect( problems ).toEqual( [] );
		expect( state ).toEqual( {
			model: 'drape', shading: 'cloth', light: 'point', tilt: 330, slant: 60.5, lightDistance: 800,
			intensity: 2.5, ambient: 0.3, color: '#ff8800', power: 120, material: 'fixed',
			camera: { azimuth: 30, elevation: - 10, distance: 450 }, rotation: [ 0, 1, 0, 0 ],
			spin: 'camera', inertia: false, flex: 'sway',
		} );

	} );

	it( 'accepts colours with or without "#", in either case, and #rgb shorthand', () => {

		expect( parseViewState( 'color=ff8800' ).state.color ).toBe( '#ff8800' );
		expect( parseViewState( 'color=%23FF8800' ).state.color ).toBe( '#ff8800' );
		expect( parseViewState( new URLSearchParams( { color: '#f80' } ) ).state.color ).toBe( '#ff8800' );
		expect( serializeViewState( { ...defaultViewState(), color: '#FF8800' } ).get( 'color' ) ).toBe( 'ff8800' );

	} );

	it( 'wraps the tilt and the camera azimuth, clamps what is out of range (with a problem)', () => {

		expect( parseViewState( 'tilt=725' ) ).toMatchObject( { state: { tilt: 5 }, problems: [] } );
		expect( parseViewState( 'tilt=-0' ).state.tilt ).toBe( 0 );
		expect( parseViewState( 'cam=190,0,100' ).state.camera ).toEqual( { azimuth: - 170, elevation: 0, distance: 100 } );

		const { state, problems } = parseViewState( 'slant=200&intensity=50&ambient=-1&power=0&cam=0,95,0.2&dist=0' );
		expect( state.slant ).toBe( 180 );
		expect( state.intensity ).toBe( 20 );
		expect( state.ambient ).toBe( 0 );
		expect( state.power ).toBe( 1 );
		expect( state.lightDistance ).toBe( 1 );
		expect( state.camera ).toEqual( { azimuth: 0, elevation: 89, distance: 1 } );
		expect( problems ).toHaveLength( 7 );
		expect( problems[ 0 ] ).toBe( 'slant: 200 is outside [0, 180]; using 180' );
		expect( problems.some( ( p ) => p.startsWith( 'cam elevation: 95 is outside [-89, 89]' ) ) ).toBe( true );

	} );

	it( 'falls back to the default for invalid values, with a message naming the parameter and what it accepts', () => {

		const { state, problems } = parseViewState(
			'model=cube&shading=&light=spot&tilt=abc&slant=0x10&dist=1e999&intensity=lots&color=red'
			+ '&cam=1,2&rot=0,0,0,0&spin=wheel&inertia=maybe&flex=wiggle&power=NaN&ambient=Infinity',
		);
		expect( state ).toEqual( defaultViewState() );
		expect( problems ).toContain( 'tilt: "abc" is not a number of degrees' );
		expect( problems ).toContain( 'model: "cube" is not a model; expected one of swatch, drape, sleeve, mannequin' );
		expect( problems ).toContain( 'shading: "" is not a shading; expected one of classic, cloth, normals' );
		expect( problems ).toContain( 'color: "red" is not a colour; expected hex rrggbb, e.g. ff8800' );
		expect( problems ).toContain( 'inertia: "maybe" is not on or off' );
		expect( problems ).toContain( 'cam: "1,2" is not a camera pose; expected azimuth,elevation,distance (degrees, degrees, mm)' );
		// One problem per bad parameter, each naming it first.
		const names = [ 'model', 'shading', 'light', 'tilt', 'slant', 'dist', 'intensity', 'color', 'cam', 'rot', 'spin', 'inertia', 'flex', 'power', 'ambient' ];
		expect( problems ).toHaveLength( names.length );
		for ( const name of names ) expect( problems.some( ( p ) => p.startsWith( name + ':' ) ), name ).toBe( true );

	} );

	it( 'ignores parameters it does not know, and cuts long values short in messages', () => {

		const { state, problems } = parseViewState( 'sample=42&utm_source=x&tilt=' + 'x'.repeat( 500 ) );
		expect( state ).toEqual( defaultViewState() );
		expect( problems ).toHaveLength( 1 );
		expect( problems[ 0 ].length ).toBeLessThan( 100 );

	} );

	it( 'normalises the rotation quaternion', () => {

		const { state } = parseViewState( 'rot=1,1,1,1' );
		expect( state.rotation ).toEqual( [ 0.5, 0.5, 0.5, 0.5 ] );

	} );

	it( 'writes rounded values, only those that differ from the defaults', () => {

		const state: ViewState = {
			...defaultViewState(),
			tilt: 12.34567, slant: 45.01, lightDistance: 612.4, intensity: 1.23456, ambient: 0.15001,
			camera: { azimuth: - 0.01, elevation: 10.06, distance: 333.333 },
			rotation: [ 0.123456, 0, 0, Math.sqrt( 1 - 0.123456 ** 2 ) ],
		};
		const query = serializeViewState( state );
		expect( Object.fromEntries( query ) ).toEqual( {
			tilt: '12.3', dist: '612', intensity: '1.23', cam: '0,10.1,333', rot: '0.1235,0,0,0.9924',
		} );

	} );

	it( 'writes a tilt just under 360° as 0 (its rounding), so it reads back in [0, 360)', () => {

		expect( serializeViewState( { ...defaultViewState(), tilt: 359.97 } ).has( 'tilt' ) ).toBe( false );
		expect( serializeViewState( { ...defaultViewState(), tilt: 359.9 } ).get( 'tilt' ) ).toBe( '359.9' );
		expect( serializeViewState( { ...defaultViewState(), camera: { azimuth: 179.97, elevation: 0, distance: 10 } } ).get( 'cam' ) ).toBe( '-180,0,10' );

	} );

	it( 'updates `into` in place: sets its own parameters, deletes defaults, keeps the others', () => {

		const into = new URLSearchParams( 'sample=42&tilt=90&model=drape&lang=fr' );
		const result = serializeViewState( { ...defaultViewState(), model: 'sleeve', spin: 'model' }, into );
		expect( result ).toBe( into );
		expect( into.toString() ).toBe( 'sample=42&model=sleeve&lang=fr&spin=model' );

	} );

	it( 'round-trips: parse( serialize( s ) ) = s up to the rounding, for random states', () => {

		const rnd = random( 20240611 );
		for ( let trial = 0; trial < 500; trial ++ ) {

			const state = randomState( rnd, trial % 2 === 0 );
			const query = serializeViewState( state ).toString();
			const { state: back, problems } = parseViewState( query );
			expect( problems, query ).toEqual( [] );
			expectSameUpToRounding( back, state );

		}

	} );

	it( 'is a fixed point after one trip: serialize( parse( serialize( s ) ) ) = serialize( s ) (the quaternion to its rounding)', () => {

		const rnd = random( 7 );
		for ( let trial = 0; trial < 300; trial ++ ) {

			const query = serializeViewState( randomState( rnd, trial % 3 === 0 ) );
			const again = serializeViewState( parseViewState( query ).state );
			// Renormalising the rounded quaternion on reading may move its last digit.
			const rot = query.get( 'rot' ), rotAgain = again.get( 'rot' );
			expect( rotAgain === null ).toBe( rot === null );
			if ( rot !== null ) {

				const a = rot.split( ',' ).map( Number ), b = rotAgain!.split( ',' ).map( Number );
				for ( let k = 0; k < 4; k ++ ) expect( Math.abs( a[ k ] - b[ k ] ) ).toBeLessThanOrEqual( 1.5e-4 );
				query.delete( 'rot' );
				again.delete( 'rot' );

			}

			expect( again.toString() ).toBe( query.toString() );

		}

	} );

	it( 'round-trips the edges: poles, range limits, −0', () => {

		const edges: Partial<ViewState>[] = [
			{ slant: 0 }, { slant: 180 }, { tilt: 0 }, { tilt: 359.94 }, { intensity: 0 }, { intensity: 20 },
			{ ambient: 0 }, { ambient: 1 }, { power: 1 }, { power: 1000 }, { lightDistance: 1 },
			{ camera: { azimuth: - 180, elevation: - 89, distance: 1 } }, { camera: { azimuth: - 0, elevation: 89, distance: 100000 } },
			{ rotation: [ 0, 0, 0, - 1 ] }, { rotation: [ - 0, 1, - 0, 0 ] },
		];
		for ( const edge of edges ) {

			const state = { ...defaultViewState(), ...edge };
			const query = serializeViewState( state ).toString();
			expect( query ).not.toMatch( /-0(?![.\d])/ );
			const { state: back, problems } = parseViewState( query );
			expect( problems, query ).toEqual( [] );
			expectSameUpToRounding( back, state );

		}

	} );

} );
