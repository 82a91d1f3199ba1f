import { describe, expect, it } from 'vitest';

import { planMaps, type FileLink, type SampleRecord } from '../../src/viewer/loading/sampleMaps.js';

const link = ( url: string ): FileLink => ( { url, media_type: 'image/png', width: null, height: null, bytes: 1 } );

function sample( files: Record<string, string>, repeat: SampleRecord[ 'repeat' ] = null ): SampleRecord {

	return {
		id: 'x', name: 'x', article_number: null, description: null, construction: null, structure: null, fibres: [],
		weight_gsm: null, width_cm: null, colour_names: [], supplier: null, tags: [],
		physical: { width_mm: 51.2, height_mm: 25.6, pixel_size_mm: 0.05, width_px: 1024, height_px: 512 },
		repeat, colour: { family: null, dominant: [] },
		files: Object.fromEntries( Object.entries( files ).map( ( [ role, url ] ) => [ role, link( url ) ] ) ),
	};

}

describe( 'planMaps', () => {

	it( 'uses the repeat tile at its repeat size, levels smallest first', () => {

		const plan = planMaps( sample( {
			'tile/albedo': '/a.png', 'tile/albedo@512': '/a512.png', 'tile/albedo@256': '/a256.png',
			'tile/normal': '/n.png', 'tile/normal@256': '/n256.png',
			'web/albedo': '/wa.png', 'web/normal': '/wn.png',
		}, { x_mm: 4.8, y_mm: 3.2 } ) );
		expect( plan ).toEqual( {
			levels: { albedo: [ '/a256.png', '/a512.png', '/a.png' ], normal: [ '/n256.png', '/n.png' ] },
			repeatMm: { x: 4.8, y: 3.2 },
			source: 'tile',
			texelMm: null,
		} );

	} );

	it( 'knows the full-resolution texel in mm from the map\'s width (for the 1:1 default camera)', () => {

		const record = sample( { 'web/albedo': '/wa.png', 'web/normal': '/wn.png', 'tile/albedo': '/a.png', 'tile/normal': '/n.png' }, { x_mm: 4.8, y_mm: 3.2 } );
		record.files[ 'tile/albedo' ].width = 96;
		record.files[ 'web/albedo' ].width = 1024;
		expect( planMaps( record )?.texelMm ).toBeCloseTo( 0.05 );
		record.repeat = null;
		expect( planMaps( record )?.texelMm ).toBeCloseTo( 51.2 / 1024 );

	} );

	it( 'falls back to the whole capture at its physical size without a repeat', () => {

		const plan = planMaps( sample( { 'web/albedo': '/wa.png', 'web/albedo@256': '/wa256.png', 'web/normal': '/wn.png' } ) );
		expect( plan?.source ).toBe( 'whole' );
		expect( plan?.repeatMm ).toEqual( { x: 51.2, y: 25.6 } );
		expect( plan?.levels.albedo ).toEqual( [ '/wa256.png', '/wa.png' ] );
		// A repeat without its tile files is not usable either.
		expect( planMaps( sample( { 'web/albedo': '/wa.png', 'web/normal': '/wn.png' }, { x_mm: 4, y_mm: 4 } ) )?.source ).toBe( 'whole' );

	} );

	it( 'is null when a map is missing', () => {

		expect( planMaps( sample( { 'web/albedo': '/wa.png' } ) ) ).toBeNull();

	} );

} );
