import type { MipLevel } from './normalMips.js';
import type { MapSource, MipReply, MipRequest } from './mipWorker.js';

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

interface Waiting {
	resolve: ( chains: [ MipChain, MipChain ] ) => void;
	reject: ( reply: { error: string; which?: 'albedo' | 'normal'; unsupported?: boolean } ) => void;
}

/**
 * The page's one map worker (`mipWorker.ts`): `load` hands it a pair of maps (albedo and normal: the
 * files' bytes, or URLs it fetches) and resolves with their mip chains (`tiles`: the maps are repeat
 * tiles, their levels filtered round their edges). Rejects with `{ error, which, unsupported }` — unsupported when the browser cannot read
 * texels in a worker (no WebGL 2 on an OffscreenCanvas), so the caller falls back to the GPU's own mipmaps.
 */
export class MipLoader {

	private static shared: MipLoader | null = null;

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
			if ( 'albedo' in reply ) waiting.resolve( [ new MipChain( reply.albedo ), new MipChain( reply.normal ) ] );
			else waiting.reject( reply );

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

	load( albedo: MapSource, normal: MapSource, tiles: boolean, signal?: AbortSignal ): Promise<[ MipChain, MipChain ]> {

		const id = this.next ++;
		return new Promise( ( resolve, reject ) => {

			if ( signal?.aborted ) {

				reject( new DOMException( 'aborted', 'AbortError' ) );
				return;

			}

			signal?.addEventListener( 'abort', () => {

				if ( ! this.waiting.delete( id ) ) return;
				this.worker.postMessage( { id, cancel: true } satisfies MipRequest );
				reject( new DOMException( 'aborted', 'AbortError' ) );

			}, { once: true } );
			this.waiting.set( id, { resolve, reject } );
			// A Blob is passed by reference (its bytes are not copied).
			this.worker.postMessage( { id, albedo, normal, tiles } satisfies MipRequest );

		} );

	}

}
