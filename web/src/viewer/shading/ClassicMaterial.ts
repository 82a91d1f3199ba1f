import { Color, DoubleSide, ShaderMaterial, Texture, Vector2, Vector4 } from 'three';

import type { ShadingParams } from './fittedMaterial.js';
import { MAP_LOD_BIAS_GLSL } from './mapLodBias.js';
import { NORMAL_VARIANCE_GLSL } from './normalVariance.js';
import { MAPPED_NORMAL_GLSL, TANGENT_FRAME_VARYINGS, TANGENT_FRAME_VERTEX_SHADER } from './tangentFrame.js';

export interface ClassicMaterialOptions {
	/** Albedo (sRGB, alpha = transparency, trimmed below 0.5). */
	albedoMap?: Texture | null;
	/** Tangent-space normal map (linear, OpenGL +Y; alpha = gloss). */
	normalMap?: Texture | null;
	/** Size of one texture repeat in mm: uv (in mm) is divided by it. Default 100 × 100. */
	repeatMm?: Vector2;
	/** Blinn-Phong exponent. Default 40. */
	specularPower?: number;
	/** Scale of the specular term (times the gloss map). Default 0.6. */
	specularStrength?: number;
	/** Ambient level (white × albedo). Default 0.15. */
	ambient?: number;
}

const fragmentShader = /* glsl */`
	uniform sampler2D albedoMap;
	uniform sampler2D normalMap;
	uniform vec4 lightPosition; // w = 0: direction toward the light; w = 1: the point light's position
	uniform vec3 lightColor; // colour × intensity
	uniform float lightReferenceDistance; // point light: full intensity at this distance
	uniform float ambient;
	uniform float specularPower;
	uniform float specularStrength;
	uniform vec2 glossMix; // the gloss map's part in the specular weight: glossMix.x + glossMix.y · gloss

	${ MAP_LOD_BIAS_GLSL }
	${ TANGENT_FRAME_VARYINGS }
	${ MAPPED_NORMAL_GLSL }
	${ NORMAL_VARIANCE_GLSL }

	void main() {

		vec4 albedo = texture2D( albedoMap, vUv, albedoLodBias );
		#ifdef ALPHA_TRIM
			if ( albedo.a < 0.5 ) discard; // the transparency map trims the surface
		#endif

		vec4 normalTexel = texture2D( normalMap, vUv, normalLodBias );
		vec3 tangentNormal = normalTexel.xyz * 2.0 - 1.0;
		float gloss = glossMix.x + glossMix.y * normalTexel.a;
		// Toksvig: where the relief under a pixel varies, the filtered (mipmapped) normal is shorter than
		// one; that lost length is the normals' spread, which widens and dims the highlight, so a far
		// swatch shows the average of its highlights instead of sparkling.
		float toksvig = toksvigFactor( tangentNormal, specularPower );
		float power = max( toksvig * specularPower, 1.0 );
		float energy = ( 1.0 + power ) / ( 1.0 + specularPower );

		vec3 geometricNormal = normalize( vNormal ) * facing();
		vec3 n = mappedNormal( tangentNormal );

		vec3 toLight = lightPosition.xyz - vWorldPosition * lightPosition.w;
		float lightDistance = length( toLight );
		vec3 L = toLight / max( lightDistance, 1e-6 );
		float attenuation = lightPosition.w > 0.5
			? ( lightReferenceDistance * lightReferenceDistance ) / max( lightDistance * lightDistance, 1e-6 )
			: 1.0;
		vec3 V = normalize( cameraPosition - vWorldPosition );
		vec3 H = normalize( L + V );

		// The mean of n·L over the relief under the pixel is the mean normal's: the unit normal's times the
		// filtered normal's length (the normalised mean alone would brighten a far swatch).
		float diffuse = max( dot( n, L ), 0.0 ) * normalLength( tangentNormal );
		float specular = diffuse > 0.0 ? gloss * specularStrength * energy * pow( max( dot( n, H ), 0.0 ), power ) : 0.0;
		// Relief does not catch a light that is behind the cloth itself.
		float lit = smoothstep( - 0.05, 0.15, dot( geometricNormal, L ) ) * attenuation;

		vec3 colour = albedo.rgb * ambient + lightColor * lit * ( albedo.rgb * diffuse + vec3( specular ) );
		gl_FragColor = vec4( colour, 1.0 );

		#include <tonemapping_fragment>
		#include <colorspace_fragment>

	}
`;

/**
 * The seed system's shading, per pixel: ambient + Lambert diffuse + Blinn-Phong specular with the
 * half-angle vector (its exponent lowered by the normal map's filtered variance, Toksvig's way: see
 * `normalVariance.ts`), the specular term scaled by the gloss map (the web normal map's alpha) and the
 * surface trimmed by the transparency map (the albedo's alpha). Normals come from the tangent-space
 * normal map in the frame of the geometry's `tangent` attribute (texture +x ↔ dP/du, +y ↔ dP/dv), the
 * frame the capture used. One light, directional or point, in world coordinates; computed in linear
 * light (the albedo texture is decoded from sRGB by the GPU) and written in the renderer's output
 * colour space.
 */
export class ClassicMaterial extends ShaderMaterial {

	readonly isClassicMaterial = true;

	constructor( options: ClassicMaterialOptions = {} ) {

		const repeat = options.repeatMm ?? new Vector2( 100, 100 );
		super( {
			name: 'ClassicMaterial',
			vertexShader: TANGENT_FRAME_VERTEX_SHADER,
			fragmentShader,
			side: DoubleSide,
			defines: { ALPHA_TRIM: '' },
			uniforms: {
				albedoMap: { value: options.albedoMap ?? null },
				normalMap: { value: options.normalMap ?? null },
				albedoLodBias: { value: 0 },
				normalLodBias: { value: 0 },
				uvScale: { value: new Vector2( 1 / repeat.x, 1 / repeat.y ) },
				lightPosition: { value: new Vector4( 0, 0, 1, 0 ) },
				lightColor: { value: new Color( 1, 1, 1 ) },
				lightReferenceDistance: { value: 600 },
				ambient: { value: options.ambient ?? 0.15 },
				specularPower: { value: options.specularPower ?? 40 },
				specularStrength: { value: options.specularStrength ?? 0.6 },
				glossMix: { value: new Vector2( 0, 1 ) },
			},
		} );

	}

	/**
	 * Draws with these parameters (the sample's fitted ones or the fixed defaults): the weight and power of
	 * the highlight, the gloss map scaling it per pixel — as it is for the fixed weight, divided by its mean
	 * `glossMean` for a fitted weight (the fit gives the sample's mean), or not at all when the map is blank.
	 */
	setShading( params: ShadingParams, glossMean: number | null ): this {

		this.uniforms.specularStrength.value = params.specularWeight;
		this.uniforms.specularPower.value = params.power;
		const mix = this.uniforms.glossMix.value as Vector2;
		if ( ! params.glossNormalised ) mix.set( 0, 1 );
		else if ( glossMean !== null && glossMean > 1 / 255 ) mix.set( 0, 1 / glossMean );
		else mix.set( 1, 0 );
		return this;

	}

	/**
	 * Whether the albedo's alpha trims the surface. Off for an opaque albedo: a shader that may discard
	 * loses the early depth test, so every hidden fragment would be shaded too.
	 */
	setAlphaTrim( trim: boolean ): this {

		if ( ( this.defines.ALPHA_TRIM !== undefined ) !== trim ) {

			if ( trim ) this.defines.ALPHA_TRIM = '';
			else delete this.defines.ALPHA_TRIM;
			this.needsUpdate = true;

		}

		return this;

	}

	/** Sets the LOD biases the maps are sampled with (see `mapLodBias.ts`). */
	setLodBias( albedo: number, normal: number ): this {

		this.uniforms.albedoLodBias.value = albedo;
		this.uniforms.normalLodBias.value = normal;
		return this;

	}

	/** Sets the size of one texture repeat, mm. */
	setRepeat( xMm: number, yMm: number ): this {

		( this.uniforms.uvScale.value as Vector2 ).set( 1 / xMm, 1 / yMm );
		return this;

	}

}
