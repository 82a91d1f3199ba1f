// The map worker: fetches a map, decodes it exactly as stored (no premultiplied alpha: the normal
// map's alpha is gloss, and a 2D canvas would zero the normals where it is 0; no colour conversion),
// reads its texels back through a WebGL 2 texture of its own OffscreenCanvas, and builds the mip levels
// (`normalMips.ts`) — all off the main thread. Answers `MipReply`; transfers the levels' buffers.

import { albedoMips, normalMips, type MipLevel } from './normalMips.js';

export interface MipRequest {
	id: number;
	/** Set: cancel request `id`. */
	cancel?: boolean;
	url?: string;
	kind?: 'albedo' | 'normal';
	/** The map is a repeat tile: its levels are filtered round its edges (else clamped at them). */
	tiles?: boolean;
}

export type MipReply =
	| { id: number; levels: MipLevel[] }
	| { id: number; error: string; unsupported?: boolean };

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

async function build( request: MipRequest, signal: AbortSignal ): Promise<MipReply> {

	const { id, url = '', kind = 'albedo', tiles = true } = request;
	let response: Response;
	try {

		response = await fetch( url, { signal } );

	} catch {

		return { id, error: 'network error' };

	}

	if ( ! response.ok ) return { id, error: `HTTP ${ response.status }` };
	let bitmap: ImageBitmap;
	try {

		bitmap = await createImageBitmap( await response.blob(), { imageOrientation: 'flipY', premultiplyAlpha: 'none', colorSpaceConversion: 'none' } );

	} catch {

		return { id, error: 'not a readable image' };

	}

	try {

		const texels = readTexels( bitmap );
		if ( ! texels ) return { id, error: 'no WebGL 2 in workers', unsupported: true };
		const build = kind === 'normal' ? normalMips : albedoMips;
		return { id, levels: build( texels, bitmap.width, bitmap.height, tiles ) };

	} finally {

		bitmap.close();

	}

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
		scope.postMessage( reply, 'levels' in reply ? reply.levels.map( ( level ) => level.data.buffer as ArrayBuffer ) : [] );

	}, ( error: unknown ) => {

		pending.delete( request.id );
		scope.postMessage( { id: request.id, error: String( error ), unsupported: true } );

	} );

};
