/** The bar a scale bar shows: a round length and its width on screen. */
export interface ScaleChoice {
	lengthMm: number;
	px: number;
}

/** The widest the bar grows, CSS pixels. */
export const MAX_BAR_PX = 120;
const STEPS = [ 1, 2, 5 ];

/**
 * The longest round length (1, 2 or 5 × 10^k mm) that is at most `maxPx` CSS pixels long at
 * `mmPerPixel`, written into `out` (no allocation). A degenerate scale (≤ 0, not finite) gives 0 × 0.
 */
export function chooseScaleBar( mmPerPixel: number, out: ScaleChoice, maxPx = MAX_BAR_PX ): ScaleChoice {

	if ( ! ( mmPerPixel > 0 ) || ! Number.isFinite( mmPerPixel ) ) {

		out.lengthMm = 0;
		out.px = 0;
		return out;

	}

	const longest = mmPerPixel * maxPx * ( 1 + 1e-9 ); // a hair over, so exact fits count
	let length = 0;
	for ( let k = Math.floor( Math.log10( longest ) ) + 1; length === 0; k -- ) {

		const decade = 10 ** k;
		for ( let s = STEPS.length - 1; s >= 0 && length === 0; s -- ) if ( STEPS[ s ] * decade <= longest ) length = STEPS[ s ] * decade;

	}

	out.lengthMm = length;
	out.px = length / mmPerPixel;
	return out;

}

/** How a length reads on the bar: "5 mm", "0.2 mm", "200 mm". */
export function scaleLabel( lengthMm: number ): string {

	return `${ Number( lengthMm.toPrecision( 1 ) ) } mm`;

}

/** What the bar reads its scale from: mm per CSS pixel at the model's centre, as the camera now stands. */
export interface ScaleSource {
	mmPerPixel(): number;
}

/**
 * A scale bar over the view: a round length in mm under `MAX_BAR_PX` pixels at the depth of the model's
 * centre (the origin the camera orbits), so on the flat swatch head-on it measures the fabric exactly.
 * `update()` is cheap and allocation-free — it writes the DOM only when the bar's whole-pixel width or
 * its length changes, from strings made once — so the viewer calls it after every frame it draws.
 */
export class ScaleBar {

	readonly element: HTMLElement;

	private readonly bar: HTMLElement;
	private readonly label: HTMLElement;
	private readonly source: ScaleSource;
	private readonly choice: ScaleChoice = { lengthMm: 0, px: 0 };
	private shownPx = - 1;
	private shownLength = - 1;
	private readonly widths: string[] = [];
	/** Label and aria-label per length, made once each. */
	private readonly labels = new Map<number, [ string, string ]>();

	constructor( container: HTMLElement, source: ScaleSource ) {

		const document = container.ownerDocument ?? globalThis.document;
		this.source = source;
		this.element = document.createElement( 'div' );
		this.element.className = 'scale-bar';
		this.element.setAttribute( 'role', 'img' );
		this.bar = document.createElement( 'div' );
		this.bar.className = 'scale-bar-line';
		this.label = document.createElement( 'span' );
		this.label.className = 'scale-bar-label';
		this.element.append( this.bar, this.label );
		for ( let px = 0; px <= MAX_BAR_PX; px ++ ) this.widths.push( `${ px }px` );
		container.append( this.element );

	}

	/** The bar as shown: its length, mm, and width, CSS pixels. */
	get shown(): Readonly<ScaleChoice> {

		return this.choice;

	}

	update(): void {

		const { lengthMm, px } = chooseScaleBar( this.source.mmPerPixel(), this.choice );
		const whole = Math.min( MAX_BAR_PX, Math.max( 0, Math.round( px ) ) );
		if ( whole !== this.shownPx ) {

			this.shownPx = whole;
			this.bar.style.width = this.widths[ whole ];

		}

		if ( lengthMm !== this.shownLength ) {

			this.shownLength = lengthMm;
			let texts = this.labels.get( lengthMm );
			if ( texts === undefined ) {

				const text = scaleLabel( lengthMm );
				texts = [ text, `Scale: the bar is ${ text }` ];
				this.labels.set( lengthMm, texts );

			}

			this.label.textContent = texts[ 0 ];
			this.element.setAttribute( 'aria-label', texts[ 1 ] );
			this.element.hidden = lengthMm === 0;

		}

	}

	dispose(): void {

		this.element.remove();

	}

}
