// Mip levels of the viewer's maps, built on the CPU from what the texels mean (not from their bytes):
// normals averaged as vectors, albedo in linear light, gloss as it is. Pure functions over typed
// arrays (RGBA, 8 bits, row 0 first), so they run in a worker (`mipWorker.ts`) and in unit tests.
//
// Normal levels. Each texel of level 0 is decoded to a unit vector n = 2 v − 1 (renormalised: the
// 8-bit encoding is off by up to ~0.007 in length), and each coarser texel holds a weighted mean of
// the unit normals around it (the low-pass below), in float (no rounding between levels). The mean is
// stored un-normalised, encoded as (n̄ + 1) / 2: its direction is the mean normal's, and its length
// |n̄| ≤ 1 is what is left of the normals' spread — Toksvig's 1 − |n̄| ≈ σ²/2 of the slopes, which
// the shaders turn into a wider highlight and added roughness (`shading/normalVariance.ts`), and
// the factor by which the mean of max(n·L, 0) falls short of the mean normal's own n̂·L. Because
// the GPU's trilinear and anisotropic taps also average the stored vectors linearly, a sample between
// texels and levels keeps that meaning. Given the albedo drawn with it, each normal is also weighted by
// the albedo's luminance (see `normalMips`). Gloss (alpha) is averaged as a plain value.
//
// Albedo levels. sRGB is decoded to linear light, averaged with the same weights, and encoded again (the GPU's own mip
// generation for sRGB textures is not specified to do that), alpha (the mask) averaged as it is.
//
// The low-pass. A 2 × 2 box is a poor one: at the coarser level's Nyquist frequency it still passes
// 0.64 of the contrast, which the level's texels can only hold as aliases — moiré that trilinear
// sampling then shows where a good pixel filter (a pixel's box ⊗ a Gaussian of σ = 0.5 px, variance
// 1/12 + 1/4 = 1/3 px²) keeps 0.18. So each level is instead a Gaussian of the map, positive weights
// only (an averaged normal stays a convex combination of unit normals: its shortening still measures
// their spread), centred on the level's texels and sampled there — as high-quality mip generators do
// (NVIDIA Texture Tools' Kaiser filter) — in linear light, wrapping round the edges of a repeat tile
// (it tiles) and clamped at those of a whole capture (it does not).
//
// Its width. Level k's Gaussian has σ = MIP_SIGMA = 1/√2 of the level's own texels (2^k map texels),
// and the materials sample every map with a LOD bias of MIP_LOD_BIAS = −0.5 (`mapLodBias` in
// `shading/`). Then a pixel of 2^(k + 0.5) map texels — the middle of the range where level k carries
// the most weight — is drawn from level k alone, through its bilinear tent (variance 1/6 of a level
// texel²): 1/2 + 1/6 = 2/3 level texel² = 1/3 of that pixel², the reference filter's variance; between
// such sizes trilinear blends two levels that each fit their own. And because the level's texels are
// then 1/√2 of a pixel, and its Gaussian leaves only exp(−π²/4) = 0.085 of the contrast at the level's
// Nyquist frequency, what the level cannot hold is filtered out before it is sampled. (A Gaussian of
// the plain 0.41 texel that fits a pixel of exactly 2^k texels leaves 0.44 there: it aliases.)
//
// Each level is filtered from the map two levels finer (from the map itself for levels 1 and 2), by
// the Gaussian whose variance adds to what that level has (σ² = σ_k² − σ_j²): two levels up, that
// level's own aliases are far above the new level's band, and it is 16 × cheaper than the map itself.
//
// Sizes follow OpenGL: level k is max(1, ⌊w / 2^k⌋) × max(1, ⌊h / 2^k⌋), down to 1 × 1; a level texel's
// centre is where the GPU samples it (i + 0.5 of the level's texels, in normalised coordinates), also
// where a side is odd.

/** The Gaussian of level k, in level-k texels (see the header). */
export const MIP_SIGMA = Math.SQRT1_2;

/** The LOD bias the levels are made for (every material samples them with it). */
export const MIP_LOD_BIAS = - 0.5;

/** Taps out to this many σ (the weights are renormalised: 1 % of the peak is left out). */
const RADIUS_SIGMAS = 3;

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

/** The taps of a resampling from `source` samples to `target`: source indices and weights, `span` per target. */
interface Taps {
	index: Int32Array;
	weights: Float32Array;
	span: number;
}

/**
 * A Gaussian of `sigma` source samples centred on each target sample ((i + 0.5) · source / target in
 * the source's coordinates, whose samples are at j + 0.5), normalised, indices wrapped or clamped.
 */
function gaussianTaps( source: number, target: number, sigma: number, wrap: boolean ): Taps {

	const ratio = source / target;
	const reach = sigma > 1e-6 ? RADIUS_SIGMAS * sigma : 0;
	const span = Math.ceil( 2 * reach ) + 2;
	const index = new Int32Array( target * span ), weights = new Float32Array( target * span );
	for ( let i = 0; i < target; i ++ ) {

		const centre = ( i + 0.5 ) * ratio;
		const first = Math.ceil( centre - 0.5 - reach ), last = Math.max( first, Math.floor( centre - 0.5 + reach ) );
		let sum = 0;
		for ( let j = first, t = i * span; j <= last; j ++, t ++ ) {

			const d = sigma > 1e-6 ? ( j + 0.5 - centre ) / sigma : 0;
			const w = Math.exp( - 0.5 * d * d );
			index[ t ] = wrap ? ( ( j % source ) + source ) % source : Math.min( source - 1, Math.max( 0, j ) );
			weights[ t ] = w;
			sum += w;

		}

		for ( let t = i * span; t < i * span + last - first + 1; t ++ ) weights[ t ] /= sum;

	}

	return { index, weights, span };

}

/**
 * Resamples a float image of `channels` channels (4 unless told) to `tw` × `th` through a separable
 * Gaussian of `sigmaX` × `sigmaY` source texels (rows first, then columns), wrapping round its edges or
 * clamped. Returns a new array.
 */
export function gaussianResample(
	source: Float32Array, width: number, height: number, tw: number, th: number,
	sigmaX: number, sigmaY: number, wrap: boolean, channels = 4,
): Float32Array {

	const across = gaussianTaps( width, tw, sigmaX, wrap ), down = gaussianTaps( height, th, sigmaY, wrap );
	const rows = new Float32Array( tw * height * channels );
	for ( let y = 0; y < height; y ++ ) {

		const inRow = y * width * channels, outRow = y * tw * channels;
		for ( let x = 0; x < tw; x ++ ) {

			const q = outRow + x * channels;
			if ( channels === 4 ) {

				let r = 0, g = 0, b = 0, a = 0;
				for ( let t = x * across.span, end = t + across.span; t < end; t ++ ) {

					const w = across.weights[ t ];
					if ( w === 0 ) continue;
					const p = inRow + across.index[ t ] * 4;
					r += w * source[ p ]; g += w * source[ p + 1 ]; b += w * source[ p + 2 ]; a += w * source[ p + 3 ];

				}

				rows[ q ] = r; rows[ q + 1 ] = g; rows[ q + 2 ] = b; rows[ q + 3 ] = a;

			} else {

				for ( let t = x * across.span, end = t + across.span; t < end; t ++ ) {

					const w = across.weights[ t ], p = inRow + across.index[ t ] * channels;
					for ( let c = 0; c < channels; c ++ ) rows[ q + c ] += w * source[ p + c ];

				}

			}

		}

	}

	const out = new Float32Array( tw * th * channels );
	const stride = tw * channels;
	for ( let y = 0; y < th; y ++ ) {

		const outRow = y * stride;
		for ( let t = y * down.span, end = t + down.span; t < end; t ++ ) {

			const w = down.weights[ t ];
			if ( w === 0 ) continue;
			const inRow = down.index[ t ] * stride;
			for ( let i = 0; i < stride; i ++ ) out[ outRow + i ] += w * rows[ inRow + i ];

		}

	}

	return out;

}

/** The Gaussian to add, in source texels, to go from a level with σ `had` (its own texels) to one `ratio` × coarser. */
function addedSigma( ratio: number, had: number ): number {

	return Math.sqrt( Math.max( 0, ( MIP_SIGMA * ratio ) ** 2 - had * had ) );

}

/** Every level below the float image `level0` (`channels` channels), as floats: level 1 first. */
function floatLevels( level0: Float32Array, width: number, height: number, wrap: boolean, channels = 4 ): Float32Array[] {

	const sizes = mipSizes( width, height );
	const values: Float32Array[] = [ level0 ];
	for ( let k = 1; k < sizes.length; k ++ ) {

		const j = Math.max( 0, k - 2 );
		const [ sw, sh ] = sizes[ j ], [ tw, th ] = sizes[ k ];
		// Level 0 is the map (no Gaussian yet); a level whose side stopped at 1 texel has all of it.
		const had = j === 0 ? 0 : MIP_SIGMA;
		values.push( gaussianResample( values[ j ], sw, sh, tw, th, addedSigma( sw / tw, had ), addedSigma( sh / th, had ), wrap, channels ) );

	}

	return values.slice( 1 );

}

/** Every level from the float image `level0` (4 channels) down, each encoded by `encode`. */
function pyramid(
	first: Uint8Array, level0: Float32Array, width: number, height: number, wrap: boolean,
	encode: ( values: Float32Array, out: Uint8Array, k: number ) => void,
): MipLevel[] {

	const levels: MipLevel[] = [ { width, height, data: first } ];
	floatLevels( level0, width, height, wrap ).forEach( ( values, index ) => {

		const [ tw, th ] = mipSizes( width, height )[ index + 1 ];
		const data = new Uint8Array( tw * th * 4 );
		encode( values, data, index + 1 );
		levels.push( { width: tw, height: th, data } );

	} );

	return levels;

}

const toByte = ( value: number ): number => Math.min( 255, Math.max( 0, Math.round( value * 255 ) ) );

/** Weights of the normals where the albedo is black: its luminance floor (the plain mean there). */
const DARKEST = 1e-3;

/**
 * Mip levels of a web normal map (RGB = (n + 1) / 2, A = gloss): level 0 is `rgba` itself; each
 * coarser level holds the weighted mean unit normal around each texel, un-normalised, and the mean
 * gloss. `tiles`: the map is a repeat tile (filtered round its edges), else clamped at them.
 *
 * `albedo` (sRGB, the same size, drawn with it): each normal is also weighted by the albedo's linear
 * luminance Y there, n̄ = Σ w Y n / Σ w Y. The diffuse light of the texels under a pixel is
 * Σ w ρ max(n·L, 0) ≈ (Σ w ρ n)·L, not (Σ w ρ)(Σ w n)·L: where the albedo and the relief go together
 * (a twill's pale floats are its raised yarns) the product of the two filtered maps is off by their
 * covariance. With the normal weighted by Y, ρ̄ n̄·L = (Σ w ρ n)·L wherever the albedo's chroma is
 * the same under the pixel — at no cost to the shaders (no extra texture, no extra read). The weights
 * are positive, so n̄ is still a convex combination of unit normals and its length still their
 * (weighted) spread.
 */
export function normalMips( rgba: Uint8Array, width: number, height: number, tiles = true, albedo?: Uint8Array ): MipLevel[] {

	const count = width * height;
	const weighted = albedo !== undefined && albedo.length === rgba.length;
	const vectors = new Float32Array( count * 4 );
	const gloss = weighted ? new Float32Array( count ) : null;
	for ( let i = 0; i < count * 4; i += 4 ) {

		const x = rgba[ i ] / 127.5 - 1, y = rgba[ i + 1 ] / 127.5 - 1, z = rgba[ i + 2 ] / 127.5 - 1;
		const length = Math.hypot( x, y, z );
		let s = length > 1e-6 ? 1 / length : 0;
		if ( gloss && albedo ) {

			const weight = DARKEST + 0.2126 * SRGB_TO_LINEAR[ albedo[ i ] ] + 0.7152 * SRGB_TO_LINEAR[ albedo[ i + 1 ] ] + 0.0722 * SRGB_TO_LINEAR[ albedo[ i + 2 ] ];
			s *= weight;
			vectors[ i + 3 ] = weight;
			gloss[ i / 4 ] = rgba[ i + 3 ] / 255;

		} else {

			vectors[ i + 3 ] = rgba[ i + 3 ] / 255;

		}

		vectors[ i ] = x * s; vectors[ i + 1 ] = y * s; vectors[ i + 2 ] = z * s;

	}

	const glossLevels = gloss ? floatLevels( gloss, width, height, tiles, 1 ) : null;
	return pyramid( rgba, vectors, width, height, tiles, ( values, out, k ) => {

		const glossLevel = glossLevels?.[ k - 1 ];
		for ( let i = 0; i < values.length; i += 4 ) {

			const s = glossLevel ? 1 / values[ i + 3 ] : 1;
			out[ i ] = toByte( ( values[ i ] * s + 1 ) * 0.5 );
			out[ i + 1 ] = toByte( ( values[ i + 1 ] * s + 1 ) * 0.5 );
			out[ i + 2 ] = toByte( ( values[ i + 2 ] * s + 1 ) * 0.5 );
			out[ i + 3 ] = toByte( glossLevel ? glossLevel[ i / 4 ] : values[ i + 3 ] );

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

/** Mip levels of an sRGB albedo map (alpha: the mask): colour averaged in linear light; `tiles` as for `normalMips`. */
export function albedoMips( rgba: Uint8Array, width: number, height: number, tiles = true ): MipLevel[] {

	const linear = new Float32Array( width * height * 4 );
	for ( let i = 0; i < linear.length; i += 4 ) {

		linear[ i ] = SRGB_TO_LINEAR[ rgba[ i ] ];
		linear[ i + 1 ] = SRGB_TO_LINEAR[ rgba[ i + 1 ] ];
		linear[ i + 2 ] = SRGB_TO_LINEAR[ rgba[ i + 2 ] ];
		linear[ i + 3 ] = rgba[ i + 3 ] / 255;

	}

	return pyramid( rgba, linear, width, height, tiles, ( values, out ) => {

		for ( let i = 0; i < values.length; i += 4 ) {

			out[ i ] = toByte( linearToSrgb( values[ i ] ) );
			out[ i + 1 ] = toByte( linearToSrgb( values[ i + 1 ] ) );
			out[ i + 2 ] = toByte( linearToSrgb( values[ i + 2 ] ) );
			out[ i + 3 ] = toByte( values[ i + 3 ] );

		}

	} );

}
