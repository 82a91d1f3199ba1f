import type { Texture } from 'three';

// The LOD bias every material samples the maps with: the one their mip levels were built for. The
// CPU-built levels (`loading/normalMips.ts`) are Gaussians made to be read half a level finer than the
// GPU would pick (MIP_LOD_BIAS = −0.5: each level's texels 1/√2 of a pixel, so the Gaussian that fits the
// pixel filter also removes what the level could only alias); the GPU's own box mipmaps (the fallback
// where workers cannot read texels) are read as they are (0). WebGL has no sampler LOD bias, so it is
// a uniform per map, passed to texture( …, bias ) in the fragment shaders.

/** The uniforms' declarations, for a fragment shader's head. */
export const MAP_LOD_BIAS_GLSL = /* glsl */`
	uniform float albedoLodBias;
	uniform float normalLodBias;
`;

/** The bias a map's texture is to be sampled with (`userData.lodBias`, set by `mapTexture`). */
export function lodBiasOf( texture: Texture | null | undefined ): number {

	const bias = texture?.userData.lodBias as number | undefined;
	return typeof bias === 'number' ? bias : 0;

}
