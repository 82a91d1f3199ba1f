import { describe, expect, it } from 'vitest';

import { CLOSEST_TEXELS, FARTHEST_FRAMINGS, framingDistance, mmPerCssPixel, oneToOneDistance, zoomLimits } from '../../src/viewer/framing.js';

describe( 'framing', () => {

	it( 'puts one texel on one CSS pixel at the 1:1 distance', () => {

		for ( const [ texel, height ] of [ [ 0.4, 252 ], [ 0.05, 800 ], [ 1.5625, 360 ] ] ) {

			const d = oneToOneDistance( texel, height, 35 );
			expect( mmPerCssPixel( d, height, 35 ) ).toBeCloseTo( texel, 10 );

		}

		expect( oneToOneDistance( 0.4, 252, 35 ) ).toBeCloseTo( 159.8, 1 );

	} );

	it( 'zooms from a few texels across the view to a few whole framings', () => {

		const { min, max } = zoomLimits( 0.1, 35, 141.4 );
		// CLOSEST_TEXELS texels over the view's height at the closest, whatever the canvas's size.
		expect( mmPerCssPixel( min, 300, 35 ) * 300 ).toBeCloseTo( CLOSEST_TEXELS * 0.1, 10 );
		expect( max ).toBeCloseTo( FARTHEST_FRAMINGS * framingDistance( 141.4, 35 ), 10 );
		expect( zoomLimits( 0, 35, 141.4 ).min ).toBe( 20 );

	} );

} );
