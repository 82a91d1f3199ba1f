import { Color, DoubleSide, MeshPhysicalMaterial, Texture, Vector2, Vector3, type WebGLProgramParametersWithUniforms } from 'three';

import { CLOTH_FRAGMENT_SHADER } from './clothShader.js';
import type { ShadingParams } from './fittedMaterial.js';
import { canEncodeSRGBFast } from './srgbOutput.js';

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
 * variance (specular anti-aliasing, as Filament does it: see `normalVariance.ts`); far away, the diffuse
 * and the sheen are those of the relief's spread of normals (`clothShader.ts`).
 *
 * The parameters are the physical material's own (roughness, specularIntensity, ior, specularColor,
 * sheen, sheenColor, sheenRoughness, anisotropy, anisotropyRotation, map, normalMap, normalScale), but
 * the fragment shader is `clothShader.ts`: the physical model as it applies to what the viewer draws,
 * each map read once. What is constant over the surface is computed here before each draw.
 */
export class ClothMaterial extends MeshPhysicalMaterial {

	readonly isClothMaterial = true;

	/** Read by the shader: change it and the next frame uses it. */
	readonly glossUniform: { value: number };

	/** The LOD biases the albedo and normal maps are sampled with (see `mapLodBias.ts`). */
	readonly albedoLodBias = { value: 0 };
	readonly normalLodBias = { value: 0 };

	/**
	 * Per-material constants of the shader, recomputed from the parameters before each draw. Vectors
	 * only: their fields hold doubles in place, where a number in a uniform's `value` (a field that
	 * also holds textures and vectors) would be a new heap number at every store.
	 */
	private readonly derived = {
		specularF0: { value: new Vector3() },
		sheenLobe: { value: new Vector2() },
		sheenAlbedo: { value: new Vector3() },
		anisotropyFrame: { value: new Vector3( 1, 0, 0 ) },
	};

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
		this.updateDerived();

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
		this.updateDerived();
		return this;

	}

	/**
	 * The shader's per-material constants from the parameters as they are now (whoever set them):
	 * F0, Charlie's normalisation and exponent, the sheen albedo fit's coefficients (Estevez and Kulla
	 * 2017, as three's IBLSheenBRDF), the sheen colour's largest component and the anisotropy's direction
	 * and strength. No allocation (once optimised: interpreted code boxes every intermediate double).
	 */
	updateDerived(): void {

		const { specularF0, sheenLobe, sheenAlbedo, anisotropyFrame } = this.derived;
		const reflectance = ( ( this.ior - 1 ) / ( this.ior + 1 ) ) ** 2;
		const c = this.specularColor;
		specularF0.value.set(
			Math.min( reflectance * c.r, 1 ) * this.specularIntensity,
			Math.min( reflectance * c.g, 1 ) * this.specularIntensity,
			Math.min( reflectance * c.b, 1 ) * this.specularIntensity,
		);
		const r = Math.min( Math.max( this.sheenRoughness, 0.0001 ), 1 );
		const inverseAlpha = 1 / ( r * r );
		sheenLobe.value.set( ( 2 + inverseAlpha ) / ( 2 * Math.PI ), 0.5 * inverseAlpha );
		const r2 = r * r, rInv = 1 / ( r + 0.1 );
		// three's sheenColor uniform is the colour times the sheen weight.
		const s = this.sheenColor;
		sheenAlbedo.value.set( // the fit in log2 units (the shader takes exp2)
			( - 1.9362 + 1.0678 * r + 0.4573 * r2 - 0.8469 * rInv ) * Math.LOG2E,
			( - 0.6014 + 0.5538 * r - 0.4670 * r2 - 0.1255 * rInv ) * Math.LOG2E,
			Math.max( s.r, s.g, s.b ) * this.sheen,
		);
		// three's anisotropyVector, strength · (cos, sin) of the rotation, as a unit direction and the
		// saturated strength (its shader normalises it for every fragment).
		const strength = Math.abs( this.anisotropy );
		if ( strength === 0 ) {

			anisotropyFrame.value.set( 1, 0, 0 );

		} else {

			const scale = this.anisotropy / strength;
			anisotropyFrame.value.set( scale * Math.cos( this.anisotropyRotation ), scale * Math.sin( this.anisotropyRotation ), Math.min( strength, 1 ) );

		}

	}

	override onBeforeRender(): void {

		this.updateDerived();

	}

	override onBeforeCompile( shader: WebGLProgramParametersWithUniforms ): void {

		shader.uniforms.glossEffect = this.glossUniform;
		shader.uniforms.albedoLodBias = this.albedoLodBias;
		shader.uniforms.normalLodBias = this.normalLodBias;
		Object.assign( shader.uniforms, this.derived );
		// The output encoding is part of three's program key, so the define follows it.
		shader.fragmentShader = ( canEncodeSRGBFast( shader.outputColorSpace ) ? '#define FAST_SRGB_OUTPUT\n' : '' ) + CLOTH_FRAGMENT_SHADER;

	}

	override customProgramCacheKey(): string {

		return 'selvedge-cloth-shader';

	}

}
