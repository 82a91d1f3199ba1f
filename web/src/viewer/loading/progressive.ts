// Progressive map loading for a viewer (the sample page, the compare page): a quick first frame, then the
// maps the view is correct with.
//
// First frame: the smallest level of each map, fetched and decoded in the map worker while the page
// makes its WebGL context and model (`loadMapPair`: a PNG's texels as stored, so the albedo's opacity
// and the gloss's mean are known and the shaders compiled for them stay the ones drawn with), drawn
// with the GPU's own mipmaps; no GPU context of the worker's on the way. Then full resolution: the
// largest level's Gaussian mip chains, built in the worker (`normalMips.ts`; needed for a correct far
// view), replace them. When the smallest level is the only one, the worker builds the chains from the
// texels it decoded for the first frame.

import type { Viewer } from '../Viewer.js';
import { planMaps, type MapPlan, type SampleRecord } from './sampleMaps.js';
import { buildMipChains, loadMapPair, mapTexture, type MapImage } from './textures.js';

export type MapsPhase = 'preview' | 'ready';

/** The albedo's and the normal map's URLs at one level of the plan (0: the smallest; past the end: full resolution). */
function levelUrls( plan: MapPlan, level: number ): [ string, string ] {

	const { albedo, normal } = plan.levels;
	return [ albedo[ Math.min( level, albedo.length - 1 ) ], normal[ Math.min( level, normal.length - 1 ) ] ];

}

/** Albedo and normal at one level of the plan, as stored (for a first frame: `loadMapPair`). */
export function loadMapLevel( plan: MapPlan, level: number, signal?: AbortSignal ): Promise<[ MapImage, MapImage ]> {

	const [ albedo, normal ] = levelUrls( plan, level );
	const pair = loadMapPair( albedo, normal, signal );
	// A failure is the caller's to handle when it awaits the pair (which may be later).
	pair.catch( () => undefined );
	return pair;

}

export interface LoadSampleMapsOptions {
	/** The smallest level (`loadMapLevel( plan, 0 )`), when the caller started loading it before the viewer existed. */
	first?: Promise<[ MapImage, MapImage ]>;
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
	const first = await ( options.first ?? loadMapLevel( plan, 0, signal ) );
	await show( first );
	onPhase( 'preview' );

	// Full resolution: the largest level's Gaussian mip chains, from the worker. Asked for after the
	// first frame, so that the worker's filtering does not compete with it for the CPU.
	const [ albedo, normal ] = levelUrls( plan, last );
	const smallest = levelUrls( plan, 0 ).filter( ( url ) => url !== albedo && url !== normal );
	await show( await buildMipChains( albedo, normal, plan.source === 'tile', signal, smallest ) );
	onPhase( 'ready' );

}

function close( image: MapImage ): void {

	if ( 'close' in image ) image.close();

}

export { planMaps, type MapImage, type MapPlan, type SampleRecord };
