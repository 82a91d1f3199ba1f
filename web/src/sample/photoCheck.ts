// Check against the photographs: one of the capture's photographs beside a re-render of the flat
// swatch (the whole web albedo and normal map, once, head-on, orthographic) under that photograph's
// light — directional, no ambient: Lambert diffuse plus the classic shading's Blinn-Phong highlight
// scaled by the gloss map, in linear light — and their difference. Exposure and highlight level are
// fitted to the photo by least squares on linear luminance (photo ≈ a · diffuse + b · highlight, b ≥ 0):
// dark, glossy fabrics are mostly highlight, which a diffuse-only render cannot match.

import {
	LinearFilter, Mesh, NoColorSpace, OrthographicCamera, PlaneGeometry, Scene, ShaderMaterial, SRGBColorSpace,
	Texture, Vector3, WebGLRenderer,
} from 'three';

import { fetchBitmap } from '../viewer/loading/textures.js';
import { el, formatNumber } from './dom.js';
import { PhotoCheckZoom } from './PhotoCheckZoom.js';
import type { CaptureLight, FullSample } from './metadataPanel.js';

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
	uniform float component; // 0: diffuse (albedo · n·l); 1: highlight (gloss · (n·h)^power), grey
	uniform float specularPower;
	varying vec2 vUv;
	void main() {
		vec3 albedo = texture2D( albedoMap, vUv ).rgb; // decoded from sRGB by the sampler
		vec4 normalTexel = texture2D( normalMap, vUv );
		// The flat swatch's tangent frame is the capture frame: the tangent-space normal is the normal.
		vec3 n = normalize( normalTexel.xyz * 2.0 - 1.0 );
		float diffuse = max( dot( n, lightDirection ), 0.0 );
		vec3 h = normalize( lightDirection + vec3( 0.0, 0.0, 1.0 ) ); // the camera looks down −z
		float highlight = diffuse > 0.0 ? normalTexel.a * pow( max( dot( n, h ), 0.0 ), specularPower ) : 0.0;
		gl_FragColor = vec4( component < 0.5 ? albedo * diffuse : vec3( highlight ), 1.0 );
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
	const section = el( 'section', { class: 'photo-check', 'aria-label': 'Check against the photographs', 'data-photo-check': 'idle' },
		el( 'h2', {}, 'Check against the photographs' ),
		el( 'label', {}, 'Photograph ', select ),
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
	let run = 0;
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

			// Least squares on linear luminance: photo ≈ gain · diffuse + level · highlight, level ≥ 0.
			let pd = 0, dd = 0, ph = 0, hh = 0, dh = 0, photoSum = 0;
			const lum = ( d: Uint8ClampedArray, i: number ): number => 0.2126 * toLinear[ d[ i ] ] + 0.7152 * toLinear[ d[ i + 1 ] ] + 0.0722 * toLinear[ d[ i + 2 ] ];
			for ( let p = 0; p < count; p ++ ) {

				const yp = lum( photoPixels, 4 * p ), yd = lum( renderPixels, 4 * p ), yh = toLinear[ highlightPixels[ 4 * p ] ];
				pd += yp * yd; dd += yd * yd; ph += yp * yh; hh += yh * yh; dh += yd * yh;
				photoSum += yp;

			}

			const determinant = dd * hh - dh * dh;
			let gain = dd > 0 ? pd / dd : 1, level = 0;
			if ( determinant > 1e-12 * dd * hh ) {

				const g = ( pd * hh - ph * dh ) / determinant, l = ( ph * dd - pd * dh ) / determinant;
				if ( l > 0 && g > 0 ) {

					gain = g;
					level = l;

				}

			}

			const photoMean = photoSum / count;

			renderCanvas.width = diffCanvas.width = width;
			renderCanvas.height = diffCanvas.height = height;
			const renderContext = renderCanvas.getContext( '2d' )!, diffContext = diffCanvas.getContext( '2d' )!;
			const scaled = renderContext.createImageData( width, height ), diff = diffContext.createImageData( width, height );
			let absSum = 0, squareSum = 0;
			const perPixel = new Float32Array( count );
			for ( let p = 0; p < count; p ++ ) {

				let d = 0;
				for ( let c = 0; c < 3; c ++ ) {

					const i = 4 * p + c;
					const r = gain * toLinear[ renderPixels[ i ] ] + level * toLinear[ highlightPixels[ 4 * p ] ];
					scaled.data[ i ] = toSrgb8( r );
					const e = Math.abs( toLinear[ photoPixels[ i ] ] - r );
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

			renderContext.putImageData( scaled, 0, 0 );
			diffContext.putImageData( diff, 0, 0 );
			const meanPercent = photoMean > 0 ? 100 * absSum / count / photoMean : 0;
			const rmsPercent = photoMean > 0 ? 100 * Math.sqrt( squareSum / count ) / photoMean : 0;
			numbers.dataset.mean = meanPercent.toFixed( 3 );
			numbers.dataset.rms = rmsPercent.toFixed( 3 );
			numbers.dataset.gain = gain.toFixed( 4 );
			numbers.dataset.highlight = level.toFixed( 4 );
			numbers.dataset.photo = String( index );
			numbers.textContent = `Mean difference ${ formatNumber( meanPercent, 1 ) }%, RMS ${ formatNumber( rmsPercent, 1 ) }% of the photo's mean`
				+ ` (diffuse × ${ formatNumber( gain, 3 ) } for the exposure, highlight × ${ formatNumber( level, 3 ) }; ${ width } × ${ height } px).`;
			images.hidden = false;
			zoom.button.hidden = false;
			zoom.refresh();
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
