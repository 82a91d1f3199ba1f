import { MathUtils, PerspectiveCamera, Quaternion, Vector3 } from 'three';
import { describe, expect, it } from 'vitest';

import { placeCamera } from '../../src/viewer/controls/cameraOrbit.js';
import { clampLightSlant, FRONT_MAX_SLANT, moveLightToPointer, pointOnLightSphere } from '../../src/viewer/controls/lightArcball.js';
import { lightDirectionFromTiltSlant } from '../../src/viewer/controls/lightDirection.js';
import { ViewControls, type LightPose, type Pose } from '../../src/viewer/controls/ViewControls.js';
import type { CameraPose } from '../../src/viewer/state/ViewState.js';
import { random } from './helpers.js';

const FOV = 40;
const RADIUS = 200;

function cameraAt( pose: CameraPose, aspect = 1 ): PerspectiveCamera {

	const camera = placeCamera( new PerspectiveCamera( FOV, aspect, 1, 10000 ), pose );
	camera.updateMatrixWorld();
	return camera;

}

/** The sphere's outline radius in NDC (y) for a camera at `distance` looking at its centre. */
function outlineNdc( distance: number, radius = RADIUS ): number {

	return Math.tan( Math.asin( radius / distance ) ) / Math.tan( 0.5 * FOV * MathUtils.DEG2RAD );

}

function project( point: Vector3, camera: PerspectiveCamera ): Vector3 {

	return point.clone().project( camera );

}

describe( 'pointOnLightSphere', () => {

	it( 'maps a pointer inside the outline to the near point of the sphere under it', () => {

		const rnd = random( 3 );
		for ( const pose of [ { azimuth: 0, elevation: 0, distance: 600 }, { azimuth: 70, elevation: - 30, distance: 450 } ] ) {

			const camera = cameraAt( pose );
			const rim = outlineNdc( pose.distance );
			for ( let k = 0; k < 50; k ++ ) {

				const angle = 2 * Math.PI * rnd(), r = 0.98 * rim * Math.sqrt( rnd() );
				const x = r * Math.cos( angle ), y = r * Math.sin( angle );
				const point = new Vector3();
				expect( pointOnLightSphere( x, y, camera, RADIUS, point ) ).toBe( true );
				expect( point.length() ).toBeCloseTo( RADIUS, 6 );
				// Under the pointer…
				const seen = project( point, camera );
				expect( seen.x ).toBeCloseTo( x, 9 );
				expect( seen.y ).toBeCloseTo( y, 9 );
				// …on the side facing the camera (the camera sees it: the surface normal points to it).
				expect( camera.position.clone().sub( point ).dot( point ) ).toBeGreaterThanOrEqual( 0 );

			}

		}

	} );

	it( 'maps a pointer outside the outline to the rim, in the pointer\'s direction', () => {

		const camera = cameraAt( { azimuth: 0, elevation: 0, distance: 600 } );
		const rim = outlineNdc( 600 );
		for ( const [ x, y ] of [ [ 1.2, 0 ], [ - 0.9, 0.9 ], [ 0.1, - 1.1 ], [ 3, 2 ] ] ) {

			expect( Math.hypot( x, y ) ).toBeGreaterThan( rim );
			const point = new Vector3();
			expect( pointOnLightSphere( x, y, camera, RADIUS, point ) ).toBe( false );
			expect( point.length() ).toBeCloseTo( RADIUS, 6 );
			// On the outline: the line of sight grazes the sphere there.
			expect( camera.position.clone().sub( point ).dot( point ) ).toBeCloseTo( 0, 6 );
			const seen = project( point, camera );
			expect( Math.hypot( seen.x, seen.y ) ).toBeCloseTo( rim, 9 );
			expect( Math.atan2( seen.y, seen.x ) ).toBeCloseTo( Math.atan2( y, x ), 9 );

		}

	} );

	it( 'is continuous across the outline', () => {

		const camera = cameraAt( { azimuth: 20, elevation: 10, distance: 700 } );
		const rim = outlineNdc( 700 );
		const inside = new Vector3(), outside = new Vector3();
		const c = Math.cos( 1 ), s = Math.sin( 1 );
		expect( pointOnLightSphere( c * rim * 0.99999, s * rim * 0.99999, camera, RADIUS, inside ) ).toBe( true );
		expect( pointOnLightSphere( c * rim * 1.00001, s * rim * 1.00001, camera, RADIUS, outside ) ).toBe( false );
		expect( inside.distanceTo( outside ) ).toBeLessThan( 0.02 * RADIUS );

	} );

	it( 'keeps the sphere inside the camera when the camera comes closer than its radius', () => {

		const camera = cameraAt( { azimuth: 0, elevation: 0, distance: 150 } );
		const point = new Vector3();
		expect( pointOnLightSphere( 0, 0, camera, RADIUS, point ) ).toBe( true );
		expect( point.z ).toBeGreaterThan( 0 );
		expect( point.z ).toBeLessThan( 150 );

	} );

} );

describe( 'moveLightToPointer and the slant clamp', () => {

	it( 'points the light from the centre toward the point under the pointer', () => {

		const camera = cameraAt( { azimuth: 0, elevation: 0, distance: 600 } );
		const light: LightPose = { tilt: 0, slant: 45, distance: 600 };
		const point = new Vector3();
		pointOnLightSphere( - 0.2, 0.3, camera, RADIUS, point );
		expect( moveLightToPointer( light, - 0.2, 0.3, camera, RADIUS, FRONT_MAX_SLANT ) ).toBe( true );
		const direction = lightDirectionFromTiltSlant( light.tilt, light.slant, new Vector3() );
		expect( direction.distanceTo( point.normalize() ) ).toBeLessThan( 1e-9 );
		// Upper left, seen head-on: tilt between 90° and 180°, in front.
		expect( light.tilt ).toBeGreaterThan( 90 );
		expect( light.tilt ).toBeLessThan( 180 );
		expect( light.slant ).toBeLessThan( 90 );
		expect( light.distance ).toBe( 600 );

	} );

	it( 'never lets the slant reach 90° unless back-lighting allows it', () => {

		// Seen from the side (+x), the near half of the sphere reaches behind the fabric (z < 0).
		const side = cameraAt( { azimuth: 90, elevation: 0, distance: 600 } );
		const rnd = random( 11 );
		let widest = 0, widestBack = 0;
		for ( let k = 0; k < 200; k ++ ) {

			const x = 4 * rnd() - 2, y = 4 * rnd() - 2;
			const front: LightPose = { tilt: 0, slant: 45, distance: 600 };
			moveLightToPointer( front, x, y, side, RADIUS, FRONT_MAX_SLANT );
			expect( front.slant ).toBeLessThanOrEqual( FRONT_MAX_SLANT );
			widest = Math.max( widest, front.slant );
			const back: LightPose = { tilt: 0, slant: 45, distance: 600 };
			moveLightToPointer( back, x, y, side, RADIUS, 180 );
			widestBack = Math.max( widestBack, back.slant );

		}

		expect( widest ).toBe( FRONT_MAX_SLANT ); // the clamp was reached…
		expect( widestBack ).toBeGreaterThan( 120 ); // …and back-lighting goes past it

	} );

	it( 'clamps a slant and keeps its tilt', () => {

		const light = { tilt: 357, slant: 125 };
		expect( clampLightSlant( light, FRONT_MAX_SLANT ) ).toBe( true );
		expect( light ).toEqual( { tilt: 357, slant: 89 } );
		expect( clampLightSlant( light, FRONT_MAX_SLANT ) ).toBe( false );
		expect( clampLightSlant( light, 180 ) ).toBe( false );
		expect( light.slant ).toBe( 89 );

	} );

} );

/** Just what ViewControls touches on its element. */
class FakeCanvas {

	readonly style = { touchAction: '' };
	readonly attributes = new Map<string, string>();
	private readonly listeners = new Map<string, ( ( event: unknown ) => void )[]>();

	addEventListener( type: string, listener: ( event: unknown ) => void ): void {

		this.listeners.set( type, [ ...( this.listeners.get( type ) ?? [] ), listener ] );

	}

	removeEventListener(): void {}
	hasAttribute( name: string ): boolean { return this.attributes.has( name ); }
	setAttribute( name: string, value: string ): void { this.attributes.set( name, value ); }
	removeAttribute( name: string ): void { this.attributes.delete( name ); }
	setPointerCapture(): void {}
	releasePointerCapture(): void {}
	hasPointerCapture(): boolean { return false; }
	getBoundingClientRect() { return { left: 0, top: 0, width: 800, height: 600 }; }
	focus(): void {}

	fire( type: string, fields: Record<string, unknown> ): void {

		const event = { type, timeStamp: 0, pointerId: 1, pointerType: 'mouse', button: 0, clientX: 0, clientY: 0,
			shiftKey: false, altKey: false, ctrlKey: false, preventDefault(): void {}, ...fields };
		for ( const listener of this.listeners.get( type ) ?? [] ) listener( event );

	}

}

describe( 'ViewControls with a light hemisphere', () => {

	function setup( maxLightSlant?: number ) {

		const element = new FakeCanvas();
		const pose: Pose = { rotation: new Quaternion(), camera: { azimuth: 0, elevation: 0, distance: 600 }, light: { tilt: 0, slant: 45, distance: 600 } };
		const camera = cameraAt( pose.camera, 800 / 600 );
		const controls = new ViewControls( element as unknown as HTMLElement, camera, pose, {
			lightRadius: () => RADIUS, hitLight: () => true, maxLightSlant,
		} );
		return { element, pose, camera, controls };

	}

	/** Where the light's marker (at RADIUS along it) is on the fake canvas, pixels. */
	function markerPixel( light: LightPose, camera: PerspectiveCamera ): [ number, number ] {

		const p = lightDirectionFromTiltSlant( light.tilt, light.slant, new Vector3() ).multiplyScalar( RADIUS ).project( camera );
		return [ ( p.x + 1 ) * 400, ( 1 - p.y ) * 300 ];

	}

	it( 'keeps the marker under the pointer along a drag, and on the rim outside it, with no glide after', () => {

		const { element, pose, camera, controls } = setup();
		const rimPx = outlineNdc( 600 ) * 300; // y NDC to pixels
		const path: [ number, number ][] = [ [ 520, 300 ], [ 480, 240 ], [ 400, 200 ], [ 330, 180 ], [ 200, 60 ], [ 20, 20 ], [ 380, 320 ] ];
		element.fire( 'pointerdown', { clientX: path[ 0 ][ 0 ], clientY: path[ 0 ][ 1 ] } );
		for ( const [ x, y ] of path ) {

			element.fire( 'pointermove', { clientX: x, clientY: y } );
			const [ mx, my ] = markerPixel( pose.light, camera );
			const fromCentre = Math.hypot( x - 400, y - 300 );
			if ( fromCentre < rimPx ) {

				expect( Math.hypot( mx - x, my - y ) ).toBeLessThan( 1e-6 );

			} else {

				expect( Math.hypot( mx - 400, my - 300 ) ).toBeCloseTo( rimPx, 6 );
				expect( Math.atan2( my - 300, mx - 400 ) ).toBeCloseTo( Math.atan2( y - 300, x - 400 ), 6 );

			}

			expect( pose.light.slant ).toBeLessThan( 90 );

		}

		element.fire( 'pointerup', { clientX: 380, clientY: 320 } );
		const after = { ...pose.light };
		expect( controls.update( 0.1 ) ).toBe( false );
		expect( pose.light ).toEqual( after );

	} );

	it( 'clamps the keys and the glide too', () => {

		const { element, pose, controls } = setup();
		controls.target = 'light';
		pose.light.slant = 85;
		for ( let k = 0; k < 10; k ++ ) element.fire( 'keydown', { key: 'ArrowRight' } );
		expect( pose.light.slant ).toBeLessThanOrEqual( FRONT_MAX_SLANT );
		controls.maxLightSlant = 180;
		for ( let k = 0; k < 10; k ++ ) element.fire( 'keydown', { key: 'ArrowRight' } );
		expect( pose.light.slant ).toBeGreaterThan( 90 );

	} );

} );
