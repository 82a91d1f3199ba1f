import { describe, expect, it } from 'vitest';

import {
	FIXED_SHADING, anisotropicExponent, resolveShading, shininessRoughness, specularIntensityOf, type ShadingFit,
} from '../../src/viewer/shading/fittedMaterial.js';

const FIT: ShadingFit = {
	model: 'selvedge-shading-1', specular: 0.3, shininess: 80, roughness: 0.395, anisotropy: 0.8, anisotropy_angle: 120,
	sheen_colour: [ 0.5, 0.5, 0.6 ], sheen_roughness: 0.5,
};

describe( 'fitted material', () => {

	it( 'takes every lobe the fit found', () => {

		const p = resolveShading( FIT, 'fitted', 40 );
		expect( p.fitted ).toBe( true );
		expect( p.specularWeight ).toBe( 0.3 );
		expect( p.glossNormalised ).toBe( true );
		expect( p.power ).toBe( 80 );
		expect( p.roughness ).toBeCloseTo( Math.sqrt( Math.sqrt( 2 / 82 ) ), 12 );
		expect( p.specularIntensity ).toBeCloseTo( 200 * 0.3 / 82, 12 );
		expect( p.anisotropy ).toBe( 0.8 );
		expect( p.anisotropyRotation ).toBeCloseTo( 120 * Math.PI / 180, 12 );
		expect( p.sheenColor ).toEqual( [ 0.5, 0.5, 0.6 ] );
		expect( p.sheenRoughness ).toBe( 0.5 );

	} );

	it( 'keeps the fixed defaults without a fit, for a lobe not found, and with material=fixed', () => {

		expect( resolveShading( null, 'fitted', 40 ) ).toEqual( { ...FIXED_SHADING, sheenColor: [ 0.6, 0.6, 0.6 ] } );
		expect( resolveShading( FIT, 'fixed', 40 ) ).toEqual( { ...FIXED_SHADING, sheenColor: [ 0.6, 0.6, 0.6 ] } );
		const noSheen = resolveShading( { ...FIT, sheen_colour: [ 0, 0, 0 ], sheen_roughness: null }, 'fitted', 40 );
		expect( noSheen.specularWeight ).toBe( 0.3 );
		expect( noSheen.sheenColor ).toEqual( FIXED_SHADING.sheenColor );
		expect( noSheen.sheenRoughness ).toBe( FIXED_SHADING.sheenRoughness );
		const matte = resolveShading( { ...FIT, specular: 0, shininess: null, anisotropy: 0, anisotropy_angle: null }, 'fitted', 40 );
		expect( matte.specularWeight ).toBe( FIXED_SHADING.specularWeight );
		expect( matte.power ).toBe( 40 );
		expect( matte.sheenColor ).toEqual( [ 0.5, 0.5, 0.6 ] );

	} );

	it( 'lets an explicit power win over the fitted one', () => {

		const p = resolveShading( FIT, 'fitted', 120 );
		expect( p.power ).toBe( 120 );
		expect( p.roughness ).toBeCloseTo( shininessRoughness( 120 ), 12 );
		expect( p.specularWeight ).toBe( 0.3 );

	} );

	it( 'reuses the object it is given (no allocation per call)', () => {

		const into = resolveShading( null, 'fixed', 40 );
		expect( resolveShading( FIT, 'fitted', 40, into ) ).toBe( into );

	} );

	it( 'matches the Python model', () => {

		// selvedge.capture.material.anisotropic_exponent(50, 0.7)
		const alpha = Math.sqrt( 2 / 52 ), alphaT = alpha + ( 1 - alpha ) * 0.49;
		expect( anisotropicExponent( 50, 0.7 ) ).toBeCloseTo( 2 / alphaT ** 2 - 2, 12 );
		expect( anisotropicExponent( 50, 0 ) ).toBeCloseTo( 50, 12 );
		expect( specularIntensityOf( 10, 10 ) ).toBe( 2.5 );

	} );

} );
