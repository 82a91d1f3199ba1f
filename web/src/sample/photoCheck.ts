// Check against the photographs: one of the capture's photographs beside a re-render of the flat
// swatch (the whole web albedo and normal map, once, head-on, orthographic) under that photograph's
// light — directional, no ambient, in linear light — and their difference, two ways:
//
// * with the sample's fitted material (selvedge.capture.material, stored at ingest): Lambert diffuse
//   plus the fit's specular lobe (weight, Blinn-Phong power, Ashikhmin–Shirley anisotropy) and Charlie
//   sheen (colour, roughness), exactly the fit's model; only the exposure is fitted to the photo, one
//   gain by least squares on linear luminance (photo ≈ a · render);
// * with the fixed parameters (no fit needed): Lambert diffuse plus the classic shading's Blinn-Phong
//   highlight of power 40 scaled by the gloss map, exposure and highlight level both fitted to the photo
//   (photo ≈ a · diffuse + b · highlight, b ≥ 0).
//
// Both figures are shown; the images show the fitted one unless the person picks the fixed one.
// selvedge.capture.material.photo_check computes the same numbers in Python (the tests compare them).

import {
	LinearFilter, Mesh, NoColorSpace, OrthographicCamera, PlaneGeometry, Scene, ShaderMaterial, SRGBColorSpace,
	Texture, Vector3, WebGLRenderer,
} from 'three';

import { fetchBitmap } from '../viewer/loading/textures.js';
import { el, formatNumber } from './dom.js';
import { PhotoCheckZoom } from './PhotoCheckZoom.js';
import type { CaptureLight, FullSample } from './metadataPanel.js';
import { anisotropicExponent, hasSheen, hasSpecular, type ShadingFit } from '../viewer/shading/fittedMaterial.js';

const vertexShader = /* glsl */`
	varying vec2 vUv;
	void main() {
		vUv = uv;
		gl_Position = vec4( position.xy, 0.0, 1.0 );
	}
`;

const fragmentShader = /* glsl */`
	uniform sampler2D albedoMap;
	uniform sampler2D normalMap;
	uniform vec3 lightDirection; // toward the light, capture frame (x right, y up, z to the camera)
	uniform float component; // 0: diffuse (albedo · n·l); 1: highlight (gloss · (n·h)^power), grey; 2: the fitted model
	uniform float specularPower;
	uniform float fitSpecular; // the fit's weight s (0: no lobe), power m across and m_t along the direction
	uniform float fitPower;
	uniform float fitPowerAlong;
	uniform vec3 fitDirection; // the anisotropy direction in the image plane (x, y, 0); zero: isotropic
	uniform vec3 fitSheenColour;
	uniform float fitSheenRoughness; // 0: no sheen
	varying vec2 vUv;
	const float SELVEDGE_PI = 3.141592653589793;

	// selvedge.capture.material.specular_lobe: max(0, n·h)^e(h), Ashikhmin–Shirley e along fitDirection.
	float fittedLobe( vec3 n, vec3 h ) {
		float ndoth = dot( n, h );
		float floorValue = pow( 1e-30, 1.0 / max( fitPower, 1e-6 ) );
		if ( ndoth <= floorValue ) return 0.0;
		float exponent = fitPower;
		if ( dot( fitDirection, fitDirection ) > 0.0 ) {
			vec3 t = fitDirection - dot( n, fitDirection ) * n;
			t /= max( length( t ), 1e-12 );
			float ht = dot( h, t );
			float across = max( 1.0 - ndoth * ndoth, 0.0 );
			float share = across > 1e-12 ? min( ht * ht / across, 1.0 ) : 0.5;
			exponent = fitPowerAlong * share + fitPower * ( 1.0 - share );
		}
		return pow( ndoth, exponent );
	}

	// selvedge.capture.material.charlie_sheen: π D_Charlie(n·h) V_Neubelt(n·l, n·v) max(0, n·l).
	float fittedSheen( float ndoth, float ndotl, float ndotv ) {
		float invAlpha = 1.0 / ( fitSheenRoughness * fitSheenRoughness );
		float sin2 = max( 1.0 - ndoth * ndoth, 0.0078125 );
		float distribution = ( 2.0 + invAlpha ) * pow( sin2, 0.5 * invAlpha ) / ( 2.0 * SELVEDGE_PI );
		float nl = max( ndotl, 0.0 );
		float nv = clamp( ndotv, 1e-4, 1.0 );
		return SELVEDGE_PI * distribution * nl / ( 4.0 * ( nl + nv - nl * nv ) );
	}

	void main() {
		vec3 albedo = texture2D( albedoMap, vUv ).rgb; // decoded from sRGB by the sampler
		vec4 normalTexel = texture2D( normalMap, vUv );
		// The flat swatch's tangent frame is the capture frame: the tangent-space normal is the normal.
		vec3 n = normalize( normalTexel.xyz * 2.0 - 1.0 );
		float diffuse = max( dot( n, lightDirection ), 0.0 );
		vec3 h = normalize( lightDirection + vec3( 0.0, 0.0, 1.0 ) ); // the camera looks down −z
		float highlight = diffuse > 0.0 ? normalTexel.a * pow( max( dot( n, h ), 0.0 ), specularPower ) : 0.0;
		vec3 colour = albedo * diffuse;
		if ( component > 1.5 ) {
			if ( diffuse > 0.0 ) {
				if ( fitSpecular > 0.0 ) colour += vec3( fitSpecular * fittedLobe( n, h ) );
				if ( fitSheenRoughness > 0.0 ) colour += fitSheenColour * fittedSheen( dot( n, h ), dot( n, lightDirection ), n.z );
			}
		} else if ( component > 0.5 ) {
			colour = vec3( highlight );
		}
		gl_FragColor = vec4( colour, 1.0 );
		#include <colorspace_fragment>
	}
`;

const toLinear = new Float32Array( 256 ).map( ( _, i ) => {

	const c = i / 255;
	return c <= 0.04045 ? c / 12.92 : Math.pow( ( c + 0.055 ) / 1.055, 2.4 );

} );

const toSrgb8 = ( v: number ): number => {

	const c = Math.min( Math.max( v, 0 ), 1 );
	return Math.round( 255 * ( c <= 0.0031308 ? c * 12.92 : 1.055 * Math.pow( c, 1 / 2.4 ) - 0.055 ) );

};

/** A perceptual ramp (dark blue → teal → yellow) for t in [0, 1]. */
function ramp( t: number ): [ number, number, number ] {

	const stops: [ number, number, number ][] = [ [ 13, 8, 64 ], [ 40, 90, 140 ], [ 32, 160, 130 ], [ 150, 210, 60 ], [ 253, 231, 37 ] ];
	const x = Math.min( Math.max( t, 0 ), 1 ) * ( stops.length - 1 );
	const i = Math.min( Math.floor( x ), stops.length - 2 ), f = x - i;
	const a = stops[ i ], b = stops[ i + 1 ];
	return [ a[ 0 ] + ( b[ 0 ] - a[ 0 ] ) * f, a[ 1 ] + ( b[ 1 ] - a[ 1 ] ) * f, a[ 2 ] + ( b[ 2 ] - a[ 2 ] ) * f ];

}

/** The classic shading's default Blinn-Phong exponent (the viewer's `power`). */
const SPECULAR_POWER = 40;

/** The difference that maps to the top of the ramp, as a fraction of the photo's mean. */
const RAMP_FULL = 0.5;

export interface PhotoCheckResult { gain: number; meanPercent: number; rmsPercent: number }

/** One re-render against the photo: its exposure gain (and highlight level, fixed only), figures and images. */
interface Comparison extends PhotoCheckResult { level: number; scaled: ImageData; diff: ImageData }

/**
 * The re-render (8-bit sRGB pixels as the GPU wrote them) against the photo (linear RGB): with a
 * highlight render, photo ≈ gain · render + level · highlight on linear luminance (level ≥ 0), else
 * photo ≈ gain · render; then the mean and RMS of |photo − scaled render| per channel, in % of the
 * photo's mean luminance, and the images to show.
 */
function compare( photo: Float32Array, render: Uint8ClampedArray, highlight: Uint8ClampedArray | null, width: number, height: number ): Comparison {

	const count = width * height;
	let pd = 0, dd = 0, ph = 0, hh = 0, dh = 0, photoSum = 0;
	for ( let p = 0; p < count; p ++ ) {

		const yp = 0.2126 * photo[ 3 * p ] + 0.7152 * photo[ 3 * p + 1 ] + 0.0722 * photo[ 3 * p + 2 ];
		const yd = 0.2126 * toLinear[ render[ 4 * p ] ] + 0.7152 * toLinear[ render[ 4 * p + 1 ] ] + 0.0722 * toLinear[ render[ 4 * p + 2 ] ];
		const yh = highlight ? toLinear[ highlight[ 4 * p ] ] : 0;
		pd += yp * yd; dd += yd * yd; ph += yp * yh; hh += yh * yh; dh += yd * yh;
		photoSum += yp;

	}

	const determinant = dd * hh - dh * dh;
	let gain = dd > 0 ? pd / dd : 1, level = 0;
	if ( highlight && determinant > 1e-12 * dd * hh ) {

		const g = ( pd * hh - ph * dh ) / determinant, l = ( ph * dd - pd * dh ) / determinant;
		if ( l > 0 && g > 0 ) {

			gain = g;
			level = l;

		}

	}

	const photoMean = photoSum / count;
	const scaled = new ImageData( width, height ), diff = new ImageData( width, height );
	let absSum = 0, squareSum = 0;
	const perPixel = new Float32Array( count );
	for ( let p = 0; p < count; p ++ ) {

		let d = 0;
		const h = highlight ? level * toLinear[ highlight[ 4 * p ] ] : 0;
		for ( let c = 0; c < 3; c ++ ) {

			const i = 4 * p + c;
			const r = gain * toLinear[ render[ i ] ] + h;
			scaled.data[ i ] = toSrgb8( r );
			const e = Math.abs( photo[ 3 * p + c ] - r );
			d += e / 3;
			squareSum += e * e / 3;

		}

		scaled.data[ 4 * p + 3 ] = 255;
		perPixel[ p ] = d;
		absSum += d;

	}

	for ( let p = 0; p < count; p ++ ) {

		const [ r, g, b ] = ramp( photoMean > 0 ? perPixel[ p ] / ( RAMP_FULL * photoMean ) : 0 );
		diff.data[ 4 * p ] = r;
		diff.data[ 4 * p + 1 ] = g;
		diff.data[ 4 * p + 2 ] = b;
		diff.data[ 4 * p + 3 ] = 255;

	}

	return {
		gain, level, scaled, diff,
		meanPercent: photoMean > 0 ? 100 * absSum / count / photoMean : 0,
		rmsPercent: photoMean > 0 ? 100 * Math.sqrt( squareSum / count ) / photoMean : 0,
	};

}

function lightLabel( light: CaptureLight, index: number ): string {

	const angles = light.tilt_deg != null && light.slant_deg != null
		? `tilt ${ formatNumber( light.tilt_deg, 0 ) }°, slant ${ formatNumber( light.slant_deg, 0 ) }°` : light.direction.map( ( v ) => formatNumber( v, 2 ) ).join( ', ' );
	return `Photo ${ index + 1 }: ${ angles }`;

}

/**
 * The photo check section, or null when the sample has no photographs with known lights. Renders when
 * it first scrolls into view (the 3D viewer gets the machine first). `[data-photo-check]` on the section:
 * "idle" | "loading" | "ready" | "error"; the numbers are in `.photo-check-numbers` (data-mean, data-rms, data-gain).
 * `onPhotoChosen` is called with the light of each photograph the person chooses (the page moves the
 * viewer's light there, so the view and the photograph can be compared under one light).
 */
export function photoCheck(
	sample: FullSample, options: { onPhotoChosen?: ( light: CaptureLight ) => void } = {},
): { element: HTMLElement; dispose: () => void } | null {

	const lights = sample.capture?.lights ?? [];
	const photos = lights.map( ( light, k ) => ( { light, file: sample.files[ `photo/web/${ String( k ).padStart( 2, '0' ) }` ] } ) )
		.filter( ( p ) => p.file && Array.isArray( p.light.direction ) );
	const albedoFile = sample.files[ 'web/albedo' ], normalFile = sample.files[ 'web/normal' ];
	if ( ! photos.length || ! albedoFile || ! normalFile ) return null;

	const select = el( 'select', { name: 'photo', 'aria-label': 'Photograph' } );
	photos.forEach( ( p, i ) => select.append( el( 'option', { value: String( i ) }, lightLabel( p.light, lights.indexOf( p.light ) ) ) ) );
	const photoCanvas = el( 'canvas', { class: 'photo-check-photo', 'aria-label': 'The photograph' } );
	const renderCanvas = el( 'canvas', { class: 'photo-check-render', 'aria-label': 'The re-render under its light' } );
	const diffCanvas = el( 'canvas', { class: 'photo-check-diff', 'aria-label': 'Their difference' } );
	const numbers = el( 'p', { class: 'photo-check-numbers', role: 'status' } );
	const stored = sample.material ?? null;
	const fit: ShadingFit | null = hasSpecular( stored ) || hasSheen( stored ) ? stored : null;
	const choice = el( 'fieldset', { class: 'photo-check-choice', hidden: '' },
		el( 'legend', {}, 'Re-render with' ),
		el( 'label', {}, el( 'input', { type: 'radio', name: 'photo-check-material', value: 'fitted', checked: '' } ), ' the fitted material' ),
		el( 'label', {}, el( 'input', { type: 'radio', name: 'photo-check-material', value: 'fixed' } ), ' the fixed parameters' ) );
	const section = el( 'section', { class: 'photo-check', 'aria-label': 'Check against the photographs', 'data-photo-check': 'idle' },
		el( 'h2', {}, 'Check against the photographs' ),
		el( 'label', {}, 'Photograph ', select ),
		choice,
		el( 'div', { class: 'photo-check-images', hidden: '' },
			el( 'figure', {}, photoCanvas, el( 'figcaption', {}, 'Photograph' ) ),
			el( 'figure', {}, renderCanvas, el( 'figcaption', {}, 'Re-render' ) ),
			el( 'figure', {}, diffCanvas, el( 'figcaption', {}, `|difference| (yellow ≥ ${ RAMP_FULL * 100 }% of the mean)` ) ) ),
		numbers );
	const zoom = new PhotoCheckZoom( [
		{ label: 'Photograph', key: 'photo', canvas: photoCanvas },
		{ label: 'Re-render', key: 'render', canvas: renderCanvas },
		{ label: 'Difference', key: 'diff', canvas: diffCanvas },
	] );
	zoom.button.hidden = true;
	section.append( zoom.button, zoom.dialog );

	// Shown once there is a result: never a blank canvas.
	const images = section.querySelector<HTMLElement>( '.photo-check-images' )!;
	let renderer: WebGLRenderer | null = null;
	let results: { fitted: Comparison | null; fixed: Comparison } | null = null;
	let run = 0;

	/** Puts the chosen comparison (fitted unless the fixed one is picked, or there is no fit) on show. */
	const showResult = (): void => {

		if ( ! results ) return;
		const picked = choice.querySelector<HTMLInputElement>( 'input:checked' )?.value;
		const shown = results.fitted && picked !== 'fixed' ? results.fitted : results.fixed;
		renderCanvas.getContext( '2d' )!.putImageData( shown.scaled, 0, 0 );
		diffCanvas.getContext( '2d' )!.putImageData( shown.diff, 0, 0 );
		numbers.dataset.shown = shown === results.fitted ? 'fitted' : 'fixed';
		numbers.dataset.mean = shown.meanPercent.toFixed( 3 );
		numbers.dataset.rms = shown.rmsPercent.toFixed( 3 );
		numbers.dataset.gain = shown.gain.toFixed( 4 );
		zoom.refresh();

	};
	choice.addEventListener( 'change', showResult );
	let disposed = false;

	const show = async ( index: number ): Promise<void> => {

		const mine = ++ run;
		section.dataset.photoCheck = 'loading';
		const { light, file } = photos[ index ];
		const loaded: ImageBitmap[] = [];
		const disposables: { dispose(): void }[] = [];
		try {

			const [ photo, albedo, normal ] = await Promise.all( [
				fetch( file.url ).then( ( r ) => {

					if ( ! r.ok ) throw new Error( `the photograph could not be loaded (HTTP ${ r.status })` );
					return r.blob();

				} ).then( ( blob ) => createImageBitmap( blob ) ),
				fetchBitmap( albedoFile.url, 'albedo map' ),
				fetchBitmap( normalFile.url, 'normal map' ),
			] );
			loaded.push( photo, albedo, normal );
			if ( mine !== run || disposed ) return;

			const width = photo.width, height = photo.height;
			renderer ??= new WebGLRenderer( { antialias: false, preserveDrawingBuffer: true, alpha: false } );
			renderer.setPixelRatio( 1 );
			renderer.setSize( width, height, false );
			renderer.outputColorSpace = SRGBColorSpace;

			const texture = ( bitmap: ImageBitmap, srgb: boolean ): Texture => {

				const t = new Texture( bitmap );
				t.flipY = false; // flipped while decoding: row 0 is the bottom, v up
				t.colorSpace = srgb ? SRGBColorSpace : NoColorSpace;
				t.minFilter = t.magFilter = LinearFilter;
				t.generateMipmaps = false;
				t.premultiplyAlpha = false;
				t.needsUpdate = true;
				disposables.push( t );
				return t;

			};

			const direction = new Vector3( ...light.direction ).normalize();
			const material = new ShaderMaterial( {
				vertexShader, fragmentShader,
				uniforms: {
					albedoMap: { value: texture( albedo, true ) },
					normalMap: { value: texture( normal, false ) },
					lightDirection: { value: direction },
					component: { value: 0 },
					specularPower: { value: SPECULAR_POWER },
					fitSpecular: { value: hasSpecular( fit ) ? fit.specular : 0 },
					fitPower: { value: hasSpecular( fit ) ? fit.shininess : 1 },
					fitPowerAlong: { value: hasSpecular( fit ) ? anisotropicExponent( fit.shininess, fit.anisotropy ) : 1 },
					fitDirection: { value: hasSpecular( fit ) && fit.anisotropy > 0 && fit.anisotropy_angle !== null
						? new Vector3( Math.cos( fit.anisotropy_angle * Math.PI / 180 ), Math.sin( fit.anisotropy_angle * Math.PI / 180 ), 0 )
						: new Vector3( 0, 0, 0 ) },
					fitSheenColour: { value: new Vector3( ...( hasSheen( fit ) ? fit.sheen_colour.slice( 0, 3 ) as [ number, number, number ] : [ 0, 0, 0 ] ) ) },
					fitSheenRoughness: { value: hasSheen( fit ) ? fit.sheen_roughness : 0 },
				},
			} );
			const geometry = new PlaneGeometry( 2, 2 );
			disposables.push( material, geometry );
			const scene = new Scene();
			scene.add( new Mesh( geometry, material ) );
			const camera = new OrthographicCamera( - 1, 1, 1, - 1, 0, 1 );
			renderer.render( scene, camera );

			const pixels = ( source: CanvasImageSource, canvas?: HTMLCanvasElement ): Uint8ClampedArray => {

				const c = canvas ?? document.createElement( 'canvas' );
				c.width = width;
				c.height = height;
				const context = c.getContext( '2d', { willReadFrequently: true } )!;
				context.drawImage( source, 0, 0, width, height );
				return context.getImageData( 0, 0, width, height ).data;

			};

			const photoPixels = pixels( photo, photoCanvas );
			const renderPixels = pixels( renderer.domElement );
			material.uniforms.component.value = 1;
			renderer.render( scene, camera );
			const highlightPixels = pixels( renderer.domElement );
			const count = width * height;
			const photoLinear = new Float32Array( 3 * count );
			for ( let p = 0; p < count; p ++ ) for ( let c = 0; c < 3; c ++ ) photoLinear[ 3 * p + c ] = toLinear[ photoPixels[ 4 * p + c ] ];
			const fixed = compare( photoLinear, renderPixels, highlightPixels, width, height );
			let fitted: Comparison | null = null;
			if ( fit ) {

				material.uniforms.component.value = 2;
				renderer.render( scene, camera );
				fitted = compare( photoLinear, pixels( renderer.domElement ), null, width, height );

			}

			results = { fitted, fixed };
			renderCanvas.width = diffCanvas.width = width;
			renderCanvas.height = diffCanvas.height = height;
			const figure = ( r: Comparison ): string => `mean difference ${ formatNumber( r.meanPercent, 1 ) }%, RMS ${ formatNumber( r.rmsPercent, 1 ) }%`;
			numbers.dataset.photo = String( index );
			numbers.dataset.meanFixed = fixed.meanPercent.toFixed( 3 );
			numbers.dataset.rmsFixed = fixed.rmsPercent.toFixed( 3 );
			numbers.dataset.gainFixed = fixed.gain.toFixed( 4 );
			numbers.dataset.highlight = fixed.level.toFixed( 4 );
			if ( fitted ) {

				numbers.dataset.meanFitted = fitted.meanPercent.toFixed( 3 );
				numbers.dataset.rmsFitted = fitted.rmsPercent.toFixed( 3 );
				numbers.dataset.gainFitted = fitted.gain.toFixed( 4 );

			} else {

				delete numbers.dataset.meanFitted;
				delete numbers.dataset.rmsFitted;
				delete numbers.dataset.gainFitted;

			}

			numbers.textContent = ( fitted
				? `Fitted material: ${ figure( fitted ) } of the photo's mean (exposure × ${ formatNumber( fitted.gain, 3 ) }). `
				: 'No fitted material for this sample. ' )
				+ `Fixed parameters: ${ figure( fixed ) } (diffuse × ${ formatNumber( fixed.gain, 3 ) } for the exposure, highlight × ${ formatNumber( fixed.level, 3 ) }; ${ width } × ${ height } px).`;
			choice.hidden = ! fitted;
			showResult();
			images.hidden = false;
			zoom.button.hidden = false;
			section.dataset.photoCheck = 'ready';

		} catch ( error ) {

			if ( mine !== run ) return;
			images.hidden = true;
			numbers.textContent = `The check could not be made: ${ ( error as Error ).message }`;
			section.dataset.photoCheck = 'error';

		} finally {

			for ( const d of disposables ) d.dispose();
			for ( const b of loaded ) b.close();
			renderer?.renderLists.dispose();

		}

	};

	select.addEventListener( 'change', () => {

		const index = Number( select.value );
		options.onPhotoChosen?.( photos[ index ].light );
		void show( index );

	} );

	let observer: IntersectionObserver | null = new IntersectionObserver( ( entries ) => {

		if ( ! entries.some( ( e ) => e.isIntersecting ) ) return;
		observer?.disconnect();
		observer = null;
		void show( Number( select.value ) );

	} );
	observer.observe( section );

	return {
		element: section,
		dispose: () => {

			disposed = true;
			observer?.disconnect();
			renderer?.dispose();
			renderer?.forceContextLoss();
			renderer = null;

		},
	};

}
