// The photo check's images large enough to judge: a dialog showing one of them (photograph,
// re-render, difference) at least MIN_WIDTH_PX wide, zoomable by whole factors, pixels kept sharp.
// It copies the section's canvases when it opens and when the person switches image or zoom, so the
// section stays the one place the check is computed.

import { el } from './dom.js';

/** The shortest side the enlarged image is drawn at, CSS px (the bar: large enough to judge). */
export const MIN_WIDTH_PX = 400;
export const ZOOMS = [ 1, 2, 4 ] as const;

export interface ZoomSource {
	/** Radio label and the canvas it shows. */
	label: string;
	key: string;
	canvas: HTMLCanvasElement;
}

export class PhotoCheckZoom {

	readonly button: HTMLButtonElement;
	readonly dialog: HTMLDialogElement;
	private readonly canvas: HTMLCanvasElement;
	private readonly sources: ZoomSource[];
	private chosen = 0;
	private zoom: number = ZOOMS[ 0 ];

	constructor( sources: ZoomSource[] ) {

		this.sources = sources;
		this.canvas = el( 'canvas', { class: 'photo-check-zoom-canvas', 'aria-label': 'Enlarged image' } );
		const choices = el( 'fieldset', { class: 'photo-check-zoom-choice' }, el( 'legend', {}, 'Show' ) );
		sources.forEach( ( source, k ) => {

			const input = el( 'input', { type: 'radio', name: 'photo-check-zoom', value: source.key } );
			input.checked = k === 0;
			input.addEventListener( 'change', () => { this.chosen = k; this.draw(); } );
			choices.append( el( 'label', {}, input, ` ${ source.label }` ) );

		} );
		const zoomSelect = el( 'select', { name: 'zoom', 'aria-label': 'Zoom' } );
		for ( const z of ZOOMS ) zoomSelect.append( el( 'option', { value: String( z ) }, `${ z }×` ) );
		zoomSelect.addEventListener( 'change', () => { this.zoom = Number( zoomSelect.value ); this.draw(); } );
		const close = el( 'button', { type: 'button', class: 'photo-check-zoom-close' }, 'Close' );
		close.addEventListener( 'click', () => this.dialog.close() );
		this.dialog = el( 'dialog', { class: 'photo-check-zoom', 'aria-label': 'The photo check, enlarged' },
			el( 'div', { class: 'photo-check-zoom-bar' }, choices, el( 'label', {}, 'Zoom ', zoomSelect ), close ),
			el( 'div', { class: 'photo-check-zoom-view' }, this.canvas ) );
		this.button = el( 'button', { type: 'button', class: 'photo-check-enlarge' }, 'Enlarge' );
		this.button.addEventListener( 'click', () => this.open() );

	}

	open(): void {

		this.draw();
		if ( ! this.dialog.open ) this.dialog.showModal();

	}

	/** Redraws the enlarged image if the dialog is open (the section calls this after each new check). */
	refresh(): void {

		if ( this.dialog.open ) this.draw();

	}

	private draw(): void {

		const source = this.sources[ this.chosen ].canvas;
		const width = Math.max( 1, source.width ), height = Math.max( 1, source.height );
		// A whole number of screen pixels per image pixel, at least MIN_WIDTH_PX on the shorter side.
		const base = Math.max( 1, Math.ceil( MIN_WIDTH_PX / Math.min( width, height ) ) );
		const scale = base * this.zoom;
		this.canvas.width = width;
		this.canvas.height = height;
		this.canvas.style.width = `${ width * scale }px`;
		this.canvas.style.height = `${ height * scale }px`;
		this.canvas.dataset.scale = String( scale );
		this.canvas.dataset.showing = this.sources[ this.chosen ].key;
		this.canvas.getContext( '2d' )?.drawImage( source, 0, 0 );

	}

}
