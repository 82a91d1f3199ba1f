// The viewer's maps decoded to their texels exactly as stored, as RGBA8, by fast-png (the PNG format's
// inflate and row filters). The browser's own decoders hand out pixels only through a canvas (which
// premultiplies alpha: the normal map's gloss rides in alpha, and a premultiplied copy loses the normals
// where it is low) or through a WebGL texture read back (a GPU context per reader: at a cold start on a
// software renderer that is the GPU process's slowest work, and it is shared with the viewer's own
// first frame). Decoding here costs only CPU, and runs in the map worker for the 3D view's maps.

import { convertIndexedToRgb, decode, hasPngSignature, type DecodedPng } from 'fast-png';

/** Decoded texels: RGBA, 8 bits per channel, `width × height`, rows first. */
export interface DecodedImage {
	width: number;
	height: number;
	data: Uint8Array;
}

export interface PngDecodeOptions {
	/** Row 0 of the result is the image's bottom row (uv v up, as the viewer's textures). Default false. */
	flipY?: boolean;
}

/** Whether the bytes start as a PNG does. */
export const isPng = ( bytes: Uint8Array ): boolean => hasPngSignature( bytes );

/** The decoded samples as 8-bit values per channel (16-bit keep their high byte; a palette looked up). */
function samples8( png: DecodedPng ): { data: ArrayLike<number>; channels: number } {

	if ( png.palette ) {

		const rgb = convertIndexedToRgb( png );
		return { data: rgb, channels: rgb.length / ( png.width * png.height ) };

	}

	if ( png.depth === 16 ) {

		const high = new Uint8Array( png.data.length );
		for ( let i = 0; i < high.length; i ++ ) high[ i ] = png.data[ i ] >> 8;
		return { data: high, channels: png.channels };

	}

	return { data: png.data, channels: png.channels };

}

/** Samples of 1–4 channels as RGBA8 rows (grey fills RGB; without alpha, opaque), flipped when asked. */
function toRgba( source: ArrayLike<number>, channels: number, width: number, height: number, flipY: boolean ): Uint8Array {

	const out = new Uint8Array( width * height * 4 );
	for ( let y = 0; y < height; y ++ ) {

		let p = y * width * channels;
		let q = ( flipY ? height - 1 - y : y ) * width * 4;
		for ( let x = 0; x < width; x ++, p += channels, q += 4 ) {

			const grey = channels < 3;
			out[ q ] = source[ p ];
			out[ q + 1 ] = grey ? source[ p ] : source[ p + 1 ];
			out[ q + 2 ] = grey ? source[ p ] : source[ p + 2 ];
			out[ q + 3 ] = channels === 2 || channels === 4 ? source[ p + channels - 1 ] : 255;

		}

	}

	return out;

}

/**
 * Decodes a PNG to RGBA8 texels exactly as stored (no premultiplied alpha, no colour conversion), top
 * row first unless `flipY`; null when the bytes are not a PNG it can read (a damaged or truncated file,
 * bit depths below 8 outside a palette), and the caller then decodes them otherwise.
 */
export function decodePng( bytes: Uint8Array, options: PngDecodeOptions = {} ): DecodedImage | null {

	if ( ! isPng( bytes ) ) return null;
	let png: DecodedPng;
	try {

		png = decode( bytes );

	} catch {

		return null;

	}

	if ( ! png.palette && png.depth < 8 ) return null;
	const { data, channels } = samples8( png );
	if ( png.width * png.height * channels !== data.length ) return null;
	return { width: png.width, height: png.height, data: toRgba( data, channels, png.width, png.height, options.flipY ?? false ) };

}
