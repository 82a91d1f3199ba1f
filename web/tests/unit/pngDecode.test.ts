import { deflateSync } from 'node:zlib';

import { encode } from 'fast-png';

import { describe, expect, it } from 'vitest';

import { shrink } from '../../src/sample/mapPreviews.js';
import { decodePng, isPng } from '../../src/viewer/loading/pngDecode.js';
import { random } from './helpers.js';

const CHANNELS: Record<number, number> = { 0: 1, 2: 3, 4: 2, 6: 4 };

function crc32( bytes: Uint8Array ): number {

	let crc = 0xffffffff;
	for ( const byte of bytes ) {

		crc ^= byte;
		for ( let k = 0; k < 8; k ++ ) crc = ( crc >>> 1 ) ^ ( 0xedb88320 & - ( crc & 1 ) );

	}

	return ( crc ^ 0xffffffff ) >>> 0;

}

function chunk( type: string, data: Uint8Array ): Uint8Array {

	const out = new Uint8Array( 12 + data.length );
	const view = new DataView( out.buffer );
	view.setUint32( 0, data.length );
	for ( let i = 0; i < 4; i ++ ) out[ 4 + i ] = type.charCodeAt( i );
	out.set( data, 8 );
	view.setUint32( 8 + data.length, crc32( out.subarray( 4, 8 + data.length ) ) );
	return out;

}

/** The filter `type` applied to one row (the encoder's side of what the decoder undoes). */
function filterRow( type: number, row: Uint8Array, prior: Uint8Array | null, bpp: number ): Uint8Array {

	const out = new Uint8Array( row.length );
	for ( let i = 0; i < row.length; i ++ ) {

		const a = i >= bpp ? row[ i - bpp ] : 0, b = prior ? prior[ i ] : 0, c = prior && i >= bpp ? prior[ i - bpp ] : 0;
		let predictor = 0;
		if ( type === 1 ) predictor = a;
		else if ( type === 2 ) predictor = b;
		else if ( type === 3 ) predictor = ( a + b ) >> 1;
		else if ( type === 4 ) {

			const p = a + b - c, pa = Math.abs( p - a ), pb = Math.abs( p - b ), pc = Math.abs( p - c );
			predictor = pa <= pb && pa <= pc ? a : pb <= pc ? b : c;

		}

		out[ i ] = ( row[ i ] - predictor ) & 255;

	}

	return out;

}

/** A PNG of `samples` (rows of big-endian samples), every row with its own filter, the stream in `parts` IDATs. */
function encodePng( width: number, height: number, colourType: number, depth: number, samples: Uint8Array, filters: number[], parts = 1 ): Uint8Array {

	const bpp = CHANNELS[ colourType ] * depth / 8, stride = width * bpp;
	const raw = new Uint8Array( height * ( stride + 1 ) );
	for ( let y = 0; y < height; y ++ ) {

		const row = samples.subarray( y * stride, ( y + 1 ) * stride );
		const prior = y > 0 ? samples.subarray( ( y - 1 ) * stride, y * stride ) : null;
		raw[ y * ( stride + 1 ) ] = filters[ y % filters.length ];
		raw.set( filterRow( filters[ y % filters.length ], row, prior, bpp ), y * ( stride + 1 ) + 1 );

	}

	const header = new Uint8Array( 13 );
	const view = new DataView( header.buffer );
	view.setUint32( 0, width );
	view.setUint32( 4, height );
	header.set( [ depth, colourType, 0, 0, 0 ], 8 );
	const stream = new Uint8Array( deflateSync( raw ) );
	const size = Math.ceil( stream.length / parts );
	const idats = Array.from( { length: parts }, ( _, k ) => chunk( 'IDAT', stream.subarray( k * size, ( k + 1 ) * size ) ) );
	const pieces = [ new Uint8Array( [ 0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a ] ), chunk( 'IHDR', header ),
		chunk( 'tEXt', new TextEncoder().encode( 'Comment\0skipped' ) ), ...idats, chunk( 'IEND', new Uint8Array( 0 ) ) ];
	const out = new Uint8Array( pieces.reduce( ( n, p ) => n + p.length, 0 ) );
	let at = 0;
	for ( const piece of pieces ) { out.set( piece, at ); at += piece.length; }
	return out;

}

/** What a sample of `channels`/`depth` becomes in RGBA8 (the high byte; grey fills RGB; no alpha is opaque). */
function expected( samples: Uint8Array, width: number, height: number, channels: number, depth: number ): Uint8Array {

	const step = depth / 8, out = new Uint8Array( width * height * 4 );
	for ( let i = 0; i < width * height; i ++ ) {

		const s = ( k: number ): number => samples[ ( i * channels + k ) * step ];
		const rgba = channels >= 3 ? [ s( 0 ), s( 1 ), s( 2 ), channels === 4 ? s( 3 ) : 255 ] : [ s( 0 ), s( 0 ), s( 0 ), channels === 2 ? s( 1 ) : 255 ];
		out.set( rgba, i * 4 );

	}

	return out;

}

describe( 'decodePng', () => {

	for ( const [ colourType, depth ] of [ [ 6, 8 ], [ 2, 8 ], [ 0, 8 ], [ 4, 8 ], [ 0, 16 ], [ 6, 16 ] ] ) {

		it( `reads colour type ${ colourType } at ${ depth } bits through every row filter, exactly`, () => {

			const width = 13, height = 11, channels = CHANNELS[ colourType ];
			const rnd = random( colourType * 100 + depth );
			const samples = Uint8Array.from( { length: width * height * channels * depth / 8 }, () => Math.floor( rnd() * 256 ) );
			const png = encodePng( width, height, colourType, depth, samples, [ 0, 1, 2, 3, 4, 4, 3, 2, 1 ], 3 );
			expect( isPng( png ) ).toBe( true );
			const image = decodePng( png );
			expect( image ).not.toBeNull();
			expect( [ image!.width, image!.height ] ).toEqual( [ width, height ] );
			expect( Array.from( image!.data ) ).toEqual( Array.from( expected( samples, width, height, channels, depth ) ) );

		} );

	}

	it( 'keeps RGB exactly where alpha is 0 (no premultiplication), and flips rows when asked', () => {

		const width = 4, height = 3;
		const samples = Uint8Array.from( { length: width * height * 4 }, ( _, i ) => ( i % 4 === 3 ? 0 : ( i * 37 ) & 255 ) );
		const png = encodePng( width, height, 6, 8, samples, [ 4 ] );
		const top = decodePng( png );
		const bottom = decodePng( png, { flipY: true } );
		expect( Array.from( top!.data ) ).toEqual( Array.from( samples ) );
		for ( let y = 0; y < height; y ++ ) {

			expect( Array.from( bottom!.data.subarray( y * width * 4, ( y + 1 ) * width * 4 ) ) )
				.toEqual( Array.from( samples.subarray( ( height - 1 - y ) * width * 4, ( height - y ) * width * 4 ) ) );

		}

	} );

	it( 'reads an interlaced (Adam7) file, and gives null for what is not a PNG it can read (not a PNG, a palette without its colours, a truncated stream)', () => {

		const rnd = random( 11 );
		const width = 9, height = 7;
		const rgba = Uint8Array.from( { length: width * height * 4 }, () => Math.floor( rnd() * 256 ) );
		const interlaced = encode( { width, height, data: rgba, depth: 8, channels: 4 }, { interlace: 'Adam7' } );
		expect( Array.from( decodePng( interlaced )!.data ) ).toEqual( Array.from( rgba ) );

		const samples = new Uint8Array( 4 * 4 * 3 ).fill( 7 );
		const png = encodePng( 4, 4, 2, 8, samples, [ 0 ] );
		expect( decodePng( new TextEncoder().encode( 'GIF89a, not a PNG at all' ) ) ).toBeNull();
		const palette = png.slice();
		palette[ 8 + 8 + 9 ] = 3; // IHDR's colour type, with no PLTE chunk
		expect( decodePng( palette ) ).toBeNull();
		expect( decodePng( png.subarray( 0, png.length - 20 ) ) ).toBeNull();

	} );

} );

describe( 'shrink (map previews)', () => {

	it( 'averages the pixels each output pixel covers, and leaves a small picture as it is', () => {

		const data = new Uint8ClampedArray( 4 * 2 * 4 );
		for ( let x = 0; x < 4; x ++ ) for ( let y = 0; y < 2; y ++ ) data.set( [ x * 60, y * 100, 7, 255 ], ( y * 4 + x ) * 4 );
		const small = shrink( { data, width: 4, height: 2 }, 2 );
		expect( [ small.width, small.height ] ).toEqual( [ 2, 1 ] );
		expect( Array.from( small.data ) ).toEqual( [ 30, 50, 7, 255, 150, 50, 7, 255 ] );
		const same = { data, width: 4, height: 2 };
		expect( shrink( same, 4 ) ).toBe( same );

	} );

} );
