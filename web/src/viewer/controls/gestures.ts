/**
 * The viewer's gestures, written once: the on-view hints, the settings form and the canvas's
 * aria-label are all made from this list, so they cannot say different things (they once did: the
 * label said "middle-drag moves the light" while the page listed other gestures). When ViewControls
 * changes what an input does, change it here.
 */

export interface Gesture {
	/** What the user does, e.g. "Right-drag or Shift-drag". */
	input: string;
	/** What it does, e.g. "orbits the camera". */
	action: string;
}

export const GESTURES: readonly Gesture[] = [
	{ input: 'Drag', action: 'moves what “Drag moves” chooses (the model by default)' },
	{ input: 'Drag the light’s sphere, middle-drag or Alt/Ctrl-drag', action: 'puts the light under the pointer (it follows the rim outside it)' },
	{ input: 'Right-drag or Shift-drag', action: 'orbits the camera' },
	{ input: 'Wheel', action: 'zooms (Alt/Ctrl + wheel: the light’s distance)' },
	{ input: 'Touch', action: 'one finger drags, two fingers pinch to zoom and move together to orbit' },
	{ input: 'Keys on the view', action: 'arrows move (Shift: finer), + / − zoom, M / C / L choose model, camera or light, space spins, Escape stops' },
];

/** The gestures as one sentence each, for an aria-label or a title. */
export function describeGestures( gestures: readonly Gesture[] = GESTURES ): string {

	return '3D view. ' + gestures.map( ( g ) => `${ g.input }: ${ g.action }.` ).join( ' ' );

}
