import { Mesh, type Material } from 'three';

import { createCatalogueModel, type CatalogueModel, type ModelName } from './catalogueModels.js';
import { Flex } from './Flex.js';

/** One model as the viewer draws it: its patches and geometry, a mesh, and the flex that moves it. */
export interface ModelEntry {
	model: CatalogueModel;
	mesh: Mesh;
	flex: Flex;
}

/**
 * The models a viewer has shown, each tessellated once, on first use, and kept: switching back to a model
 * costs nothing, and `dispose` frees every geometry.
 */
export class ModelShelf {

	private readonly entries = new Map<ModelName, ModelEntry>();

	/** The model's entry, built the first time with a mesh drawn in `material`. */
	get( name: ModelName, material: Material ): ModelEntry {

		let entry = this.entries.get( name );
		if ( ! entry ) {

			const model = createCatalogueModel( name );
			const mesh = new Mesh( model.geometry, material );
			mesh.name = name;
			// Flex moves the surface within a few centimetres of its rest pose.
			mesh.frustumCulled = false;
			entry = { model, mesh, flex: new Flex( model.patches, { mode: 'wave' } ) };
			this.entries.set( name, entry );

		}

		return entry;

	}

	dispose(): void {

		for ( const { model } of this.entries.values() ) model.geometry.dispose();
		this.entries.clear();

	}

}
