import { DoubleSide, ShaderMaterial, Texture, Vector2 } from 'three';

import { MAP_LOD_BIAS_GLSL } from './mapLodBias.js';
import { MAPPED_NORMAL_GLSL, TANGENT_FRAME_VARYINGS, TANGENT_FRAME_VERTEX_SHADER } from './tangentFrame.js';

const fragmentShader = /* glsl */`
	uniform sampler2D normalMap;
	${ MAP_LOD_BIAS_GLSL }

	${ TANGENT_FRAME_VARYINGS }
	${ MAPPED_NORMAL_GLSL }

	void main() {

		// The filtered normal as it is, not renormalised: far away a pixel shows the mean of the normals
		// under it (what the same view drawn finer and averaged shows), not the direction alone — the
		// mean weighted by the albedo's luminance, as the levels store it for the diffuse light.
		vec3 tangentNormal = texture2D( normalMap, vUv, normalLodBias ).xyz * 2.0 - 1.0;
		vec3 n = mappedNormal( tangentNormal ) * length( tangentNormal );
		// Data, not colour: (n + 1) / 2 as it is, no output colour-space conversion.
		gl_FragColor = vec4( n * 0.5 + 0.5, 1.0 );

	}
`;

/**
 * A debug view: the world-space normal after the normal map, as (n + 1) / 2 in RGB — the same frame
 * and the same encoding as normal.png, so on the flat swatch in the default view it shows the map as
 * captured, and on any model it shows which way the relief faces.
 */
export class NormalsMaterial extends ShaderMaterial {

	readonly isNormalsMaterial = true;

	constructor( normalMap: Texture | null = null, repeatMm: Vector2 = new Vector2( 100, 100 ) ) {

		super( {
			name: 'NormalsMaterial',
			vertexShader: TANGENT_FRAME_VERTEX_SHADER,
			fragmentShader,
			side: DoubleSide,
			uniforms: {
				normalMap: { value: normalMap },
				albedoLodBias: { value: 0 },
				normalLodBias: { value: 0 },
				uvScale: { value: new Vector2( 1 / repeatMm.x, 1 / repeatMm.y ) },
			},
		} );

	}

	/** Sets the LOD bias the normal map is sampled with (see `mapLodBias.ts`). */
	setLodBias( normal: number ): this {

		this.uniforms.normalLodBias.value = normal;
		return this;

	}

	setRepeat( xMm: number, yMm: number ): this {

		( this.uniforms.uvScale.value as Vector2 ).set( 1 / xMm, 1 / yMm );
		return this;

	}

}
