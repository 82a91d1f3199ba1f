// The map worker: takes a pair of maps (albedo and normal; their bytes, or URLs it fetches), decodes
// each exactly as stored (no premultiplied alpha: the normal map's alpha is gloss, and a 2D canvas would
// zero the normals where it is 0; no colour conversion) — a PNG by `pngDecode.ts`, anything else
// through a WebGL 2 texture of its own OffscreenCanvas read back — and builds the mip levels
// (`normalMips.ts`; the normal map's weighted by the albedo's luminance), all off the main thread.
// Answers `MipReply`; transfers the levels' buffers.

import { albedoMips, normalMips, type MipLevel } from './normalMips.js';
import { decodePng } from './pngDecode.js';

/** A map as the worker gets it: the file's bytes (fetched by the page), or its URL. */
export type MapSource = Blob | string;

export interface MipRequest {
	id: number;
	/** Set: cancel request `id`. */
	cancel?: boolean;
	/** The pair of maps drawn together (the albedo weighs the normal map's levels: `normalMips.ts`). */
	albedo?: MapSource;
	normal?: MapSource;
	/** The maps are repeat tiles: their levels are filtered round their edges (else clamped at them). */
	tiles?: boolean;
}

export type MipReply =
	| { id: number; albedo: MipLevel[]; normal: MipLevel[] }
	| { id: number; error: string; which?: 'albedo' | 'normal'; unsupported?: boolean };

const scope = self as unknown as {
	onmessage: ( ( event: MessageEvent<MipRequest> ) => void ) | null;
	postMessage: ( message: MipReply, transfer?: Transferable[] ) => void;
};
const pending = new Map<number, AbortController>();
let gl: WebGL2RenderingContext | null | undefined;

/** The texels of `bitmap`, RGBA, row 0 first (the bitmap's first row). */
function readTexels( bitmap: ImageBitmap ): Uint8Array | null {

	if ( gl === undefined ) gl = new OffscreenCanvas( 1, 1 ).getContext( 'webgl2', { premultipliedAlpha: false, antialias: false } );
	if ( ! gl ) return null;
	const { width, height } = bitmap;
	const texture = gl.createTexture(), framebuffer = gl.createFramebuffer();
	try {

		gl.bindTexture( gl.TEXTURE_2D, texture );
		gl.pixelStorei( gl.UNPACK_FLIP_Y_WEBGL, false );
		gl.pixelStorei( gl.UNPACK_PREMULTIPLY_ALPHA_WEBGL, false );
		gl.pixelStorei( gl.UNPACK_COLORSPACE_CONVERSION_WEBGL, gl.NONE );
		gl.texImage2D( gl.TEXTURE_2D, 0, gl.RGBA8, width, height, 0, gl.RGBA, gl.UNSIGNED_BYTE, bitmap );
		gl.bindFramebuffer( gl.FRAMEBUFFER, framebuffer );
		gl.framebufferTexture2D( gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, texture, 0 );
		if ( gl.checkFramebufferStatus( gl.FRAMEBUFFER ) !== gl.FRAMEBUFFER_COMPLETE ) return null;
		const texels = new Uint8Array( width * height * 4 );
		gl.pixelStorei( gl.PACK_ALIGNMENT, 1 );
		gl.readPixels( 0, 0, width, height, gl.RGBA, gl.UNSIGNED_BYTE, texels );
		return texels;

	} finally {

		gl.bindFramebuffer( gl.FRAMEBUFFER, null );
		gl.deleteFramebuffer( framebuffer );
		gl.deleteTexture( texture );

	}

}

/** A map's texels, row 0 its bottom row, or what went wrong. */
async function texelsOf( source: MapSource, signal: AbortSignal ): Promise<{ texels: Uint8Array; width: number; height: number } | { error: string; unsupported?: boolean }> {

	let blob: Blob;
	if ( typeof source === 'string' ) {

		let response: Response;
		try {

			response = await fetch( source, { signal } );

		} catch {

			return { error: 'network error' };

		}

		if ( ! response.ok ) return { error: `HTTP ${ response.status }` };
		blob = await response.blob();

	} else {

		blob = source;

	}

	const png = await decodePng( new Uint8Array( await blob.arrayBuffer() ), { flipY: true } );
	if ( png ) return { texels: png.data, width: png.width, height: png.height };

	let bitmap: ImageBitmap;
	try {

		bitmap = await createImageBitmap( blob, { imageOrientation: 'flipY', premultiplyAlpha: 'none', colorSpaceConversion: 'none' } );

	} catch {

		return { error: 'not a readable image' };

	}

	try {

		const texels = readTexels( bitmap );
		if ( ! texels ) return { error: 'no WebGL 2 in workers', unsupported: true };
		return { texels, width: bitmap.width, height: bitmap.height };

	} finally {

		bitmap.close();

	}

}

async function build( request: MipRequest, signal: AbortSignal ): Promise<MipReply> {

	const { id, tiles = true } = request;
	const [ albedo, normal ] = await Promise.all( [ texelsOf( request.albedo ?? '', signal ), texelsOf( request.normal ?? '', signal ) ] );
	if ( 'error' in albedo ) return { id, which: 'albedo', ...albedo };
	if ( 'error' in normal ) return { id, which: 'normal', ...normal };
	const weights = albedo.width === normal.width && albedo.height === normal.height ? albedo.texels : undefined;
	return {
		id,
		albedo: albedoMips( albedo.texels, albedo.width, albedo.height, tiles ),
		normal: normalMips( normal.texels, normal.width, normal.height, tiles, weights ),
	};

}

scope.onmessage = ( event ) => {

	const request = event.data;
	if ( request.cancel ) {

		pending.get( request.id )?.abort();
		return;

	}

	const abort = new AbortController();
	pending.set( request.id, abort );
	void build( request, abort.signal ).then( ( reply ) => {

		pending.delete( request.id );
		if ( abort.signal.aborted ) return;
		scope.postMessage( reply, 'albedo' in reply ? [ ...reply.albedo, ...reply.normal ].map( ( level ) => level.data.buffer as ArrayBuffer ) : [] );

	}, ( error: unknown ) => {

		pending.delete( request.id );
		scope.postMessage( { id: request.id, error: String( error ), unsupported: true } );

	} );

};
