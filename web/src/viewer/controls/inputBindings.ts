import type { ControlTarget } from './Pose.js';
import type { ZoomTarget } from './zoom.js';

/**
 * Which button and which key does what, in one place (`gestures.ts` says the same to people: change
 * both together). The controls carry the results out; nothing here moves anything.
 */

/** Degrees per arrow-key press, and with Shift. */
export const KEY_STEP = 5;
export const KEY_STEP_FINE = 1;
/** Natural log of the distance factor per zoom key press (≈ 10 %). */
export const KEY_ZOOM = 0.1;

const BUTTON_PRIMARY = 0, BUTTON_MIDDLE = 1, BUTTON_SECONDARY = 2;

/** What a key press asks for. */
export type KeyCommand =
	/** Move the target as a drag of (dx right, dy up) degrees would. */
	| { readonly action: 'move'; readonly dx: number; readonly dy: number }
	/** Zoom by this natural log of the distance factor (+ away). */
	| { readonly action: 'zoom'; readonly logScale: number }
	/** Make this what drags and keys move. */
	| { readonly action: 'target'; readonly target: ControlTarget }
	/** Toggle spinning the target. */
	| { readonly action: 'spin' }
	/** Stop a glide. */
	| { readonly action: 'stop' };

/** The fields of a key event the bindings read. */
export type KeyInput = Pick<KeyboardEvent, 'key' | 'shiftKey' | 'ctrlKey' | 'metaKey' | 'altKey' | 'isComposing'>;

/** The fields of a pointer event the bindings read. */
export type ButtonInput = Pick<PointerEvent, 'pointerType' | 'button' | 'shiftKey' | 'altKey' | 'ctrlKey'>;

function arrows( step: number ): Map<string, KeyCommand> {

	return new Map<string, KeyCommand>( [
		[ 'ArrowLeft', { action: 'move', dx: - step, dy: 0 } ],
		[ 'ArrowRight', { action: 'move', dx: step, dy: 0 } ],
		[ 'ArrowUp', { action: 'move', dx: 0, dy: step } ],
		[ 'ArrowDown', { action: 'move', dx: 0, dy: - step } ],
	] );

}

function commandFor( keys: readonly string[], command: KeyCommand ): [ string, KeyCommand ][] {

	return keys.map( ( key ) => [ key, command ] );

}

// Built once: a key press looks its command up and allocates nothing.
const ARROWS = arrows( KEY_STEP );
const FINE_ARROWS = arrows( KEY_STEP_FINE );
const KEYS = new Map<string, KeyCommand>( [
	...commandFor( [ '+', '=', 'PageUp' ], { action: 'zoom', logScale: - KEY_ZOOM } ),
	...commandFor( [ '-', '_', 'PageDown' ], { action: 'zoom', logScale: KEY_ZOOM } ),
	...commandFor( [ 'm', 'M' ], { action: 'target', target: 'model' } ),
	...commandFor( [ 'c', 'C' ], { action: 'target', target: 'camera' } ),
	...commandFor( [ 'l', 'L' ], { action: 'target', target: 'light' } ),
	[ ' ', { action: 'spin' } ],
	[ 'Escape', { action: 'stop' } ],
] );

/**
 * What a key press on the view asks for: arrows move the target 5° (Shift: 1°), + / − or PageUp /
 * PageDown zoom, M, C, L choose the target, space toggles spinning it, Escape stops a glide.
 *
 * Returns
 * -------
 * The command (one shared object per binding: do not change it), or null for a key that has none,
 * and for browser and system shortcuts (Ctrl/Cmd/Alt + key) and text composition, which are left
 * alone.
 */
export function keyCommand( event: KeyInput ): KeyCommand | null {

	if ( event.ctrlKey || event.metaKey || event.altKey || event.isComposing ) return null;
	return ( event.shiftKey ? FINE_ARROWS : ARROWS ).get( event.key ) ?? KEYS.get( event.key ) ?? null;

}

/**
 * What a pointer press drags, by its button and modifiers: the secondary button or Shift + primary
 * orbits the camera, the middle button or Alt/Ctrl + primary moves the light.
 *
 * Returns
 * -------
 * The target; 'default' for a plain primary press or a touch (the light when it lands on the light's
 * marker, else the controls' target); null for a button the controls do not use.
 */
export function pointerDragTarget( event: ButtonInput ): ControlTarget | 'default' | null {

	if ( event.pointerType === 'touch' ) return 'default';
	if ( event.button === BUTTON_SECONDARY ) return 'camera';
	if ( event.button === BUTTON_MIDDLE ) return 'light';
	if ( event.button !== BUTTON_PRIMARY ) return null;
	if ( event.shiftKey ) return 'camera';
	if ( lightModifier( event ) ) return 'light';
	return 'default';

}

/** What the wheel zooms: the light's distance with Alt/Ctrl, else the camera's. */
export function wheelZoomTarget( event: Pick<WheelEvent, 'altKey' | 'ctrlKey'> ): ZoomTarget {

	return lightModifier( event ) ? 'light' : 'camera';

}

/** Alt or Ctrl held: a drag or the wheel moves the light. */
function lightModifier( event: { altKey: boolean; ctrlKey: boolean } ): boolean {

	return event.altKey || event.ctrlKey;

}
