// Mip levels of the viewer's maps, built on the CPU from what the texels mean (not from their bytes):
// normals averaged as vectors, albedo in linear light, gloss as it is. Pure functions over typed
// arrays (RGBA, 8 bits, row 0 first), so they run in a worker (`mipWorker.ts`) and in unit tests.
//
// Normal levels. Each texel of level 0 is decoded to a unit vector n = 2 v − 1 (renormalised: the
// 8-bit encoding is off by up to ~0.007 in length), and each coarser texel holds the mean of the
// unit normals under it, in float, from level 0 down (no rounding between levels). The mean is
// stored un-normalised, encoded as (n̄ + 1) / 2: its direction is the mean normal's, and its length
// |n̄| ≤ 1 is what is left of the normals' spread — Toksvig's 1 − |n̄| ≈ σ²/2 of the slopes, which
// the shaders turn into a wider highlight and added roughness (`shading/normalVariance.ts`), and
// the factor by which the mean of max(n·L, 0) falls short of the mean normal's own n̂·L. Because
// the GPU's trilinear and anisotropic taps also average the stored vectors linearly, a sample between
// texels and levels keeps that meaning. Gloss (alpha) is averaged as a plain value.
//
// Albedo levels. sRGB is decoded to linear light, averaged, and encoded again (the GPU's own mip
// generation for sRGB textures is not specified to do that), alpha (the mask) averaged as it is.
//
// Sizes follow OpenGL: level k is max(1, ⌊w / 2^k⌋) × max(1, ⌊h / 2^k⌋), down to 1 × 1. Where a side is
// odd, a texel of the next level covers 2 + 1/⌊w/2⌋… source texels: every level is the exact area
// average (box) of the one above, with fractional weights at the edges of each footprint.

/** One level: RGBA, 8 bits per channel, rows first, row 0 first. */
export interface MipLevel {
	width: number;
	height: number;
	data: Uint8Array;
}

/** The size of every level from `width` × `height` down to 1 × 1, as OpenGL counts them. */
export function mipSizes( width: number, height: number ): [ number, number ][] {

	const sizes: [ number, number ][] = [ [ width, height ] ];
	let w = width, h = height;
	while ( w > 1 || h > 1 ) {

		w = Math.max( 1, Math.floor( w / 2 ) );
		h = Math.max( 1, Math.floor( h / 2 ) );
		sizes.push( [ w, h ] );

	}

	return sizes;

}

/** The taps of an area-average from `source` samples to `target`: start index, count, weights per target. */
interface Taps {
	start: Int32Array;
	count: Int32Array;
	weights: Float32Array;
	/** The most taps any target sample takes (weights are laid out `span` per target). */
	span: number;
}

function boxTaps( source: number, target: number ): Taps {

	const ratio = source / target;
	const span = Math.ceil( ratio ) + 1;
	const start = new Int32Array( target ), count = new Int32Array( target ), weights = new Float32Array( target * span );
	for ( let i = 0; i < target; i ++ ) {

		const from = i * ratio, to = Math.min( ( i + 1 ) * ratio, source );
		const first = Math.floor( from ), last = Math.min( Math.ceil( to ), source );
		start[ i ] = first;
		count[ i ] = last - first;
		for ( let j = first; j < last; j ++ ) weights[ i * span + j - first ] = ( Math.min( to, j + 1 ) - Math.max( from, j ) ) / ratio;

	}

	return { start, count, weights, span };

}

/**
 * Area-averages a 4-channel float image to `tw` × `th`: rows first, then columns. Returns a new array.
 */
export function boxResample( source: Float32Array, width: number, height: number, tw: number, th: number ): Float32Array {

	const across = boxTaps( width, tw ), down = boxTaps( height, th );
	const rows = new Float32Array( tw * height * 4 );
	for ( let y = 0; y < height; y ++ ) {

		const inRow = y * width * 4, outRow = y * tw * 4;
		for ( let x = 0; x < tw; x ++ ) {

			let r = 0, g = 0, b = 0, a = 0;
			const first = across.start[ x ], n = across.count[ x ], w0 = x * across.span;
			for ( let k = 0; k < n; k ++ ) {

				const w = across.weights[ w0 + k ], p = inRow + ( first + k ) * 4;
				r += w * source[ p ]; g += w * source[ p + 1 ]; b += w * source[ p + 2 ]; a += w * source[ p + 3 ];

			}

			const q = outRow + x * 4;
			rows[ q ] = r; rows[ q + 1 ] = g; rows[ q + 2 ] = b; rows[ q + 3 ] = a;

		}

	}

	const out = new Float32Array( tw * th * 4 );
	const stride = tw * 4;
	for ( let y = 0; y < th; y ++ ) {

		const first = down.start[ y ], n = down.count[ y ], w0 = y * down.span, outRow = y * stride;
		for ( let k = 0; k < n; k ++ ) {

			const w = down.weights[ w0 + k ], inRow = ( first + k ) * stride;
			for ( let i = 0; i < stride; i ++ ) out[ outRow + i ] += w * rows[ inRow + i ];

		}

	}

	return out;

}

/** Every level from the float image `level0` (4 channels) down, each encoded by `encode`. */
function pyramid(
	first: Uint8Array, level0: Float32Array, width: number, height: number,
	encode: ( values: Float32Array, out: Uint8Array ) => void,
): MipLevel[] {

	const sizes = mipSizes( width, height );
	const levels: MipLevel[] = [ { width, height, data: first } ];
	let values = level0, w = width, h = height;
	for ( let k = 1; k < sizes.length; k ++ ) {

		const [ tw, th ] = sizes[ k ];
		values = boxResample( values, w, h, tw, th );
		w = tw;
		h = th;
		const data = new Uint8Array( tw * th * 4 );
		encode( values, data );
		levels.push( { width: tw, height: th, data } );

	}

	return levels;

}

const toByte = ( value: number ): number => Math.min( 255, Math.max( 0, Math.round( value * 255 ) ) );

/**
 * Mip levels of a web normal map (RGB = (n + 1) / 2, A = gloss): level 0 is `rgba` itself; each
 * coarser level holds the mean unit normal under each texel, un-normalised, and the mean gloss.
 */
export function normalMips( rgba: Uint8Array, width: number, height: number ): MipLevel[] {

	const count = width * height;
	const vectors = new Float32Array( count * 4 );
	for ( let i = 0; i < count * 4; i += 4 ) {

		const x = rgba[ i ] / 127.5 - 1, y = rgba[ i + 1 ] / 127.5 - 1, z = rgba[ i + 2 ] / 127.5 - 1;
		const length = Math.hypot( x, y, z );
		const s = length > 1e-6 ? 1 / length : 0;
		vectors[ i ] = x * s; vectors[ i + 1 ] = y * s; vectors[ i + 2 ] = z * s; vectors[ i + 3 ] = rgba[ i + 3 ] / 255;

	}

	return pyramid( rgba, vectors, width, height, ( values, out ) => {

		for ( let i = 0; i < values.length; i += 4 ) {

			out[ i ] = toByte( ( values[ i ] + 1 ) * 0.5 );
			out[ i + 1 ] = toByte( ( values[ i + 1 ] + 1 ) * 0.5 );
			out[ i + 2 ] = toByte( ( values[ i + 2 ] + 1 ) * 0.5 );
			out[ i + 3 ] = toByte( values[ i + 3 ] );

		}

	} );

}

/** sRGB (0…1) → linear light. */
export function srgbToLinear( c: number ): number {

	return c <= 0.04045 ? c / 12.92 : Math.pow( ( c + 0.055 ) / 1.055, 2.4 );

}

/** Linear light (0…1) → sRGB. */
export function linearToSrgb( c: number ): number {

	return c <= 0.0031308 ? 12.92 * c : 1.055 * Math.pow( c, 1 / 2.4 ) - 0.055;

}

const SRGB_TO_LINEAR = Float32Array.from( { length: 256 }, ( _, v ) => srgbToLinear( v / 255 ) );

/** Mip levels of an sRGB albedo map (alpha: the mask): colour averaged in linear light. */
export function albedoMips( rgba: Uint8Array, width: number, height: number ): MipLevel[] {

	const linear = new Float32Array( width * height * 4 );
	for ( let i = 0; i < linear.length; i += 4 ) {

		linear[ i ] = SRGB_TO_LINEAR[ rgba[ i ] ];
		linear[ i + 1 ] = SRGB_TO_LINEAR[ rgba[ i + 1 ] ];
		linear[ i + 2 ] = SRGB_TO_LINEAR[ rgba[ i + 2 ] ];
		linear[ i + 3 ] = rgba[ i + 3 ] / 255;

	}

	return pyramid( rgba, linear, width, height, ( values, out ) => {

		for ( let i = 0; i < values.length; i += 4 ) {

			out[ i ] = toByte( linearToSrgb( values[ i ] ) );
			out[ i + 1 ] = toByte( linearToSrgb( values[ i + 1 ] ) );
			out[ i + 2 ] = toByte( linearToSrgb( values[ i + 2 ] ) );
			out[ i + 3 ] = toByte( values[ i + 3 ] );

		}

	} );

}
