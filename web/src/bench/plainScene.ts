// The benchmark's baseline (bench/viewer/run.py): a plain three.js scene with the geometry the viewer
// draws and a normal-mapped material — what "three.js out of the box" costs on this machine.
//
//   /bench.html?sample={id}&model=mannequin[&spin=model|none][&material=standard|physical-sheen][&width=W&height=H]
//
// width/height (CSS pixels) fix the canvas size, e.g. to the viewer's canvas on its page; by default
// the canvas fills the window. material: `standard` (the default) is MeshStandardMaterial, the issue's
// baseline; `physical-sheen` is MeshPhysicalMaterial with a sheen lobe at the viewer's fixed cloth
// defaults (sheen 1, colour #999999, roughness 0.45), the model the cloth shading draws, as three.js
// draws it, so the cloth shading can be compared with both.
//
// Nothing here is tuned: WebGLRenderer (antialias, as the viewer), TextureLoader (HTMLImageElement,
// decoded when three uploads it), the material with `map` + `normalMap` (roughness 0.85, metalness 0),
// one directional and one ambient light, and `renderer.setAnimationLoop` turning the model about y.
//
// Contract with the benchmark:
// - `performance.mark( 'selvedge:first-frame' )` right after the first `renderer.render()`, which
//   happens only once both textures are loaded (so that frame shows the textured model);
// - `document.body.dataset.bench`: 'loading' → 'ready' (after that frame) or 'error';
// - `window.benchScene`: { frames, frameTimes (ring of rAF intervals, ms), frameTimesCount, error }.
//
// The frame callback allocates nothing of its own (the ring buffer is preallocated, numbers stay in
// typed arrays), so the benchmark's heap sampling of this page shows what three.js itself allocates.

import {
	AmbientLight,
	Color,
	DirectionalLight,
	Mesh,
	MeshPhysicalMaterial,
	MeshStandardMaterial,
	NoColorSpace,
	PerspectiveCamera,
	RepeatWrapping,
	Scene,
	SRGBColorSpace,
	type Texture,
	TextureLoader,
	WebGLRenderer,
} from 'three';

import { createCatalogueModel, MODEL_NAMES, type ModelName } from '../viewer/models/catalogueModels.js';

interface FileInfo { url: string; width: number | null; height: number | null }

interface SampleData {
	id: string;
	name?: string;
	files: Record<string, FileInfo>;
	repeat?: { x_mm: number; y_mm: number } | null;
	physical?: { width_mm: number; height_mm: number } | null;
}

/** What one texture set covers: the urls and the physical size (mm) one image spans. */
export interface MaterialSource {
	albedoUrl: string;
	normalUrl: string;
	sizeMm: { x: number; y: number };
	kind: 'tile' | 'web';
}

/** The baseline's materials (`?material=`). */
export const BENCH_MATERIALS = [ 'standard', 'physical-sheen' ] as const;
export type BenchMaterial = typeof BENCH_MATERIALS[ number ];

export interface BenchState {
	/** Frames rendered so far. */
	frames: number;
	/** Ring buffer of the last `frameTimes.length` intervals between animation-frame callbacks, ms. */
	frameTimes: Float64Array;
	/** Intervals written so far (the ring holds the last min(count, length)). */
	frameTimesCount: number;
	sample: string | null;
	model: ModelName;
	material: BenchMaterial;
	source: MaterialSource | null;
	triangles: number;
	error: string | null;
}

declare global {
	interface Window { benchScene: BenchState }
}

const RING = 4096;
const SPIN_RAD_PER_MS = ( 2 * Math.PI ) / 20000; // one turn in 20 s

/** The repeat tile when the sample has one, else the whole web-size maps over the physical size. */
export function materialSource( data: SampleData ): MaterialSource {

	const files = data.files ?? {};
	const tileAlbedo = files[ 'tile/albedo' ], tileNormal = files[ 'tile/normal' ];
	if ( data.repeat && tileAlbedo && tileNormal ) {

		return { albedoUrl: tileAlbedo.url, normalUrl: tileNormal.url, sizeMm: { x: data.repeat.x_mm, y: data.repeat.y_mm }, kind: 'tile' };

	}

	const webAlbedo = files[ 'web/albedo' ], webNormal = files[ 'web/normal' ];
	if ( webAlbedo && webNormal && data.physical ) {

		return { albedoUrl: webAlbedo.url, normalUrl: webNormal.url, sizeMm: { x: data.physical.width_mm, y: data.physical.height_mm }, kind: 'web' };

	}

	throw new Error( `sample ${ data.id }: no tile/albedo + tile/normal (with a repeat) nor web/albedo + web/normal (with a physical size)` );

}

function prepare( texture: Texture, sizeMm: { x: number; y: number }, colour: boolean ): Texture {

	texture.colorSpace = colour ? SRGBColorSpace : NoColorSpace;
	texture.wrapS = texture.wrapT = RepeatWrapping;
	texture.repeat.set( 1 / sizeMm.x, 1 / sizeMm.y ); // uv is in mm
	texture.needsUpdate = true;
	return texture;

}

async function fetchSample( id: string ): Promise<SampleData> {

	const response = await fetch( `/api/samples/${ encodeURIComponent( id ) }` );
	if ( ! response.ok ) throw new Error( `GET /api/samples/${ id }: HTTP ${ response.status }` );
	const body = await response.json() as { data: SampleData };
	return body.data;

}

async function main( app: HTMLElement ): Promise<void> {

	const params = new URLSearchParams( window.location.search );
	const sample = params.get( 'sample' );
	const modelParam = params.get( 'model' ) ?? 'mannequin';
	const spin = ( params.get( 'spin' ) ?? 'model' ) !== 'none';
	const model = ( MODEL_NAMES as readonly string[] ).includes( modelParam ) ? modelParam as ModelName : 'mannequin';
	const materialParam = params.get( 'material' ) ?? 'standard';
	const materialName = ( BENCH_MATERIALS as readonly string[] ).includes( materialParam ) ? materialParam as BenchMaterial : 'standard';
	const fixedWidth = Number( params.get( 'width' ) ), fixedHeight = Number( params.get( 'height' ) );
	const fixed = fixedWidth > 0 && fixedHeight > 0;
	const width = (): number => fixed ? fixedWidth : window.innerWidth;
	const height = (): number => fixed ? fixedHeight : window.innerHeight;

	const state: BenchState = {
		frames: 0, frameTimes: new Float64Array( RING ), frameTimesCount: 0, sample, model, material: materialName, source: null,
		triangles: 0, error: null,
	};
	window.benchScene = state;
	document.body.dataset.bench = 'loading';
	if ( ! sample ) throw new Error( 'give ?sample={id}' );

	// The request for the sample starts first; the geometry is built while it is on the wire.
	const pending = fetchSample( sample );

	const renderer = new WebGLRenderer( { antialias: true } );
	renderer.setPixelRatio( window.devicePixelRatio );
	renderer.setSize( width(), height() );
	app.appendChild( renderer.domElement );

	const scene = new Scene();
	scene.background = new Color( 0xe8e6e1 );

	const { geometry, radiusMm } = createCatalogueModel( model );
	state.triangles = ( geometry.index ? geometry.index.count : geometry.getAttribute( 'position' ).count ) / 3;

	const fov = 35;
	const distance = 1.15 * radiusMm / Math.sin( ( fov / 2 ) * Math.PI / 180 );
	const camera = new PerspectiveCamera( fov, width() / height(), distance - 2 * radiusMm > 1 ? distance - 2 * radiusMm : 1, distance + 2 * radiusMm );
	camera.position.set( 0, 0, distance );
	camera.lookAt( 0, 0, 0 );

	const sun = new DirectionalLight( 0xffffff, 2.5 );
	sun.position.set( 0.6 * radiusMm, 1.0 * radiusMm, 1.4 * radiusMm );
	scene.add( sun, new AmbientLight( 0xffffff, 0.4 ) );

	const data = await pending;
	const source = materialSource( data );
	state.source = source;
	const loader = new TextureLoader();
	const [ albedo, normal ] = await Promise.all( [ loader.loadAsync( source.albedoUrl ), loader.loadAsync( source.normalUrl ) ] );

	const maps = {
		map: prepare( albedo, source.sizeMm, true ),
		normalMap: prepare( normal, source.sizeMm, false ),
		roughness: 0.85,
		metalness: 0,
	};
	const material = materialName === 'physical-sheen'
		? new MeshPhysicalMaterial( { ...maps, sheen: 1, sheenColor: new Color( 0.6, 0.6, 0.6 ), sheenRoughness: 0.45 } )
		: new MeshStandardMaterial( maps );
	const mesh = new Mesh( geometry, material );
	scene.add( mesh );

	window.addEventListener( 'resize', () => {

		camera.aspect = width() / height();
		camera.updateProjectionMatrix();
		renderer.setSize( width(), height() );

	} );

	// [ first callback's time, previous callback's time ] in a typed array: a double kept in a closure
	// variable would be boxed (a new heap number) on every store.
	const clock = new Float64Array( [ - 1, - 1 ] );
	renderer.setAnimationLoop( ( time: number ) => {

		if ( clock[ 0 ] < 0 ) clock[ 0 ] = time;
		if ( clock[ 1 ] >= 0 ) {

			state.frameTimes[ state.frameTimesCount % RING ] = time - clock[ 1 ];
			state.frameTimesCount ++;

		}

		clock[ 1 ] = time;
		if ( spin ) mesh.rotation.y = ( time - clock[ 0 ] ) * SPIN_RAD_PER_MS;
		renderer.render( scene, camera );
		state.frames ++;
		if ( state.frames === 1 ) {

			performance.mark( 'selvedge:first-frame' );
			document.body.dataset.bench = 'ready';

		}

	} );

}

const app = document.getElementById( 'app' ) ?? document.body;
main( app ).catch( ( error: unknown ) => {

	const message = error instanceof Error ? error.message : String( error );
	if ( window.benchScene ) window.benchScene.error = message;
	document.body.dataset.bench = 'error';
	app.textContent = `bench scene: ${ message }`;
	console.error( error );

} );
