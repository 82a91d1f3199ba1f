// The viewer's canvas and its WebGL 2 context, made before the viewer's code has loaded (`main.ts`).
// Creating a WebGL context blocks the thread on the GPU process, and on a software renderer at a
// cold start that takes hundreds of milliseconds; made first, it overlaps the download and compilation
// of the page's code (three.js among it) and the sample's record instead of following them. This
// module imports nothing, so the page's entry can use it without loading three.js.

/** The WebGL 2 context attributes the viewer draws with. */
export function viewerContextAttributes( antialias = true ): WebGLContextAttributes {

	return { antialias, alpha: false };

}

/**
 * A canvas with the viewer's WebGL 2 context (for `ViewerOptions.canvas`); the canvas alone where there
 * is no WebGL 2 (the viewer then says so).
 */
export function createViewerCanvas( antialias = true ): HTMLCanvasElement {

	const canvas = document.createElement( 'canvas' );
	try {

		canvas.getContext( 'webgl2', viewerContextAttributes( antialias ) );

	} catch {

		// The viewer asks again and reports it.

	}

	return canvas;

}
