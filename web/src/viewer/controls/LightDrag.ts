import { Vector2 } from 'three';

import type { ControlSettings } from './ControlSettings.js';
import { moveLightToPointer } from './lightArcball.js';
import type { ControlTarget } from './Pose.js';

/**
 * The light's arcball drag: a press on the light's marker grabs the light (`hitLight`), and while a
 * drag moves the light on its hemisphere (`lightRadius`) the light stays under the pointer
 * (`moveLightToPointer`: on the rim outside the hemisphere's outline), its slant kept at or below
 * `maxLightSlant`. It stays where it is let go: such a drag has no glide.
 *
 * It reads the element's box, the camera, the pose and those settings from its controls at every
 * event. No allocation.
 */
export class LightDrag {

	readonly isLightDrag = true;

	/** True during a drag that puts the light under the pointer. */
	active = false;

	private readonly _controls: ControlSettings;
	private readonly _ndc = new Vector2();

	constructor( controls: ControlSettings ) {

		this._controls = controls;

	}

	/** Whether a press at client (x, y) lands on the light's marker. */
	hits( clientX: number, clientY: number ): boolean {

		const hitLight = this._controls.hitLight;
		return hitLight !== null && this._toNdc( clientX, clientY ) && hitLight( this._ndc.x, this._ndc.y );

	}

	/**
	 * A drag of `target` starts: it puts the light under the pointer when it moves the light and the
	 * light has a hemisphere (`active`; else the light turns by the drag, as the other targets do).
	 */
	begin( target: ControlTarget ): void {

		this.active = target === 'light' && this._controls.lightRadius !== null;

	}

	/** The drag ended, or became a pinch. */
	end(): void {

		this.active = false;

	}

	/** Puts the light under the pointer at client (x, y). */
	moveTo( clientX: number, clientY: number ): void {

		const { lightRadius, pose, camera, maxLightSlant } = this._controls;
		if ( lightRadius === null || ! this._toNdc( clientX, clientY ) ) return;
		moveLightToPointer( pose.light, this._ndc.x, this._ndc.y, camera, lightRadius(), maxLightSlant );

	}

	/** Client (x, y) in the element's normalised device coordinates, into `_ndc`; false for an empty box. */
	private _toNdc( clientX: number, clientY: number ): boolean {

		const rect = this._controls.element.getBoundingClientRect();
		if ( ! ( rect.width > 0 && rect.height > 0 ) ) return false;
		this._ndc.set( 2 * ( clientX - rect.left ) / rect.width - 1, 1 - 2 * ( clientY - rect.top ) / rect.height );
		return true;

	}

}
