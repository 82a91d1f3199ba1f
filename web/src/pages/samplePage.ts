// The sample page, /samples/{id}: the 3D viewer with the sample's name and key facts, and the view's
// settings. The view lives in the URL query (see web/README.md), so a view can be shared.

import '../styles/sample.css';
import '../styles/sample-extras.css';

import { Vector3 } from 'three';

import type { Vocabulary } from '../api/client.js';
import { vocabularyCache } from '../api/VocabularyCache.js';
import { mountTokenControl } from '../editing/tokenControl.js';
import { mountUploadButton } from '../editing/uploadButton.js';
import { ColourwayStrip } from '../sample/ColourwayStrip.js';
import { el } from '../sample/dom.js';
import { CuratorFacts } from '../sample/CuratorFacts.js';
import { DownloadsPanel } from '../sample/DownloadsPanel.js';
import { EditingSection } from '../sample/editForm.js';
import { FieldLabels } from '../sample/FieldLabels.js';
import { mapPreviews } from '../sample/mapPreviews.js';
import { MetadataPanel } from '../sample/metadataPanel.js';
import { namedColours } from '../sample/namedColours.js';
import { photoCheck } from '../sample/photoCheck.js';
import { similarStrips } from '../sample/similarStrips.js';
import type { CaptureLight, FullSample } from '../sample/types.js';

import { GestureHints } from '../viewer/controls/GestureHints.js';
import { ScaleBar } from '../viewer/ScaleBar.js';
import { tiltSlantFromDirection } from '../viewer/controls/lightDirection.js';
import { MipLoader } from '../viewer/loading/MipLoader.js';
import { MapLoadError } from '../viewer/loading/textures.js';
import { loadMapLevel, loadSampleMaps } from '../viewer/loading/progressive.js';
import { planMaps, type SampleRecord } from '../viewer/loading/sampleMaps.js';
import { parseBackLighting, writeBackLighting } from '../viewer/state/backLighting.js';
import { parseViewState, serializeViewState, type ViewState } from '../viewer/state/ViewState.js';
import { Viewer, ViewerUnavailableError, type LightOnScreen } from '../viewer/Viewer.js';
import { sampleFacts } from './sampleFacts.js';
import { ViewSettingsForm } from './ViewSettingsForm.js';

type ViewerPhase = 'loading' | 'preview' | 'ready' | 'error';

declare global {
	interface Window {
		/** For tests and benchmarks: the page's viewer, once created. */
		selvedgeViewer?: {
			stats: Viewer[ 'stats' ];
			getState: () => ViewState;
			setState: ( partial: Partial<ViewState> ) => void;
			whenRendered: () => Promise<void>;
			/** The light's marker and its hemisphere on screen (the light-drag test reads it). */
			lightOnScreen: () => LightOnScreen;
			backLighting: () => boolean;
			/** What the shadings draw with (the sample's fitted material, or the fixed defaults). */
			shading: Viewer[ 'shadingParams' ];
			/** The maps drawn now: their size, mip levels and how those were made (first frame, or full resolution). */
			maps: Viewer[ 'mapsInfo' ];
			/** The map files the map worker fetched, with when (for the benchmark: they are not in the page's resource timing). */
			mapFiles: () => MipLoader[ 'files' ];
		};
	}
}

function setPhase( phase: ViewerPhase ): void {

	document.body.dataset.viewer = phase;

}

export interface SamplePageOptions {
	/**
	 * GET /api/samples/{id}, when the caller sent it already (`main.ts` does, before this page's code has
	 * loaded, so the record is on its way while the scripts are).
	 */
	response?: Promise<Response>;
}

export async function mountSamplePage( app: HTMLElement, id: string, options: SamplePageOptions = {} ): Promise<void> {

	setPhase( 'loading' );
	app.innerHTML = `
		<header class="site-header"><a href="/" class="site-name">Selvedge</a><span class="site-tools"></span></header>
		<div class="sample-layout">
			<section class="viewer" aria-label="3D view of the sample">
				<div class="viewer-spinner" role="status"><span class="visually-hidden">Loading the sample…</span></div>
				<p class="viewer-message" role="alert" hidden></p>
				<p class="viewer-badge backlight-badge" role="status" hidden>Back-lighting on: the light may be behind the fabric</p>
				<button type="button" class="viewer-expand" aria-pressed="false" title="Show only the 3D view (panel=off in the address)">Full view</button>
			</section>
			<aside class="sample-info">
				<h1>Loading…</h1>
				<dl class="sample-facts"></dl>
				<div class="sample-highlights"></div>
				<nav class="sample-downloads" aria-label="Downloads"></nav>
				<p class="sample-downloads-licence" hidden></p>
				<p class="view-notice" role="status" hidden></p>
				<form class="view-settings" aria-label="View settings"></form>
			</aside>
		</div>`;

	const section = app.querySelector<HTMLElement>( '.viewer' )!;
	const spinner = app.querySelector<HTMLElement>( '.viewer-spinner' )!;
	const message = app.querySelector<HTMLElement>( '.viewer-message' )!;
	const backBadge = app.querySelector<HTMLElement>( '.backlight-badge' )!;
	const heading = app.querySelector<HTMLHeadingElement>( 'h1' )!;
	const notice = app.querySelector<HTMLElement>( '.view-notice' )!;
	const form = app.querySelector<HTMLFormElement>( '.view-settings' )!;
	bindFullView( app.querySelector<HTMLButtonElement>( '.viewer-expand' )! );
	const tools = app.querySelector<HTMLElement>( '.site-tools' )!;
	mountUploadButton( tools );
	mountTokenControl( tools );

	// The rest of the page (facts, downloads, the panel's sections and what they fetch) is shown once the
	// view's first frame is drawn, or once the view has failed: see `showDetails` below.
	let showDetails = (): void => undefined;
	const fail = ( text: string ): void => {

		message.textContent = text;
		message.hidden = false;
		spinner.hidden = true;
		section.classList.add( 'has-error' );
		setPhase( 'error' );
		showDetails();

	};

	const params = new URLSearchParams( window.location.search );
	const { state, problems } = parseViewState( params );
	const back = parseBackLighting( params, state.slant );
	if ( back.problem ) problems.push( back.problem );
	// The frame-time readout is for whoever measures (?stats=1), not for every visitor.
	const showStats = params.get( 'stats' ) === '1';
	if ( problems.length ) {

		notice.textContent = `Some view settings in the address were not understood and were reset: ${ problems.join( '; ' ) }.`;
		notice.hidden = false;

	}

	let sample: SampleRecord;
	try {

		const response = await ( options.response ?? fetch( `/api/samples/${ encodeURIComponent( id ) }` ) );
		const body = await response.json().catch( () => null );
		if ( ! response.ok ) {

			heading.textContent = 'Sample not found';
			fail( response.status === 404 ? 'There is no sample with this address. Find it in the catalogue.'
				: body?.error?.message ?? `The catalogue answered ${ response.status }.` );
			return;

		}

		sample = body.data as SampleRecord;

	} catch {

		heading.textContent = 'Sample unavailable';
		fail( 'The catalogue could not be reached. Check the connection and reload.' );
		return;

	}

	document.title = `${ sample.name } · Selvedge`;
	heading.textContent = sample.name;

	// The first maps download (and decode) while the viewer starts: its WebGL context and model take a while.
	const plan = planMaps( sample );
	const firstMaps = plan ? loadMapLevel( plan, 0 ) : null;

	// Choosing a photograph in the photo check moves the viewer's light to that photograph's (once there is a viewer).
	let photoLight: ( light: CaptureLight ) => void = () => undefined;
	showDetails = (): void => {

		showDetails = () => undefined;
		mountDetails( app, sample as FullSample, ( light ) => photoLight( light ) );

	};

	if ( ! plan || ! firstMaps ) {

		fail( 'This sample has no maps to show in 3D.' );
		return;

	}

	let viewer: Viewer;
	try {

		viewer = new Viewer( section, { state, backLighting: back.on, material: sample.material ?? null } );

	} catch ( error ) {

		fail( error instanceof ViewerUnavailableError ? error.message : `The 3D view could not start: ${ ( error as Error ).message }` );
		return;

	}

	photoLight = ( light ) => {

		// The capture frame is the world frame of the default view (the flat swatch head-on).
		const [ x, y, z ] = light.direction;
		const { tilt, slant } = tiltSlantFromDirection( new Vector3( x, y, z ), viewer.getState().tilt );
		viewer.setState( { light: 'dir', tilt, slant } );

	};

	window.selvedgeViewer = {
		stats: () => viewer.stats(),
		getState: () => viewer.getState(),
		setState: ( partial ) => viewer.setState( partial ),
		whenRendered: () => viewer.whenRendered(),
		lightOnScreen: () => viewer.lightOnScreen(),
		backLighting: () => viewer.backLighting,
		shading: () => viewer.shadingParams(),
		maps: () => viewer.mapsInfo(),
		mapFiles: () => MipLoader.get()?.files ?? [],
	};

	const writeUrl = (): void => {

		const url = new URL( window.location.href );
		serializeViewState( viewer.getState(), url.searchParams );
		writeBackLighting( viewer.backLighting, url.searchParams );
		history.replaceState( history.state, '', url );

	};

	const showBackLighting = (): void => { backBadge.hidden = ! viewer.backLighting; };
	showBackLighting();
	const settings = new ViewSettingsForm( form, viewer, { onBackLighting: () => {

		showBackLighting();
		writeUrl();

	} } );
	viewer.addEventListener( 'change', () => {

		settings.show( viewer.getState() );
		writeUrl();

	} );
	viewer.addEventListener( 'contextlost', () => fail( 'The graphics context was lost (the GPU was reset). Reload the page.' ) );
	// The gesture hints come with the first frame: building them reads localStorage, slow the first time.
	let hints: GestureHints | null = null;
	const scaleBar = new ScaleBar( section, viewer );
	viewer.afterRender = () => scaleBar.update();
	let readout: ReturnType<typeof setInterval> | undefined;
	if ( showStats ) {

		const frameTime = document.createElement( 'output' );
		frameTime.className = 'frame-time';
		frameTime.setAttribute( 'aria-label', 'Frame time' );
		frameTime.title = 'Time between frames (frames are drawn only while something moves)';
		section.append( frameTime );
		readout = setInterval( () => {

			frameTime.value = viewer.frameStats.describe( performance.now() );

		}, 500 );

	}

	window.addEventListener( 'pagehide', () => {

		clearInterval( readout );
		hints?.dispose();
		scaleBar.dispose();
		viewer.dispose();

	}, { once: true } );

	try {

		await loadSampleMaps( viewer, plan, ( phase ) => {

			if ( phase === 'ready' ) performance.mark( 'selvedge:full-resolution' );
			else {

				spinner.hidden = true;
				// In a task of its own: the first frame reaches the screen before the rest is built.
				setTimeout( () => {

					hints = new GestureHints( section );
					showDetails();

				}, 0 );

			}

			setPhase( phase );

		}, { first: firstMaps } );

	} catch ( error ) {

		fail( error instanceof MapLoadError ? `${ error.message } Reload to try again.`
			: `The maps could not be shown: ${ ( error as Error ).message }` );

	}

}

/**
 * Everything on the page beside the view and its settings: the key facts, the downloads, and the panel's
 * sections (`mountExtras`), labelled by the vocabulary when it is at hand, else relabelled when it
 * arrives. Built after the view's first frame: their reads (the vocabulary, the downloads, previews,
 * photographs, similar samples) and their work (the photo check's re-render, the previews' decoding)
 * would otherwise compete with it for the server, the main thread and the GPU.
 */
function mountDetails( app: HTMLElement, sample: FullSample, onPhotoChosen: ( light: CaptureLight ) => void ): void {

	const heading = app.querySelector<HTMLHeadingElement>( 'h1' )!;
	const facts = app.querySelector<HTMLDListElement>( '.sample-facts' )!;
	facts.replaceChildren( ...sampleFacts( sample ) );
	// The vocabulary (field labels: country names, care symbols, the edit form); without it values read as stored.
	const vocabulary = vocabularyCache.load().catch( (): Vocabulary | null => null );
	// The sample's own reads (downloads, similar); cancelled before the sample is deleted, so that none
	// is answered "not found".
	const reads = new AbortController();
	const downloads = new DownloadsPanel( {
		signal: reads.signal,
		element: app.querySelector<HTMLElement>( '.sample-downloads' )!,
		licence: app.querySelector<HTMLElement>( '.sample-downloads-licence' )!,
	} );
	void downloads.show( sample );
	const at = vocabularyCache.peek();
	const extras = mountExtras( app, sample, new FieldLabels( at ), ( updated ) => {

		document.title = `${ updated.name } · Selvedge`;
		heading.textContent = updated.name;
		facts.replaceChildren( ...sampleFacts( updated ) );
		void downloads.show( updated );

	}, reads, onPhotoChosen );
	// Tests (and anything else waiting for the labelled sections) read this.
	const labelled = (): void => { document.body.dataset.sampleLabels = 'ready'; };
	if ( at ) labelled();
	else void vocabulary.then( ( known ) => { if ( known ) extras.setLabels( new FieldLabels( known ) ); labelled(); } );

}

/**
 * The panel's sections beside the viewer: named colours, the curator facts and the colourways under the
 * key facts; after the view settings, metadata, maps, photo check, similar and editing.
 */
function mountExtras(
	app: HTMLElement, initial: FullSample, labels: FieldLabels, onUpdated: ( sample: FullSample ) => void, reads: AbortController,
	onPhotoChosen: ( light: CaptureLight ) => void,
): { setLabels: ( labels: FieldLabels ) => void } {

	let sample = initial;
	const panel = app.querySelector<HTMLElement>( '.sample-info' )!;
	const highlights = app.querySelector<HTMLElement>( '.sample-highlights' )!;
	const curator = new CuratorFacts( sample, labels );
	const colourways = new ColourwayStrip();
	colourways.update( sample.colourways );
	const colours = el( 'div', { class: 'sample-colours-slot' } );
	const showColours = ( s: FullSample ): void => colours.replaceChildren( ...[ namedColours( s.colour.dominant, s.colour.family ) ].filter( ( n ): n is HTMLElement => n !== null ) );
	showColours( sample );
	highlights.replaceChildren( colours, curator.element, colourways.element );

	const metadata = new MetadataPanel( sample, labels );
	const check = photoCheck( sample, { onPhotoChosen } );
	const editing = new EditingSection( sample, labels, ( updated ) => {

		sample = updated;
		metadata.update( updated );
		curator.update( updated );
		colourways.update( updated.colourways );
		showColours( updated );
		onUpdated( updated );

	}, () => reads.abort() );
	panel.append( metadata.element, mapPreviews( sample ), ...( check ? [ check.element ] : [] ), similarStrips( sample.id, reads.signal ), editing.element );
	document.body.dataset.sampleDetails = 'ready';
	if ( check ) window.addEventListener( 'pagehide', () => check.dispose(), { once: true } );
	return {
		setLabels: ( next ) => {

			curator.setLabels( next );
			curator.update( sample );
			metadata.setLabels( next );
			metadata.update( sample );
			editing.setLabels( next );

		},
	};

}

/** "Full view": the 3D view fills the window (header and panel hidden); `panel=off` in the URL. */
function bindFullView( button: HTMLButtonElement ): void {

	const apply = ( on: boolean ): void => {

		document.body.classList.toggle( 'view-only', on );
		button.setAttribute( 'aria-pressed', String( on ) );
		button.textContent = on ? 'Show details' : 'Full view';

	};

	apply( new URLSearchParams( window.location.search ).get( 'panel' ) === 'off' );
	button.addEventListener( 'click', () => {

		const on = ! document.body.classList.contains( 'view-only' );
		apply( on );
		const url = new URL( window.location.href );
		if ( on ) url.searchParams.set( 'panel', 'off' );
		else url.searchParams.delete( 'panel' );
		history.replaceState( history.state, '', url );

	} );

}

