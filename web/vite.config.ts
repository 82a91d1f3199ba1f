import { fileURLToPath } from 'node:url';
import { defineConfig } from 'vitest/config';

const root = fileURLToPath( new URL( '.', import.meta.url ) );
const page = ( name: string ): string => fileURLToPath( new URL( name, import.meta.url ) );

// Multi-page build. The Python server (`selvedge serve` with `web_dist` pointing at web/dist) serves
// dist/index.html at "/" and dist/sample.html at "/samples/{id}", so every asset URL must be absolute
// ("/assets/…"), which `base: "/"` guarantees whatever the page's own path is.
export default defineConfig( {
	root,
	base: '/',
	build: {
		outDir: 'dist',
		emptyOutDir: true,
		target: 'es2022',
		sourcemap: true,
		rollupOptions: {
			input: {
				index: page( 'index.html' ),
				sample: page( 'sample.html' ),
			},
		},
	},
	test: {
		environment: 'node',
		// Relative to this folder (web/): web/tests/unit/**/*.test.ts.
		include: [ 'tests/unit/**/*.test.ts' ],
	},
} );
