import { describe, expect, it } from 'vitest';

import { chooseScaleBar, MAX_BAR_PX, ScaleBar, scaleLabel } from '../../src/viewer/ScaleBar.js';
import { asHtml, installMiniDom } from './miniDom.js';

describe( 'chooseScaleBar', () => {

	it( 'picks the longest 1, 2 or 5 × 10^k mm that fits in 120 px', () => {

		const out = { lengthMm: 0, px: 0 };
		const cases: [ number, number ][] = [
			[ 1, 100 ], // 120 mm fit: 100 mm
			[ 0.25, 20 ], // 30 mm: 20 mm
			[ 0.05, 5 ], // 6 mm: 5 mm
			[ 0.01, 1 ], // 1.2 mm: 1 mm
			[ 0.004, 0.2 ], // 0.48 mm: 0.2 mm
			[ 10, 1000 ], // 1200 mm: 1000 mm
			[ 1 / 120, 1 ], // exactly 1 mm at 120 px counts
		];
		for ( const [ mmPerPixel, length ] of cases ) {

			chooseScaleBar( mmPerPixel, out );
			expect( out.lengthMm ).toBeCloseTo( length, 10 );
			expect( out.px ).toBeLessThanOrEqual( MAX_BAR_PX + 1e-6 );
			// The next round length up would not fit.
			expect( out.px ).toBeGreaterThan( MAX_BAR_PX / 2.5 - 1e-6 );

		}

	} );

	it( 'is empty for a scale it cannot use', () => {

		for ( const bad of [ 0, - 1, Number.NaN, Number.POSITIVE_INFINITY ] ) expect( chooseScaleBar( bad, { lengthMm: 1, px: 1 } ) ).toEqual( { lengthMm: 0, px: 0 } );

	} );

	it( 'labels lengths as people write them', () => {

		expect( scaleLabel( 0.2 ) ).toBe( '0.2 mm' );
		expect( scaleLabel( 0.1 * 3 ) ).toBe( '0.3 mm' );
		expect( scaleLabel( 50 ) ).toBe( '50 mm' );
		expect( scaleLabel( 1000 ) ).toBe( '1000 mm' );

	} );

} );

describe( 'ScaleBar', () => {

	it( 'follows the scale and writes the DOM only when the bar changes', () => {

		const dom = installMiniDom();
		{

			let scale = 0.25;
			const container = asHtml( dom.createElement( 'div' ) );
			const bar = new ScaleBar( container, { mmPerPixel: () => scale } );
			bar.update();
			const line = bar.element.querySelector( '.scale-bar-line' ) as HTMLElement;
			const label = bar.element.querySelector( '.scale-bar-label' ) as HTMLElement;
			expect( label.textContent ).toBe( '20 mm' );
			expect( line.style.width ).toBe( '80px' );
			scale = 0.5; // zoomed out: 50 mm at 100 px
			bar.update();
			expect( label.textContent ).toBe( '50 mm' );
			expect( line.style.width ).toBe( '100px' );
			const width = line.style.width;
			bar.update(); // nothing moved: the same string object stays
			expect( line.style.width ).toBe( width );
			expect( bar.shown.lengthMm ).toBe( 50 );

		}

	} );

} );
