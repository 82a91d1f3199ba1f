import { Box3, Vector3 } from 'three';

import { PatchGeometry } from '../geometry/PatchGeometry.js';
import { PatchModel } from '../geometry/PatchModel.js';
import { drape } from './drape.js';
import { flatSwatch } from './flatSwatch.js';
import { mannequin } from './mannequin.js';
import { sleeve } from './sleeve.js';

export const MODEL_NAMES = [ 'swatch', 'drape', 'sleeve', 'mannequin' ] as const;
export type ModelName = typeof MODEL_NAMES[ number ];

export interface CatalogueModel {
	readonly name: ModelName;
	/** The model's grids of Bézier patches (one for the swatch, drape and sleeve; six for the mannequin). */
	readonly patches: PatchModel;
	/** All grids in one geometry: one draw call. */
	readonly geometry: PatchGeometry;
	/** Radius of the bounding sphere about the origin, mm: the default camera frames it. */
	readonly radiusMm: number;
	/**
	 * The surface is closed (watertight: web/tests/unit/models.test.ts checks it), so no view sees its
	 * inside and back faces can be culled — half the triangles a software rasteriser sets up and shades.
	 */
	readonly closed: boolean;
}

/** Which models are closed: the dress form is capped at the base, neck and arms; the others are open sheets or tubes. */
const CLOSED: Record<ModelName, boolean> = { swatch: false, drape: false, sleeve: false, mannequin: true };

/** Whether a model is closed (see `CatalogueModel.closed`), without building it. */
export function isClosedModel( name: ModelName ): boolean {

	return CLOSED[ name ];

}

/**
 * Quads per patch along u and v: enough for smooth silhouettes and flex, ~30–60k triangles (swatch 4
 * patches: 4.6k; drape 96: 36.9k; sleeve 32: 32.8k; mannequin 130: 43.9k). The mannequin's grids meet
 * u edge to v edge at the armholes, so its segments are equal in u and v.
 */
const SEGMENTS: Record<ModelName, { segmentsU: number; segmentsV: number }> = {
	swatch: { segmentsU: 24, segmentsV: 24 },
	drape: { segmentsU: 12, segmentsV: 16 },
	sleeve: { segmentsU: 32, segmentsV: 16 },
	mannequin: { segmentsU: 13, segmentsV: 13 },
};

function patchesFor( name: ModelName ): PatchModel {

	switch ( name ) {

		case 'swatch': return PatchModel.from( flatSwatch() );
		case 'drape': return PatchModel.from( drape() );
		case 'sleeve': return PatchModel.from( sleeve() );
		case 'mannequin': return mannequin();

	}

}

/**
 * The viewer's models, tessellated the same way everywhere (the viewer and the benchmark's plain
 * three.js baseline use this, so they draw identical geometry).
 */
export function createCatalogueModel( name: ModelName ): CatalogueModel {

	const patches = patchesFor( name );
	const geometry = new PatchGeometry( patches, SEGMENTS[ name ] );
	geometry.computeBoundingBox();
	const box = geometry.boundingBox ?? new Box3();
	const corner = new Vector3( Math.max( Math.abs( box.min.x ), Math.abs( box.max.x ) ),
		Math.max( Math.abs( box.min.y ), Math.abs( box.max.y ) ), Math.max( Math.abs( box.min.z ), Math.abs( box.max.z ) ) );
	return { name, patches, geometry, radiusMm: corner.length(), closed: CLOSED[ name ] };

}
