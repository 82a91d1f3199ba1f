// The sample's measured shading (the API's `material`, fitted at ingest by selvedge.capture.material)
// turned into the viewer's material parameters, and today's fixed defaults where there is no fit.
//
// The fit's model, in the capture frame (camera on +z, h the half vector), on the scale of the albedo:
//   i = ρ max(0, n·l) + [n·l > 0] (s B(n, h) + c S(n, l, h)),
// B = max(0, n·h)^e(h) (Blinn-Phong power m, Ashikhmin–Shirley exponent along the anisotropy direction),
// S = π D_Charlie(n·h) V_Neubelt n·l (three.js's BRDF_Sheen, so c is its sheenColor).

/** GET /api/samples/{id}'s `material` (null fields: that lobe was not found). */
export interface ShadingFit {
	model?: string;
	specular: number;
	shininess: number | null;
	roughness: number | null;
	anisotropy: number;
	anisotropy_angle: number | null;
	sheen_colour: number[];
	sheen_roughness: number | null;
}

/** What the shadings draw with. */
export interface ShadingParams {
	/** Whether any parameter comes from the sample's fit. */
	fitted: boolean;
	/** Classic: weight of the Blinn-Phong term. Fixed: 0.6 × the gloss map; fitted: the fit's s × the gloss map / its mean. */
	specularWeight: number;
	/** Classic: whether the weight is scaled by gloss / mean gloss (fitted) or by the raw gloss map (fixed). */
	glossNormalised: boolean;
	/** Blinn-Phong power (classic) and, as a GGX roughness, the cloth shading's. */
	power: number;
	/** Cloth: roughness where the gloss map is 0 (perceptual, glTF). */
	roughness: number;
	/** Cloth: specularIntensity (F0 = 0.04 × it), matching the fit's weight; 1 when fixed. */
	specularIntensity: number;
	/** Cloth: anisotropy strength and direction (radians counter-clockwise from +u, the capture's +x). */
	anisotropy: number;
	anisotropyRotation: number;
	/** Cloth: sheen weight, linear RGB colour and roughness. */
	sheen: number;
	sheenColor: [ number, number, number ];
	sheenRoughness: number;
}

/** The viewer's fixed defaults (the shadings as they were before the fit). */
export const FIXED_SHADING: Readonly<ShadingParams> = Object.freeze( {
	fitted: false,
	specularWeight: 0.6,
	glossNormalised: false,
	power: 40,
	roughness: 0.85,
	specularIntensity: 1,
	anisotropy: 0,
	anisotropyRotation: 0,
	sheen: 1,
	sheenColor: [ 0.6, 0.6, 0.6 ] as [ number, number, number ],
	sheenRoughness: 0.45,
} );

/** The `power` URL parameter's default: a power other than this is the viewer's choice, not the fit's. */
export const DEFAULT_POWER = 40;

/** Perceptual (glTF) roughness √α of a Blinn-Phong power, α = √(2 / (m + 2)) (Walter et al. 2007). */
export function shininessRoughness( power: number ): number {

	return Math.sqrt( Math.sqrt( 2 / ( power + 2 ) ) );

}

/** The power along the anisotropy direction for power m across it and strength a (KHR_materials_anisotropy). */
export function anisotropicExponent( power: number, strength: number ): number {

	const alpha = Math.sqrt( 2 / ( power + 2 ) );
	const alphaT = alpha + ( 1 - alpha ) * strength * strength;
	return Math.max( 2 / ( alphaT * alphaT ) - 2, 0 );

}

/**
 * GGX's Fresnel scale (three.js's specularIntensity, F0 = 0.04 × it) that gives a Blinn-Phong lobe of
 * weight s and power m the same energy head-on: D_GGX ≈ (m + 2) / 2π (n·h)^m and V n·l ≈ 1/4, so
 * F ≈ 8 s / (m + 2). Kept within [0, 2.5].
 */
export function specularIntensityOf( weight: number, power: number ): number {

	return Math.min( Math.max( 200 * weight / ( power + 2 ), 0 ), 2.5 );

}

/** Whether a fit found its specular lobe; its sheen. */
export function hasSpecular( fit: ShadingFit | null | undefined ): fit is ShadingFit & { shininess: number } {

	return !! fit && fit.specular > 0 && typeof fit.shininess === 'number' && fit.shininess > 0;

}

export function hasSheen( fit: ShadingFit | null | undefined ): fit is ShadingFit & { sheen_roughness: number } {

	return !! fit && typeof fit.sheen_roughness === 'number' && Array.isArray( fit.sheen_colour )
		&& fit.sheen_colour.length === 3 && Math.max( ...fit.sheen_colour ) > 0;

}

/**
 * The parameters to draw with: each lobe the fit found comes from it (with `source` 'fitted'), each it
 * did not find — or every one without a fit, or with `source` 'fixed' — is today's default. A `power`
 * other than the default (40, what the URL leaves out) is the viewer's explicit choice and wins over
 * the fitted power.
 */
export function resolveShading(
	fit: ShadingFit | null | undefined, source: 'fitted' | 'fixed', power: number, into: ShadingParams = { ...FIXED_SHADING, sheenColor: [ 0.6, 0.6, 0.6 ] },
): ShadingParams {

	const colour = into.sheenColor; // kept: no allocation per call
	Object.assign( into, FIXED_SHADING );
	into.sheenColor = colour;
	colour[ 0 ] = FIXED_SHADING.sheenColor[ 0 ];
	colour[ 1 ] = FIXED_SHADING.sheenColor[ 1 ];
	colour[ 2 ] = FIXED_SHADING.sheenColor[ 2 ];
	into.power = power;
	into.roughness = FIXED_SHADING.roughness;
	if ( source === 'fixed' ) return into;
	if ( hasSpecular( fit ) ) {

		into.fitted = true;
		into.specularWeight = fit.specular;
		into.glossNormalised = true;
		if ( power === DEFAULT_POWER ) into.power = fit.shininess;
		into.roughness = shininessRoughness( into.power );
		into.specularIntensity = specularIntensityOf( fit.specular, into.power );
		if ( fit.anisotropy > 0 && fit.anisotropy_angle !== null ) {

			into.anisotropy = fit.anisotropy;
			into.anisotropyRotation = fit.anisotropy_angle * Math.PI / 180;

		}

	}

	if ( hasSheen( fit ) ) {

		into.fitted = true;
		into.sheen = 1;
		colour[ 0 ] = fit.sheen_colour[ 0 ];
		colour[ 1 ] = fit.sheen_colour[ 1 ];
		colour[ 2 ] = fit.sheen_colour[ 2 ];
		into.sheenRoughness = fit.sheen_roughness;

	}

	return into;

}

/**
 * The mean of an image's alpha channel (the web normal map's gloss), from a small copy; null when it
 * cannot be read (no canvas). Used to normalise the gloss map when the fit gives the sample's mean weight.
 */
export function meanAlpha( image: CanvasImageSource & { width: number; height: number } ): number | null {

	if ( typeof document === 'undefined' || ! image.width || ! image.height || ! isDrawable( image ) ) return null;
	const size = 64;
	const canvas = document.createElement( 'canvas' );
	canvas.width = canvas.height = size;
	const context = canvas.getContext( '2d', { willReadFrequently: true } );
	if ( ! context ) return null;
	context.clearRect( 0, 0, size, size );
	context.drawImage( image, 0, 0, size, size );
	const data = context.getImageData( 0, 0, size, size ).data;
	let sum = 0;
	for ( let i = 3; i < data.length; i += 4 ) sum += data[ i ];
	return sum / ( size * size * 255 );

}

/** Mip levels as the viewer uploads them (loading/textures.ts): RGBA8 texels, finest first. */
interface MipLevel { data: ArrayLike<number>; width: number; height: number }

function isDrawable( image: unknown ): boolean {

	return ( typeof ImageBitmap !== 'undefined' && image instanceof ImageBitmap )
		|| ( typeof HTMLImageElement !== 'undefined' && image instanceof HTMLImageElement )
		|| ( typeof HTMLCanvasElement !== 'undefined' && image instanceof HTMLCanvasElement )
		|| ( typeof OffscreenCanvas !== 'undefined' && image instanceof OffscreenCanvas );

}

/**
 * The mean alpha (the web normal map's gloss) of a texture: as its loader measured it
 * (`userData.meanAlpha`), else from its own mip chain when it has one — a level of at most 64 × 64
 * texels, whose filter keeps the mean — else from a small copy of its image.
 */
export function textureMeanAlpha( texture: { image: unknown; mipmaps?: unknown[]; userData?: Record<string, unknown> } ): number | null {

	const measured = texture.userData?.meanAlpha;
	if ( typeof measured === 'number' ) return measured;
	const levels = ( texture.mipmaps ?? [] ) as MipLevel[];
	const level = levels.find( ( candidate ) => candidate?.data && candidate.width * candidate.height <= 4096 );
	if ( level ) {

		let sum = 0;
		for ( let i = 3; i < level.data.length; i += 4 ) sum += level.data[ i ];
		return sum / ( level.width * level.height * 255 );

	}

	const image = texture.image as ( CanvasImageSource & { width: number; height: number } ) | null;
	return image ? meanAlpha( image ) : null;

}
