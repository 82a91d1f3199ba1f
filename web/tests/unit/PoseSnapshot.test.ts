import { Quaternion, Vector3 } from 'three';
import { describe, expect, it } from 'vitest';

import type { Pose } from '../../src/viewer/controls/Pose.js';
import { PoseSnapshot } from '../../src/viewer/PoseSnapshot.js';

function newPose(): Pose {

	return {
		rotation: new Quaternion( 0.1, 0.2, 0.3, 0.9 ).normalize(),
		camera: { azimuth: 10, elevation: 20, distance: 500 },
		light: { tilt: 30, slant: 40, distance: 600 },
	};

}

describe( 'PoseSnapshot', () => {

	it( 'differs before anything is recorded, and not from the pose it recorded', () => {

		const pose = newPose();
		const snapshot = new PoseSnapshot();
		expect( snapshot.differs( pose ) ).toBe( true );
		expect( snapshot.record( pose ).differs( pose ) ).toBe( false );
		expect( snapshot.differs( newPose() ) ).toBe( false );

	} );

	it( 'notices a change of any one of the ten numbers', () => {

		const changes: ( ( pose: Pose ) => void )[] = [
			( p ) => { p.rotation.x += 1e-12; }, ( p ) => { p.rotation.y = - p.rotation.y; },
			( p ) => { p.rotation.z = 0; }, ( p ) => { p.rotation.w = 1; },
			( p ) => { p.camera.azimuth += 1; }, ( p ) => { p.camera.elevation -= 1; }, ( p ) => { p.camera.distance *= 2; },
			( p ) => { p.light.tilt = 0; }, ( p ) => { p.light.slant = 89; }, ( p ) => { p.light.distance = 1; },
		];
		for ( const change of changes ) {

			const pose = newPose();
			const snapshot = new PoseSnapshot().record( pose );
			change( pose );
			expect( snapshot.differs( pose ) ).toBe( true );
			expect( snapshot.record( pose ).differs( pose ) ).toBe( false );

		}

	} );

	it( 'keeps its own copy: a recorded pose changed in place differs', () => {

		const pose = newPose();
		const snapshot = new PoseSnapshot().record( pose );
		pose.rotation.premultiply( new Quaternion().setFromAxisAngle( new Vector3( 0, 1, 0 ), 0.1 ) );
		expect( snapshot.differs( pose ) ).toBe( true );

	} );

} );
