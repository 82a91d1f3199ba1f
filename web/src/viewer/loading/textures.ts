import {
	DataTexture, LinearFilter, LinearMipmapLinearFilter, NoColorSpace, RepeatWrapping, SRGBColorSpace, Texture,
} from 'three';

import { MipChain, MipLoader } from './MipLoader.js';
import { MIP_LOD_BIAS } from './normalMips.js';

/** A map as loaded: its mip chain built on the CPU, or (where workers cannot read texels) a bitmap. */
export type MapImage = MipChain | ImageBitmap;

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

/**
 * Fetches an image and decodes it off the main thread into an ImageBitmap, flipped so row 0 is the
 * bottom (uv v up, as the capture frame) and left exactly as stored: no premultiplied alpha (the
 * normal map's alpha is gloss, not coverage) and no colour-space conversion (normal maps are data;
 * the albedo's sRGB decode happens in the GPU's sampler).
 */
export async function fetchBitmap( url: string, what: string, signal?: AbortSignal ): Promise<ImageBitmap> {

	let response: Response;
	try {

		response = await fetch( url, { signal } );

	} catch ( error ) {

		if ( ( error as Error ).name === 'AbortError' ) throw error;
		throw new MapLoadError( what, url, 'network error' );

	}

	if ( ! response.ok ) throw new MapLoadError( what, url, `HTTP ${ response.status }` );
	const blob = await response.blob();
	try {

		return await createImageBitmap( blob, { imageOrientation: 'flipY', premultiplyAlpha: 'none', colorSpaceConversion: 'none' } );

	} catch {

		throw new MapLoadError( what, url, 'not a readable image' );

	}

}

/**
 * Fetches a pair of maps (albedo and normal, drawn together) and builds their mip levels in the page's
 * map worker (normals averaged as vectors, weighted by the albedo's luminance, albedo in linear light,
 * each level a Gaussian low-pass: `normalMips.ts`; `tiles`: the maps are repeat tiles, filtered round
 * their edges); where the browser cannot do that in a worker, the maps as ImageBitmaps, whose mipmaps
 * the GPU makes.
 */
export async function fetchMaps( albedoUrl: string, normalUrl: string, tiles: boolean, signal?: AbortSignal ): Promise<[ MapImage, MapImage ]> {

	const loader = MipLoader.get();
	if ( loader ) {

		try {

			return await loader.load( albedoUrl, normalUrl, tiles, signal );

		} catch ( error ) {

			if ( ( error as Error ).name === 'AbortError' ) throw error;
			const reply = error as { error: string; which?: 'albedo' | 'normal'; unsupported?: boolean };
			if ( ! reply.unsupported ) {

				throw reply.which === 'normal'
					? new MapLoadError( 'normal map', normalUrl, reply.error )
					: new MapLoadError( 'albedo map', albedoUrl, reply.error );

			}

		}

	}

	return Promise.all( [ fetchBitmap( albedoUrl, 'albedo map', signal ), fetchBitmap( normalUrl, 'normal map', signal ) ] );

}

/**
 * A repeating, mipmapped texture of a map: sRGB for albedo, linear data for normals; trilinear, and
 * anisotropic as the viewer sets it. A mip chain is uploaded level by level as it is (no GPU mipmaps).
 * `userData.lodBias` is the LOD bias the materials sample it with: MIP_LOD_BIAS for the chain's
 * Gaussian levels (see `normalMips.ts`), 0 for the GPU's own box mipmaps. `userData.opaque` says that
 * an albedo has no transparent texel (then the materials skip their trim test: a shader that can
 * discard loses the early depth test, and a software renderer then shades every hidden fragment);
 * it is only known, and true, for a mip chain read to its last texel.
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

	const bitmap = image;
	const texture = settings( new Texture( bitmap ), kind, anisotropy, true );
	texture.userData.lodBias = 0;
	texture.userData.opaque = kind !== 'albedo' ? true : undefined;
	// The bitmap is the texture's only copy once uploaded; free it with the texture.
	texture.addEventListener( 'dispose', () => bitmap.close() );
	return texture;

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
