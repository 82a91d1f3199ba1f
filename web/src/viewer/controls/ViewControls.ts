import { EventDispatcher, type PerspectiveCamera } from 'three';

import type { SpinTarget } from '../state/ViewState.js';
import { CHANGE_EVENT, type ViewControlsEventMap } from './controlEvents.js';
import type { ControlHost } from './ControlSettings.js';
import { describeGestures } from './gestures.js';
import { Glide } from './Glide.js';
import { keyCommand, wheelZoomTarget, type KeyCommand } from './inputBindings.js';
import { FRONT_MAX_SLANT } from './lightArcball.js';
import { LightDrag } from './LightDrag.js';
import { PointerGestures } from './PointerGestures.js';
import type { ControlTarget, Pose } from './Pose.js';
import { movePose, spinPose } from './poseMoves.js';
import { wheelPixels, zoomPose, zoomTargetFor } from './zoom.js';

export type { ViewControlsEventMap } from './controlEvents.js';
export type { ControlTarget, LightPose, Pose } from './Pose.js';

export interface ViewControlsOptions {
	/** What a primary drag and the arrow keys move. Default 'model'. */
	target?: ControlTarget;
	/** After a drag: true, the motion brakes smoothly; false, it stops at once. Default true. */
	inertia?: boolean;
	/** Inertia decay rate, 1/s. Default 4. */
	damping?: number;
	/** Auto-rotation: the model about world +y, the camera's azimuth or the light's tilt. Default 'none'. */
	spin?: SpinTarget;
	/** Auto-rotation speed, degrees per second. Default 20. */
	spinSpeed?: number;
	/** Degrees of rotation per pixel of drag. Default 0.4. */
	rotateSpeed?: number;
	/** Wheel zoom: natural log of the distance factor per pixel of wheel travel. Default 0.001 (≈ 10 % a notch). */
	zoomSpeed?: number;
	/** Camera distance clamp, mm. Defaults 20 and 5000. */
	minDistance?: number;
	maxDistance?: number;
	/** Light distance clamp, mm. Defaults 20 and 5000. */
	minLightDistance?: number;
	maxLightDistance?: number;
	/**
	 * True when the pointer, in normalised device coordinates, is on the light's marker: a primary
	 * drag starting there moves the light whatever the target. Default: none.
	 */
	hitLight?: ( ( ndcX: number, ndcY: number ) => boolean ) | null;
	/**
	 * The radius, mm, of the light's hemisphere about the model's centre (where its marker is drawn).
	 * Given, a pointer drag of the light puts it under the pointer (arcball, `moveLightToPointer`);
	 * null, the drag turns it by the pointer's motion as a trackball. Default: null.
	 */
	lightRadius?: ( () => number ) | null;
	/**
	 * Highest light slant, degrees, whatever moves the light (drag, keys, glide). Default 89
	 * (`FRONT_MAX_SLANT`): the light stays in front of the fabric; 180 allows back-lighting.
	 */
	maxLightSlant?: number;
}

/** Slots of the frame clock: the step being applied (s) and the last frame timestamp (ms, −1: none). */
const DELTA = 0, LAST_FRAME = 1;

/**
 * Mouse, pen, touch and keyboard input for the viewer, moving the model, the camera and the light
 * independently by changing a `Pose` in place.
 *
 * Pointer (`PointerGestures`):
 * - primary button drag (one finger on touch): moves `target`, or the light when it starts on the
 *   light's marker (`hitLight`);
 * - secondary button or Shift + drag: orbits the camera; middle button or Alt/Ctrl + drag: moves
 *   the light;
 * - wheel: zooms the camera (Alt/Ctrl + wheel: the light's distance), exponentially (`zoom.ts`);
 * - two fingers: pinch zooms the camera (the light when `target` is 'light'), their common motion
 *   orbits the camera.
 *
 * The model turns as a trackball in camera space (its near side follows the pointer whatever the
 * orbit), the camera orbits like three's OrbitControls (the scene appears to turn with the pointer)
 * (`movePose`). A pointer drag of the light, with `lightRadius`, puts it under the pointer on its
 * hemisphere (arcball: on the rim outside its outline, `LightDrag`) and it stays where it is let go;
 * keys turn it as the model would. Its slant never exceeds `maxLightSlant`. Which input does what is
 * in `inputBindings.ts`; the gestures are listed for people in `gestures.ts` (the element's
 * aria-label comes from there).
 *
 * Keyboard, when the element has focus (`keyCommand`): arrows move the target 5° a press (Shift: 1°),
 * as a drag that way would; + / − or PageUp / PageDown zoom (the light's distance when the target is
 * the light); M, C, L choose the target; space toggles spinning the target; Escape stops a glide.
 *
 * After a drag the motion glides to a halt with `inertia` (`Glide`), and `spin` auto-rotates; both
 * advance in `update()`, which the render loop calls every frame. A drag pauses the spin of what it
 * moves.
 *
 * While attached the element gets `touch-action: none` (the page must not pan or zoom under a
 * gesture), and a tabindex, role and aria-label when it has none, so it can take keyboard focus and
 * be announced; `dispose()` removes all of that and every listener.
 *
 * Option fields are public and may be changed at any time.
 */
export class ViewControls extends EventDispatcher<ViewControlsEventMap> implements ControlHost {

	readonly isViewControls = true;

	readonly element: HTMLElement;
	/** The camera drags are seen through (its orientation gives the screen axes). */
	readonly camera: PerspectiveCamera;
	readonly pose: Pose;

	target: ControlTarget;
	inertia: boolean;
	spin: SpinTarget;
	spinSpeed: number;
	rotateSpeed: number;
	zoomSpeed: number;
	minDistance: number;
	maxDistance: number;
	minLightDistance: number;
	maxLightDistance: number;
	hitLight: ( ( ndcX: number, ndcY: number ) => boolean ) | null;
	lightRadius: ( () => number ) | null;
	maxLightSlant: number;
	/** False: user input is ignored (a drag in progress is ended); `update()` still spins and glides. */
	enabled = true;

	private readonly _glide: Glide;
	private readonly _gestures: PointerGestures;
	private readonly _clock = new Float64Array( [ 0, - 1 ] );

	// What the constructor changed on the element, to restore on dispose.
	private readonly _previousTouchAction: string;
	private readonly _addedAttributes: string[] = [];

	constructor( element: HTMLElement, camera: PerspectiveCamera, pose: Pose, options: ViewControlsOptions = {} ) {

		super();

		const {
			target = 'model',
			inertia = true,
			damping = 4,
			spin = 'none',
			spinSpeed = 20,
			rotateSpeed = 0.4,
			zoomSpeed = 0.001,
			minDistance = 20,
			maxDistance = 5000,
			minLightDistance = 20,
			maxLightDistance = 5000,
			hitLight = null,
			lightRadius = null,
			maxLightSlant = FRONT_MAX_SLANT,
		} = options;

		this.element = element;
		this.camera = camera;
		this.pose = pose;
		this.target = target;
		this.inertia = inertia;
		this.spin = spin;
		this.spinSpeed = spinSpeed;
		this.rotateSpeed = rotateSpeed;
		this.zoomSpeed = zoomSpeed;
		this.minDistance = minDistance;
		this.maxDistance = maxDistance;
		this.minLightDistance = minLightDistance;
		this.maxLightDistance = maxLightDistance;
		this.hitLight = hitLight;
		this.lightRadius = lightRadius;
		this.maxLightSlant = maxLightSlant;
		this._glide = new Glide( { damping } );

		this._previousTouchAction = element.style.touchAction;
		element.style.touchAction = 'none';
		this._addAttribute( 'tabindex', '0' );
		this._addAttribute( 'role', 'application' );
		this._addAttribute( 'aria-label', describeGestures() );

		this._gestures = new PointerGestures( this, this._glide, new LightDrag( this ) );
		element.addEventListener( 'wheel', this._onWheel, { passive: false } );
		element.addEventListener( 'contextmenu', this._onContextMenu );
		element.addEventListener( 'keydown', this._onKeyDown );

	}

	/** Inertia decay rate, 1/s. */
	get damping(): number {

		return this._glide.damping;

	}

	set damping( value: number ) {

		this._glide.damping = value;

	}

	/** True during a drag or touch gesture. */
	get dragging(): boolean {

		return this._gestures.dragging;

	}

	/** True while the pose glides after a drag. */
	get gliding(): boolean {

		return this._glide.active;

	}

	/**
	 * Advances the glide after a drag and the auto-rotation. Call once a frame; no allocation.
	 *
	 * Parameters
	 * ----------
	 * deltaSeconds
	 *     Time since the last call (≤ 0 or NaN: nothing moves).
	 *
	 * Returns
	 * -------
	 * Whether the pose changed. No 'change' event is dispatched from here: update() runs in the frame
	 * loop, and three's dispatchEvent copies its listener list on every call, which would allocate
	 * each frame; the caller has the return value.
	 */
	update( deltaSeconds: number ): boolean {

		this._clock[ DELTA ] = deltaSeconds;
		return this._advance();

	}

	/**
	 * update() driven by animation-frame timestamps (ms): the step is the time since the previous call,
	 * capped at 0.1 s. Nothing is allocated, not even the boxed number a computed delta passed to
	 * update() would be.
	 */
	updateAt( frameTimeMs: number ): boolean {

		const clock = this._clock;
		clock[ DELTA ] = clock[ LAST_FRAME ] < 0 ? 0 : Math.min( frameTimeMs - clock[ LAST_FRAME ], 100 ) / 1000;
		clock[ LAST_FRAME ] = frameTimeMs;
		return this._advance();

	}

	private _advance(): boolean {

		const deltaSeconds = this._clock[ DELTA ];
		if ( ! ( deltaSeconds > 0 ) ) return false;
		let changed = false;

		if ( this._glide.active ) {

			if ( ! this.inertia ) this._glide.stop();
			else changed = this._glide.advance( deltaSeconds, this.pose, this.camera, this.maxLightSlant );

		}

		const spin = this.spin;
		if ( spin !== 'none' && this.spinSpeed !== 0 && ! this._gestures.isMoving( spin ) ) {

			spinPose( this.pose, spin, this.spinSpeed * deltaSeconds );
			changed = true;

		}

		return changed;

	}

	/** Stops any glide now. */
	stop(): void {

		this._glide.stop();

	}

	/**
	 * Removes every listener, releases any pointer it holds, and restores the element's touch-action
	 * and the attributes it added.
	 */
	dispose(): void {

		const element = this.element;
		element.removeEventListener( 'wheel', this._onWheel );
		element.removeEventListener( 'contextmenu', this._onContextMenu );
		element.removeEventListener( 'keydown', this._onKeyDown );
		for ( const name of this._addedAttributes ) element.removeAttribute( name );
		this._addedAttributes.length = 0;
		element.style.touchAction = this._previousTouchAction;
		this._glide.stop();
		this._gestures.dispose();

	}

	// Wheel, context menu, keyboard ------------------------------------------------------------

	private readonly _onWheel = ( event: WheelEvent ): void => {

		if ( ! this.enabled ) return;
		event.preventDefault();
		const pixels = wheelPixels( event.deltaY, event.deltaMode );
		if ( pixels === 0 ) return;
		// Wheel down (positive) moves away, as in three's OrbitControls.
		zoomPose( this.pose, wheelZoomTarget( event ), pixels * this.zoomSpeed, this );
		this.dispatchEvent( CHANGE_EVENT );

	};

	private readonly _onContextMenu = ( event: Event ): void => {

		// The secondary button orbits; a menu popping up at the end of the drag would be in the way.
		if ( this.enabled ) event.preventDefault();

	};

	private readonly _onKeyDown = ( event: KeyboardEvent ): void => {

		if ( ! this.enabled ) return;
		const command = keyCommand( event );
		if ( command === null || ! this._run( command ) ) return;
		event.preventDefault();
		// Stopping a glide changes nothing of the pose.
		if ( command.action !== 'stop' ) this.dispatchEvent( CHANGE_EVENT );

	};

	/** Carries out a key's command; false when it had nothing to do. */
	private _run( command: KeyCommand ): boolean {

		switch ( command.action ) {

			case 'move': movePose( this.pose, this.target, command.dx, command.dy, this.camera, this.maxLightSlant ); return true;
			case 'zoom': zoomPose( this.pose, zoomTargetFor( this.target ), command.logScale, this ); return true;
			case 'target': this.target = command.target; return true;
			case 'spin': this.spin = this.spin === this.target ? 'none' : this.target; return true;
			case 'stop':
				// Only when there is something to stop, so Escape still closes an enclosing dialog.
				if ( ! this._glide.active ) return false;
				this._glide.stop();
				return true;

		}

	}

	private _addAttribute( name: string, value: string ): void {

		if ( this.element.hasAttribute( name ) ) return;
		this.element.setAttribute( name, value );
		this._addedAttributes.push( name );

	}

}
