import { PerspectiveCamera, Vector3 } from 'three';
import { describe, expect, it } from 'vitest';

import { placeCamera } from '../../src/viewer/controls/cameraOrbit.js';
import { LightRig } from '../../src/viewer/lights/LightRig.js';
import { hitsMarker } from '../../src/viewer/lights/markerPicking.js';

const FOV = 40, CAMERA_DISTANCE = 600;

function setup( markerRadiusMm = 9 ) {

	const camera = placeCamera( new PerspectiveCamera( FOV, 1, 1, 10000 ), { azimuth: 0, elevation: 0, distance: CAMERA_DISTANCE } );
	camera.updateMatrixWorld();
	// Slant 0: the marker straight toward the camera, 300 mm from the origin (300 mm from the camera).
	const lights = new LightRig( { markerRadiusMm } );
	lights.slant = 0;
	lights.update();
	return { camera, lights, marker: lights.marker };

}

/** The marker's radius on screen, NDC, for a sphere of `radiusMm` 300 mm in front of the camera. */
function screenRadius( radiusMm: number ): number {

	return radiusMm / 300 / Math.tan( 0.5 * FOV * Math.PI / 180 );

}

describe( 'hitsMarker', () => {

	it( 'hits within 1.5 × the marker\'s radius on screen of its centre', () => {

		const { camera, marker } = setup( 30 );
		const r = screenRadius( 30 );
		expect( hitsMarker( marker, camera, 0, 0 ) ).toBe( true );
		expect( hitsMarker( marker, camera, 1.45 * r, 0 ) ).toBe( true );
		expect( hitsMarker( marker, camera, 0, - 1.45 * r ) ).toBe( true );
		expect( hitsMarker( marker, camera, 1.55 * r, 0 ) ).toBe( false );
		expect( hitsMarker( marker, camera, 0.5, 0.5 ) ).toBe( false );

	} );

	it( 'follows the marker\'s geometry and scale, down to a fingertip\'s 0.04', () => {

		const { camera, marker } = setup( 30 );
		const r = screenRadius( 30 );
		marker.scale.setScalar( 0.5 );
		expect( hitsMarker( marker, camera, 0.7 * r, 0 ) ).toBe( true );
		expect( hitsMarker( marker, camera, 0.8 * r, 0 ) ).toBe( false );

		const small = setup( 1 );
		expect( screenRadius( 1 ) * 1.5 ).toBeLessThan( 0.04 );
		expect( hitsMarker( small.marker, small.camera, 0.059, 0 ) ).toBe( true );
		expect( hitsMarker( small.marker, small.camera, 0.061, 0 ) ).toBe( false );

	} );

	it( 'misses a hidden marker and one behind the camera', () => {

		const { camera, marker } = setup( 30 );
		marker.visible = false;
		expect( hitsMarker( marker, camera, 0, 0 ) ).toBe( false );
		marker.visible = true;
		marker.position.copy( new Vector3( 0, 0, CAMERA_DISTANCE + 100 ) );
		expect( hitsMarker( marker, camera, 0, 0 ) ).toBe( false );

	} );

} );
