import { ShaderChunk } from 'three';

const DIRECT_DIFFUSE = 'reflectedLight.directDiffuse += irradiance * diffuseBRDF * ( 1.0 - F );';
const SHEEN_D = 'float D = D_Charlie( sheenRoughness, dotNH );';
// Charlie's D is a function of sin²θh; over normals tilted about n̂ with slope variance s² per axis
// (s² ≈ 1 − |n̄| ≈ σ²), E[sin²θ] ≈ sin²θ̂ + s² (3 cos²θ̂ − 1): i.e. E[cos²θ] ≈ cos²θ̂ (1 − 3 s²) + s².
const FILTERED_SHEEN_D = 'float D = D_Charlie( sheenRoughness, sqrt( saturate( dotNH * dotNH * ( 1.0 - 3.0 * filteredNormalVariance ) + filteredNormalVariance ) ) );';

/**
 * Patches a physical material's fragment shader (after `NORMAL_VARIANCE_GLSL` is in it) so the direct
 * diffuse light is that of the mean normal under the pixel: three lights with the normalised filtered
 * normal n̂, but the mean of max(n·L, 0) over the relief a pixel covers is n̄·L = |n̄| n̂·L (where the
 * relief faces the light), so the diffuse term is scaled by the filtered normal's length. Ambient light
 * does not depend on the normal and is left as it is. The direct sheen lobe's distribution is that of
 * the spread normals: Charlie sheen is a power of sin²θh, so it is evaluated at the mean of sin²θh over
 * normals tilted about n̂ with a slope variance s² ≈ σ² = (1 − |n̄|) / |n̄| (capped, as Filament caps the
 * specular one), E[sin²θh] ≈ sin²θ̂h + s² (3 cos²θ̂h − 1), to first order in s². Widening the sheen
 * roughness instead (as `varianceRoughness` does the GGX lobe) is not that: the Charlie roughness is an
 * exponent, not a slope variance, and the wider lobe overshot the texels' mean sheen by 40 % on the far
 * twill (and raised its energy compensation, dimming the diffuse); the sheen of the mean normal alone is
 * half the mean. The first-order mean is the closest (a little under: the power is convex). The sheen
 * roughness, and so its energy compensation and ambient sheen, are the material's. Up close |n̄| = 1
 * and nothing changes.
 */
export function filteredDiffuse( fragmentShader: string ): string {

	const chunk = ShaderChunk.lights_physical_pars_fragment;
	if ( ! chunk.includes( DIRECT_DIFFUSE ) ) throw new Error( 'three.js changed RE_Direct_Physical: update filteredDiffuse.ts' );
	if ( ! chunk.includes( SHEEN_D ) ) throw new Error( 'three.js changed BRDF_Sheen: update filteredDiffuse.ts' );
	return 'float filteredNormalLength = 1.0;\nfloat filteredNormalVariance = 0.0;\n' + fragmentShader
		.replace( '#include <lights_physical_pars_fragment>', chunk
			.replace( DIRECT_DIFFUSE, DIRECT_DIFFUSE.replace( ';', ' * filteredNormalLength;' ) )
			.replace( SHEEN_D, FILTERED_SHEEN_D ) )
		.replace( '#include <lights_fragment_begin>', `#ifdef USE_NORMALMAP
				filteredNormalLength = normalLength( texture2D( normalMap, vNormalMapUv ).xyz * 2.0 - 1.0 );
				filteredNormalVariance = min( ( 1.0 - filteredNormalLength ) / filteredNormalLength, 0.09 );
			#endif
			#include <lights_fragment_begin>` );

}
