// The compare page, /compare?a={id}&b={id}[&c=…&d=…]: the samples side by side, each in its own
// viewer, on the same model under one light. The viewers share one pose (model rotation, camera,
// light), so whichever is dragged, all move together during the drag; one settings bar sets the
// view state of all of them. The view parameters of the sample page (tilt, model, cam…) work here too.

import '../styles/compare.css';

import { ApiError, getSample } from '../api/client.js';
import { COMPARE_PARAMS, compareIds, factsLine, MAX_COMPARE } from '../compare/compareList.js';
import { loadMapLevel, loadSampleMaps, planMaps, type MapImage, type MapPlan, type SampleRecord } from '../viewer/loading/progressive.js';
import { GESTURES } from '../viewer/controls/gestures.js';
import { MapLoadError } from '../viewer/loading/textures.js';
import { MODEL_NAMES } from '../viewer/models/catalogueModels.js';
import type { ShadingFit } from '../viewer/shading/fittedMaterial.js';
import {
	LIGHT_KINDS, parseViewState, serializeViewState, SHADINGS, SPIN_TARGETS, VIEW_STATE_RANGES, type ViewState,
} from '../viewer/state/ViewState.js';
import { maxSlantFor, parseBackLighting } from '../viewer/state/backLighting.js';
import { Viewer, ViewerUnavailableError } from '../viewer/Viewer.js';

type PanelPhase = 'loading' | 'preview' | 'ready' | 'error';

declare global {
	interface Window {
		/** For tests: the compare page's viewers, driven together. */
		selvedgeCompare?: {
			/** How many viewers are showing (a panel whose sample is missing has none). */
			readonly viewers: number;
			getState: () => ViewState;
			setState: ( partial: Partial<ViewState> ) => void;
			/** Resolves once every viewer with maps has drawn a frame since now. */
			whenRendered: () => Promise<void>;
		};
	}
}

const LABELS: Record<string, string> = {
	swatch: 'Flat swatch', drape: 'Drape', sleeve: 'Sleeve', mannequin: 'Mannequin',
	classic: 'Classic', cloth: 'Cloth (sheen)', normals: 'Normals (debug)',
	dir: 'Directional', point: 'Point', none: 'None', model: 'Model', camera: 'Camera', light: 'Light',
};

interface Panel {
	element: HTMLElement;
	view: HTMLElement;
	heading: HTMLElement;
	facts: HTMLElement;
	spinner: HTMLElement;
	message: HTMLElement;
	phase: PanelPhase;
	viewer: Viewer | null;
}

function options( values: readonly string[] ): string {

	return values.map( ( v ) => `<option value="${ v }">${ LABELS[ v ] ?? v }</option>` ).join( '' );

}

export function mountComparePage( app: HTMLElement ): void {

	document.title = 'Compare · Selvedge';
	document.body.dataset.compare = 'loading';
	const ids = compareIds( window.location.search );
	const { state: initial, problems } = parseViewState( window.location.search );
	// Back-lighting (`back=on`, or an old link's slant above 89°) as on the sample page; it stays in the URL.
	const back = parseBackLighting( new URLSearchParams( window.location.search ), initial.slant );
	if ( back.problem ) problems.push( back.problem );
	const slant = VIEW_STATE_RANGES.slant;
	app.innerHTML = `
		<header class="site-header compare-header">
			<a href="/" class="site-name">Selvedge</a>
			<a href="/" class="compare-back">← Back to the catalogue</a>
			<h1>Compare</h1>
		</header>
		<form class="compare-settings" aria-label="View settings for every sample">
			<label>Model <select name="model">${ options( MODEL_NAMES ) }</select></label>
			<label>Shading <select name="shading">${ options( SHADINGS ) }</select></label>
			<label>Light <select name="light">${ options( LIGHT_KINDS ) }</select></label>
			<label>Light tilt <input type="range" name="tilt" min="0" max="360" step="1"><output name="tilt-value"></output></label>
			<label>Light slant <input type="range" name="slant" min="${ slant[ 0 ] }" max="${ maxSlantFor( back.on ) }" step="1"><output name="slant-value"></output></label>
			<label>Intensity <input type="range" name="intensity" min="0" max="4" step="0.01"></label>
			<label>Auto-rotate <select name="spin">${ options( SPIN_TARGETS ) }</select></label>
			<label><input type="checkbox" name="inertia"> Inertia</label>
		</form>
		<p class="view-notice compare-notice" role="status" hidden></p>
		<div class="compare-panels"></div>
		<p class="compare-help">Every view moves together. ${ GESTURES.map( ( g ) => `${ g.input }: ${ g.action }` ).join( ' · ' ) }.</p>`;

	const notice = app.querySelector<HTMLElement>( '.compare-notice' )!;
	const panelsElement = app.querySelector<HTMLElement>( '.compare-panels' )!;
	const form = app.querySelector<HTMLFormElement>( '.compare-settings' )!;
	const notes: string[] = [];
	if ( problems.length ) notes.push( `Some view settings in the address were not understood and were reset: ${ problems.join( '; ' ) }.` );
	if ( ids.length === 0 ) notes.push( 'No samples to compare: pick some in the catalogue (“Compare” on a sample), or open /compare?a=ID&b=ID.' );
	if ( notes.length ) {

		notice.textContent = notes.join( ' ' );
		notice.hidden = false;

	}

	panelsElement.style.setProperty( '--panels', String( Math.max( 1, ids.length ) ) );
	const panels: Panel[] = ids.slice( 0, MAX_COMPARE ).map( ( id, k ) => {

		const element = document.createElement( 'article' );
		element.className = 'compare-panel';
		element.dataset.param = COMPARE_PARAMS[ k ];
		element.dataset.sampleId = id;
		element.innerHTML = `
			<h2 class="compare-name"></h2>
			<p class="compare-facts"></p>
			<section class="viewer compare-view" aria-label="3D view">
				<div class="viewer-spinner" role="status"><span class="visually-hidden">Loading the sample…</span></div>
				<p class="viewer-message" role="alert" hidden></p>
			</section>`;
		const heading = element.querySelector<HTMLElement>( '.compare-name' )!;
		heading.textContent = id;
		panelsElement.append( element );
		return {
			element, heading,
			view: element.querySelector<HTMLElement>( '.compare-view' )!,
			facts: element.querySelector<HTMLElement>( '.compare-facts' )!,
			spinner: element.querySelector<HTMLElement>( '.viewer-spinner' )!,
			message: element.querySelector<HTMLElement>( '.viewer-message' )!,
			phase: 'loading',
			viewer: null,
		};

	} );

	const viewers: Viewer[] = [];
	const abort = new AbortController();

	const updatePagePhase = (): void => {

		const phases = panels.map( ( p ) => p.phase );
		document.body.dataset.compare = phases.every( ( p ) => p === 'ready' || p === 'error' ) ? 'ready'
			: phases.every( ( p ) => p !== 'loading' ) ? 'preview' : 'loading';

	};

	const setPhase = ( panel: Panel, phase: PanelPhase ): void => {

		panel.phase = phase;
		panel.element.dataset.state = phase;
		updatePagePhase();

	};

	const fail = ( panel: Panel, text: string ): void => {

		panel.message.textContent = text;
		panel.message.hidden = false;
		panel.spinner.hidden = true;
		panel.view.classList.add( 'has-error' );
		setPhase( panel, 'error' );

	};

	// ---------------------------------------------------------------- the shared view

	/** The view as the first viewer has it (they all share pose and state; only it spins). */
	const currentState = (): ViewState => viewers[ 0 ]?.getState() ?? initial;

	const setAll = ( partial: Partial<ViewState> ): void => {

		viewers.forEach( ( viewer, k ) => viewer.setState( k === 0 ? partial : { ...partial, spin: 'none' } ) );
		showSettings( currentState() );

	};

	const field = <T extends HTMLElement>( name: string ): T => form.elements.namedItem( name ) as T;

	const showSettings = ( state: ViewState ): void => {

		for ( const name of [ 'model', 'shading', 'light', 'spin' ] as const ) field<HTMLSelectElement>( name ).value = state[ name ];
		for ( const name of [ 'tilt', 'slant', 'intensity' ] as const ) {

			const input = field<HTMLInputElement>( name );
			if ( document.activeElement !== input ) input.value = String( state[ name ] );

		}

		field<HTMLOutputElement>( 'tilt-value' ).value = `${ Math.round( state.tilt ) }°`;
		field<HTMLOutputElement>( 'slant-value' ).value = `${ Math.round( state.slant ) }°`;
		field<HTMLInputElement>( 'inertia' ).checked = state.inertia;

	};

	const writeUrl = (): void => {

		const url = new URL( window.location.href );
		serializeViewState( currentState(), url.searchParams );
		history.replaceState( history.state, '', url );

	};

	const onInput = ( event: Event ): void => {

		const target = event.target as HTMLInputElement | HTMLSelectElement;
		const name = target.name;
		if ( name === 'model' || name === 'shading' || name === 'light' || name === 'spin' ) {

			setAll( { [ name ]: target.value } as Partial<ViewState> );

		} else if ( name === 'tilt' || name === 'slant' || name === 'intensity' ) {

			setAll( { [ name ]: Number( target.value ) } );

		} else if ( name === 'inertia' ) {

			setAll( { inertia: ( target as HTMLInputElement ).checked } );

		}

	};

	form.addEventListener( 'input', onInput );
	form.addEventListener( 'change', onInput );
	form.addEventListener( 'submit', ( event ) => event.preventDefault() );
	showSettings( initial );

	window.selvedgeCompare = {
		get viewers() {

			return viewers.length;

		},
		getState: currentState,
		setState: setAll,
		whenRendered: async () => {

			await Promise.all( viewers.filter( ( v ) => v.hasMaps ).map( ( v ) => v.whenRendered() ) );

		},
	};

	/** A new viewer on the shared pose; the first one owns the spin. */
	const addViewer = ( panel: Panel, material: ShadingFit | null ): Viewer => {

		const first = viewers[ 0 ];
		// The sample's fitted shading goes in at once: the shaders are compiled for it as the viewer starts.
		const viewer = first
			? new Viewer( panel.view, { state: { ...first.getState(), spin: 'none' }, pose: first.pose, backLighting: back.on, material } )
			: new Viewer( panel.view, { state: initial, backLighting: back.on, material } );
		viewers.push( viewer );
		panel.viewer = viewer;
		viewer.addEventListener( 'change', () => {

			showSettings( currentState() );
			writeUrl();

		} );
		viewer.controls.addEventListener( 'change', () => {

			// Space on a view toggles its spin: hand it to the first viewer, the only one that may spin
			// the shared pose (two would turn it twice as fast).
			const lead = viewers[ 0 ];
			if ( viewer !== lead && viewer.controls.spin !== 'none' ) {

				lead.controls.spin = viewer.controls.spin;
				viewer.controls.spin = 'none';
				showSettings( currentState() );

			}

		} );
		// A drag on another view holds the lead's spin until it ends, as a drag on the lead itself does
		// (otherwise the two motions add up on the shared pose).
		let heldSpin: typeof viewer.controls.spin | null = null;
		viewer.controls.addEventListener( 'start', () => {

			const lead = viewers[ 0 ];
			if ( viewer !== lead && lead.controls.spin !== 'none' ) {

				heldSpin = lead.controls.spin;
				lead.controls.spin = 'none';

			}

		} );
		viewer.controls.addEventListener( 'end', () => {

			if ( heldSpin !== null ) viewers[ 0 ].controls.spin = heldSpin;
			heldSpin = null;

		} );
		viewer.addEventListener( 'contextlost', () => fail( panel, 'The graphics context was lost (the GPU was reset). Reload the page.' ) );
		return viewer;

	};

	// ---------------------------------------------------------------- the samples

	const records = panels.map( ( panel ) => getSample( panel.element.dataset.sampleId! ) );
	records.forEach( ( record ) => record.catch( () => undefined ) );

	/** The sample's record on the panel; its plan and first maps, or null (the panel then says why). */
	const prepare = async ( panel: Panel, record: Promise<SampleRecord> ) => {

		const id = panel.element.dataset.sampleId!;
		let sample: SampleRecord;
		try {

			sample = await record;

		} catch ( error ) {

			panel.heading.textContent = 'Sample not found';
			fail( panel, error instanceof ApiError && error.status === 404
				? `There is no sample “${ id }”. Pick samples to compare in the catalogue.`
				: ( error as Error ).message );
			return null;

		}

		const link = document.createElement( 'a' );
		link.href = `/samples/${ encodeURIComponent( sample.id ) }`;
		link.textContent = sample.name;
		panel.heading.replaceChildren( link );
		panel.facts.textContent = factsLine( sample );
		panel.view.setAttribute( 'aria-label', `3D view of ${ sample.name }` );

		const plan = planMaps( sample );
		if ( ! plan ) {

			fail( panel, 'This sample has no maps to show in 3D.' );
			return null;

		}

		return { plan, first: loadMapLevel( plan, 0, abort.signal ), material: sample.material ?? null };

	};

	const load = async ( panel: Panel, viewer: Viewer, plan: MapPlan, first: Promise<[ MapImage, MapImage ]> ): Promise<void> => {

		try {

			await loadSampleMaps( viewer, plan, ( phase ) => {

				if ( phase === 'preview' ) panel.spinner.hidden = true;
				setPhase( panel, phase );

			}, { first, signal: abort.signal } );

		} catch ( error ) {

			if ( ( error as Error ).name === 'AbortError' ) return;
			fail( panel, error instanceof MapLoadError ? `${ error.message } Reload to try again.`
				: `The maps could not be shown: ${ ( error as Error ).message }` );

		}

	};

	// The records load in parallel; the viewers are made in panel order (the first one made owns the
	// spin), and each loads its maps without waiting for the others.
	void ( async () => {

		for ( const [ k, panel ] of panels.entries() ) {

			const ready = await prepare( panel, records[ k ] );
			if ( ! ready ) continue;
			let viewer: Viewer;
			try {

				viewer = addViewer( panel, ready.material );

			} catch ( error ) {

				fail( panel, error instanceof ViewerUnavailableError ? error.message : `The 3D view could not start: ${ ( error as Error ).message }` );
				continue;

			}

			void load( panel, viewer, ready.plan, ready.first );

		}

	} )();
	updatePagePhase();

	window.addEventListener( 'pagehide', () => {

		abort.abort();
		for ( const viewer of viewers ) viewer.dispose();

	}, { once: true } );

}
