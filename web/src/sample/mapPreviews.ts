// Small previews of the sample's maps (albedo, normal, height, gloss), each linking to the full file,
// and the repeat size.
//
// Each map is shown as a person reads it, not as the browser would draw the file: the web normal map
// carries the gloss in its alpha (mostly low: an <img> of it is ~93 % transparent and looks blank), so
// the normals are drawn with their RGB as stored and alpha 1; gloss and height are each drawn as their
// own opaque greyscale image. The normals are read exactly as stored (no premultiplied alpha, which
// would round their RGB away under a low gloss): a PNG by `pngDecode.ts`, any other file through a
// WebGL texture read back; gloss and height (opaque files, or the alpha alone) the same way while small,
// else through a 2D canvas, exact for them. The result is encoded as a PNG here (fast-png) and
// shown as an <img> of it: like the albedo's, a plain image to the page. For PNG maps of up to a
// megapixel, no GPU context is made on the way (the 3D view is using the GPU process).

import { encode } from 'fast-png';

import { decodePng } from '../viewer/loading/pngDecode.js';
import type { FileLink, SampleRecord } from '../viewer/loading/sampleMaps.js';
import { el, formatNumber } from './dom.js';

type MapKind = 'albedo' | 'normal' | 'height' | 'gloss';

/** How a preview turns a file's RGBA into what is shown. */
type Transform = 'image' | 'opaque' | 'grey-red' | 'grey-alpha';

interface Source { role: string; transform: Transform }

/** Per map, the files it can be shown from, in order of preference, and its caption. */
const MAPS: [ MapKind, Source[], string ][] = [
	[ 'albedo', [ { role: 'web/albedo', transform: 'image' }, { role: 'map/albedo', transform: 'image' } ], 'Albedo (reflectance, sRGB)' ],
	[ 'normal', [ { role: 'web/normal', transform: 'opaque' }, { role: 'map/normal', transform: 'opaque' } ], 'Normal (tangent space, OpenGL)' ],
	[ 'height', [ { role: 'map/height', transform: 'grey-red' } ], 'Height (16-bit, high is light)' ],
	[ 'gloss', [ { role: 'map/gloss', transform: 'grey-red' }, { role: 'web/normal', transform: 'grey-alpha' } ], 'Gloss (glossy is light)' ],
];

/** Up to this many texels a gloss or height PNG is decoded on the page (a few ms), not by the browser. */
const DECODE_HERE_TEXELS = 1024 * 1024;

/** Longest side of a preview's pixels: the figure is ~10 rem wide; twice that covers a 2× screen. */
const PREVIEW_PX = 256;

export function mapPreviews( sample: SampleRecord ): HTMLElement {

	const grid = el( 'div', { class: 'map-previews' } );
	for ( const [ kind, sources, caption ] of MAPS ) {

		const source = sources.find( ( s ) => sample.files[ s.role ] );
		if ( ! source ) continue;
		const file = sample.files[ source.role ];
		const full = sample.files[ `map/${ kind }` ] ?? file;
		const size = file.width && file.height ? ` · ${ file.width } × ${ file.height } px` : '';
		const figure = el( 'figure', { class: 'map-preview', 'data-map': kind } );
		const image = el( 'img', { alt: `${ kind } map`, loading: 'eager', decoding: 'async', width: '96', height: '96' } );
		if ( source.transform === 'image' ) {

			image.src = file.url;

		} else {

			figure.dataset.preview = 'loading';
			drawPreview( file, source.transform ).then( ( blob ) => {

				const url = URL.createObjectURL( blob );
				image.addEventListener( 'load', () => { URL.revokeObjectURL( url ); figure.dataset.preview = 'ready'; }, { once: true } );
				image.src = url;

			} ).catch( () => {

				figure.dataset.preview = 'error';
				image.alt = `${ kind } map (could not be shown)`;

			} );

		}

		figure.append( el( 'a', { href: full.url, title: `Open the full ${ kind } map` }, image ), el( 'figcaption', {}, caption + size ) );
		grid.append( figure );

	}

	const repeat = sample.repeat?.x_mm && sample.repeat?.y_mm
		? `Repeat: ${ formatNumber( sample.repeat.x_mm ) } × ${ formatNumber( sample.repeat.y_mm ) } mm`
		: 'Repeat: none found';
	const area = sample.physical.width_mm && sample.physical.height_mm
		? ` · captured ${ formatNumber( sample.physical.width_mm, 1 ) } × ${ formatNumber( sample.physical.height_mm, 1 ) } mm` : '';
	return el( 'section', { class: 'sample-maps', 'aria-label': 'Maps' },
		el( 'h2', {}, 'Maps' ), grid, el( 'p', { class: 'repeat-size', 'data-field': 'repeat' }, repeat + area ) );

}

/** Fetches a map, reads its pixels as stored, transforms them and returns them as a PNG. */
async function drawPreview( file: FileLink, transform: Transform ): Promise<Blob> {

	const response = await fetch( file.url );
	if ( ! response.ok ) throw new Error( `HTTP ${ response.status }` );
	const bytes = new Uint8Array( await response.arrayBuffer() );
	const longest = Math.max( file.width ?? 0, file.height ?? 0 );
	const scale = longest > PREVIEW_PX ? PREVIEW_PX / longest : 1;
	const pixels = await readPixels( bytes, transform, scale, file );
	applyTransform( pixels.data, transform );
	// Encoded here, not by a canvas: Chromium backs a 2D canvas with a GPU context, which waits on the GPU
	// process the 3D view is using.
	const shown = shrink( pixels, PREVIEW_PX );
	const png = encode( { width: shown.width, height: shown.height, data: new Uint8Array( shown.data.buffer, shown.data.byteOffset, shown.data.length ), depth: 8, channels: 4 } );
	return new Blob( [ png as Uint8Array<ArrayBuffer> ], { type: 'image/png' } );

}

interface Pixels { data: Uint8ClampedArray; width: number; height: number }

/** The pixels at most `longest` on their longer side: each one the mean of the pixels it covers. */
export function shrink( pixels: Pixels, longest: number ): Pixels {

	const { width, height, data } = pixels;
	if ( Math.max( width, height ) <= longest ) return pixels;
	const factor = longest / Math.max( width, height );
	const tw = Math.max( 1, Math.round( width * factor ) ), th = Math.max( 1, Math.round( height * factor ) );
	const out = new Uint8ClampedArray( tw * th * 4 );
	for ( let y = 0; y < th; y ++ ) {

		const y0 = Math.floor( y * height / th ), y1 = Math.max( y0 + 1, Math.floor( ( y + 1 ) * height / th ) );
		for ( let x = 0; x < tw; x ++ ) {

			const x0 = Math.floor( x * width / tw ), x1 = Math.max( x0 + 1, Math.floor( ( x + 1 ) * width / tw ) );
			let r = 0, g = 0, b = 0, a = 0;
			for ( let v = y0; v < y1; v ++ ) for ( let u = x0; u < x1; u ++ ) {

				const i = ( v * width + u ) * 4;
				r += data[ i ]; g += data[ i + 1 ]; b += data[ i + 2 ]; a += data[ i + 3 ];

			}

			const n = ( y1 - y0 ) * ( x1 - x0 ), o = ( y * tw + x ) * 4;
			out[ o ] = r / n; out[ o + 1 ] = g / n; out[ o + 2 ] = b / n; out[ o + 3 ] = a / n;

		}

	}

	return { data: out, width: tw, height: th };

}

/** Makes RGBA pixels opaque (alpha 255), or grey from their red or alpha channel, in place. */
export function applyTransform( data: Uint8ClampedArray, transform: Transform ): void {

	for ( let i = 0; i < data.length; i += 4 ) {

		if ( transform === 'grey-red' || transform === 'grey-alpha' ) {

			const v = transform === 'grey-red' ? data[ i ] : data[ i + 3 ];
			data[ i ] = data[ i + 1 ] = data[ i + 2 ] = v;

		}

		data[ i + 3 ] = 255;

	}

}

/**
 * A file's RGBA exactly as stored, top row first (already at `scale` where the browser decodes it).
 * Where the RGB under a low alpha is what is shown (the normal map: `'opaque'`), a PNG is decoded here
 * (`pngDecode.ts`: no premultiplication, no GPU context), any other file read through a WebGL texture.
 * Gloss and height (opaque files, or the alpha alone) are decoded here too while they are small; a
 * larger one is shrunk while the browser decodes it and read through a 2D canvas (exact for them) —
 * which may wait on the GPU process for the decoded bitmap.
 */
async function readPixels( bytes: Uint8Array, transform: Transform, scale: number, file: FileLink ): Promise<Pixels> {

	// Decoded here: the normal map whatever its size (its RGB under alpha), others while that is cheap.
	const texels = ( file.width ?? Infinity ) * ( file.height ?? Infinity );
	if ( transform === 'opaque' || texels <= DECODE_HERE_TEXELS ) {

		const png = decodePng( bytes );
		if ( png ) return { data: new Uint8ClampedArray( png.data.buffer, png.data.byteOffset, png.data.length ), width: png.width, height: png.height };

	}

	// Shrink while decoding when the file is large (the record knows its size).
	const options: ImageBitmapOptions = { premultiplyAlpha: 'none', colorSpaceConversion: 'none' };
	if ( scale < 1 && file.width && file.height ) {

		options.resizeWidth = Math.max( 1, Math.round( file.width * scale ) );
		options.resizeHeight = Math.max( 1, Math.round( file.height * scale ) );
		options.resizeQuality = 'medium';

	}

	const bitmap = await createImageBitmap( new Blob( [ bytes as Uint8Array<ArrayBuffer> ] ), options );
	try {

		const { width, height } = bitmap;
		const exact = transform === 'opaque' ? readWithWebGL( bitmap ) : null;
		if ( exact ) return { data: exact, width, height };
		const canvas = document.createElement( 'canvas' );
		canvas.width = width;
		canvas.height = height;
		const context = canvas.getContext( '2d', { willReadFrequently: true } )!;
		context.drawImage( bitmap, 0, 0 );
		return context.getImageData( 0, 0, width, height );

	} finally {

		bitmap.close();

	}

}

/**
 * Reads a bitmap through a WebGL texture: uploaded without premultiplying, so RGB survives any alpha
 * (a 2D canvas stores premultiplied colour and would lose it where alpha is low). Null without WebGL.
 */
function readWithWebGL( bitmap: ImageBitmap ): Uint8ClampedArray<ArrayBuffer> | null {
	const canvas = document.createElement( 'canvas' );
	const gl = canvas.getContext( 'webgl2' ) ?? canvas.getContext( 'webgl' );
	if ( ! gl ) return null;
	try {

		const texture = gl.createTexture();
		gl.bindTexture( gl.TEXTURE_2D, texture );
		gl.pixelStorei( gl.UNPACK_FLIP_Y_WEBGL, false );
		gl.pixelStorei( gl.UNPACK_PREMULTIPLY_ALPHA_WEBGL, false );
		gl.pixelStorei( gl.UNPACK_COLORSPACE_CONVERSION_WEBGL, gl.NONE );
		gl.texImage2D( gl.TEXTURE_2D, 0, gl.RGBA, gl.RGBA, gl.UNSIGNED_BYTE, bitmap );
		const framebuffer = gl.createFramebuffer();
		gl.bindFramebuffer( gl.FRAMEBUFFER, framebuffer );
		gl.framebufferTexture2D( gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, texture, 0 );
		if ( gl.checkFramebufferStatus( gl.FRAMEBUFFER ) !== gl.FRAMEBUFFER_COMPLETE ) return null;
		// Texture row 0 is the bitmap's top row, and readPixels starts at row 0: top row first.
		const data = new Uint8ClampedArray( bitmap.width * bitmap.height * 4 );
		gl.readPixels( 0, 0, bitmap.width, bitmap.height, gl.RGBA, gl.UNSIGNED_BYTE, data );
		gl.deleteFramebuffer( framebuffer );
		gl.deleteTexture( texture );
		return gl.getError() === gl.NO_ERROR ? data : null;

	} finally {

		// Contexts are few (the viewer and the photo check need theirs): give this one back now.
		gl.getExtension( 'WEBGL_lose_context' )?.loseContext();

	}

}
