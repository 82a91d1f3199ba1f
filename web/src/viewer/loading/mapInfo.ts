import type { Texture } from 'three';

import { lodBiasOf } from '../shading/mapLodBias.js';

/** What a map's texture is: its size, and its mip levels (the GPU's own, or a chain built on the CPU). */
export interface MapInfo {
	width: number;
	height: number;
	/** 'chain': levels built on the CPU (`loading/normalMips.ts`); 'gpu': the GPU's own; 'none': a placeholder. */
	mipmaps: 'chain' | 'gpu' | 'none';
	levels: number;
	lodBias: number;
}

/** What `texture` is (for tests, tools and the first frame's mark; it allocates). */
export function mapInfo( texture: Texture ): MapInfo {

	const image = texture.image as { width?: number; height?: number } | null;
	const chain = texture.mipmaps?.length ?? 0;
	const width = image?.width ?? 0, height = image?.height ?? 0;
	const mipmaps = chain > 0 ? 'chain' : texture.generateMipmaps && width * height > 1 ? 'gpu' : 'none';
	const levels = chain > 0 ? chain : mipmaps === 'gpu' ? Math.floor( Math.log2( Math.max( width, height ) ) ) + 1 : 1;
	return { width, height, mipmaps, levels, lodBias: lodBiasOf( texture ) };

}
