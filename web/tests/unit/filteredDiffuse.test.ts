import { describe, expect, it } from 'vitest';

import { filteredDiffuse } from '../../src/viewer/shading/filteredDiffuse.js';

const SHADER = 'void main() {\n#include <lights_physical_pars_fragment>\n#include <lights_fragment_begin>\n}';

describe( 'filteredDiffuse', () => {

	it( 'scales the direct diffuse by the normal length and filters the sheen distribution, not its roughness', () => {

		const patched = filteredDiffuse( SHADER );
		expect( patched ).toContain( 'irradiance * diffuseBRDF * ( 1.0 - F ) * filteredNormalLength;' );
		expect( patched ).toContain( 'D_Charlie( sheenRoughness, sqrt( saturate( dotNH * dotNH * ( 1.0 - 3.0 * filteredNormalVariance ) + filteredNormalVariance ) ) )' );
		expect( patched ).not.toContain( 'float D = D_Charlie( sheenRoughness, dotNH );' );
		expect( patched ).not.toContain( 'material.sheenRoughness =' );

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

} );
