import type { Object3D } from 'three';

import { Inertia } from './Inertia.js';
import type { ControlTarget, Pose } from './Pose.js';
import { movePose } from './poseMoves.js';

/**
 * The glide after a drag: `Inertia` (which works in the drag's own degrees) applied to what the drag
 * moved. A gesture sets `target` when it `begin`s; the controls `advance` it every frame.
 */
export class Glide extends Inertia {

	readonly isGlide = true;

	/** What the glide moves: what the last drag moved. */
	target: ControlTarget = 'model';

	/**
	 * Advances the glide by `deltaSeconds` and moves `target` by the step, as a drag would
	 * (`movePose`). No allocation.
	 *
	 * Returns
	 * -------
	 * Whether the pose moved.
	 */
	advance( deltaSeconds: number, pose: Pose, camera: Object3D, maxLightSlant: number ): boolean {

		if ( ! this.step( deltaSeconds ) ) return false;
		movePose( pose, this.target, this.stepX, this.stepY, camera, maxLightSlant );
		return true;

	}

}
