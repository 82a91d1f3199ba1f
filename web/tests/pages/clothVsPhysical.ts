// A test page (tests/browser/test_cloth_material.py bundles it and runs it in Chromium): the cloth shading
// against three.js's own MeshPhysicalMaterial with the same parameters, where the two models agree — a
// relief that is not filtered (one texel, so |n̄| = 1: no added roughness, full diffuse, Charlie's own
// sheen) and no gloss map effect. Each case draws a sphere with each material and compares the pixels.
// `window.clothVsPhysical` gets { case: { meanDiff, maxDiff, meanLevel } } (8-bit levels, RGB).

import {
	AmbientLight, Color, DataTexture, DirectionalLight, DoubleSide, FrontSide, HemisphereLight, LightProbe,
	LinearSRGBColorSpace, Mesh, MeshPhysicalMaterial, NoColorSpace, PerspectiveCamera, PointLight, Scene, SphereGeometry,
	SpotLight, SRGBColorSpace, WebGLRenderer,
} from 'three';

import { ClothMaterial } from '../../src/viewer/shading/ClothMaterial.js';

interface Outcome { meanDiff: number; maxDiff: number; meanLevel: number }

declare global {
	interface Window { clothVsPhysical?: Record<string, Outcome> }
}

const SIZE = 128;

function texel( rgba: [ number, number, number, number ], colorSpace: string ): DataTexture {

	const texture = new DataTexture( new Uint8Array( rgba ), 1, 1 );
	texture.colorSpace = colorSpace;
	texture.needsUpdate = true;
	return texture;

}

/** A unit normal (x, y, z) as a normal map texel, gloss in alpha. */
function normalTexel( x: number, y: number, z: number ): DataTexture {

	const l = Math.hypot( x, y, z );
	const encode = ( v: number ): number => Math.round( ( v / l + 1 ) / 2 * 255 );
	return texel( [ encode( x ), encode( y ), encode( z ), 200 ], NoColorSpace );

}

interface Case {
	name: string;
	tangents?: boolean;
	setup: ( scene: Scene, material: ClothMaterial, renderer: WebGLRenderer ) => void;
}

const CASES: Case[] = [
	{ name: 'directional light, flat relief, double-sided', setup: ( scene ) => scene.add( new DirectionalLight( 0xffffff, 2 ) ) },
	{ name: 'tilted relief in the tangent attribute frame', tangents: true, setup: ( scene, material ) => {

		scene.add( new DirectionalLight( 0xffeedd, 2 ) );
		material.normalMap = normalTexel( 0.35, - 0.2, 0.9 );

	} },
	{ name: 'tilted relief, derivative frame, fitted-like parameters', setup: ( scene, material ) => {

		scene.add( new DirectionalLight( 0xffffff, 3 ) );
		material.normalMap = normalTexel( - 0.3, 0.25, 0.9 );
		material.roughness = 0.47;
		material.specularIntensity = 1.2;
		material.sheenColor.setRGB( 0.5, 0.45, 0.6 );
		material.sheenRoughness = 0.8;

	} },
	{ name: 'point, spot, hemisphere and probe light', setup: ( scene ) => {

		const point = new PointLight( 0xffffff, 8 );
		point.position.set( 2, 1, 3 );
		const spot = new SpotLight( 0xccddff, 10, 0, 0.6 );
		spot.position.set( - 2, 2, 2 );
		scene.add( point, spot, new HemisphereLight( 0x8899aa, 0x443322, 0.5 ), new LightProbe() );

	} },
	{ name: 'anisotropic, no sheen, front side', tangents: true, setup: ( scene, material ) => {

		scene.add( new DirectionalLight( 0xffffff, 2 ) );
		material.anisotropy = 0.6;
		material.anisotropyRotation = 0.7;
		material.sheen = 0;
		material.side = FrontSide;

	} },
	{ name: 'no maps', setup: ( scene, material ) => {

		scene.add( new DirectionalLight( 0xffffff, 2 ) );
		material.map = null;
		material.normalMap = null;

	} },
	{ name: 'linear output', setup: ( scene, _material, renderer ) => {

		scene.add( new DirectionalLight( 0xffffff, 2 ) );
		renderer.outputColorSpace = LinearSRGBColorSpace;

	} },
];

function pixels( renderer: WebGLRenderer, scene: Scene, camera: PerspectiveCamera ): Uint8Array {

	renderer.render( scene, camera );
	const gl = renderer.getContext();
	const out = new Uint8Array( SIZE * SIZE * 4 );
	gl.readPixels( 0, 0, SIZE, SIZE, gl.RGBA, gl.UNSIGNED_BYTE, out );
	return out;

}

function run(): Record<string, Outcome> {

	const renderer = new WebGLRenderer();
	renderer.setSize( SIZE, SIZE );
	document.body.append( renderer.domElement );
	const camera = new PerspectiveCamera( 40, 1, 0.1, 10 );
	camera.position.set( 0, 0.5, 3.2 );
	camera.lookAt( 0, 0, 0 );
	const outcomes: Record<string, Outcome> = {};
	for ( const test of CASES ) {

		renderer.outputColorSpace = SRGBColorSpace;
		const geometry = new SphereGeometry( 1, 64, 32 );
		if ( test.tangents ) geometry.computeTangents();
		const scene = new Scene();
		scene.add( new AmbientLight( 0xffffff, 0.5 ) );
		const cloth = new ClothMaterial( {
			albedoMap: texel( [ 170, 60, 80, 255 ], SRGBColorSpace ), normalMap: normalTexel( 0, 0, 1 ), glossEffect: 0,
			sheenColor: new Color( 0.6, 0.6, 0.6 ),
		} );
		cloth.side = DoubleSide;
		cloth.alphaTest = 0;
		test.setup( scene, cloth, renderer );
		const mesh = new Mesh<SphereGeometry, MeshPhysicalMaterial>( geometry, cloth );
		scene.add( mesh );
		const drawn = pixels( renderer, scene, camera );
		const physical = new MeshPhysicalMaterial().copy( cloth );
		mesh.material = physical;
		const reference = pixels( renderer, scene, camera );
		let sum = 0, max = 0, level = 0;
		for ( let i = 0; i < drawn.length; i += 4 ) {

			for ( let c = 0; c < 3; c ++ ) {

				const d = Math.abs( drawn[ i + c ] - reference[ i + c ] );
				sum += d;
				max = Math.max( max, d );
				level += reference[ i + c ];

			}

		}

		const count = drawn.length / 4 * 3;
		outcomes[ test.name ] = { meanDiff: sum / count, maxDiff: max, meanLevel: level / count };
		geometry.dispose();
		cloth.dispose();
		physical.dispose();

	}

	renderer.dispose();
	return outcomes;

}

window.clothVsPhysical = run();
