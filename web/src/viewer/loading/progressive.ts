// Progressive map loading for a viewer (the sample page, the compare page): the smallest level of
// each map first (a quick first frame), then full resolution.

import type { Viewer } from '../Viewer.js';
import { planMaps, type MapPlan, type SampleRecord } from './sampleMaps.js';
import { fetchMaps, mapTexture, type MapImage } from './textures.js';

export type MapsPhase = 'preview' | 'ready';

/** Albedo and normal at one level of the plan (0: the smallest; past the end: full resolution). */
export function fetchMapLevel( plan: MapPlan, level: number, signal?: AbortSignal ): Promise<[ MapImage, MapImage ]> {

	const { albedo, normal } = plan.levels;
	const tiles = plan.source === 'tile';
	const pair = fetchMaps( albedo[ Math.min( level, albedo.length - 1 ) ], normal[ Math.min( level, normal.length - 1 ) ], tiles, signal );
	// A failure is the caller's to handle when it awaits the pair (which may be later).
	pair.catch( () => undefined );
	return pair;

}

/**
 * Shows the sample's maps in `viewer`, smallest level first, then full resolution; `onPhase` hears
 * 'preview' and 'ready' once each is on the canvas. Rejects (MapLoadError, AbortError) when a map
 * cannot be loaded; `first` lets the caller start the first download before the viewer exists.
 */
export async function loadSampleMaps(
	viewer: Viewer, plan: MapPlan, onPhase: ( phase: MapsPhase ) => void,
	options: { first?: Promise<[ MapImage, MapImage ]>; signal?: AbortSignal } = {},
): Promise<void> {

	const show = async ( maps: Promise<[ MapImage, MapImage ]> ): Promise<void> => {

		const [ albedo, normal ] = await maps;
		if ( options.signal?.aborted ) {

			albedo.close();
			normal.close();
			throw new DOMException( 'aborted', 'AbortError' );

		}

		viewer.setMaps( mapTexture( albedo, 'albedo' ), mapTexture( normal, 'normal' ), plan.repeatMm.x, plan.repeatMm.y );
		await viewer.whenRendered();

	};

	// The default camera shows the full-resolution map's texels 1:1, from the first (smaller) level on.
	if ( plan.texelMm ) viewer.setTexelSize( plan.texelMm );
	const last = Math.max( plan.levels.albedo.length, plan.levels.normal.length ) - 1;
	await show( options.first ?? fetchMapLevel( plan, 0, options.signal ) );
	onPhase( 'preview' );
	if ( last > 0 ) await show( fetchMapLevel( plan, last, options.signal ) );
	onPhase( 'ready' );

}

export { planMaps, type MapImage, type MapPlan, type SampleRecord };
