// The map worker: fetches a pair of maps (albedo and normal), decodes each exactly as stored (no
// premultiplied alpha: the normal map's alpha is gloss, and a 2D canvas would zero the normals where it
// is 0; no colour conversion) — a PNG by `pngDecode.ts`, anything else through a WebGL 2 texture of its
// own OffscreenCanvas read back — and builds their mip levels (`normalMips.ts`; the normal map's
// weighted by the albedo's luminance), all off the main thread. Answers `MipReply`.
//
// Two requests. 'decode': the two maps' texels as stored (a PNG only: no GPU context on the way), for
// the viewer's first frame; the worker keeps them, so that 'chains' for the same files does not fetch
// and decode them again. 'chains': the mip levels (their buffers transferred).

import { albedoMips, normalMips, type MipLevel } from './normalMips.js';
import { decodePng, type DecodedImage } from './pngDecode.js';

export interface MipRequest {
	id: number;
	/** 'decode': the texels, PNG only; 'chains': the mip chains; 'cancel': stop request `id`. */
	kind: 'decode' | 'chains' | 'cancel';
	/** The pair of maps drawn together (the albedo weighs the normal map's levels: `normalMips.ts`). */
	albedoUrl?: string;
	normalUrl?: string;
	/** The maps are repeat tiles: their levels are filtered round their edges (else clamped at them). */
	tiles?: boolean;
	/** 'chains': files a 'decode' read that are no longer needed (a smaller level of the same maps). */
	release?: string[];
}

/** When a file the worker fetched was requested and its last byte received (ms since the epoch), and its size. */
export interface FileTiming {
	url: string;
	requested: number;
	received: number;
	bytes: number;
}

export type MipReply =
	| { id: number; albedo: MipLevel[]; normal: MipLevel[]; files: FileTiming[] }
	| { id: number; decoded: [ DecodedImage, DecodedImage ]; files: FileTiming[] }
	| { id: number; error: string; which?: 'albedo' | 'normal'; unsupported?: boolean };

type Texels = DecodedImage | { error: string; unsupported?: boolean };

const scope = self as unknown as {
	onmessage: ( ( event: MessageEvent<MipRequest> ) => void ) | null;
	postMessage: ( message: MipReply, transfer?: Transferable[] ) => void;
};
const pending = new Map<number, AbortController>();
/** The files fetched since the last reply (for the page's measurements: the worker's fetches are not in its timeline). */
let fetched: FileTiming[] = [];
/** Texels decoded for 'decode', by URL, until a 'chains' request for them takes them. */
const kept = new Map<string, Promise<Texels>>();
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

/** A map's texels, row 0 its bottom row, or what went wrong; `pngOnly`: a file that is not a PNG is 'unsupported'. */
async function texelsOf( url: string, signal: AbortSignal, pngOnly: boolean ): Promise<Texels> {

	let bytes: Uint8Array;
	try {

		const requested = performance.timeOrigin + performance.now();
		const response = await fetch( url, { signal } );
		if ( ! response.ok ) return { error: `HTTP ${ response.status }` };
		bytes = new Uint8Array( await response.arrayBuffer() );
		fetched.push( { url, requested, received: performance.timeOrigin + performance.now(), bytes: bytes.length } );

	} catch {

		return { error: 'network error' };

	}

	const png = decodePng( bytes, { flipY: true } );
	if ( png ) return png;
	if ( pngOnly ) return { error: 'not a PNG', unsupported: true };

	let bitmap: ImageBitmap;
	try {

		bitmap = await createImageBitmap( new Blob( [ bytes as Uint8Array<ArrayBuffer> ] ), { imageOrientation: 'flipY', premultiplyAlpha: 'none', colorSpaceConversion: 'none' } );

	} catch {

		return { error: 'not a readable image' };

	}

	try {

		const texels = readTexels( bitmap );
		if ( ! texels ) return { error: 'no WebGL 2 in workers', unsupported: true };
		return { data: texels, width: bitmap.width, height: bitmap.height };

	} finally {

		bitmap.close();

	}

}

/** The texels 'decode' kept for `url` (taken: once), else fetched and decoded now. */
function takeTexels( url: string, signal: AbortSignal ): Promise<Texels> {

	const known = kept.get( url );
	kept.delete( url );
	return known ?? texelsOf( url, signal, false );

}

function takeFetched(): FileTiming[] {

	const files = fetched;
	fetched = [];
	return files;

}

async function decode( request: MipRequest, signal: AbortSignal ): Promise<MipReply> {

	const { id, albedoUrl = '', normalUrl = '' } = request;
	// Kept whatever becomes of this request (a 'chains' request may follow it), unless it fails.
	const pair = [ albedoUrl, normalUrl ].map( ( url ) => {

		const texels = texelsOf( url, signal, true );
		kept.set( url, texels );
		return texels;

	} );
	const [ albedo, normal ] = await Promise.all( pair );
	if ( 'error' in albedo || 'error' in normal ) {

		kept.delete( albedoUrl );
		kept.delete( normalUrl );
		return 'error' in albedo ? { id, which: 'albedo', ...albedo } : { id, which: 'normal', ...( normal as { error: string } ) };

	}

	return { id, decoded: [ albedo, normal ], files: takeFetched() };

}

async function chains( request: MipRequest, signal: AbortSignal ): Promise<MipReply> {

	const { id, albedoUrl = '', normalUrl = '', tiles = true } = request;
	for ( const url of request.release ?? [] ) kept.delete( url );
	const [ albedo, normal ] = await Promise.all( [ takeTexels( albedoUrl, signal ), takeTexels( normalUrl, signal ) ] );
	if ( 'error' in albedo ) return { id, which: 'albedo', ...albedo };
	if ( 'error' in normal ) return { id, which: 'normal', ...normal };
	const weights = albedo.width === normal.width && albedo.height === normal.height ? albedo.data : undefined;
	return {
		id,
		albedo: albedoMips( albedo.data, albedo.width, albedo.height, tiles ),
		normal: normalMips( normal.data, normal.width, normal.height, tiles, weights ),
		files: takeFetched(),
	};

}

scope.onmessage = ( event ) => {

	const request = event.data;
	if ( request.kind === 'cancel' ) {

		pending.get( request.id )?.abort();
		return;

	}

	const abort = new AbortController();
	pending.set( request.id, abort );
	const work = request.kind === 'decode' ? decode( request, abort.signal ) : chains( request, abort.signal );
	void work.then( ( reply ) => {

		pending.delete( request.id );
		if ( abort.signal.aborted ) return;
		// Decoded texels are copied (the worker keeps its own for the chains); levels are transferred.
		scope.postMessage( reply, 'albedo' in reply ? [ ...reply.albedo, ...reply.normal ].map( ( level ) => level.data.buffer as ArrayBuffer ) : [] );

	}, ( error: unknown ) => {

		pending.delete( request.id );
		scope.postMessage( { id: request.id, error: String( error ), unsupported: true } );

	} );

};
