// A PNG decoder for the viewer's maps: the texels exactly as stored, as RGBA8. The browser's own decoders
// only hand out pixels through a canvas (which premultiplies alpha: the normal map's gloss rides in
// alpha, and a premultiplied copy loses the normals where it is low) or through a WebGL texture read
// back (a GPU context per reader: at a cold start on a software renderer that is the GPU process's
// slowest work, and it is shared with the viewer's own first frame). Decoding here costs only CPU: the
// inflate is the browser's (DecompressionStream), the row filters are undone below.
//
// What the catalogue writes is covered: 8- and 16-bit grey, grey + alpha, RGB and RGBA, not interlaced
// (16-bit samples keep their high byte). Anything else (a palette, interlacing, a damaged file) gives
// null, and the caller decodes the file the browser's way.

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

const SIGNATURE = [ 0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a ];
/** Channels per PNG colour type (0 grey, 2 RGB, 4 grey + alpha, 6 RGBA; 3, the palette, is not read). */
const CHANNELS: Record<number, number> = { 0: 1, 2: 3, 4: 2, 6: 4 };

interface Header {
	width: number;
	height: number;
	depth: number;
	channels: number;
	idat: Uint8Array[];
}

/** Whether the bytes start as a PNG does. */
export function isPng( bytes: Uint8Array ): boolean {

	return bytes.length >= 8 && SIGNATURE.every( ( value, i ) => bytes[ i ] === value );

}

/** The chunks the decoder needs (IHDR, IDAT), or null when the file is not one it reads. */
function readChunks( bytes: Uint8Array ): Header | null {

	if ( ! isPng( bytes ) ) return null;
	const view = new DataView( bytes.buffer, bytes.byteOffset, bytes.byteLength );
	let header: Omit<Header, 'idat'> | null = null;
	const idat: Uint8Array[] = [];
	for ( let at = 8; at + 8 <= bytes.length; ) {

		const length = view.getUint32( at );
		const type = String.fromCharCode( bytes[ at + 4 ], bytes[ at + 5 ], bytes[ at + 6 ], bytes[ at + 7 ] );
		const start = at + 8, end = start + length;
		if ( end + 4 > bytes.length ) return null; // truncated
		if ( type === 'IHDR' ) {

			const width = view.getUint32( start ), height = view.getUint32( start + 4 );
			const depth = bytes[ start + 8 ], colourType = bytes[ start + 9 ], interlace = bytes[ start + 12 ];
			const channels = CHANNELS[ colourType ];
			if ( ! channels || ( depth !== 8 && depth !== 16 ) || interlace !== 0 || width === 0 || height === 0 ) return null;
			header = { width, height, depth, channels };

		} else if ( type === 'IDAT' ) {

			idat.push( bytes.subarray( start, end ) );

		} else if ( type === 'IEND' ) {

			break;

		}

		at = end + 4; // the chunk's CRC is not checked: the inflate's own checksum guards the texels

	}

	return header && idat.length ? { ...header, idat } : null;

}

/** Inflates a zlib stream (the IDAT chunks, in order) with the browser's decompressor. */
async function inflate( parts: Uint8Array[], expected: number ): Promise<Uint8Array | null> {

	if ( typeof DecompressionStream === 'undefined' ) return null;
	const stream = new DecompressionStream( 'deflate' );
	// Written straight in (a Blob's stream would read the bytes back through the browser's blob store).
	const writer = stream.writable.getWriter();
	const written = ( async () => {

		for ( const part of parts ) await writer.write( part as Uint8Array<ArrayBuffer> );
		await writer.close();

	} )();
	written.catch( () => undefined ); // a corrupt stream fails the reader too, which answers for it
	const out = new Uint8Array( expected );
	let filled = 0;
	const reader = stream.readable.getReader();
	try {

		for ( ;; ) {

			const { done, value } = await reader.read();
			if ( done ) break;
			if ( filled + value.length > expected ) {

				void reader.cancel().catch( () => undefined );
				return null; // more than the header says: not ours

			}

			out.set( value, filled );
			filled += value.length;

		}

		await written;

	} catch {

		return null; // a corrupt stream

	}

	return filled === expected ? out : null;

}

/**
 * Undoes the row filters in place (`raw` is the inflated stream: each row a filter byte, then the row),
 * and writes RGBA8 rows into `out` (flipped when asked).
 */
function unfilter( raw: Uint8Array, header: Header, out: Uint8Array, flipY: boolean ): boolean {

	const { width, height, depth, channels } = header;
	const bpp = channels * depth / 8; // bytes per pixel: the filters' left neighbour
	const stride = width * bpp;
	for ( let y = 0; y < height; y ++ ) {

		const rowStart = y * ( stride + 1 ) + 1;
		const filter = raw[ rowStart - 1 ];
		const prior = rowStart - stride - 1; // the row above, already unfiltered
		const hasPrior = y > 0;
		switch ( filter ) {

			case 0: break;
			case 1:
				for ( let i = bpp; i < stride; i ++ ) raw[ rowStart + i ] = ( raw[ rowStart + i ] + raw[ rowStart + i - bpp ] ) & 255;
				break;
			case 2:
				if ( hasPrior ) for ( let i = 0; i < stride; i ++ ) raw[ rowStart + i ] = ( raw[ rowStart + i ] + raw[ prior + i ] ) & 255;
				break;
			case 3:
				for ( let i = 0; i < stride; i ++ ) {

					const left = i >= bpp ? raw[ rowStart + i - bpp ] : 0, up = hasPrior ? raw[ prior + i ] : 0;
					raw[ rowStart + i ] = ( raw[ rowStart + i ] + ( ( left + up ) >> 1 ) ) & 255;

				}

				break;
			case 4:
				for ( let i = 0; i < stride; i ++ ) {

					const a = i >= bpp ? raw[ rowStart + i - bpp ] : 0;
					const b = hasPrior ? raw[ prior + i ] : 0;
					const c = i >= bpp && hasPrior ? raw[ prior + i - bpp ] : 0;
					const p = a + b - c, pa = Math.abs( p - a ), pb = Math.abs( p - b ), pc = Math.abs( p - c );
					raw[ rowStart + i ] = ( raw[ rowStart + i ] + ( pa <= pb && pa <= pc ? a : pb <= pc ? b : c ) ) & 255;

				}

				break;
			default:
				return false;

		}

		expandRow( raw, rowStart, header, out, ( flipY ? height - 1 - y : y ) * width * 4 );

	}

	return true;

}

/** One unfiltered row as RGBA8 (16-bit samples keep their high byte; grey fills RGB; no alpha is 255). */
function expandRow( raw: Uint8Array, start: number, header: Header, out: Uint8Array, at: number ): void {

	const { width, depth, channels } = header;
	const step = depth / 8; // bytes per sample; the high byte comes first
	for ( let x = 0, p = start, q = at; x < width; x ++, q += 4 ) {

		if ( channels >= 3 ) {

			out[ q ] = raw[ p ]; out[ q + 1 ] = raw[ p + step ]; out[ q + 2 ] = raw[ p + 2 * step ];
			out[ q + 3 ] = channels === 4 ? raw[ p + 3 * step ] : 255;

		} else {

			out[ q ] = out[ q + 1 ] = out[ q + 2 ] = raw[ p ];
			out[ q + 3 ] = channels === 2 ? raw[ p + step ] : 255;

		}

		p += channels * step;

	}

}

/**
 * Decodes a PNG to RGBA8 texels exactly as stored (no premultiplied alpha, no colour conversion), top
 * row first unless `flipY`; null when the file is not a PNG this decoder reads (the caller then decodes
 * it otherwise).
 */
export async function decodePng( bytes: Uint8Array, options: PngDecodeOptions = {} ): Promise<DecodedImage | null> {

	const header = readChunks( bytes );
	if ( ! header ) return null;
	const { width, height, depth, channels } = header;
	const raw = await inflate( header.idat, height * ( width * channels * depth / 8 + 1 ) );
	if ( ! raw ) return null;
	const data = new Uint8Array( width * height * 4 );
	return unfilter( raw, header, data, options.flipY ?? false ) ? { width, height, data } : null;

}
