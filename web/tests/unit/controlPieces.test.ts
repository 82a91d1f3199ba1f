import { PerspectiveCamera, Quaternion } from 'three';
import { describe, expect, it } from 'vitest';

import { placeCamera } from '../../src/viewer/controls/cameraOrbit.js';
import type { ControlSettings } from '../../src/viewer/controls/ControlSettings.js';
import { Glide } from '../../src/viewer/controls/Glide.js';
import {
	KEY_STEP, KEY_STEP_FINE, KEY_ZOOM, keyCommand, pointerDragTarget, wheelZoomTarget, type KeyInput,
} from '../../src/viewer/controls/inputBindings.js';
import { LightDrag } from '../../src/viewer/controls/LightDrag.js';
import { rotateModelByDrag, spinModel } from '../../src/viewer/controls/modelRotation.js';
import type { Pose } from '../../src/viewer/controls/Pose.js';
import { movePose, spinPose } from '../../src/viewer/controls/poseMoves.js';
import { LINE_PIXELS, PAGE_PIXELS, wheelPixels, zoomPose, zoomTargetFor, type ZoomLimits } from '../../src/viewer/controls/zoom.js';

function key( key: string, fields: Partial<KeyInput> = {} ): KeyInput {

	return { key, shiftKey: false, ctrlKey: false, metaKey: false, altKey: false, isComposing: false, ...fields };

}

function press( fields: Partial<Parameters<typeof pointerDragTarget>[ 0 ]> = {} ) {

	return { pointerType: 'mouse', button: 0, shiftKey: false, altKey: false, ctrlKey: false, ...fields };

}

function newPose(): Pose {

	return {
		rotation: new Quaternion(),
		camera: { azimuth: 0, elevation: 0, distance: 500 },
		light: { tilt: 0, slant: 45, distance: 600 },
	};

}

const frontCamera = (): PerspectiveCamera => placeCamera( new PerspectiveCamera( 40, 1, 1, 10000 ), { azimuth: 0, elevation: 0, distance: 500 } );

describe( 'keyCommand', () => {

	it( 'arrows move the target by KEY_STEP degrees a press, KEY_STEP_FINE with Shift, as a drag that way', () => {

		expect( KEY_STEP ).toBe( 5 );
		expect( KEY_STEP_FINE ).toBe( 1 );
		expect( keyCommand( key( 'ArrowLeft' ) ) ).toEqual( { action: 'move', dx: - 5, dy: 0 } );
		expect( keyCommand( key( 'ArrowRight' ) ) ).toEqual( { action: 'move', dx: 5, dy: 0 } );
		expect( keyCommand( key( 'ArrowUp' ) ) ).toEqual( { action: 'move', dx: 0, dy: 5 } );
		expect( keyCommand( key( 'ArrowDown' ) ) ).toEqual( { action: 'move', dx: 0, dy: - 5 } );
		expect( keyCommand( key( 'ArrowLeft', { shiftKey: true } ) ) ).toEqual( { action: 'move', dx: - 1, dy: 0 } );
		expect( keyCommand( key( 'ArrowDown', { shiftKey: true } ) ) ).toEqual( { action: 'move', dx: 0, dy: - 1 } );

	} );

	it( 'zooms in with + = PageUp and out with − _ PageDown, Shift or not (+ is a shifted key)', () => {

		for ( const k of [ '+', '=', 'PageUp' ] ) {

			expect( keyCommand( key( k ) ) ).toEqual( { action: 'zoom', logScale: - KEY_ZOOM } );
			expect( keyCommand( key( k, { shiftKey: true } ) ) ).toEqual( { action: 'zoom', logScale: - KEY_ZOOM } );

		}

		for ( const k of [ '-', '_', 'PageDown' ] ) expect( keyCommand( key( k ) ) ).toEqual( { action: 'zoom', logScale: KEY_ZOOM } );

	} );

	it( 'M, C, L choose the target in either case; space spins; Escape stops', () => {

		expect( keyCommand( key( 'm' ) ) ).toEqual( { action: 'target', target: 'model' } );
		expect( keyCommand( key( 'M', { shiftKey: true } ) ) ).toEqual( { action: 'target', target: 'model' } );
		expect( keyCommand( key( 'c' ) ) ).toEqual( { action: 'target', target: 'camera' } );
		expect( keyCommand( key( 'C' ) ) ).toEqual( { action: 'target', target: 'camera' } );
		expect( keyCommand( key( 'l' ) ) ).toEqual( { action: 'target', target: 'light' } );
		expect( keyCommand( key( 'L' ) ) ).toEqual( { action: 'target', target: 'light' } );
		expect( keyCommand( key( ' ' ) ) ).toEqual( { action: 'spin' } );
		expect( keyCommand( key( 'Escape' ) ) ).toEqual( { action: 'stop' } );

	} );

	it( 'leaves other keys, shortcuts and text composition alone, and allocates nothing', () => {

		for ( const k of [ 'a', 'Tab', 'Enter', 'constructor', 'toString', '' ] ) expect( keyCommand( key( k ) ) ).toBeNull();
		for ( const modifier of [ 'ctrlKey', 'metaKey', 'altKey', 'isComposing' ] as const ) {

			expect( keyCommand( key( 'ArrowRight', { [ modifier ]: true } ) ) ).toBeNull();
			expect( keyCommand( key( 'm', { [ modifier ]: true } ) ) ).toBeNull();

		}

		// One shared command per binding.
		expect( keyCommand( key( 'ArrowUp' ) ) ).toBe( keyCommand( key( 'ArrowUp' ) ) );
		expect( keyCommand( key( '+' ) ) ).toBe( keyCommand( key( 'PageUp' ) ) );

	} );

} );

describe( 'pointerDragTarget and wheelZoomTarget', () => {

	it( 'maps buttons and modifiers: secondary or Shift the camera, middle or Alt/Ctrl the light', () => {

		expect( pointerDragTarget( press() ) ).toBe( 'default' );
		expect( pointerDragTarget( press( { button: 2 } ) ) ).toBe( 'camera' );
		expect( pointerDragTarget( press( { shiftKey: true } ) ) ).toBe( 'camera' );
		expect( pointerDragTarget( press( { button: 1 } ) ) ).toBe( 'light' );
		expect( pointerDragTarget( press( { altKey: true } ) ) ).toBe( 'light' );
		expect( pointerDragTarget( press( { ctrlKey: true } ) ) ).toBe( 'light' );
		// The button wins over modifiers; Shift over Alt.
		expect( pointerDragTarget( press( { button: 2, altKey: true } ) ) ).toBe( 'camera' );
		expect( pointerDragTarget( press( { button: 1, shiftKey: true } ) ) ).toBe( 'light' );
		expect( pointerDragTarget( press( { shiftKey: true, altKey: true } ) ) ).toBe( 'camera' );
		expect( pointerDragTarget( press( { pointerType: 'pen' } ) ) ).toBe( 'default' );

	} );

	it( 'ignores other buttons, and buttons and modifiers on touch', () => {

		expect( pointerDragTarget( press( { button: 3 } ) ) ).toBeNull();
		expect( pointerDragTarget( press( { button: 4, shiftKey: true } ) ) ).toBeNull();
		expect( pointerDragTarget( press( { pointerType: 'touch', button: 2, shiftKey: true } ) ) ).toBe( 'default' );

	} );

	it( 'zooms the light with Alt or Ctrl held, else the camera', () => {

		expect( wheelZoomTarget( { altKey: false, ctrlKey: false } ) ).toBe( 'camera' );
		expect( wheelZoomTarget( { altKey: true, ctrlKey: false } ) ).toBe( 'light' );
		expect( wheelZoomTarget( { altKey: false, ctrlKey: true } ) ).toBe( 'light' );

	} );

} );

describe( 'zoom', () => {

	const limits: ZoomLimits = { minDistance: 100, maxDistance: 1000, minLightDistance: 50, maxLightDistance: 800 };

	it( 'zooms the camera or the light exponentially, each within its own limits', () => {

		const pose = newPose();
		zoomPose( pose, 'camera', Math.log( 1.5 ), limits );
		expect( pose.camera.distance ).toBeCloseTo( 750, 9 );
		expect( pose.light.distance ).toBe( 600 );
		zoomPose( pose, 'camera', 10, limits );
		expect( pose.camera.distance ).toBe( 1000 );
		zoomPose( pose, 'camera', - 10, limits );
		expect( pose.camera.distance ).toBe( 100 );

		zoomPose( pose, 'light', Math.log( 0.5 ), limits );
		expect( pose.light.distance ).toBeCloseTo( 300, 9 );
		zoomPose( pose, 'light', 10, limits );
		expect( pose.light.distance ).toBe( 800 );
		zoomPose( pose, 'light', - 10, limits );
		expect( pose.light.distance ).toBe( 50 );
		expect( pose.camera.distance ).toBe( 100 );

	} );

	it( 'clamps a distance already outside the limits even without a zoom', () => {

		const pose = newPose();
		pose.camera.distance = 5000;
		zoomPose( pose, 'camera', 0, limits );
		expect( pose.camera.distance ).toBe( 1000 );

	} );

	it( 'the keys and a pinch zoom the light only when it is the target', () => {

		expect( zoomTargetFor( 'light' ) ).toBe( 'light' );
		expect( zoomTargetFor( 'camera' ) ).toBe( 'camera' );
		expect( zoomTargetFor( 'model' ) ).toBe( 'camera' );

	} );

	it( 'counts wheel travel in pixels, lines or pages', () => {

		expect( wheelPixels( 53, 0 ) ).toBe( 53 );
		expect( wheelPixels( - 3, 1 ) ).toBe( - 3 * LINE_PIXELS );
		expect( wheelPixels( 1, 2 ) ).toBe( PAGE_PIXELS );
		expect( wheelPixels( 0, 1 ) ).toBe( 0 );

	} );

} );

describe( 'movePose and spinPose', () => {

	it( 'move only the part they are given, as the single-purpose moves do', () => {

		const camera = frontCamera();
		const pose = newPose();
		movePose( pose, 'model', 30, 10, camera, 89 );
		expect( pose.rotation.angleTo( rotateModelByDrag( new Quaternion(), 30, 10, camera ) ) ).toBeCloseTo( 0, 6 );
		expect( pose.camera ).toEqual( { azimuth: 0, elevation: 0, distance: 500 } );
		expect( pose.light ).toEqual( { tilt: 0, slant: 45, distance: 600 } );

		// The camera orbits the other way: the scene appears to turn with the drag.
		movePose( pose, 'camera', 30, 10, camera, 89 );
		expect( pose.camera.azimuth ).toBeCloseTo( - 30, 9 );
		expect( pose.camera.elevation ).toBeCloseTo( - 10, 9 );

		const rotation = pose.rotation.clone();
		movePose( pose, 'light', 0, - 20, camera, 89 );
		expect( pose.light.tilt ).toBeGreaterThan( 0 );
		expect( pose.rotation.equals( rotation ) ).toBe( true );

	} );

	it( 'keep the light at or below its highest slant', () => {

		const camera = frontCamera();
		const pose = newPose();
		for ( let k = 0; k < 20; k ++ ) movePose( pose, 'light', 10, 0, camera, 60 );
		expect( pose.light.slant ).toBeLessThanOrEqual( 60 );
		expect( pose.light.slant ).toBeCloseTo( 60, 9 );

	} );

	it( 'spin the model about +y, the camera\'s azimuth, or the light\'s tilt wrapped into [0, 360)', () => {

		const pose = newPose();
		spinPose( pose, 'model', 90 );
		expect( pose.rotation.angleTo( spinModel( new Quaternion(), 90 ) ) ).toBeCloseTo( 0, 9 );
		spinPose( pose, 'camera', 200 );
		expect( pose.camera.azimuth ).toBeCloseTo( - 160, 9 );
		spinPose( pose, 'light', - 30 );
		expect( pose.light.tilt ).toBeCloseTo( 330, 9 );
		expect( pose.light.slant ).toBe( 45 );

	} );

} );

describe( 'Glide', () => {

	it( 'moves what the drag moved by the inertia\'s steps until it comes to rest', () => {

		const camera = frontCamera();
		const glide = new Glide( { damping: 4 } );
		const pose = newPose();
		glide.target = 'camera';
		glide.begin( 0 );
		for ( let t = 16; t <= 160; t += 16 ) glide.track( 1, 0, t );
		expect( glide.release( 160 ) ).toBe( true );

		let travelled = 0, frames = 0;
		while ( glide.advance( 1 / 60, pose, camera, 89 ) ) {

			travelled += glide.stepX;
			frames ++;

		}

		expect( frames ).toBeGreaterThan( 10 );
		expect( glide.active ).toBe( false );
		// The camera swung the other way by the glide's whole travel; nothing else moved.
		expect( pose.camera.azimuth ).toBeCloseTo( - travelled, 9 );
		expect( pose.rotation.equals( new Quaternion() ) ).toBe( true );
		expect( glide.advance( 1 / 60, pose, camera, 89 ) ).toBe( false );

	} );

} );

/** The controls' settings, changeable as ViewControls' own fields are. */
type Settings = { -readonly [ K in keyof ControlSettings ]: ControlSettings[ K ] };

describe( 'LightDrag', () => {

	function controlsOver( box: { left: number; top: number; width: number; height: number } ) {

		const hits: number[][] = [];
		const controls: Settings = {
			element: { getBoundingClientRect: () => box } as unknown as HTMLElement,
			camera: frontCamera(),
			pose: newPose(),
			enabled: true,
			target: 'model',
			inertia: true,
			rotateSpeed: 0.4,
			minDistance: 20, maxDistance: 5000, minLightDistance: 20, maxLightDistance: 5000,
			hitLight: ( x: number, y: number ) => {

				hits.push( [ x, y ] );
				return x > 0;

			},
			lightRadius: () => 200,
			maxLightSlant: 89,
		};
		return { controls, hits, drag: new LightDrag( controls ) };

	}

	it( 'hit-tests in the element\'s normalised device coordinates (y up)', () => {

		const { controls, hits, drag } = controlsOver( { left: 100, top: 50, width: 400, height: 200 } );
		expect( drag.hits( 500, 50 ) ).toBe( true );
		expect( drag.hits( 100, 250 ) ).toBe( false );
		expect( drag.hits( 300, 150 ) ).toBe( false );
		expect( hits ).toEqual( [ [ 1, 1 ], [ - 1, - 1 ], [ 0, 0 ] ] );

		controls.hitLight = null;
		expect( drag.hits( 500, 50 ) ).toBe( false );

	} );

	it( 'never hits, nor moves the light, on an element with an empty box', () => {

		const { controls, hits, drag } = controlsOver( { left: 0, top: 0, width: 0, height: 300 } );
		expect( drag.hits( 10, 10 ) ).toBe( false );
		expect( hits ).toEqual( [] );
		drag.begin( 'light' );
		drag.moveTo( 10, 10 );
		expect( controls.pose.light ).toEqual( { tilt: 0, slant: 45, distance: 600 } );

	} );

	it( 'is active for a drag of the light with a hemisphere only, until it ends', () => {

		const { controls, drag } = controlsOver( { left: 0, top: 0, width: 400, height: 400 } );
		drag.begin( 'model' );
		expect( drag.active ).toBe( false );
		drag.begin( 'light' );
		expect( drag.active ).toBe( true );
		drag.end();
		expect( drag.active ).toBe( false );
		controls.lightRadius = null;
		drag.begin( 'light' );
		expect( drag.active ).toBe( false );

	} );

	it( 'puts the light under the pointer: the box\'s centre is the light toward the camera', () => {

		const { controls, drag } = controlsOver( { left: 0, top: 0, width: 400, height: 400 } );
		drag.begin( 'light' );
		drag.moveTo( 200, 200 );
		expect( controls.pose.light.slant ).toBeCloseTo( 0, 6 );
		// Right of centre: toward +x, tilt 0; above it: toward +y, tilt 90.
		drag.moveTo( 300, 200 );
		expect( controls.pose.light.tilt ).toBeCloseTo( 0, 6 );
		expect( controls.pose.light.slant ).toBeGreaterThan( 0 );
		drag.moveTo( 200, 100 );
		expect( controls.pose.light.tilt ).toBeCloseTo( 90, 6 );
		expect( controls.pose.light.distance ).toBe( 600 );

	} );

} );
