import { readFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';
import type { Plugin } from 'vite';
import { defineConfig } from 'vitest/config';

const root = fileURLToPath( new URL( '.', import.meta.url ) );
const page = ( name: string ): string => fileURLToPath( new URL( name, import.meta.url ) );

// Swagger UI for the API docs (/docs, served by the server from this build's swagger-ui/ folder, so the
// docs work offline and under a 'self'-only policy): the npm package's bundle, stylesheet and favicon,
// copied as they are (less the stylesheet's source-map comment: the map is not shipped), with its licence.
const SWAGGER_UI_FILES = [
	'swagger-ui-bundle.js', 'swagger-ui.css', 'favicon-32x32.png', 'LICENSE', 'NOTICE', 'swagger-ui-bundle.js.LICENSE.txt',
];

function swaggerUi(): Plugin {

	const folder = dirname( createRequire( import.meta.url ).resolve( 'swagger-ui-dist/package.json' ) );
	return {
		name: 'selvedge-swagger-ui',
		apply: 'build',
		generateBundle() {

			for ( const name of SWAGGER_UI_FILES ) {

				let source: string | Buffer = readFileSync( join( folder, name ) );
				if ( name.endsWith( '.css' ) ) source = source.toString( 'utf8' ).replace( /\/\*# sourceMappingURL=[^*]*\*\/\s*$/, '' );
				this.emitFile( { type: 'asset', fileName: `swagger-ui/${ name }`, source } );

			}

		},
	};

}

// The build goes into the Python package (selvedge/server/frontend), which `selvedge serve` serves:
// index.html for every front-end path ("/", "/samples/{id}", …; src/main.ts picks the page), so asset
// URLs must be absolute ("/assets/…"), which `base: "/"` guarantees whatever the page's own path is.
// bench.html is the benchmark's plain three.js baseline scene (bench/viewer), built alongside.
export default defineConfig( {
	root,
	base: '/',
	plugins: [ swaggerUi() ],
	build: {
		outDir: fileURLToPath( new URL( '../src/selvedge/server/frontend', import.meta.url ) ),
		emptyOutDir: true,
		target: 'es2022',
		sourcemap: true,
		// three.js alone is ~540 kB minified (136 kB gzipped); it is one chunk, loaded by the viewer pages only.
		chunkSizeWarningLimit: 700,
		rollupOptions: {
			input: {
				index: page( 'index.html' ),
				bench: page( 'bench.html' ),
				gltf: page( 'gltf-preview.html' ),
			},
		},
	},
	test: {
		environment: 'node',
		// Relative to this folder (web/): web/tests/unit/**/*.test.ts.
		include: [ 'tests/unit/**/*.test.ts' ],
		// A guard against a hang, not a speed check: on a shared 2-core machine the geometry tests
		// (the dress form's 130 patches, flexed three times) took up to 12 s against Vitest's 5 s default.
		testTimeout: 60_000,
	},
} );
