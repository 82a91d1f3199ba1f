import { Color, DoubleSide, MeshPhysicalMaterial, Texture } from 'three';

import { filteredDiffuse } from './filteredDiffuse.js';
import type { ShadingParams } from './fittedMaterial.js';
import { biasedMapSamples } from './mapLodBias.js';
import { NORMAL_VARIANCE_GLSL } from './normalVariance.js';

export interface ClothMaterialOptions {
	albedoMap?: Texture | null;
	/** Tangent-space normal map, alpha = gloss. */
	normalMap?: Texture | null;
	/** Roughness where the gloss map is 0. Default 0.85. */
	roughness?: number;
	/** How much full gloss lowers the roughness (roughness · (1 − glossEffect · gloss)). Default 0.55. */
	glossEffect?: number;
	/** Sheen lobe weight, colour and roughness (three.js's Charlie sheen). Defaults 1, #ffffff × 0.6, 0.45. */
	sheen?: number;
	sheenColor?: Color;
	sheenRoughness?: number;
}

/**
 * Physically based cloth: three.js's physical material with a sheen lobe (the grazing-angle glow of
 * fibres), the albedo as base colour with its alpha trimming the surface, the normal map in the
 * geometry's tangent frame, and the roughness modulated by the gloss map that rides in the normal
 * map's alpha (so no extra texture is fetched or uploaded), then widened by the normal map's filtered
 * variance (specular anti-aliasing, as Filament does it: see `normalVariance.ts`).
 */
export class ClothMaterial extends MeshPhysicalMaterial {

	readonly isClothMaterial = true;

	/** Read by the shader: change it and the next frame uses it. */
	readonly glossUniform: { value: number };

	/** The LOD biases the albedo and normal maps are sampled with (see `mapLodBias.ts`). */
	readonly albedoLodBias = { value: 0 };
	readonly normalLodBias = { value: 0 };

	constructor( options: ClothMaterialOptions = {} ) {

		super( {
			name: 'ClothMaterial',
			map: options.albedoMap ?? null,
			normalMap: options.normalMap ?? null,
			roughness: options.roughness ?? 0.85,
			metalness: 0,
			sheen: options.sheen ?? 1,
			sheenColor: options.sheenColor ?? new Color( 0.6, 0.6, 0.6 ),
			sheenRoughness: options.sheenRoughness ?? 0.45,
			side: DoubleSide,
			alphaTest: 0.5,
		} );
		this.glossUniform = { value: options.glossEffect ?? 0.55 };

	}

	/**
	 * Draws with these parameters (the sample's fitted ones or the fixed defaults): roughness from the
	 * highlight's power, its weight as the Fresnel scale, the anisotropy (strength and direction in the
	 * uv tangent frame: the capture's +x is +u) and the sheen's colour and roughness.
	 */
	setShading( params: ShadingParams ): this {

		this.roughness = params.roughness;
		this.specularIntensity = params.specularIntensity;
		this.anisotropy = params.anisotropy;
		this.anisotropyRotation = params.anisotropyRotation;
		this.sheen = params.sheen;
		this.sheenColor.setRGB( params.sheenColor[ 0 ], params.sheenColor[ 1 ], params.sheenColor[ 2 ] );
		this.sheenRoughness = params.sheenRoughness;
		return this;

	}

	override onBeforeCompile( shader: { uniforms: Record<string, { value: unknown }>; fragmentShader: string } ): void {

		shader.uniforms.glossEffect = this.glossUniform;
		shader.uniforms.albedoLodBias = this.albedoLodBias;
		shader.uniforms.normalLodBias = this.normalLodBias;
		shader.fragmentShader = 'uniform float glossEffect;\n' + NORMAL_VARIANCE_GLSL + shader.fragmentShader.replace(
			'#include <roughnessmap_fragment>',
			`float roughnessFactor = roughness;
			#ifdef USE_NORMALMAP
				vec4 normalTexel = texture2D( normalMap, vNormalMapUv );
				roughnessFactor *= 1.0 - glossEffect * normalTexel.a;
				// The normals' spread under the pixel (the filtered normal's lost length) as roughness.
				roughnessFactor = varianceRoughness( roughnessFactor, normalTexel.xyz * 2.0 - 1.0 );
			#endif`,
		);
		shader.fragmentShader = biasedMapSamples( filteredDiffuse( shader.fragmentShader ) );

	}

	override customProgramCacheKey(): string {

		return 'selvedge-cloth-variance-bias';

	}

}
