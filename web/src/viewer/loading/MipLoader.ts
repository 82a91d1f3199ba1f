import type { MipLevel } from './normalMips.js';
import type { FileTiming, MipReply, MipRequest } from './mipWorker.js';
import type { DecodedImage } from './pngDecode.js';

/** A map's texels with their mip levels built on the CPU (`normalMips.ts`), level 0 first. */
export class MipChain {

	readonly levels: MipLevel[];

	constructor( levels: MipLevel[] ) {

		this.levels = levels;

	}

	get width(): number {

		return this.levels[ 0 ].width;

	}

	get height(): number {

		return this.levels[ 0 ].height;

	}

	/** Nothing to free (the arrays go with the texture); here so a chain is closed like an ImageBitmap. */
	close(): void {

		// Typed arrays are garbage-collected.

	}

}

function pageTime( file: FileTiming ): FileTiming {

	const origin = performance.timeOrigin;
	return { url: file.url, requested: file.requested - origin, received: file.received - origin, bytes: file.bytes };

}

/** Why the worker could not answer: `which` map, and `unsupported` when the browser cannot do it in a worker. */
export interface MipFailure {
	error: string;
	which?: 'albedo' | 'normal';
	unsupported?: boolean;
}

interface Waiting {
	resolve: ( reply: MipReply ) => void;
	reject: ( failure: MipFailure ) => void;
}

/**
 * The page's one map worker (`mipWorker.ts`), which fetches and decodes a pair of maps (albedo and
 * normal) off the main thread: `decode` resolves with their texels as stored (PNG only), `load` with
 * their mip chains (`tiles`: the maps are repeat tiles, their levels filtered round their edges),
 * reusing what `decode` read of the same files. Both reject with a `MipFailure` — `unsupported` when
 * the worker cannot do it (a file that is not a PNG for `decode`; no WebGL 2 on an OffscreenCanvas to
 * read one for `load`), so the caller does it on the page instead.
 *
 * `MipLoader.get()` early (the page's entry does) starts the worker while the page's code loads.
 */
export class MipLoader {

	private static shared: MipLoader | null = null;

	/**
	 * The map files the worker fetched: when each was requested and received, in this page's
	 * `performance.now()` time (the worker's fetches are not in the page's resource timing; the
	 * benchmark reads these).
	 */
	readonly files: { url: string; requested: number; received: number; bytes: number }[] = [];

	private readonly worker: Worker;
	private readonly waiting = new Map<number, Waiting>();
	private next = 1;

	private constructor() {

		this.worker = new Worker( new URL( './mipWorker.ts', import.meta.url ), { type: 'module', name: 'selvedge-maps' } );
		this.worker.onmessage = ( event: MessageEvent<MipReply> ) => {

			const reply = event.data;
			const waiting = this.waiting.get( reply.id );
			if ( ! waiting ) return;
			this.waiting.delete( reply.id );
			if ( 'error' in reply ) {

				waiting.reject( reply );
				return;

			}

			for ( const file of reply.files ) this.files.push( pageTime( file ) );
			waiting.resolve( reply );

		};
		this.worker.onerror = () => {

			for ( const waiting of this.waiting.values() ) waiting.reject( { error: 'the map worker failed', unsupported: true } );
			this.waiting.clear();

		};

	}

	/** The page's loader, or null where workers are not available. */
	static get(): MipLoader | null {

		if ( typeof Worker === 'undefined' || typeof OffscreenCanvas === 'undefined' ) return null;
		try {

			MipLoader.shared ??= new MipLoader();

		} catch {

			return null;

		}

		return MipLoader.shared;

	}

	/** The two maps' texels as stored, row 0 the bottom row (for a first frame). */
	async decode( albedoUrl: string, normalUrl: string, signal?: AbortSignal ): Promise<[ DecodedImage, DecodedImage ]> {

		const reply = await this.request( { kind: 'decode', albedoUrl, normalUrl }, signal );
		return ( reply as { decoded: [ DecodedImage, DecodedImage ] } ).decoded;

	}

	/** The two maps' mip chains; `release`: files `decode` read that are not needed any more (a smaller level's). */
	async load( albedoUrl: string, normalUrl: string, tiles: boolean, signal?: AbortSignal, release: string[] = [] ): Promise<[ MipChain, MipChain ]> {

		const reply = await this.request( { kind: 'chains', albedoUrl, normalUrl, tiles, release }, signal );
		const { albedo, normal } = reply as { albedo: MipLevel[]; normal: MipLevel[] };
		return [ new MipChain( albedo ), new MipChain( normal ) ];

	}

	private request( message: Omit<MipRequest, 'id'>, signal?: AbortSignal ): Promise<MipReply> {

		const id = this.next ++;
		return new Promise( ( resolve, reject ) => {

			if ( signal?.aborted ) {

				reject( new DOMException( 'aborted', 'AbortError' ) );
				return;

			}

			signal?.addEventListener( 'abort', () => {

				if ( ! this.waiting.delete( id ) ) return;
				this.worker.postMessage( { id, kind: 'cancel' } satisfies MipRequest );
				reject( new DOMException( 'aborted', 'AbortError' ) );

			}, { once: true } );
			this.waiting.set( id, { resolve, reject } );
			this.worker.postMessage( { id, ...message } satisfies MipRequest );

		} );

	}

}
