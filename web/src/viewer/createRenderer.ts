import { SRGBColorSpace, WebGLRenderer } from 'three';

/** Thrown when the browser cannot draw (no WebGL 2). */
export class ViewerUnavailableError extends Error {

	constructor( reason: string ) {

		super( `This browser cannot show the 3D view: ${ reason }` );
		this.name = 'ViewerUnavailableError';

	}

}

export interface RendererOptions {
	/** Multisampled edges. Default true. */
	antialias?: boolean;
	/** Cap on devicePixelRatio (software GL and phones pay for every pixel). Default 2. */
	maxPixelRatio?: number;
	/**
	 * Anisotropic filtering of the maps (sharp cloth at grazing angles). Default the GPU's most
	 * (`getMaxAnisotropy()`) and 1 on a software renderer (SwiftShader, llvmpipe), where 8× doubles
	 * the time of every frame.
	 */
	anisotropy?: number;
}

/**
 * A WebGL 2 renderer on `canvas` (sRGB output, the pixel ratio capped) and the anisotropic filtering its
 * maps should use: the GPU's most, but 1 on a software renderer (SwiftShader, llvmpipe), where 8× doubles
 * the time of every frame. Throws `ViewerUnavailableError` when the browser has no WebGL 2.
 */
export function createRenderer( canvas: HTMLCanvasElement, options: RendererOptions = {} ): { renderer: WebGLRenderer; anisotropy: number } {

	const antialias = options.antialias ?? true;
	const context = canvas.getContext( 'webgl2', { antialias, alpha: false } );
	if ( ! context ) throw new ViewerUnavailableError( 'WebGL 2 is not available or is turned off.' );
	let renderer: WebGLRenderer;
	try {

		renderer = new WebGLRenderer( { canvas, context, antialias } );

	} catch ( error ) {

		throw new ViewerUnavailableError( ( error as Error ).message );

	}

	renderer.outputColorSpace = SRGBColorSpace;
	renderer.setPixelRatio( Math.min( window.devicePixelRatio || 1, options.maxPixelRatio ?? 2 ) );
	const maxAnisotropy = renderer.capabilities.getMaxAnisotropy();
	const anisotropy = Math.min( options.anisotropy ?? ( isSoftwareRenderer( context ) ? 1 : maxAnisotropy ), maxAnisotropy );
	return { renderer, anisotropy };

}

/** Whether the context renders on the CPU (where every texel fetched costs frame time). */
function isSoftwareRenderer( gl: WebGL2RenderingContext ): boolean {

	// Firefox reports the real renderer in RENDERER (and deprecates the debug extension); Chrome still
	// says "WebKit WebGL" there and tells it through the extension.
	let name = String( gl.getParameter( gl.RENDERER ) );
	if ( /^webkit webgl$/i.test( name ) ) {

		const debug = gl.getExtension( 'WEBGL_debug_renderer_info' );
		if ( debug ) name = String( gl.getParameter( debug.UNMASKED_RENDERER_WEBGL ) );

	}

	return /swiftshader|llvmpipe|softpipe|software/i.test( name );

}
