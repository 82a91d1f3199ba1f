import {
	DataTexture, LinearFilter, LinearMipmapLinearFilter, NoColorSpace, RepeatWrapping, SRGBColorSpace, Texture,
} from 'three';

import { MipChain, MipLoader, type MipFailure } from './MipLoader.js';
import { MIP_LOD_BIAS } from './normalMips.js';
import { decodePng, type DecodedImage } from './pngDecode.js';

/**
 * A map as loaded: its mip chain built on the CPU, or its texels alone (a PNG decoded here), or a bitmap
 * (any other file); the last two are drawn with the GPU's own mipmaps.
 */
export type MapImage = MipChain | DecodedImage | ImageBitmap;

/** What failed while loading a map, for the page to say. */
export class MapLoadError extends Error {

	readonly url: string;

	constructor( what: string, url: string, reason: string ) {

		super( `The ${ what } could not be loaded (${ reason }).` );
		this.name = 'MapLoadError';
		this.url = url;

	}

}

export type MapKind = 'albedo' | 'normal';

/** A map's file as fetched on the page: its bytes. */
export interface MapFile {
	url: string;
	bytes: Uint8Array;
}

/** Fetches a map's file; `what` names it in the error ("albedo map"). */
export async function fetchMapFile( url: string, what: string, signal?: AbortSignal ): Promise<MapFile> {

	let response: Response;
	try {

		response = await fetch( url, { signal } );

	} catch ( error ) {

		if ( ( error as Error ).name === 'AbortError' ) throw error;
		throw new MapLoadError( what, url, 'network error' );

	}

	if ( ! response.ok ) throw new MapLoadError( what, url, `HTTP ${ response.status }` );
	try {

		// The bytes themselves (a Blob would be read back through the browser's blob store, twice).
		return { url, bytes: new Uint8Array( await response.arrayBuffer() ) };

	} catch ( error ) {

		if ( ( error as Error ).name === 'AbortError' ) throw error;
		throw new MapLoadError( what, url, 'network error' );

	}

}

/**
 * Fetches an image and decodes it off the main thread into an ImageBitmap, flipped so row 0 is the
 * bottom (uv v up, as the capture frame) and left exactly as stored: no premultiplied alpha and no
 * colour-space conversion (as `decodeMapFile` leaves a file that is not a PNG).
 */
export async function fetchBitmap( url: string, what: string, signal?: AbortSignal ): Promise<ImageBitmap> {

	const file = await fetchMapFile( url, what, signal );
	try {

		return await createImageBitmap( new Blob( [ file.bytes as Uint8Array<ArrayBuffer> ] ), { imageOrientation: 'flipY', premultiplyAlpha: 'none', colorSpaceConversion: 'none' } );

	} catch {

		throw new MapLoadError( what, url, 'not a readable image' );

	}

}

/**
 * Decodes a map's file exactly as stored, row 0 its bottom row (uv v up, as the capture frame): a PNG
 * by `pngDecode.ts` (the texels themselves: so whether an albedo is opaque, and a normal map's mean
 * gloss, are known before it is drawn); anything else into an ImageBitmap, decoded off the main thread,
 * flipped, with no premultiplied alpha (the normal map's alpha is gloss, not coverage) and no
 * colour-space conversion (normal maps are data; the albedo's sRGB decode happens in the GPU's sampler).
 */
export async function decodeMapFile( file: MapFile, what: string ): Promise<DecodedImage | ImageBitmap> {

	const png = decodePng( file.bytes, { flipY: true } );
	if ( png ) return png;
	try {

		return await createImageBitmap( new Blob( [ file.bytes as Uint8Array<ArrayBuffer> ] ), { imageOrientation: 'flipY', premultiplyAlpha: 'none', colorSpaceConversion: 'none' } );

	} catch {

		throw new MapLoadError( what, file.url, 'not a readable image' );

	}

}

/** The MapLoadError for a worker's failure with the pair `albedoUrl`, `normalUrl`; null when it is `unsupported`. */
function workerError( error: unknown, albedoUrl: string, normalUrl: string ): Error | null {

	if ( ( error as Error ).name === 'AbortError' ) return error as Error;
	const failure = error as MipFailure;
	if ( failure.unsupported ) return null;
	return failure.which === 'normal'
		? new MapLoadError( 'normal map', normalUrl, failure.error )
		: new MapLoadError( 'albedo map', albedoUrl, failure.error );

}

/** Fetches and decodes both maps on the page (where the worker cannot). */
async function onThePage( albedoUrl: string, normalUrl: string, signal?: AbortSignal ): Promise<[ MapImage, MapImage ]> {

	const [ albedo, normal ] = await Promise.all( [ fetchMapFile( albedoUrl, 'albedo map', signal ), fetchMapFile( normalUrl, 'normal map', signal ) ] );
	return Promise.all( [ decodeMapFile( albedo, 'albedo map' ), decodeMapFile( normal, 'normal map' ) ] );

}

/**
 * A pair of maps (albedo and normal, drawn together) as stored, for a first frame with the GPU's own
 * mipmaps: fetched and decoded in the page's map worker (PNGs: their texels, so whether the albedo is
 * opaque and the gloss's mean are known), which keeps them for `buildMipChains`; on the page where the
 * worker cannot (no workers; a file that is not a PNG).
 */
export async function loadMapPair( albedoUrl: string, normalUrl: string, signal?: AbortSignal ): Promise<[ MapImage, MapImage ]> {

	const loader = MipLoader.get();
	if ( loader ) {

		try {

			return await loader.decode( albedoUrl, normalUrl, signal );

		} catch ( error ) {

			const failure = workerError( error, albedoUrl, normalUrl );
			if ( failure ) throw failure;

		}

	}

	return onThePage( albedoUrl, normalUrl, signal );

}

/**
 * Builds the mip chains of a pair of maps (albedo and normal, drawn together) in the page's map worker
 * (normals averaged as vectors, weighted by the albedo's luminance, albedo in linear light, each level a
 * Gaussian low-pass: `normalMips.ts`; `tiles`: the maps are repeat tiles, filtered round their edges);
 * where the browser cannot do that in a worker, the maps decoded on the page, whose mipmaps the GPU makes.
 * `release`: the files `loadMapPair` had the worker read that are not these (a smaller level's), which it drops.
 */
export async function buildMipChains(
	albedoUrl: string, normalUrl: string, tiles: boolean, signal?: AbortSignal, release: string[] = [],
): Promise<[ MapImage, MapImage ]> {

	const loader = MipLoader.get();
	if ( loader ) {

		try {

			return await loader.load( albedoUrl, normalUrl, tiles, signal, release );

		} catch ( error ) {

			const failure = workerError( error, albedoUrl, normalUrl );
			if ( failure ) throw failure;

		}

	}

	return onThePage( albedoUrl, normalUrl, signal );

}

/**
 * A repeating, mipmapped texture of a map: sRGB for albedo, linear data for normals; trilinear, and
 * anisotropic as the viewer sets it. A mip chain is uploaded level by level as it is (no GPU mipmaps);
 * texels alone or a bitmap get the GPU's own mipmaps (2 × 2 boxes: quick, for a first frame; the far
 * view's filtering is the chain's).
 * `userData.lodBias` is the LOD bias the materials sample it with: MIP_LOD_BIAS for the chain's
 * Gaussian levels (see `normalMips.ts`), 0 for the GPU's own box mipmaps. `userData.opaque` says that
 * an albedo has no transparent texel (then the materials skip their trim test: a shader that can
 * discard loses the early depth test, and a software renderer then shades every hidden fragment);
 * it is known, and true, only where the texels were read to the last (a chain or a decoded PNG).
 * `userData.meanAlpha` is the mean of the alpha channel (a normal map's gloss) where the texels are at hand.
 */
export function mapTexture( image: MapImage, kind: MapKind, anisotropy = 1 ): Texture {

	if ( image instanceof MipChain ) {

		const [ first ] = image.levels;
		const texture = new DataTexture( first.data, first.width, first.height );
		texture.mipmaps = image.levels.map( ( level ) => ( { data: level.data, width: level.width, height: level.height } ) ) as unknown as typeof texture.mipmaps;
		texture.userData.lodBias = MIP_LOD_BIAS;
		texture.userData.opaque = kind !== 'albedo' || allOpaque( first.data );
		return settings( texture, kind, anisotropy, false );

	}

	if ( isDecoded( image ) ) {

		const texture = new DataTexture( image.data, image.width, image.height );
		texture.userData.lodBias = 0;
		texture.userData.opaque = kind !== 'albedo' || allOpaque( image.data );
		texture.userData.meanAlpha = meanAlphaOf( image.data );
		return settings( texture, kind, anisotropy, true );

	}

	const bitmap = image;
	const texture = settings( new Texture( bitmap ), kind, anisotropy, true );
	texture.userData.lodBias = 0;
	texture.userData.opaque = kind !== 'albedo' ? true : undefined;
	// The bitmap is the texture's only copy once uploaded; free it with the texture.
	texture.addEventListener( 'dispose', () => bitmap.close() );
	return texture;

}

function isDecoded( image: MapImage ): image is DecodedImage {

	return ( image as DecodedImage ).data instanceof Uint8Array;

}

/** The mean alpha of RGBA8 data, 0…1. */
function meanAlphaOf( rgba: Uint8Array ): number {

	let sum = 0;
	for ( let i = 3; i < rgba.length; i += 4 ) sum += rgba[ i ];
	return sum / ( Math.max( 1, rgba.length / 4 ) * 255 );

}

/** Whether every texel of RGBA8 data has full alpha. */
export function allOpaque( rgba: ArrayLike<number> ): boolean {

	for ( let i = 3; i < rgba.length; i += 4 ) if ( rgba[ i ] !== 255 ) return false;
	return true;

}

function settings<T extends Texture>( texture: T, kind: MapKind, anisotropy: number, generateMipmaps: boolean ): T {

	texture.name = kind;
	texture.flipY = false; // done while decoding
	texture.premultiplyAlpha = false;
	texture.colorSpace = kind === 'albedo' ? SRGBColorSpace : NoColorSpace;
	texture.wrapS = texture.wrapT = RepeatWrapping;
	texture.magFilter = LinearFilter;
	texture.minFilter = LinearMipmapLinearFilter;
	texture.generateMipmaps = generateMipmaps;
	texture.anisotropy = anisotropy;
	texture.needsUpdate = true;
	return texture;

}
