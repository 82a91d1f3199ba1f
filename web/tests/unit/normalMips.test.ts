import { describe, expect, it } from 'vitest';

import {
	albedoMips, gaussianResample, linearToSrgb, MIP_SIGMA, mipSizes, normalMips, srgbToLinear,
} from '../../src/viewer/loading/normalMips.js';

const encode = ( n: number ): number => Math.round( ( n + 1 ) * 127.5 );

/** An RGBA normal map of `width` × `height` from a function of the texel. */
function normalMap( width: number, height: number, normal: ( x: number, y: number ) => [ number, number, number ], gloss = 0 ): Uint8Array {

	const data = new Uint8Array( width * height * 4 );
	for ( let y = 0; y < height; y ++ ) for ( let x = 0; x < width; x ++ ) {

		const [ nx, ny, nz ] = normal( x, y ), l = Math.hypot( nx, ny, nz ), i = ( y * width + x ) * 4;
		data.set( [ encode( nx / l ), encode( ny / l ), encode( nz / l ), gloss ], i );

	}

	return data;

}

const decoded = ( data: Uint8Array, i: number ): [ number, number, number ] =>
	[ data[ i ] / 127.5 - 1, data[ i + 1 ] / 127.5 - 1, data[ i + 2 ] / 127.5 - 1 ];

describe( 'mipSizes', () => {

	it( 'halves each side down to 1 × 1, as OpenGL counts levels', () => {

		expect( mipSizes( 8, 8 ) ).toEqual( [ [ 8, 8 ], [ 4, 4 ], [ 2, 2 ], [ 1, 1 ] ] );
		expect( mipSizes( 160, 176 ) ).toEqual( [ [ 160, 176 ], [ 80, 88 ], [ 40, 44 ], [ 20, 22 ], [ 10, 11 ], [ 5, 5 ], [ 2, 2 ], [ 1, 1 ] ] );
		expect( mipSizes( 5, 1 ) ).toEqual( [ [ 5, 1 ], [ 2, 1 ], [ 1, 1 ] ] );

	} );

	it( 'gives every level of a built chain its size and a buffer of that size', () => {

		const levels = normalMips( normalMap( 12, 7, () => [ 0, 0, 1 ] ), 12, 7 );
		expect( levels.map( ( l ) => [ l.width, l.height ] ) ).toEqual( mipSizes( 12, 7 ) );
		for ( const level of levels ) expect( level.data.length ).toBe( level.width * level.height * 4 );

	} );

} );

describe( 'normalMips', () => {

	it( 'averages the normals as vectors and keeps the shortened mean (its length is the spread)', () => {

		// Stripes one texel wide tilted ±30° about y: the mean is +z, of length cos 30°.
		const tilt = Math.PI / 6;
		const rgba = normalMap( 8, 8, ( x ) => [ ( x % 2 ? 1 : - 1 ) * Math.sin( tilt ), 0, Math.cos( tilt ) ], 200 );
		const levels = normalMips( rgba, 8, 8 );
		expect( levels[ 0 ].data ).toBe( rgba ); // level 0 is the map as stored
		for ( const level of levels.slice( 1 ) ) {

			for ( let i = 0; i < level.data.length; i += 4 ) {

				const [ x, y, z ] = decoded( level.data, i );
				expect( Math.abs( x ) ).toBeLessThan( 0.01 );
				expect( Math.abs( y ) ).toBeLessThan( 0.01 );
				expect( Math.hypot( x, y, z ) ).toBeCloseTo( Math.cos( tilt ), 2 );
				expect( level.data[ i + 3 ] ).toBe( 200 ); // gloss averaged as a value

			}

		}

	} );

	it( 'keeps a flat map unit length at every level', () => {

		const levels = normalMips( normalMap( 16, 16, () => [ 0.3, - 0.2, 0.93 ] ), 16, 16 );
		const [ x, y, z ] = decoded( levels.at( - 1 )!.data, 0 );
		expect( Math.hypot( x, y, z ) ).toBeCloseTo( 1, 2 );

	} );

} );

describe( 'normalMips weighted by the albedo', () => {

	it( 'weights each normal by the albedo\'s luminance, so ρ̄ n̄ is the mean of ρ n', () => {

		// Stripes one texel wide: tilted +30° under white, −30° under 18 % grey (linear). The mean of ρ n is
		// (1 · n₊ + 0.18 · n₋) / 2 and ρ̄ = 0.59, so n̄ = (n₊ + 0.18 n₋) / 1.18: x = sin 30° · 0.82 / 1.18.
		const tilt = Math.PI / 6, grey = Math.round( linearToSrgb( 0.18 ) * 255 );
		const rgba = normalMap( 8, 8, ( x ) => [ ( x % 2 ? - 1 : 1 ) * Math.sin( tilt ), 0, Math.cos( tilt ) ], 200 );
		const albedo = new Uint8Array( 8 * 8 * 4 );
		for ( let i = 0; i < 64; i ++ ) {

			const v = i % 2 ? grey : 255;
			albedo.set( [ v, v, v, 255 ], i * 4 );

		}

		const y = srgbToLinear( grey / 255 );
		const weighted = normalMips( rgba, 8, 8, true, albedo ), plain = normalMips( rgba, 8, 8, true );
		for ( const level of weighted.slice( 1 ) ) {

			for ( let i = 0; i < level.data.length; i += 4 ) {

				const [ x, , z ] = decoded( level.data, i );
				expect( x ).toBeCloseTo( Math.sin( tilt ) * ( 1 - y ) / ( 1 + y ), 1 );
				expect( z ).toBeCloseTo( Math.cos( tilt ), 1 );
				expect( level.data[ i + 3 ] ).toBe( 200 ); // gloss is not weighted

			}

		}

		// Without the albedo it is the plain mean (the stripes cancel).
		for ( const level of plain.slice( 1 ) ) expect( Math.abs( decoded( level.data, 0 )[ 0 ] ) ).toBeLessThan( 0.01 );
		// An albedo of another size is not used.
		expect( normalMips( rgba, 8, 8, true, new Uint8Array( 4 ) )[ 1 ].data ).toEqual( plain[ 1 ].data );

	} );

} );

describe( 'albedoMips', () => {

	it( 'averages colour in linear light, not in sRGB code values', () => {

		// A black and white checkerboard: the mean is half the light, sRGB 188, not code value 128.
		const rgba = new Uint8Array( 4 * 4 * 4 );
		for ( let i = 0; i < 16; i ++ ) {

			const white = ( ( i % 4 ) + Math.floor( i / 4 ) ) % 2 === 0 ? 255 : 0;
			rgba.set( [ white, white, white, 255 ], i * 4 );

		}

		const levels = albedoMips( rgba, 4, 4 );
		const expected = Math.round( linearToSrgb( 0.5 ) * 255 );
		expect( expected ).toBe( 188 );
		for ( const level of levels.slice( 1 ) ) {

			for ( let i = 0; i < level.data.length; i += 4 ) {

				expect( level.data[ i ] ).toBe( expected );
				expect( level.data[ i + 3 ] ).toBe( 255 );

			}

		}

	} );

	it( 'round-trips sRGB', () => {

		for ( const v of [ 0, 0.02, 0.2, 0.5, 1 ] ) expect( linearToSrgb( srgbToLinear( v ) ) ).toBeCloseTo( v, 6 );

	} );

} );

describe( 'the levels\' low-pass', () => {

	/** A normal map, flat, whose gloss (alpha, averaged as a plain value) is 128 + 100 cos(2π x / period). */
	const glossWave = ( size: number, period: number ): Uint8Array => {

		const rgba = normalMap( size, size, () => [ 0, 0, 1 ] );
		for ( let y = 0; y < size; y ++ ) for ( let x = 0; x < size; x ++ ) rgba[ ( y * size + x ) * 4 + 3 ] = Math.round( 128 + 100 * Math.cos( 2 * Math.PI * x / period ) );
		return rgba;

	};

	/** The amplitude of a cosine of `period` level-0 texels in row 0 of a level's alpha (a least-squares fit). */
	const amplitude = ( level: { width: number; data: Uint8Array }, period: number, size: number ): number => {

		let c = 0, s = 0;
		for ( let x = 0; x < level.width; x ++ ) {

			// Texel x of a level of width w is centred at (x + 0.5) · size / w − 0.5 level-0 texels.
			const at = ( x + 0.5 ) * size / level.width - 0.5, v = level.data[ x * 4 + 3 ] - 128;
			c += v * Math.cos( 2 * Math.PI * at / period );
			s += v * Math.sin( 2 * Math.PI * at / period );

		}

		return 2 * Math.hypot( c, s ) / level.width;

	};

	it( 'keeps a constant map constant at every level, also round a tile\'s edges and at odd sizes', () => {

		for ( const [ w, h ] of [ [ 16, 16 ], [ 12, 7 ], [ 5, 1 ] ] ) for ( const tiles of [ true, false ] ) {

			const rgba = new Uint8Array( w * h * 4 );
			for ( let i = 0; i < w * h; i ++ ) rgba.set( [ 90, 160, 220, 255 ], i * 4 );
			for ( const level of albedoMips( rgba, w, h, tiles ) ) {

				for ( let i = 0; i < level.data.length; i += 4 ) expect( Array.from( level.data.subarray( i, i + 4 ) ) ).toEqual( [ 90, 160, 220, 255 ] );

			}

		}

	} );

	it( 'attenuates a frequency by the Gaussian of the level (σ = 1/√2 of its texels)', () => {

		// On a 64-texel tile, level k's Gaussian has σ = 2^k / √2 map texels, which leaves exp(−2π² σ² f²)
		// of a cosine of frequency f: 0.54 of period 8 in level 1 and of period 16 in level 2.
		const size = 64;
		for ( const [ k, period ] of [ [ 1, 8 ], [ 2, 16 ], [ 3, 64 ] ] ) {

			const levels = normalMips( glossWave( size, period ), size, size );
			const sigma = MIP_SIGMA * 2 ** k;
			const expected = 100 * Math.exp( - 2 * ( Math.PI ** 2 ) * ( sigma ** 2 ) / ( period ** 2 ) );
			const measured = amplitude( levels[ k ], period, size );
			expect( Math.abs( measured - expected ), `level ${ k }: ${ measured } vs ${ expected }` ).toBeLessThan( 1.5 );

		}

		// The level's Nyquist frequency (period 2 of its texels) is all but gone: exp(−π²/4) = 0.085 of
		// it is left, where a 2 × 2 box would keep 0.64 (and fold it into a moiré).
		const nyquist = normalMips( glossWave( size, 4 ), size, size )[ 1 ];
		let most = 0;
		for ( let i = 3; i < nyquist.data.length; i += 4 ) most = Math.max( most, Math.abs( nyquist.data[ i ] - 128 ) );
		expect( most ).toBeLessThan( 100 * Math.exp( - ( Math.PI ** 2 ) / 4 ) + 1.5 );

	} );

	it( 'wraps round a repeat tile\'s edges and clamps at a whole capture\'s', () => {

		// Black texels in the first column, white elsewhere: in a tile the last column's neighbour is the
		// first (darker near both edges alike); in a whole capture the last column only sees white.
		const size = 16, rgba = new Uint8Array( size * size * 4 );
		for ( let i = 0; i < size * size; i ++ ) {

			const v = i % size === 0 ? 0 : 255;
			rgba.set( [ v, v, v, 255 ], i * 4 );

		}

		const tiled = albedoMips( rgba, size, size, true )[ 1 ], clamped = albedoMips( rgba, size, size, false )[ 1 ];
		const last = ( tiled.width - 1 ) * 4;
		expect( tiled.data[ last ] ).toBeLessThan( 250 );
		expect( clamped.data[ last ] ).toBe( 255 );
		expect( tiled.data[ 0 ] ).toBeGreaterThan( clamped.data[ 0 ] ); // the clamped edge repeats its black texel; the tile's sees white beyond

	} );

	it( 'is a normalised Gaussian centred on the target texels, also from odd sizes', () => {

		// 5 texels into 2: centres at 1.25 and 3.75 source texels; a ramp keeps its values there (to the
		// truncation of the taps at 3 σ, which falls unevenly about a centre between texels).
		const source = new Float32Array( 5 * 4 );
		for ( let x = 0; x < 5; x ++ ) source.fill( x + 0.5, x * 4, x * 4 + 4 );
		const out = gaussianResample( source, 5, 1, 2, 1, 0.5, 0, false );
		expect( out[ 0 ] ).toBeCloseTo( 1.25, 1 );
		expect( out[ 4 ] ).toBeCloseTo( 3.75, 1 );

	} );

} );
