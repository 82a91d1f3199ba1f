import { Color, ShaderChunk } from 'three';
import { describe, expect, it } from 'vitest';

import { ClothMaterial } from '../../src/viewer/shading/ClothMaterial.js';
import { CLOTH_FRAGMENT_SHADER, FILTERED_SHEEN_GLSL } from '../../src/viewer/shading/clothShader.js';
import { FAST_SRGB_COEFFICIENTS } from '../../src/viewer/shading/srgbOutput.js';

/** The shader with three's `#include <chunk>`s expanded (as WebGLProgram does), comments removed. */
function resolved( source: string ): string {

	const chunks = ShaderChunk as unknown as Record<string, string>;
	const expand = ( text: string ): string => text.replace( /^[ \t]*#include +<([\w\d./]+)>/gm, ( _, name: string ) => {

		if ( chunks[ name ] === undefined ) throw new Error( `no shader chunk ${ name }` );
		return expand( chunks[ name ] );

	} );
	return expand( source ).replace( /\/\/.*$/gm, '' ).replace( /\/\*[\s\S]*?\*\//g, '' );

}

const count = ( text: string, pattern: RegExp ): number => ( text.match( pattern ) ?? [] ).length;

describe( 'the cloth shader', () => {

	it( 'includes only chunks three has and reads each map and the DFG table once', () => {

		const shader = resolved( CLOTH_FRAGMENT_SHADER );
		expect( count( shader, /texture2D\(\s*map\s*,/g ) ).toBe( 1 );
		expect( count( shader, /texture2D\(\s*normalMap\s*,/g ) ).toBe( 1 );
		expect( count( shader, /texture(2D|Lod)\(\s*dfgLUT\s*,/g ) ).toBe( 1 );
		expect( shader ).not.toMatch( /envMap|RE_IndirectSpecular/ );

	} );

	it( 'filters the sheen distribution, not its roughness', () => {

		expect( FILTERED_SHEEN_GLSL ).toContain( 'saturate( dotNH * dotNH * ( 1.0 - 3.0 * slopeVariance ) + slopeVariance )' );
		expect( CLOTH_FRAGMENT_SHADER ).toContain( 'filteredSheenD( sheenLobe, dotNH, surface.slopeVariance )' );
		expect( CLOTH_FRAGMENT_SHADER ).toContain( 'irradiance * surface.albedo * ( 1.0 - F ) * surface.normalLength' );

	} );

	it( 'uses the first-order mean of sin²θh over normals tilted with slope variance s²', () => {

		// Monte Carlo: normals n = normalize( (δx, δy, 1) ), δ ~ N(0, s²) per axis; h at θ from z.
		let seed = 7;
		const random = () => ( seed = ( seed * 16807 ) % 2147483647 ) / 2147483647;
		const gauss = () => Math.sqrt( - 2 * Math.log( random() ) ) * Math.cos( 2 * Math.PI * random() );
		const s2 = 0.02;
		for ( const theta of [ 0.2, 0.6, 1.2 ] ) {

			const h = [ Math.sin( theta ), 0, Math.cos( theta ) ];
			let sum = 0;
			let length = 0;
			const count = 200000;
			for ( let i = 0; i < count; i ++ ) {

				const x = gauss() * Math.sqrt( s2 ), y = gauss() * Math.sqrt( s2 ), norm = Math.hypot( x, y, 1 );
				const cos = ( h[ 0 ] * x + h[ 2 ] ) / norm;
				sum += 1 - cos * cos;
				length += 1 / norm;

			}

			const variance = ( 1 - length / count ) / ( length / count ); // the shader's σ² from |n̄|
			const cos2 = Math.cos( theta ) ** 2;
			const model = 1 - ( cos2 * ( 1 - 3 * variance ) + variance );
			expect( Math.abs( model - sum / count ) ).toBeLessThan( 0.1 * s2 + 0.002 );

		}

	} );

	it( 'encodes sRGB as three does, to within a fiftieth of an 8-bit level', () => {

		const [ c1, c2, c3, c4, c5 ] = FAST_SRGB_COEFFICIENTS;
		const fast = ( x: number ): number => {

			if ( x <= 0.0031308 ) return 12.92 * x;
			const s1 = Math.sqrt( x ), s2 = Math.sqrt( s1 );
			return c1 * s1 + c2 * s2 + c3 * s1 * s2 + c4 * x + c5;

		};
		const exact = ( x: number ): number => x <= 0.0031308 ? 12.92 * x : 1.055 * x ** ( 1 / 2.4 ) - 0.055;
		let worst = 0;
		for ( let i = 0; i <= 100000; i ++ ) {

			const x = ( i / 100000 ) ** 3; // dense in the darks, where the curve is steep
			worst = Math.max( worst, Math.abs( fast( x ) - exact( x ) ) * 255 );

		}

		expect( worst ).toBeLessThan( 0.02 );

	} );

} );

describe( 'ClothMaterial', () => {

	it( 'computes the per-material constants as three.js does in its shader', () => {

		const material = new ClothMaterial( { sheenColor: new Color( 0.2, 0.6, 0.4 ), sheenRoughness: 0.45 } );
		material.specularIntensity = 0.5;
		material.sheen = 0.5;
		material.updateDerived();
		const uniforms: Record<string, { value: unknown }> = {};
		material.onBeforeCompile( { uniforms, fragmentShader: '', vertexShader: '', outputColorSpace: 'srgb' } as never );
		// F0 = ((ior − 1) / (ior + 1))² × specularColor × specularIntensity, ior 1.5.
		expect( ( uniforms.specularF0.value as { x: number } ).x ).toBeCloseTo( 0.04 * 0.5, 12 );
		const alpha = 0.45 * 0.45;
		const lobe = uniforms.sheenLobe.value as { x: number; y: number };
		expect( lobe.x ).toBeCloseTo( ( 2 + 1 / alpha ) / ( 2 * Math.PI ), 12 );
		expect( lobe.y ).toBeCloseTo( 0.5 / alpha, 12 );
		// three's IBLSheenBRDF at cos θ = 0.7, as exp2( a' cos θ + b' ).
		const r = 0.45, rInv = 1 / ( r + 0.1 );
		const a = - 1.9362 + 1.0678 * r + 0.4573 * r * r - 0.8469 * rInv, b = - 0.6014 + 0.5538 * r - 0.4670 * r * r - 0.1255 * rInv;
		const albedo = uniforms.sheenAlbedo.value as { x: number; y: number; z: number };
		expect( 2 ** ( albedo.x * 0.7 + albedo.y ) ).toBeCloseTo( Math.exp( a * 0.7 + b ), 12 );
		// three's sheenColor uniform is sheenColor × sheen.
		expect( albedo.z ).toBeCloseTo( 0.6 * 0.5, 12 );
		// three's anisotropyVector, strength (cos, sin) of the rotation, as a unit direction and the strength.
		material.anisotropy = - 1.5;
		material.anisotropyRotation = 0.4;
		material.updateDerived();
		const frame = uniforms.anisotropyFrame.value as { x: number; y: number; z: number };
		expect( [ frame.x, frame.y, frame.z ] ).toEqual( [ - Math.cos( 0.4 ), - Math.sin( 0.4 ), 1 ] );

	} );

	it( 'draws with the fast sRGB encoding only for an sRGB output', () => {

		const material = new ClothMaterial();
		const srgb = { uniforms: {}, fragmentShader: '', vertexShader: '', outputColorSpace: 'srgb' };
		const linear = { uniforms: {}, fragmentShader: '', vertexShader: '', outputColorSpace: 'srgb-linear' };
		material.onBeforeCompile( srgb as never );
		material.onBeforeCompile( linear as never );
		expect( srgb.fragmentShader ).toMatch( /^#define FAST_SRGB_OUTPUT\n/ );
		expect( linear.fragmentShader ).not.toContain( '#define FAST_SRGB_OUTPUT' );
		expect( linear.fragmentShader ).toContain( 'sRGBOutputFast' ); // defined, not used

	} );

} );
