import type { Pose } from './controls/Pose.js';

const ROTATION = 0, CAMERA = 4, LIGHT = 7, SIZE = 10;

/**
 * A pose's numbers as last recorded (the model's rotation xyzw, the camera's azimuth, elevation and
 * distance, the light's tilt, slant and distance), to tell whether the pose has changed since: the
 * viewer records what it draws, and redraws a pose that another viewer sharing it moved. No
 * allocation after construction.
 */
export class PoseSnapshot {

	private readonly _values = new Float64Array( SIZE ).fill( NaN );

	/** Whether `pose` differs from the one last recorded (true before any). */
	differs( pose: Pose ): boolean {

		const { camera, rotation, light } = pose, v = this._values;
		return v[ ROTATION ] !== rotation.x || v[ ROTATION + 1 ] !== rotation.y || v[ ROTATION + 2 ] !== rotation.z || v[ ROTATION + 3 ] !== rotation.w ||
			v[ CAMERA ] !== camera.azimuth || v[ CAMERA + 1 ] !== camera.elevation || v[ CAMERA + 2 ] !== camera.distance ||
			v[ LIGHT ] !== light.tilt || v[ LIGHT + 1 ] !== light.slant || v[ LIGHT + 2 ] !== light.distance;

	}

	/** Records `pose`. */
	record( pose: Pose ): this {

		const { camera, rotation, light } = pose, v = this._values;
		v[ ROTATION ] = rotation.x; v[ ROTATION + 1 ] = rotation.y; v[ ROTATION + 2 ] = rotation.z; v[ ROTATION + 3 ] = rotation.w;
		v[ CAMERA ] = camera.azimuth; v[ CAMERA + 1 ] = camera.elevation; v[ CAMERA + 2 ] = camera.distance;
		v[ LIGHT ] = light.tilt; v[ LIGHT + 1 ] = light.slant; v[ LIGHT + 2 ] = light.distance;
		return this;

	}

}
