import { describe, expect, it } from 'vitest';

import { albedoMips, boxResample, linearToSrgb, mipSizes, normalMips, srgbToLinear } from '../../src/viewer/loading/normalMips.js';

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

describe( 'boxResample', () => {

	it( 'is the exact area average, also from odd sizes', () => {

		// 5 texels 0…4 into 2: [0, 1, half of 2] and [half of 2, 3, 4], each over 2.5 texels.
		const source = new Float32Array( 5 * 4 );
		for ( let x = 0; x < 5; x ++ ) source.fill( x, x * 4, x * 4 + 4 );
		const out = boxResample( source, 5, 1, 2, 1 );
		expect( out[ 0 ] ).toBeCloseTo( ( 0 + 1 + 1 ) / 2.5, 6 );
		expect( out[ 4 ] ).toBeCloseTo( ( 1 + 3 + 4 ) / 2.5, 6 );

	} );

} );
