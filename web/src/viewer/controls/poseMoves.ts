import { MathUtils, type Object3D } from 'three';

import { orbitCamera } from './cameraOrbit.js';
import { clampLightSlant } from './lightArcball.js';
import { moveLightByDrag } from './lightDirection.js';
import { rotateModelByDrag, spinModel } from './modelRotation.js';
import type { ControlTarget, Pose } from './Pose.js';

/**
 * Moves one part of the pose as a screen drag of (dx right, dy up) degrees would: the model turns as
 * a trackball in camera space, the camera orbits the other way (the scene appears to turn with the
 * pointer), the light turns as the model would, its slant kept at or below `maxLightSlant`. The drags,
 * the keys and the glide after a drag all move things through here. No allocation.
 *
 * Parameters
 * ----------
 * pose
 *     Changed in place.
 * target
 *     What moves.
 * dxDeg, dyDeg
 *     The drag, degrees: + right, + up.
 * camera
 *     The camera the drag is seen through.
 * maxLightSlant
 *     Degrees.
 */
export function movePose( pose: Pose, target: ControlTarget, dxDeg: number, dyDeg: number, camera: Object3D, maxLightSlant: number ): void {

	if ( target === 'model' ) rotateModelByDrag( pose.rotation, dxDeg, dyDeg, camera );
	else if ( target === 'camera' ) orbitCamera( pose.camera, - dxDeg, - dyDeg );
	else {

		moveLightByDrag( pose.light, dxDeg, dyDeg, camera );
		clampLightSlant( pose.light, maxLightSlant );

	}

}

/**
 * The auto-rotation's step: the model about world +y, the camera's azimuth, or the light's tilt
 * (wrapped into [0, 360)), by `degrees`. No allocation.
 */
export function spinPose( pose: Pose, target: ControlTarget, degrees: number ): void {

	if ( target === 'model' ) spinModel( pose.rotation, degrees );
	else if ( target === 'camera' ) orbitCamera( pose.camera, degrees, 0 );
	else pose.light.tilt = MathUtils.euclideanModulo( pose.light.tilt + degrees, 360 );

}
