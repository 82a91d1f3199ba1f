import { NORMAL_VARIANCE_GLSL } from './normalVariance.js';
import { FAST_SRGB_OUTPUT_GLSL } from './srgbOutput.js';

// The cloth shading's fragment shader: three.js's physical model with a sheen lobe, as MeshPhysicalMaterial
// computes it for what the viewer draws — directional or point lights plus ambient light, no environment
// map, no shadows, a dielectric — written out for those cases instead of going through the physical
// material's general pipeline. Software GL (SwiftShader) pays on the CPU for every texel fetched and every
// instruction of every fragment, and that pipeline, with the patches the cloth needed, read the normal map
// three times, evaluated the indirect specular terms (zero without an environment map) and recomputed the
// half vector, the Fresnel term and the sheen's albedo fit for each use. Here each map is read once (the
// gloss and the normals' spread come from the texel the relief does), each quantity is computed once, and
// what does not vary over the surface (F0, the sheen lobe's constants) comes from the CPU
// (`ClothMaterial.updateDerived`).
//
// The terms are three.js r187's RE_Direct_Physical and RE_IndirectDiffuse_Physical, in the same order,
// with the cloth's filtered-relief terms (`normalVariance.ts`, `filteredSheenD` below), and three's DFG
// table (one bilinear fetch; Karis's analytic fit would save about 5 % of the shader but is up to 0.4 off
// the table's F0 scale and 0.09 off its bias, a few levels on rims where F90 is large). Two
// simplifications, not visible in 8-bit output:
// - the interpolated tangent and bitangent are not renormalised before the mapped normal is (between
//   vertices they are shorter than one by ~θ²/8 for the small angle θ between neighbouring frames);
// - the sRGB encoding is `sRGBOutputFast` (`srgbOutput.ts`) where the output is sRGB.
//
// Uniform names are the physical material's (three's WebGLMaterials and WebGLRenderer fill them, dfgLUT
// included) plus the cloth's own (`ClothMaterial`); the vertex shader is three's meshphysical one. Not
// drawn (the viewer uses none, and the physical material's parameters for them are ignored): environment
// maps, light, AO, emissive and the other extra maps, clearcoat, iridescence, transmission, received
// shadows, rect-area lights, metalness.

/** The Charlie sheen distribution evaluated over the relief's spread of normals (the far-away cloth). */
export const FILTERED_SHEEN_GLSL = /* glsl */`
	// Charlie's D is a power of sin²θh; over normals tilted about n̂ with slope variance s² per axis
	// (s² ≈ σ² = (1 − |n̄|) / |n̄|, capped, as Filament caps the specular one), the first-order mean is
	// E[sin²θh] ≈ sin²θ̂h + s² (3 cos²θ̂h − 1), i.e. E[cos²θh] ≈ cos²θ̂h (1 − 3 s²) + s². Widening the sheen
	// roughness instead (as varianceRoughnessOf does the GGX lobe) is not that: the Charlie roughness is an
	// exponent, not a slope variance; the wider lobe overshot the texels' mean sheen by 40 % on the far
	// twill and raised its energy compensation, dimming the diffuse. The sheen of the mean normal alone is
	// half the mean; the first-order mean is the closest (a little under: the power is convex). Up close
	// s² = 0 and this is Charlie's D. sheenLobe = ( (2 + 1/α) / 2π, 1 / 2α ), α = sheenRoughness².
	float filteredSheenD( vec2 sheenLobe, float dotNH, float slopeVariance ) {

		float cos2h = saturate( dotNH * dotNH * ( 1.0 - 3.0 * slopeVariance ) + slopeVariance );
		float sin2h = max( 1.0 - cos2h, 0.0078125 ); // 2^(-14/2), so sin2h^2 > 0 in fp16 (three's bound)
		return sheenLobe.x * pow( sin2h, sheenLobe.y );

	}
`;

export const CLOTH_FRAGMENT_SHADER = /* glsl */`
uniform vec3 diffuse;
uniform vec3 emissive;
uniform float roughness;
uniform float opacity;
uniform float specularIntensity;

uniform float glossEffect;
uniform float albedoLodBias;
uniform float normalLodBias;
// F0: three's min( ((ior − 1) / (ior + 1))² specularColor, 1 ) specularIntensity.
uniform vec3 specularF0;
// The split-sum DFG terms (F0 scale, bias) by perceptual roughness (u) and n·v (v).
uniform sampler2D dfgLUT;

#ifdef USE_SHEEN
	uniform vec3 sheenColor;
	// Charlie's ( (2 + 1/α) / 2π, 1 / 2α ), α = sheenRoughness². The sheen's directional albedo is
	// exp2( sheenAlbedo.x cosθ + sheenAlbedo.y ) (three's fit exp( a cosθ + b ), over ln 2), and
	// sheenAlbedo.z = max3( sheenColor ) of it is taken from the layers beneath.
	uniform vec2 sheenLobe;
	uniform vec3 sheenAlbedo;
#endif

#ifdef USE_ANISOTROPY
	// three's anisotropyVector as direction (xy, unit, in the tangent frame) and strength (z, saturated).
	uniform vec3 anisotropyFrame;
#endif

varying vec3 vViewPosition;

#include <common>
#include <dithering_pars_fragment>
#include <color_pars_fragment>
#include <uv_pars_fragment>
#include <map_pars_fragment>
#include <alphatest_pars_fragment>
#include <alphahash_pars_fragment>
#include <fog_pars_fragment>
#include <lights_pars_begin>
#include <normal_pars_fragment>
#include <normalmap_pars_fragment>
#include <logdepthbuf_pars_fragment>
#include <clipping_planes_pars_fragment>

${ NORMAL_VARIANCE_GLSL }
${ FILTERED_SHEEN_GLSL }
${ FAST_SRGB_OUTPUT_GLSL }

// What the light loop needs of the fragment, computed once.
struct ClothSurface {
	vec3 position;
	vec3 normal;
	vec3 viewDir;
	float dotNV;
	vec3 albedo; // diffuse colour / π (Lambert)
	float alpha; // GGX α: the perceptual roughness squared
	vec3 specularCompensation; // the direct specular's multiple-scattering energy compensation
	float normalLength; // |n̄| of the filtered normal: the relief's mean n·L is |n̄| n̂·L
	float slopeVariance;
	float sheenAlbedoV;
	#ifdef USE_ANISOTROPY
		float alphaT;
		vec3 anisotropyT;
		vec3 anisotropyB;
	#endif
};

vec3 sheenDirect = vec3( 0.0 );

// RE_Direct_Physical for a dielectric, with the cloth's filtered diffuse and sheen.
void clothDirect( const in IncidentLight light, const in ClothSurface surface, inout ReflectedLight reflected ) {

	vec3 l = light.direction;
	vec3 n = surface.normal;
	float dotNL = saturate( dot( n, l ) );
	float dotNV = surface.dotNV;
	vec3 irradiance = dotNL * light.color;

	vec3 halfDir = normalize( l + surface.viewDir );
	float dotNH = saturate( dot( n, halfDir ) );
	float dotVH = saturate( dot( surface.viewDir, halfDir ) );

	#ifdef USE_SHEEN

		// Neubelt's visibility; what the sheen reflects is taken from the layers under it by its albedo
		// at the view and light directions.
		float sheenV = saturate( 1.0 / ( 4.0 * ( dotNL + dotNV - dotNL * dotNV ) ) );
		sheenDirect += irradiance * sheenColor * ( filteredSheenD( sheenLobe, dotNH, surface.slopeVariance ) * sheenV );
		float sheenAlbedoL = saturate( exp2( sheenAlbedo.x * dotNL + sheenAlbedo.y ) );
		irradiance *= 1.0 - sheenAlbedo.z * max( surface.sheenAlbedoV, sheenAlbedoL );

	#endif

	// One Fresnel term for the specular lobe and for what it leaves the diffuse: without metal both have
	// the same F0.
	float fresnel = exp2( ( - 5.55473 * dotVH - 6.98316 ) * dotVH );
	vec3 F = specularF0 * ( 1.0 - fresnel ) + specularIntensity * fresnel;

	float alpha = surface.alpha;

	#ifdef USE_ANISOTROPY

		float dotTL = dot( surface.anisotropyT, l );
		float dotTV = dot( surface.anisotropyT, surface.viewDir );
		float dotTH = dot( surface.anisotropyT, halfDir );
		float dotBL = dot( surface.anisotropyB, l );
		float dotBV = dot( surface.anisotropyB, surface.viewDir );
		float dotBH = dot( surface.anisotropyB, halfDir );
		float alphaT = max( surface.alphaT, alpha );
		float gv = dotNL * length( vec3( alphaT * dotTV, alpha * dotBV, dotNV ) );
		float gl = dotNV * length( vec3( alphaT * dotTL, alpha * dotBL, dotNL ) );
		float V = 0.5 / max( gv + gl, EPSILON );
		float a2 = alphaT * alpha;
		highp vec3 v = vec3( alpha * dotTH, alphaT * dotBH, a2 * dotNH );
		float w2 = a2 / dot( v, v );
		float VD = V * RECIPROCAL_PI * a2 * w2 * w2;

	#else

		// Smith-GGX height-correlated visibility times the GGX distribution, with one division.
		float a2 = alpha * alpha;
		float gv = dotNL * sqrt( a2 + ( 1.0 - a2 ) * dotNV * dotNV );
		float gl = dotNV * sqrt( a2 + ( 1.0 - a2 ) * dotNL * dotNL );
		float denominator = dotNH * dotNH * ( a2 - 1.0 ) + 1.0;
		float VD = ( 0.5 * RECIPROCAL_PI ) * a2 / ( max( gv + gl, EPSILON ) * denominator * denominator );

	#endif

	reflected.directSpecular += irradiance * F * VD * surface.specularCompensation;
	reflected.directDiffuse += irradiance * surface.albedo * ( 1.0 - F ) * surface.normalLength;

}

void main() {

	vec4 diffuseColor = vec4( diffuse, opacity );
	#include <clipping_planes_fragment>
	#include <logdepthbuf_fragment>

	#ifdef USE_MAP
		diffuseColor *= texture2D( map, vMapUv, albedoLodBias );
	#endif
	#include <color_fragment>
	#include <alphatest_fragment>
	#include <alphahash_fragment>

	// The normal map's one read: the relief (xyz), the gloss (alpha), and from the filtered vector's
	// length the spread of the normals under the pixel.
	#ifdef USE_NORMALMAP
		vec4 normalTexel = texture2D( normalMap, vNormalMapUv, normalLodBias );
	#else
		vec4 normalTexel = vec4( 0.5, 0.5, 1.0, 0.0 );
	#endif
	vec3 mapN = normalTexel.xyz * 2.0 - 1.0;
	float filteredLength = normalLength( mapN );
	float variance = ( 1.0 - filteredLength ) / filteredLength;
	float perceptualRoughness = varianceRoughnessOf( roughness * ( 1.0 - glossEffect * normalTexel.a ), variance );

	float faceDirection = gl_FrontFacing ? 1.0 : - 1.0;
	vec3 geometryNormal = normalize( vNormal );
	#ifdef DOUBLE_SIDED
		geometryNormal *= faceDirection;
	#endif
	#if defined( USE_TANGENT )
		mat3 tbn = mat3( vTangent, vBitangent, geometryNormal );
	#elif defined( USE_NORMALMAP )
		mat3 tbn = getTangentFrame( - vViewPosition, geometryNormal, vNormalMapUv );
	#elif defined( USE_ANISOTROPY )
		mat3 tbn = getTangentFrame( - vViewPosition, geometryNormal, vUv );
	#else
		mat3 tbn = mat3( vec3( 1.0, 0.0, 0.0 ), vec3( 0.0, 1.0, 0.0 ), geometryNormal ); // only its normal is used
	#endif
	#ifdef DOUBLE_SIDED
		tbn[ 0 ] *= faceDirection;
		tbn[ 1 ] *= faceDirection;
	#endif
	#ifdef USE_NORMALMAP
		mapN.xy *= normalScale;
	#endif
	vec3 normal = normalize( tbn * mapN );

	ClothSurface surface;
	surface.position = - vViewPosition;
	surface.normal = normal;
	surface.viewDir = isOrthographic ? vec3( 0.0, 0.0, 1.0 ) : normalize( vViewPosition );
	surface.dotNV = saturate( dot( normal, surface.viewDir ) );
	surface.albedo = RECIPROCAL_PI * diffuseColor.rgb;
	surface.normalLength = filteredLength;
	surface.slopeVariance = min( variance, 0.09 );

	// three's geometric specular anti-aliasing: the surface's curvature under the pixel widens the lobe.
	vec3 dxy = max( abs( dFdx( geometryNormal ) ), abs( dFdy( geometryNormal ) ) );
	float geometryRoughness = max( max( dxy.x, dxy.y ), dxy.z );
	perceptualRoughness = min( max( perceptualRoughness, 0.045 ) + geometryRoughness, 1.0 );
	surface.alpha = perceptualRoughness * perceptualRoughness;

	// Level 0 given: the table has no mip levels, and an implicit level costs software GL the derivatives.
	vec2 dfg = textureLod( dfgLUT, vec2( perceptualRoughness, surface.dotNV ), 0.0 ).rg;
	surface.specularCompensation = 1.0 + specularF0 * ( 1.0 / ( dfg.x + dfg.y ) - 1.0 );

	#ifdef USE_SHEEN
		surface.sheenAlbedoV = saturate( exp2( sheenAlbedo.x * surface.dotNV + sheenAlbedo.y ) );
	#else
		surface.sheenAlbedoV = 0.0;
	#endif

	#ifdef USE_ANISOTROPY
		// The roughness along the direction grows with the strength (three's).
		vec2 anisotropyV = anisotropyFrame.xy;
		surface.alphaT = mix( surface.alpha, 1.0, anisotropyFrame.z * anisotropyFrame.z );
		surface.anisotropyT = tbn[ 0 ] * anisotropyV.x + tbn[ 1 ] * anisotropyV.y;
		surface.anisotropyB = tbn[ 1 ] * anisotropyV.x - tbn[ 0 ] * anisotropyV.y;
	#endif

	ReflectedLight reflectedLight = ReflectedLight( vec3( 0.0 ), vec3( 0.0 ), vec3( 0.0 ), vec3( 0.0 ) );
	IncidentLight directLight;

	#if NUM_DIR_LIGHTS > 0
		#pragma unroll_loop_start
		for ( int i = 0; i < NUM_DIR_LIGHTS; i ++ ) {

			getDirectionalLightInfo( directionalLights[ i ], directLight );
			clothDirect( directLight, surface, reflectedLight );

		}
		#pragma unroll_loop_end
	#endif

	#if NUM_POINT_LIGHTS > 0
		#pragma unroll_loop_start
		for ( int i = 0; i < NUM_POINT_LIGHTS; i ++ ) {

			getPointLightInfo( pointLights[ i ], surface.position, directLight );
			clothDirect( directLight, surface, reflectedLight );

		}
		#pragma unroll_loop_end
	#endif

	#if NUM_SPOT_LIGHTS > 0
		#pragma unroll_loop_start
		for ( int i = 0; i < NUM_SPOT_LIGHTS; i ++ ) {

			getSpotLightInfo( spotLights[ i ], surface.position, directLight );
			clothDirect( directLight, surface, reflectedLight );

		}
		#pragma unroll_loop_end
	#endif

	// Ambient (and hemisphere, probe) light, RE_IndirectDiffuse_Physical: the diffuse keeps what the
	// specular lobe's single and multiple scattering leave (Fdez-Agüera 2019), then what the sheen leaves.
	vec3 irradiance = getAmbientLightIrradiance( ambientLightColor );
	#if defined( USE_LIGHT_PROBES )
		irradiance += getLightProbeIrradiance( lightProbe, normal );
	#endif
	#if NUM_HEMI_LIGHTS > 0
		#pragma unroll_loop_start
		for ( int i = 0; i < NUM_HEMI_LIGHTS; i ++ ) {

			irradiance += getHemisphereLightIrradiance( hemisphereLights[ i ], normal );

		}
		#pragma unroll_loop_end
	#endif

	vec3 singleScattering = specularF0 * dfg.x + specularIntensity * dfg.y;
	float scatteredEnergy = 1.0 - ( dfg.x + dfg.y );
	vec3 averageFresnel = specularF0 + ( 1.0 - specularF0 ) * 0.047619; // 1/21
	vec3 multiScattering = singleScattering * averageFresnel / ( 1.0 - scatteredEnergy * averageFresnel ) * scatteredEnergy;
	vec3 indirectDiffuse = irradiance * surface.albedo * ( 1.0 - singleScattering - multiScattering );
	vec3 outgoingLight = reflectedLight.directDiffuse + reflectedLight.directSpecular + emissive;

	#ifdef USE_SHEEN
		outgoingLight += sheenDirect + irradiance * sheenColor * ( surface.sheenAlbedoV * RECIPROCAL_PI );
		indirectDiffuse *= 1.0 - sheenAlbedo.z * surface.sheenAlbedoV;
	#endif

	outgoingLight += indirectDiffuse;

	#include <opaque_fragment>
	#include <tonemapping_fragment>
	#ifdef FAST_SRGB_OUTPUT
		gl_FragColor = sRGBOutputFast( gl_FragColor );
	#else
		#include <colorspace_fragment>
	#endif
	#include <fog_fragment>
	#include <premultiplied_alpha_fragment>
	#include <dithering_fragment>

}
`;
