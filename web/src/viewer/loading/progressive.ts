// Progressive map loading for a viewer (the sample page, the compare page): a quick first frame, then the
// maps the view is correct with.
//
// First frame: the smallest level of each map, decoded on the page (`decodeMapFile`: a PNG's texels as
// stored, so the albedo's opacity and the gloss's mean are known and the shaders compiled for them stay
// the ones drawn with) and drawn with the GPU's own mipmaps — no worker, no second GPU context on the
// way. Then full resolution: the largest level's Gaussian mip chains, built in the map worker
// (`normalMips.ts`; needed for a correct far view), replace them. When the smallest level is the only
// one, its files are fetched once and the worker builds the chains from the same bytes.

import type { Viewer } from '../Viewer.js';
import { planMaps, type MapPlan, type SampleRecord } from './sampleMaps.js';
import { MipLoader } from './MipLoader.js';
import { buildMipChains, decodeMapFile, fetchMapFile, mapTexture, type MapFile, type MapImage } from './textures.js';

export type MapsPhase = 'preview' | 'ready';

/** Albedo and normal files at one level of the plan (0: the smallest; past the end: full resolution). */
export function fetchMapLevel( plan: MapPlan, level: number, signal?: AbortSignal ): Promise<[ MapFile, MapFile ]> {

	const { albedo, normal } = plan.levels;
	const pair = Promise.all( [
		fetchMapFile( albedo[ Math.min( level, albedo.length - 1 ) ], 'albedo map', signal ),
		fetchMapFile( normal[ Math.min( level, normal.length - 1 ) ], 'normal map', signal ),
	] );
	// A failure is the caller's to handle when it awaits the pair (which may be later).
	pair.catch( () => undefined );
	return pair;

}

export interface LoadSampleMapsOptions {
	/** The smallest level's files, when the caller started fetching them before the viewer existed. */
	first?: Promise<[ MapFile, MapFile ]>;
	signal?: AbortSignal;
}

/**
 * Shows the sample's maps in `viewer`: the smallest level first (GPU mipmaps), then the full-resolution
 * mip chains; `onPhase` hears 'preview' once the first frame is on the canvas and 'ready' once the
 * full-resolution maps are. Rejects (MapLoadError, AbortError) when a map cannot be loaded.
 */
export async function loadSampleMaps(
	viewer: Viewer, plan: MapPlan, onPhase: ( phase: MapsPhase ) => void, options: LoadSampleMapsOptions = {},
): Promise<void> {

	const { signal } = options;
	const show = async ( [ albedo, normal ]: [ MapImage, MapImage ] ): Promise<void> => {

		if ( signal?.aborted ) {

			close( albedo );
			close( normal );
			throw new DOMException( 'aborted', 'AbortError' );

		}

		viewer.setMaps( mapTexture( albedo, 'albedo' ), mapTexture( normal, 'normal' ), plan.repeatMm.x, plan.repeatMm.y );
		await viewer.whenRendered();

	};

	// The default camera shows the full-resolution map's texels 1:1, from the first (smaller) level on.
	if ( plan.texelMm ) viewer.setTexelSize( plan.texelMm );
	const last = Math.max( plan.levels.albedo.length, plan.levels.normal.length ) - 1;
	const first = await ( options.first ?? fetchMapLevel( plan, 0, signal ) );
	// The worker starts now (its script loads while the first frame is made), so it is up when needed.
	MipLoader.get();
	const preview = await Promise.all( [ decodeMapFile( first[ 0 ], 'albedo map' ), decodeMapFile( first[ 1 ], 'normal map' ) ] );
	await show( preview );
	onPhase( 'preview' );

	// Full resolution: the largest level's files (the same ones when there is one level), made into
	// Gaussian mip chains by the worker. Started after the first frame, so that the worker's decoding
	// and filtering do not compete with it for the CPU.
	const full = last > 0 ? await fetchMapLevel( plan, last, signal ) : first;
	const chains = await buildMipChains( full[ 0 ], full[ 1 ], plan.source === 'tile', signal );
	await show( chains );
	onPhase( 'ready' );

}

function close( image: MapImage ): void {

	if ( 'close' in image ) image.close();

}

export { planMaps, type MapFile, type MapImage, type MapPlan, type SampleRecord };
