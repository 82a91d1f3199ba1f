import type { SpinTarget } from '../state/ViewState.js';
import { CHANGE_EVENT, END_EVENT, START_EVENT } from './controlEvents.js';
import type { ControlHost } from './ControlSettings.js';
import type { Glide } from './Glide.js';
import { pointerDragTarget } from './inputBindings.js';
import type { LightDrag } from './LightDrag.js';
import type { ControlTarget } from './Pose.js';
import { movePose } from './poseMoves.js';
import { zoomPose, zoomTargetFor } from './zoom.js';

/**
 * - 'drag': one pointer moves `_dragTarget`;
 * - 'pinch': two touches zoom and orbit the camera;
 * - 'hold': touches remain after a pinch and are ignored until all lift (the fingers of a pinch
 *   rarely lift together, and the last one would otherwise jerk the model).
 */
type Gesture = 'none' | 'drag' | 'pinch' | 'hold';

/**
 * The pointer half of `ViewControls`: routes mouse, pen and touch events on its element into
 * gestures. A press starts a drag of what its button says (`pointerDragTarget`; the light when it
 * lands on the light's marker, `LightDrag`), a second finger turns a one-finger drag into a pinch
 * (zoom by the fingers' span, orbit by their midpoint), and the gesture ends when every pointer of
 * it has lifted. Each gesture dispatches 'start' and 'end' on the controls once, and 'change' on
 * every move that moved something; a released drag hands its motion to the glide.
 *
 * It holds the pointers of the gesture (captured, so a drag may leave the element) and reads the
 * controls' settings at every event. `dispose()` removes its listeners and releases the pointers.
 */
export class PointerGestures {

	readonly isPointerGestures = true;

	private readonly _controls: ControlHost;
	private readonly _glide: Glide;
	private readonly _lightDrag: LightDrag;

	private _gesture: Gesture = 'none';
	private _dragTarget: ControlTarget = 'model';
	private _pointerType = '';
	// Up to two pointers of the current gesture (-1: free slot) and where each was last.
	private readonly _pointerIds = [ - 1, - 1 ];
	private readonly _pointerX = [ 0, 0 ];
	private readonly _pointerY = [ 0, 0 ];
	private _pinchSpan = 1;

	constructor( controls: ControlHost, glide: Glide, lightDrag: LightDrag ) {

		this._controls = controls;
		this._glide = glide;
		this._lightDrag = lightDrag;
		const element = controls.element;
		element.addEventListener( 'pointerdown', this._onPointerDown );
		element.addEventListener( 'pointermove', this._onPointerMove );
		element.addEventListener( 'pointerup', this._onPointerUp );
		element.addEventListener( 'pointercancel', this._onPointerUp );
		element.addEventListener( 'lostpointercapture', this._onPointerUp );

	}

	/** True during a drag or touch gesture. */
	get dragging(): boolean {

		return this._gesture !== 'none';

	}

	/** Whether a gesture is moving `what` now (its spin then pauses). */
	isMoving( what: SpinTarget ): boolean {

		if ( this._gesture === 'drag' ) return this._dragTarget === what;
		if ( this._gesture === 'pinch' ) return what === 'camera';
		return false;

	}

	/** Removes the listeners and releases any pointer it holds (no 'end' is dispatched). */
	dispose(): void {

		const element = this._controls.element;
		element.removeEventListener( 'pointerdown', this._onPointerDown );
		element.removeEventListener( 'pointermove', this._onPointerMove );
		element.removeEventListener( 'pointerup', this._onPointerUp );
		element.removeEventListener( 'pointercancel', this._onPointerUp );
		element.removeEventListener( 'lostpointercapture', this._onPointerUp );
		this._lightDrag.end();
		this._forgetPointers();

	}

	// Events -----------------------------------------------------------------------------------

	private readonly _onPointerDown = ( event: PointerEvent ): void => {

		if ( ! this._controls.enabled ) return;

		if ( this._gesture === 'none' ) {

			if ( ! this._startDrag( event ) ) return;

		} else if ( this._takesSecondFinger( event ) ) {

			// A second finger: the one-finger drag (if any) becomes a pinch, without a glide.
			this._setPointer( 1, event );
			this._startPinch( event.timeStamp );

		} else {

			// A third finger, or another device during a drag: not part of this gesture.
			return;

		}

		this._capture( event );

	};

	private readonly _onPointerMove = ( event: PointerEvent ): void => {

		const slot = this._slotOf( event.pointerId );
		if ( slot === - 1 ) return;
		if ( ! this._controls.enabled ) {

			this._endGesture( false, event.timeStamp );
			return;

		}

		const dx = event.clientX - this._pointerX[ slot ], dy = event.clientY - this._pointerY[ slot ];
		if ( dx === 0 && dy === 0 ) return;
		this._pointerX[ slot ] = event.clientX;
		this._pointerY[ slot ] = event.clientY;
		// 'hold': the pointer is followed, nothing moves.
		if ( this._gesture === 'drag' ) this._drag( dx, dy, event );
		else if ( this._gesture === 'pinch' ) this._pinch( dx, dy, event.timeStamp );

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

	// Gestures ---------------------------------------------------------------------------------

	/** A first pointer goes down: starts a drag, unless its button is not one the controls use. */
	private _startDrag( event: PointerEvent ): boolean {

		const target = this._dragTargetFor( event );
		if ( target === null ) return false;
		this._pointerType = event.pointerType;
		this._setPointer( 0, event );
		this._gesture = 'drag';
		this._dragTarget = target;
		this._glide.target = target;
		this._glide.begin( event.timeStamp );
		this._lightDrag.begin( target );
		this._controls.dispatchEvent( START_EVENT );
		if ( this._lightDrag.active ) {

			// The light goes under the pointer at once (a press on its sphere moves it by at most the
			// sphere's size; a middle or Alt press elsewhere puts it there).
			this._lightDrag.moveTo( event.clientX, event.clientY );
			this._controls.dispatchEvent( CHANGE_EVENT );

		}

		return true;

	}

	/** Which drag a pointerdown starts, or null for a button this doesn't use. */
	private _dragTargetFor( event: PointerEvent ): ControlTarget | null {

		const target = pointerDragTarget( event );
		if ( target !== 'default' ) return target;
		return this._lightDrag.hits( event.clientX, event.clientY ) ? 'light' : this._controls.target;

	}

	/** Whether a pointerdown during a gesture is the second finger of a touch drag (or of a pinch's hold). */
	private _takesSecondFinger( event: PointerEvent ): boolean {

		return event.pointerType === 'touch' && this._pointerType === 'touch' &&
			( this._gesture === 'drag' || this._gesture === 'hold' ) && this._pointerIds[ 1 ] === - 1;

	}

	private _startPinch( timeMs: number ): void {

		this._gesture = 'pinch';
		this._lightDrag.end();
		this._glide.target = 'camera';
		this._glide.begin( timeMs );
		this._pinchSpan = this._span();

	}

	/** One pointer dragged by (dx, dy) pixels. */
	private _drag( dx: number, dy: number, event: PointerEvent ): void {

		if ( this._lightDrag.active ) {

			this._lightDrag.moveTo( event.clientX, event.clientY );

		} else {

			// Pixels down the screen are degrees down: dy up is − the pixel delta.
			const speed = this._controls.rotateSpeed;
			this._move( this._dragTarget, dx * speed, - dy * speed, event.timeStamp );

		}

		this._controls.dispatchEvent( CHANGE_EVENT );

	}

	/** One finger of a pinch moved by (dx, dy) pixels. */
	private _pinch( dx: number, dy: number, timeMs: number ): void {

		// The midpoint moves by half this finger's motion; the span changes with it.
		const controls = this._controls, speed = controls.rotateSpeed;
		this._move( 'camera', 0.5 * dx * speed, - 0.5 * dy * speed, timeMs );
		const span = this._span();
		// Fingers apart (span grows): closer, so the log factor is −log( span / previous ).
		if ( span > 0 && this._pinchSpan > 0 ) zoomPose( controls.pose, zoomTargetFor( controls.target ), Math.log( this._pinchSpan / span ), controls );
		this._pinchSpan = span;
		controls.dispatchEvent( CHANGE_EVENT );

	}

	/** Moves `target` by a drag of (dx, dy) degrees, and tracks the drag for the glide after it. */
	private _move( target: ControlTarget, dxDeg: number, dyDeg: number, timeMs: number ): void {

		const { pose, camera, maxLightSlant } = this._controls;
		movePose( pose, target, dxDeg, dyDeg, camera, maxLightSlant );
		this._glide.track( dxDeg, dyDeg, timeMs );

	}

	/** The gesture's drag ended: glide (a real release with inertia on, not of a light under the pointer) or stop. */
	private _release( released: boolean, timeMs: number ): void {

		if ( released && this._controls.inertia && ! this._lightDrag.active ) this._glide.release( timeMs );
		else this._glide.stop();

	}

	private _endGesture( released: boolean, timeMs: number ): void {

		if ( this._gesture === 'drag' ) this._release( released, timeMs );
		this._lightDrag.end();
		this._forgetPointers();
		this._controls.dispatchEvent( END_EVENT );

	}

	// Pointers ---------------------------------------------------------------------------------

	/**
	 * Captures the pressed pointer (the drag goes on outside the element) and keeps the press from
	 * selecting text or starting the middle button's autoscroll; that also keeps the element from
	 * taking focus on its own, so give it focus for the keyboard.
	 */
	private _capture( event: PointerEvent ): void {

		const element = this._controls.element;
		try {

			element.setPointerCapture( event.pointerId );

		} catch {

			// The pointer may already be gone (a fast tap); the gesture then ends on pointerup anyway.

		}

		event.preventDefault();
		if ( element.ownerDocument?.activeElement !== element ) element.focus?.( { preventScroll: true } );

	}

	/** Ends the gesture without a word and lets its pointers go. */
	private _forgetPointers(): void {

		// Forget the pointers before releasing their capture, so its lostpointercapture finds nothing to end.
		const id0 = this._pointerIds[ 0 ], id1 = this._pointerIds[ 1 ];
		this._pointerIds[ 0 ] = this._pointerIds[ 1 ] = - 1;
		this._gesture = 'none';
		this._releaseCapture( id0 );
		this._releaseCapture( id1 );

	}

	private _releaseCapture( pointerId: number ): void {

		const element = this._controls.element;
		if ( pointerId !== - 1 && element.hasPointerCapture?.( pointerId ) ) element.releasePointerCapture( pointerId );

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

}
