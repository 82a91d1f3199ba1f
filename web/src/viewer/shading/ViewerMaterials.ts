import { DataTexture, NoColorSpace, SRGBColorSpace, Vector2, type Side, type Texture } from 'three';

import { mapInfo, type MapInfo } from '../loading/mapInfo.js';
import type { MaterialSource, ShadingName } from '../state/ViewState.js';
import { ClassicMaterial } from './ClassicMaterial.js';
import { ClothMaterial } from './ClothMaterial.js';
import { textureMeanAlpha, resolveShading, type ShadingFit, type ShadingParams } from './fittedMaterial.js';
import { lodBiasOf } from './mapLodBias.js';
import { NormalsMaterial } from './NormalsMaterial.js';

/**
 * The viewer's three shadings and what they draw with: the sample's maps (owned: a map replaced is
 * disposed), the repeat in mm, the sample's fitted shading and the parameters resolved from it. Every
 * material is bound to the same maps at once, so switching shading is one assignment, and each keeps its
 * final shader variant from the start (stand-in maps until the sample's arrive).
 */
export class ViewerMaterials {

	readonly classic = new ClassicMaterial();
	readonly cloth = new ClothMaterial();
	readonly normals = new NormalsMaterial();

	private textures: { albedo: Texture; normal: Texture };
	private shown = false;
	/** The sample's fitted shading (null: none), the mean of its gloss map, and what the shadings draw with. */
	private fit: ShadingFit | null;
	private glossMean: number | null = null;
	private readonly params: ShadingParams = resolveShading( null, 'fixed', 40 );
	private readonly repeatMm = new Vector2( 100, 100 );

	/**
	 * @param anisotropy Anisotropic filtering of the maps (1: off).
	 * @param fit The sample's fitted shading when known before the shaders compile (it decides the cloth
	 * shader's variant).
	 */
	constructor( private readonly anisotropy: number, fit: ShadingFit | null = null ) {

		this.fit = fit;
		this.textures = { albedo: placeholderTexture( [ 255, 255, 255, 255 ], SRGBColorSpace ),
			normal: placeholderTexture( [ 128, 128, 255, 0 ], NoColorSpace ) };
		this.bindMaps();

	}

	/** The material of a shading. */
	for( shading: ShadingName ): ClassicMaterial | ClothMaterial | NormalsMaterial {

		return this[ shading ];

	}

	all(): [ ClassicMaterial, ClothMaterial, NormalsMaterial ] {

		return [ this.classic, this.cloth, this.normals ];

	}

	/** Whether the sample's maps are bound yet (the stand-ins before). */
	get mapsShown(): boolean {

		return this.shown;

	}

	/** The albedo bound now. */
	get albedo(): Texture {

		return this.textures.albedo;

	}

	/**
	 * Binds these maps (albedo sRGB with alpha = transparency, normal linear with alpha = gloss, one repeat
	 * being `repeatXMm × repeatYMm`), disposing the ones they replace. Call `resolve` after: the classic
	 * shading's gloss follows the new map's mean.
	 */
	setMaps( albedo: Texture, normal: Texture, repeatXMm: number, repeatYMm: number ): void {

		const previous = this.textures;
		this.textures = { albedo, normal };
		this.shown = true;
		this.repeatMm.set( repeatXMm, repeatYMm );
		this.glossMean = textureMeanAlpha( normal ) ?? this.glossMean;
		this.bindMaps();
		if ( previous.albedo !== albedo ) previous.albedo.dispose();
		if ( previous.normal !== normal ) previous.normal.dispose();

	}

	/** Sets the sample's fitted shading (null: none). Call `resolve` after. */
	setFit( fit: ShadingFit | null ): void {

		this.fit = fit;

	}

	/** Resolves the shading parameters from the fit and the view's choice, into every material. */
	resolve( source: MaterialSource, power: number ): void {

		resolveShading( this.fit, source, power, this.params );
		this.classic.setShading( this.params, this.glossMean );
		this.cloth.setShading( this.params );

	}

	/** What the shadings draw with now. */
	shading(): Readonly<ShadingParams> {

		return this.params;

	}

	/** Sets which faces every material draws; a material whose side changes recompiles. */
	setSide( side: Side ): void {

		for ( const material of this.all() ) {

			if ( material.side !== side ) {

				material.side = side;
				material.needsUpdate = true;

			}

		}

	}

	/** The maps bound now (for tests and tools; it allocates). */
	mapsInfo(): { shown: boolean; albedo: MapInfo; normal: MapInfo } {

		return { shown: this.shown, albedo: mapInfo( this.textures.albedo ), normal: mapInfo( this.textures.normal ) };

	}

	dispose(): void {

		this.textures.albedo.dispose();
		this.textures.normal.dispose();
		for ( const material of this.all() ) material.dispose();

	}

	private bindMaps(): void {

		const { albedo, normal } = this.textures;
		const { x, y } = this.repeatMm;
		for ( const texture of [ albedo, normal ] ) {

			texture.anisotropy = this.anisotropy;
			// The physical material reads the texture matrix; the shader materials take uvScale.
			texture.repeat.set( 1 / x, 1 / y );
			texture.updateMatrix();

		}

		const { classic, cloth, normals } = this;
		classic.uniforms.albedoMap.value = albedo;
		classic.uniforms.normalMap.value = normal;
		classic.setRepeat( x, y );
		normals.uniforms.normalMap.value = normal;
		normals.setRepeat( x, y );
		cloth.map = albedo;
		cloth.normalMap = normal;
		// An opaque albedo trims nothing: the shaders then never discard, keeping the early depth test.
		const trim = albedo.userData.opaque !== true;
		classic.setAlphaTrim( trim );
		cloth.alphaTest = trim ? 0.5 : 0;
		// Each map is read at the LOD bias its mip levels were built for (`mapLodBias.ts`).
		classic.setLodBias( lodBiasOf( albedo ), lodBiasOf( normal ) );
		normals.setLodBias( lodBiasOf( normal ) );
		cloth.albedoLodBias.value = lodBiasOf( albedo );
		cloth.normalLodBias.value = lodBiasOf( normal );

	}

}

/** A 1 × 1 texture of one texel. */
function placeholderTexture( texel: [ number, number, number, number ], colorSpace: string ): DataTexture {

	const texture = new DataTexture( new Uint8Array( texel ), 1, 1 );
	texture.colorSpace = colorSpace;
	texture.userData.opaque = texel[ 3 ] === 255 || colorSpace !== SRGBColorSpace;
	texture.needsUpdate = true;
	return texture;

}
