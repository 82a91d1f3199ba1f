import { ShaderChunk } from 'three';

const DIRECT_DIFFUSE = 'reflectedLight.directDiffuse += irradiance * diffuseBRDF * ( 1.0 - F );';

/**
 * Patches a physical material's fragment shader (after `NORMAL_VARIANCE_GLSL` is in it) so the direct
 * diffuse light is that of the mean normal under the pixel: three lights with the normalised filtered
 * normal n̂, but the mean of max(n·L, 0) over the relief a pixel covers is n̄·L = |n̄| n̂·L (where the
 * relief faces the light), so the diffuse term is scaled by the filtered normal's length. Ambient light
 * does not depend on the normal and is left as it is. The sheen lobe's roughness is widened by the
 * normals' spread the way Filament widens the specular one (`varianceRoughness`): Charlie sheen grows
 * where the relief tilts away, so the mean of the tilted yarns' sheen is more than the sheen of their
 * mean normal. Up close |n̄| = 1 and nothing changes.
 */
export function filteredDiffuse( fragmentShader: string ): string {

	const chunk = ShaderChunk.lights_physical_pars_fragment;
	if ( ! chunk.includes( DIRECT_DIFFUSE ) ) throw new Error( 'three.js changed RE_Direct_Physical: update filteredDiffuse.ts' );
	return 'float filteredNormalLength = 1.0;\n' + fragmentShader
		.replace( '#include <lights_physical_pars_fragment>',
			chunk.replace( DIRECT_DIFFUSE, DIRECT_DIFFUSE.replace( ';', ' * filteredNormalLength;' ) ) )
		.replace( '#include <lights_fragment_begin>', `#ifdef USE_NORMALMAP
				filteredNormalLength = normalLength( texture2D( normalMap, vNormalMapUv ).xyz * 2.0 - 1.0 );
				#ifdef USE_SHEEN
					material.sheenRoughness = varianceRoughness( material.sheenRoughness, texture2D( normalMap, vNormalMapUv ).xyz * 2.0 - 1.0 );
				#endif
			#endif
			#include <lights_fragment_begin>` );

}
