import { EventDispatcher, MathUtils, type PerspectiveCamera } from 'three';

import type { SpinTarget } from '../state/ViewState.js';
import { orbitCamera, zoomDistance } from './cameraOrbit.js';
import { describeGestures } from './gestures.js';
import { Inertia } from './Inertia.js';
import { clampLightSlant, FRONT_MAX_SLANT, moveLightToPointer } from './lightArcball.js';
import { moveLightByDrag } from './lightDirection.js';
import { rotateModelByDrag, spinModel } from './modelRotation.js';
import type { ControlTarget, Pose } from './Pose.js';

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

export interface ViewControlsEventMap {
	/** The pose changed (or, from the keyboard, the target or spin). */
	change: {};
	/** A drag or touch gesture started. */
	start: {};
	/** It ended (every pointer lifted). */
	end: {};
}

/** Degrees per arrow-key press, and with Shift. */
const KEY_STEP = 5;
const KEY_STEP_FINE = 1;
/** Natural log of the distance factor per zoom key press (≈ 10 %). */
const KEY_ZOOM = 0.1;
/** Wheel deltas in lines or pages, in pixels. */
const LINE_PIXELS = 16;
const PAGE_PIXELS = 800;

const BUTTON_PRIMARY = 0, BUTTON_MIDDLE = 1, BUTTON_SECONDARY = 2;

/** Slots of the frame clock: the step being applied (s) and the last frame timestamp (ms, −1: none). */
const DELTA = 0, LAST_FRAME = 1;

/**
 * - 'drag': one pointer moves `_dragTarget`;
 * - 'pinch': two touches zoom and orbit the camera;
 * - 'hold': touches remain after a pinch and are ignored until all lift (the fingers of a pinch
 *   rarely lift together, and the last one would otherwise jerk the model).
 */
type Gesture = 'none' | 'drag' | 'pinch' | 'hold';

const _changeEvent = { type: 'change' } as const;
const _startEvent = { type: 'start' } as const;
const _endEvent = { type: 'end' } as const;

/**
 * Mouse, pen, touch and keyboard input for the viewer, moving the model, the camera and the light
 * independently by changing a `Pose` in place.
 *
 * Pointer:
 * - primary button drag (one finger on touch): moves `target`, or the light when it starts on the
 *   light's marker (`hitLight`);
 * - secondary button or Shift + drag: orbits the camera; middle button or Alt/Ctrl + drag: moves
 *   the light;
 * - wheel: zooms the camera (Alt/Ctrl + wheel: the light's distance), exponentially;
 * - two fingers: pinch zooms the camera (the light when `target` is 'light'), their common motion
 *   orbits the camera.
 *
 * The model turns as a trackball in camera space (its near side follows the pointer whatever the
 * orbit), the camera orbits like three's OrbitControls (the scene appears to turn with the pointer).
 * A pointer drag of the light, with `lightRadius`, puts it under the pointer on its hemisphere
 * (arcball: on the rim outside its outline) and it stays where it is let go; keys turn it as the
 * model would. Its slant never exceeds `maxLightSlant`. The gestures are listed for people in
 * `gestures.ts` (the element's aria-label comes from there).
 *
 * Keyboard, when the element has focus: arrows move the target 5° a press (Shift: 1°), as a drag
 * that way would; + / − or PageUp / PageDown zoom (the light's distance when the target is the
 * light); M, C, L choose the target; space toggles spinning the target; Escape stops a glide.
 *
 * After a drag the motion glides to a halt with `inertia` (`Inertia`), and `spin` auto-rotates;
 * both advance in `update()`, which the render loop calls every frame. A drag pauses the spin of
 * what it moves.
 *
 * While attached the element gets `touch-action: none` (the page must not pan or zoom under a
 * gesture), and a tabindex, role and aria-label when it has none, so it can take keyboard focus and
 * be announced; `dispose()` removes all of that and every listener.
 *
 * Option fields are public and may be changed at any time.
 */
export class ViewControls extends EventDispatcher<ViewControlsEventMap> {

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

	private readonly _glide: Inertia;
	private readonly _clock = new Float64Array( [ 0, - 1 ] );
	private _glideTarget: ControlTarget = 'model';

	private _gesture: Gesture = 'none';
	private _dragTarget: ControlTarget = 'model';
	private _pointerType = '';
	// Up to two pointers of the current gesture (-1: free slot) and where each was last.
	private readonly _pointerIds = [ - 1, - 1 ];
	private readonly _pointerX = [ 0, 0 ];
	private readonly _pointerY = [ 0, 0 ];
	private _pinchSpan = 1;
	/** The current drag puts the light under the pointer (no glide after it: it stays where let go). */
	private _lightToPointer = false;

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
		this._glide = new Inertia( { damping } );

		this._previousTouchAction = element.style.touchAction;
		element.style.touchAction = 'none';
		this._addAttribute( 'tabindex', '0' );
		this._addAttribute( 'role', 'application' );
		this._addAttribute( 'aria-label', describeGestures() );

		element.addEventListener( 'pointerdown', this._onPointerDown );
		element.addEventListener( 'pointermove', this._onPointerMove );
		element.addEventListener( 'pointerup', this._onPointerUp );
		element.addEventListener( 'pointercancel', this._onPointerUp );
		element.addEventListener( 'lostpointercapture', this._onPointerUp );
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

		return this._gesture !== 'none';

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

			if ( ! this.inertia ) {

				this._glide.stop();

			} else if ( this._glide.step( deltaSeconds ) ) {

				this._moveBy( this._glideTarget, this._glide.stepX, this._glide.stepY );
				changed = true;

			}

		}

		const spin = this.spin;
		if ( spin !== 'none' && this.spinSpeed !== 0 && ! this._isMoving( spin ) ) {

			const degrees = this.spinSpeed * deltaSeconds;
			if ( spin === 'model' ) spinModel( this.pose.rotation, degrees );
			else if ( spin === 'camera' ) orbitCamera( this.pose.camera, degrees, 0 );
			else this.pose.light.tilt = MathUtils.euclideanModulo( this.pose.light.tilt + degrees, 360 );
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
		element.removeEventListener( 'pointerdown', this._onPointerDown );
		element.removeEventListener( 'pointermove', this._onPointerMove );
		element.removeEventListener( 'pointerup', this._onPointerUp );
		element.removeEventListener( 'pointercancel', this._onPointerUp );
		element.removeEventListener( 'lostpointercapture', this._onPointerUp );
		element.removeEventListener( 'wheel', this._onWheel );
		element.removeEventListener( 'contextmenu', this._onContextMenu );
		element.removeEventListener( 'keydown', this._onKeyDown );
		for ( const name of this._addedAttributes ) element.removeAttribute( name );
		this._addedAttributes.length = 0;
		element.style.touchAction = this._previousTouchAction;
		this._glide.stop();
		const id0 = this._pointerIds[ 0 ], id1 = this._pointerIds[ 1 ];
		this._pointerIds[ 0 ] = this._pointerIds[ 1 ] = - 1;
		this._gesture = 'none';
		this._releaseCapture( id0 );
		this._releaseCapture( id1 );

	}

	// Moving things ----------------------------------------------------------------------------

	/** Moves `target` as a screen drag of (dx right, dy up) degrees would. */
	private _moveBy( target: ControlTarget, dxDeg: number, dyDeg: number ): void {

		const pose = this.pose;
		if ( target === 'model' ) rotateModelByDrag( pose.rotation, dxDeg, dyDeg, this.camera );
		else if ( target === 'camera' ) orbitCamera( pose.camera, - dxDeg, - dyDeg );
		else {

			moveLightByDrag( pose.light, dxDeg, dyDeg, this.camera );
			clampLightSlant( pose.light, this.maxLightSlant );

		}

	}

	/** Puts the light under the pointer at client (x, y). */
	private _lightToPointerAt( clientX: number, clientY: number ): void {

		const rect = this.element.getBoundingClientRect();
		if ( ! ( rect.width > 0 && rect.height > 0 ) || this.lightRadius === null ) return;
		const ndcX = 2 * ( clientX - rect.left ) / rect.width - 1;
		const ndcY = 1 - 2 * ( clientY - rect.top ) / rect.height;
		moveLightToPointer( this.pose.light, ndcX, ndcY, this.camera, this.lightRadius(), this.maxLightSlant );

	}

	/** Zooms the camera, or the light's distance. */
	private _zoom( light: boolean, logScale: number ): void {

		if ( light ) {

			const l = this.pose.light;
			l.distance = zoomDistance( l.distance, logScale, this.minLightDistance, this.maxLightDistance );

		} else {

			const c = this.pose.camera;
			c.distance = zoomDistance( c.distance, logScale, this.minDistance, this.maxDistance );

		}

	}

	/** Whether a gesture is moving `what` now (its spin then pauses). */
	private _isMoving( what: SpinTarget ): boolean {

		if ( this._gesture === 'drag' ) return this._dragTarget === what;
		if ( this._gesture === 'pinch' ) return what === 'camera';
		return false;

	}

	// Pointer ----------------------------------------------------------------------------------

	private readonly _onPointerDown = ( event: PointerEvent ): void => {

		if ( ! this.enabled ) return;
		const isTouch = event.pointerType === 'touch';

		if ( this._gesture === 'none' ) {

			const target = this._dragTargetFor( event );
			if ( target === null ) return;
			this._pointerType = event.pointerType;
			this._setPointer( 0, event );
			this._startDrag( target, event.timeStamp );
			this.dispatchEvent( _startEvent );
			if ( this._lightToPointer ) {

				// The light goes under the pointer at once (a press on its sphere moves it by at most the
				// sphere's size; a middle or Alt press elsewhere puts it there).
				this._lightToPointerAt( event.clientX, event.clientY );
				this.dispatchEvent( _changeEvent );

			}

		} else if ( isTouch && this._pointerType === 'touch' && ( this._gesture === 'drag' || this._gesture === 'hold' ) && this._pointerIds[ 1 ] === - 1 ) {

			// A second finger: the one-finger drag (if any) becomes a pinch, without a glide.
			this._setPointer( 1, event );
			this._startPinch( event.timeStamp );

		} else {

			// A third finger, or another device during a drag: not part of this gesture.
			return;

		}

		try {

			this.element.setPointerCapture( event.pointerId );

		} catch {

			// The pointer may already be gone (a fast tap); the gesture then ends on pointerup anyway.

		}

		// No text selection or middle-button autoscroll; that also keeps the element from taking
		// focus on its own, so give it focus for the keyboard.
		event.preventDefault();
		if ( this.element.ownerDocument?.activeElement !== this.element ) this.element.focus?.( { preventScroll: true } );

	};

	private readonly _onPointerMove = ( event: PointerEvent ): void => {

		const slot = this._slotOf( event.pointerId );
		if ( slot === - 1 ) return;
		if ( ! this.enabled ) {

			this._endGesture( false, event.timeStamp );
			return;

		}

		const dx = event.clientX - this._pointerX[ slot ], dy = event.clientY - this._pointerY[ slot ];
		if ( dx === 0 && dy === 0 ) return;

		if ( this._gesture === 'drag' && this._lightToPointer ) {

			this._pointerX[ slot ] = event.clientX;
			this._pointerY[ slot ] = event.clientY;
			this._lightToPointerAt( event.clientX, event.clientY );
			this.dispatchEvent( _changeEvent );

		} else if ( this._gesture === 'drag' ) {

			this._pointerX[ slot ] = event.clientX;
			this._pointerY[ slot ] = event.clientY;
			// Pixels down the screen are degrees down: dy up is − the pixel delta.
			const dxDeg = dx * this.rotateSpeed, dyDeg = - dy * this.rotateSpeed;
			this._moveBy( this._dragTarget, dxDeg, dyDeg );
			this._glide.track( dxDeg, dyDeg, event.timeStamp );
			this.dispatchEvent( _changeEvent );

		} else if ( this._gesture === 'pinch' ) {

			// The midpoint moves by half this finger's motion; the span changes with it.
			this._pointerX[ slot ] = event.clientX;
			this._pointerY[ slot ] = event.clientY;
			const dxDeg = 0.5 * dx * this.rotateSpeed, dyDeg = - 0.5 * dy * this.rotateSpeed;
			this._moveBy( 'camera', dxDeg, dyDeg );
			this._glide.track( dxDeg, dyDeg, event.timeStamp );
			const span = this._span();
			// Fingers apart (span grows): closer, so the log factor is −log( span / previous ).
			if ( span > 0 && this._pinchSpan > 0 ) this._zoom( this.target === 'light', Math.log( this._pinchSpan / span ) );
			this._pinchSpan = span;
			this.dispatchEvent( _changeEvent );

		} else {

			this._pointerX[ slot ] = event.clientX;
			this._pointerY[ slot ] = event.clientY;

		}

	};

	private readonly _onPointerUp = ( event: PointerEvent ): void => {

		const slot = this._slotOf( event.pointerId );
		if ( slot === - 1 ) return;
		const released = event.type === 'pointerup';

		if ( this._gesture === 'pinch' ) {

			// One finger of two lifts: the camera orbit may glide; ignore the other finger from now.
			this._pointerIds[ slot ] = - 1;
			if ( slot === 0 ) this._copySlot( 1, 0 );
			this._gesture = 'hold';
			this._release( released, event.timeStamp );

		} else {

			this._endGesture( released, event.timeStamp );

		}

		this._releaseCapture( event.pointerId );

	};

	/** Which drag a pointerdown starts, or null for a button this doesn't use. */
	private _dragTargetFor( event: PointerEvent ): ControlTarget | null {

		if ( event.pointerType !== 'touch' ) {

			if ( event.button === BUTTON_SECONDARY ) return 'camera';
			if ( event.button === BUTTON_MIDDLE ) return 'light';
			if ( event.button !== BUTTON_PRIMARY ) return null;
			if ( event.shiftKey ) return 'camera';
			if ( event.altKey || event.ctrlKey ) return 'light';

		}

		if ( this.hitLight !== null ) {

			const rect = this.element.getBoundingClientRect();
			if ( rect.width > 0 && rect.height > 0 ) {

				const ndcX = 2 * ( event.clientX - rect.left ) / rect.width - 1;
				const ndcY = 1 - 2 * ( event.clientY - rect.top ) / rect.height;
				if ( this.hitLight( ndcX, ndcY ) ) return 'light';

			}

		}

		return this.target;

	}

	private _startDrag( target: ControlTarget, timeMs: number ): void {

		this._gesture = 'drag';
		this._dragTarget = target;
		this._lightToPointer = target === 'light' && this.lightRadius !== null;
		this._glideTarget = target;
		this._glide.begin( timeMs );

	}

	private _startPinch( timeMs: number ): void {

		this._gesture = 'pinch';
		this._lightToPointer = false;
		this._glideTarget = 'camera';
		this._glide.begin( timeMs );
		this._pinchSpan = this._span();

	}

	/** The gesture's drag ended: glide (a real release with inertia on) or stop. */
	private _release( released: boolean, timeMs: number ): void {

		if ( released && this.inertia && ! ( this._gesture === 'drag' && this._lightToPointer ) ) this._glide.release( timeMs );
		else this._glide.stop();

	}

	private _endGesture( released: boolean, timeMs: number ): void {

		if ( this._gesture === 'drag' ) this._release( released, timeMs );
		// Forget the pointers before releasing their capture, so its lostpointercapture finds nothing to end.
		const id0 = this._pointerIds[ 0 ], id1 = this._pointerIds[ 1 ];
		this._pointerIds[ 0 ] = this._pointerIds[ 1 ] = - 1;
		this._gesture = 'none';
		this._releaseCapture( id0 );
		this._releaseCapture( id1 );
		this.dispatchEvent( _endEvent );

	}

	private _releaseCapture( pointerId: number ): void {

		if ( pointerId !== - 1 && this.element.hasPointerCapture?.( pointerId ) ) this.element.releasePointerCapture( pointerId );

	}

	private _setPointer( slot: number, event: PointerEvent ): void {

		this._pointerIds[ slot ] = event.pointerId;
		this._pointerX[ slot ] = event.clientX;
		this._pointerY[ slot ] = event.clientY;

	}

	private _copySlot( from: number, to: number ): void {

		this._pointerIds[ to ] = this._pointerIds[ from ];
		this._pointerX[ to ] = this._pointerX[ from ];
		this._pointerY[ to ] = this._pointerY[ from ];
		this._pointerIds[ from ] = - 1;

	}

	private _slotOf( pointerId: number ): number {

		if ( this._gesture === 'none' ) return - 1;
		if ( this._pointerIds[ 0 ] === pointerId ) return 0;
		if ( this._pointerIds[ 1 ] === pointerId ) return 1;
		return - 1;

	}

	/** Distance between the two touches, pixels. */
	private _span(): number {

		return Math.hypot( this._pointerX[ 1 ] - this._pointerX[ 0 ], this._pointerY[ 1 ] - this._pointerY[ 0 ] );

	}

	// Wheel, context menu, keyboard ------------------------------------------------------------

	private readonly _onWheel = ( event: WheelEvent ): void => {

		if ( ! this.enabled ) return;
		event.preventDefault();
		const pixels = event.deltaY * ( event.deltaMode === 1 ? LINE_PIXELS : event.deltaMode === 2 ? PAGE_PIXELS : 1 );
		if ( pixels === 0 ) return;
		// Wheel down (positive) moves away, as in three's OrbitControls.
		this._zoom( event.altKey || event.ctrlKey, pixels * this.zoomSpeed );
		this.dispatchEvent( _changeEvent );

	};

	private readonly _onContextMenu = ( event: Event ): void => {

		// The secondary button orbits; a menu popping up at the end of the drag would be in the way.
		if ( this.enabled ) event.preventDefault();

	};

	private readonly _onKeyDown = ( event: KeyboardEvent ): void => {

		// Leave browser and system shortcuts (Ctrl/Cmd/Alt + key) and text composition alone.
		if ( ! this.enabled || event.ctrlKey || event.metaKey || event.altKey || event.isComposing ) return;

		const step = event.shiftKey ? KEY_STEP_FINE : KEY_STEP;

		switch ( event.key ) {

			case 'ArrowLeft': this._moveBy( this.target, - step, 0 ); break;
			case 'ArrowRight': this._moveBy( this.target, step, 0 ); break;
			case 'ArrowUp': this._moveBy( this.target, 0, step ); break;
			case 'ArrowDown': this._moveBy( this.target, 0, - step ); break;

			case '+': case '=': case 'PageUp': this._zoom( this.target === 'light', - KEY_ZOOM ); break;
			case '-': case '_': case 'PageDown': this._zoom( this.target === 'light', KEY_ZOOM ); break;

			case 'm': case 'M': this.target = 'model'; break;
			case 'c': case 'C': this.target = 'camera'; break;
			case 'l': case 'L': this.target = 'light'; break;

			case ' ': this.spin = this.spin === this.target ? 'none' : this.target; break;

			case 'Escape':
				// Only when there is something to stop, so Escape still closes an enclosing dialog.
				if ( ! this._glide.active ) return;
				this._glide.stop();
				event.preventDefault();
				return;

			default: return;

		}

		event.preventDefault();
		this.dispatchEvent( _changeEvent );

	};

	private _addAttribute( name: string, value: string ): void {

		if ( this.element.hasAttribute( name ) ) return;
		this.element.setAttribute( name, value );
		this._addedAttributes.push( name );

	}

}
