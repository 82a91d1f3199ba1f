import type { ShadingFit } from '../shading/fittedMaterial.js';

/** The parts of GET /api/samples/{id} that the viewer and the sample page read. */
export interface FileLink {
	url: string;
	media_type: string;
	width: number | null;
	height: number | null;
	bytes: number;
}

export interface SampleRecord {
	id: string;
	name: string;
	article_number: string | null;
	description: string | null;
	construction: string | null;
	structure: string | null;
	fibres: { fibre: string; percent: number | null }[];
	weight_gsm: number | null;
	width_cm: number | null;
	colour_names: string[];
	supplier: string | null;
	tags: string[];
	physical: { width_mm: number | null; height_mm: number | null; pixel_size_mm: number | null; width_px: number | null; height_px: number | null };
	repeat: { x_mm: number | null; y_mm: number | null } | null;
	colour: { family: string | null; dominant: { hex: string; weight: number }[] };
	files: Record<string, FileLink>;
	/** The shading parameters fitted at ingest (absent or null: none). */
	material?: ShadingFit | null;
}

/** One map at its sizes, smallest first (the last is full resolution). */
export interface MapLevels {
	albedo: string[];
	normal: string[];
}

export interface MapPlan {
	levels: MapLevels;
	/** Physical size of one texture repeat, mm. */
	repeatMm: { x: number; y: number };
	/** 'tile' when the sample's seamless repeat tile is used, 'whole' for the whole capture. */
	source: 'tile' | 'whole';
	/** One texel of the full-resolution map, mm (the repeat's width over the map's width); null when unknown. */
	texelMm: number | null;
}

function texelMm( link: FileLink | undefined, repeatXMm: number ): number | null {

	return link?.width ? repeatXMm / link.width : null;

}

/** Used when a sample does not know its physical size (then its scale is a guess). */
const FALLBACK_SIZE_MM = 100;

function levelsOf( files: Record<string, FileLink>, role: string ): string[] {

	const sized: [ number, string ][] = [];
	for ( const [ name, link ] of Object.entries( files ) ) {

		const match = name.startsWith( `${ role }@` ) ? /@(\d+)$/.exec( name ) : null;
		if ( match ) sized.push( [ Number( match[ 1 ] ), link.url ] );

	}

	sized.sort( ( a, b ) => a[ 0 ] - b[ 0 ] );
	const full = files[ role ];
	return [ ...sized.map( ( [ , url ] ) => url ), ...( full ? [ full.url ] : [] ) ];

}

/**
 * Which files to draw a sample with: the seamless repeat tile at its repeat size when the catalogue
 * found one (textiles are shown tiled over large models), else the whole capture at its physical
 * size; each as its levels, smallest first, for progressive loading. Null when a map is missing.
 */
export function planMaps( sample: SampleRecord ): MapPlan | null {

	const repeat = sample.repeat;
	if ( repeat?.x_mm && repeat?.y_mm && sample.files[ 'tile/normal' ] && sample.files[ 'tile/albedo' ] ) {

		return {
			levels: { albedo: levelsOf( sample.files, 'tile/albedo' ), normal: levelsOf( sample.files, 'tile/normal' ) },
			repeatMm: { x: repeat.x_mm, y: repeat.y_mm },
			source: 'tile',
			texelMm: texelMm( sample.files[ 'tile/albedo' ], repeat.x_mm ),
		};

	}

	const albedo = levelsOf( sample.files, 'web/albedo' ), normal = levelsOf( sample.files, 'web/normal' );
	if ( albedo.length === 0 || normal.length === 0 ) return null;
	const widthMm = sample.physical.width_mm ?? FALLBACK_SIZE_MM;
	return {
		levels: { albedo, normal },
		repeatMm: { x: widthMm, y: sample.physical.height_mm ?? FALLBACK_SIZE_MM },
		source: 'whole',
		texelMm: sample.physical.width_mm ? texelMm( sample.files[ 'web/albedo' ], widthMm ) : null,
	};

}
