import { FRONT_MAX_SLANT } from '../viewer/controls/lightArcball.js';
import { MODEL_NAMES } from '../viewer/models/catalogueModels.js';
import { maxSlantFor } from '../viewer/state/backLighting.js';
import {
	FLEX_NAMES, LIGHT_KINDS, MATERIAL_SOURCES, SHADINGS, SPIN_TARGETS, VIEW_STATE_RANGES, defaultViewState, type ViewState,
} from '../viewer/state/ViewState.js';
import type { Viewer } from '../viewer/Viewer.js';

const LABELS: Record<string, string> = {
	swatch: 'Flat swatch', drape: 'Drape', sleeve: 'Sleeve', mannequin: 'Mannequin',
	classic: 'Classic (Blinn-Phong)', cloth: 'Cloth (physical, sheen)', normals: 'Normals (debug)',
	dir: 'Directional', point: 'Point', none: 'None', model: 'Model', camera: 'Camera', light: 'Light',
	wave: 'Wave', sway: 'Sway', fitted: 'Fitted to the photographs', fixed: 'Fixed defaults',
};

interface Slider { key: keyof ViewState; label: string; min: number; max: number; step: number; unit: string }

/** The fields that clamp (or wrap) what is typed and say so beside themselves. */
const NOTED: readonly string[] = [ 'tilt', 'slant' ];

export interface ViewSettingsFormOptions {
	/** Called when the back-lighting checkbox changes (after the viewer has been told). */
	onBackLighting?: ( on: boolean ) => void;
}

const SLIDERS: Slider[] = [
	{ key: 'tilt', label: 'Light tilt', min: 0, max: 360, step: 1, unit: '°' },
	{ key: 'slant', label: 'Light slant', min: VIEW_STATE_RANGES.slant[ 0 ], max: VIEW_STATE_RANGES.slant[ 1 ], step: 1, unit: '°' },
	{ key: 'lightDistance', label: 'Light distance', min: 50, max: 3000, step: 10, unit: 'mm' },
	{ key: 'intensity', label: 'Intensity', min: 0, max: 4, step: 0.01, unit: '' },
	{ key: 'ambient', label: 'Ambient', min: 0, max: 1, step: 0.01, unit: '' },
	{ key: 'power', label: 'Specular power', min: 1, max: 300, step: 1, unit: '' },
];

function select( name: string, label: string, values: readonly string[] ): string {

	return `<label>${ label } <select name="${ name }">${ values.map( ( v ) => `<option value="${ v }">${ LABELS[ v ] ?? v }</option>` ).join( '' ) }</select></label>`;

}

/**
 * The view's settings as a form — model, shading, light, what a drag moves, motion — two-way bound
 * to a Viewer: editing a field sets the viewer's state; `show()` puts the viewer's state back into
 * the fields (after a drag, a reset, a URL).
 */
export class ViewSettingsForm {

	private readonly form: HTMLFormElement;
	private readonly viewer: Viewer;
	private readonly onBackLighting: ( on: boolean ) => void;

	constructor( form: HTMLFormElement, viewer: Viewer, options: ViewSettingsFormOptions = {} ) {

		this.form = form;
		this.viewer = viewer;
		this.onBackLighting = options.onBackLighting ?? ( () => undefined );
		form.innerHTML = `
			<fieldset><legend>Model and shading</legend>
				${ select( 'model', 'Model', MODEL_NAMES ) }
				${ select( 'shading', 'Shading', SHADINGS ) }
				${ select( 'material', 'Material', MATERIAL_SOURCES ) }
				${ select( 'flex', 'Flex', FLEX_NAMES ) }
			</fieldset>
			<fieldset><legend>Light</legend>
				${ select( 'light', 'Kind', LIGHT_KINDS ) }
				<label>Colour <input type="color" name="color"></label>
				${ SLIDERS.map( ( s ) => `<label>${ s.label } <input type="range" name="${ s.key }" min="${ s.min }" max="${ s.max }" step="${ s.step }">
					<input type="number" name="${ s.key }-value" min="${ s.min }" max="${ s.max }" step="${ s.step }" aria-label="${ s.label }${ s.unit ? ` (${ s.unit })` : '' }">${ NOTED.includes( s.key ) ? `
					<small class="field-note" data-note="${ s.key }" role="status" hidden></small>` : '' }</label>` ).join( '' ) }
				<label><input type="checkbox" name="backLight"> Allow back-lighting (the light may go behind the fabric)</label>
			</fieldset>
			<fieldset><legend>Motion</legend>
				<div role="radiogroup" aria-label="A drag moves">
					<span>Drag moves</span>
					${ [ 'model', 'camera', 'light' ].map( ( t ) => `<label><input type="radio" name="target" value="${ t }"> ${ LABELS[ t ] }</label>` ).join( '' ) }
				</div>
				${ select( 'spin', 'Auto-rotate', SPIN_TARGETS ) }
				<label><input type="checkbox" name="inertia"> Inertia after a drag</label>
				<button type="button" name="reset">Reset view</button>
			</fieldset>`;

		form.addEventListener( 'input', this.onInput );
		form.addEventListener( 'change', this.onInput );
		form.addEventListener( 'submit', ( event ) => event.preventDefault() );
		this.field<HTMLButtonElement>( 'reset' ).addEventListener( 'click', () => {

			const defaults = defaultViewState();
			const { model, shading } = viewer.getState();
			viewer.controls.stop();
			viewer.setState( { ...defaults, model, shading } );
			this.show( viewer.getState() );

		} );
		this.show( viewer.getState() );

	}

	private field<T extends Element>( name: string, value?: string ): T {

		if ( value !== undefined ) return this.form.querySelector<T>( `[name="${ name }"][value="${ value }"]` )!;
		return this.form.querySelector<T>( `[name="${ name }"]` )!;

	}

	/** Puts a state into the fields. */
	show( state: ViewState ): void {

		for ( const name of [ 'model', 'shading', 'material', 'flex', 'light', 'spin' ] as const ) this.field<HTMLSelectElement>( name ).value = state[ name ];
		this.field<HTMLInputElement>( 'color' ).value = state.color;
		this.field<HTMLInputElement>( 'inertia' ).checked = state.inertia;
		const back = this.viewer.backLighting;
		this.field<HTMLInputElement>( 'backLight' ).checked = back;
		const maxSlant = String( maxSlantFor( back ) );
		this.field<HTMLInputElement>( 'slant' ).max = maxSlant;
		this.field<HTMLInputElement>( 'slant-value' ).max = maxSlant;
		for ( const slider of SLIDERS ) {

			const value = state[ slider.key ] as number;
			this.field<HTMLInputElement>( slider.key ).value = String( value );
			this.field<HTMLInputElement>( `${ slider.key }-value` ).value = String( Number( value.toFixed( 2 ) ) );

		}

		this.field<HTMLInputElement>( 'lightDistance' ).closest( 'label' )!.hidden = state.light !== 'point';
		// The target is not part of the view (the keyboard can change it: M, C, L).
		this.field<HTMLInputElement>( 'target', this.viewer.controls.target ).checked = true;

	}

	/** Shows (or, empty, hides) the note beside a field. */
	private note( key: string, message: string ): void {

		const note = this.form.querySelector<HTMLElement>( `.field-note[data-note="${ key }"]` );
		if ( ! note ) return;
		note.textContent = message;
		note.hidden = message === '';

	}

	private readonly onInput = ( event: Event ): void => {

		const input = event.target as HTMLInputElement | HTMLSelectElement;
		const name = input.name;
		if ( ! name || name === 'reset' ) return;
		if ( name === 'target' ) {

			this.viewer.controls.target = input.value as 'model' | 'camera' | 'light';
			return;

		}

		if ( name === 'backLight' ) {

			const on = ( input as HTMLInputElement ).checked;
			this.viewer.backLighting = on;
			this.note( 'slant', '' );
			this.show( this.viewer.getState() );
			this.onBackLighting( on );
			return;

		}

		const key = name.endsWith( '-value' ) ? name.slice( 0, - '-value'.length ) : name;
		const slider = SLIDERS.find( ( s ) => s.key === key );
		if ( slider ) {

			let value = Number( input.value );
			if ( input.value === '' || ! Number.isFinite( value ) ) return; // mid-edit in the number box
			if ( key === 'tilt' || key === 'slant' ) {

				const [ kept, message ] = key === 'tilt' ? wrapTilt( value ) : clampSlant( value, this.viewer.backLighting );
				this.note( key, message );
				if ( kept !== value ) input.value = String( kept );
				value = kept;

			}

			this.viewer.setState( { [ key ]: value } as Partial<ViewState> );
			// Keep the slider and its number box together.
			const other = this.field<HTMLInputElement>( name === key ? `${ key }-value` : key );
			if ( other !== input ) other.value = String( value );
			return;

		}

		if ( key === 'inertia' ) this.viewer.setState( { inertia: ( input as HTMLInputElement ).checked } );
		else this.viewer.setState( { [ key ]: input.value } as Partial<ViewState> );
		if ( key === 'light' ) this.show( this.viewer.getState() );

	};

}

/** A typed tilt, wrapped into [0, 360), and what to say about it ('' when it was in range). */
export function wrapTilt( value: number ): [ number, string ] {

	if ( value >= 0 && value <= 360 ) return [ value, '' ];
	const wrapped = ( ( value % 360 ) + 360 ) % 360 + 0;
	return [ wrapped, `Tilt goes round from 0 to 360°: ${ value }° is ${ Number( wrapped.toFixed( 2 ) ) }°.` ];

}

/** A typed slant, clamped to what the light may take, and what to say about it ('' when in range). */
export function clampSlant( value: number, backLighting: boolean ): [ number, string ] {

	const max = maxSlantFor( backLighting );
	if ( value < 0 ) return [ 0, 'Slant starts at 0° (light head-on).' ];
	if ( value <= max ) return [ value, '' ];
	return [ max, backLighting ? `Slant goes up to ${ max }°.`
		: `Kept at ${ FRONT_MAX_SLANT }°, in front of the fabric: allow back-lighting to go further.` ];

}
