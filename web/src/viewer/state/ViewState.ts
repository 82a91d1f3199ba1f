import { MODEL_NAMES, type ModelName } from '../models/catalogueModels.js';

/**
 * The viewer's view state and its URL query form, so that a view can be shared as a link.
 *
 * Frame: x right, y up, z toward the viewer (the default camera looks down −z at the flat swatch, so
 * world = screen there). The light's direction is (sin σ cos τ, sin σ sin τ, cos σ) for tilt τ (from
 * +x toward +y) and slant σ (from +z).
 *
 * URL parameters (all optional; a missing one means the default):
 *
 * | parameter   | field           | form                                                  |
 * |-------------|-----------------|-------------------------------------------------------|
 * | `model`     | model           | swatch, drape, sleeve, mannequin                      |
 * | `shading`   | shading         | classic, cloth, normals                               |
 * | `light`     | light           | dir, point                                            |
 * | `tilt`      | tilt            | degrees (any; normalised to [0, 360))                 |
 * | `slant`     | slant           | degrees in [0, 180]                                   |
 * | `dist`      | lightDistance   | mm                                                    |
 * | `intensity` | intensity       | [0, 20]                                               |
 * | `ambient`   | ambient         | [0, 1]                                                |
 * | `color`     | color           | hex rrggbb (or rgb), with or without '#': ff8800      |
 * | `power`     | power           | [1, 1000]; other than 40 it overrides the fitted power |
 * | `material`  | material        | fitted, fixed                                         |
 * | `cam`       | camera          | azimuth,elevation,distance (degrees, degrees, mm)     |
 * | `rot`       | rotation        | x,y,z,w (a quaternion; normalised)                    |
 * | `spin`      | spin            | none, model, camera, light                            |
 * | `inertia`   | inertia         | on, off                                               |
 * | `flex`      | flex            | none, wave, sway                                      |
 */

export const SHADINGS = [ 'classic', 'cloth', 'normals' ] as const;
export type ShadingName = typeof SHADINGS[ number ];

export const LIGHT_KINDS = [ 'dir', 'point' ] as const;
export type LightKind = typeof LIGHT_KINDS[ number ];

export const SPIN_TARGETS = [ 'none', 'model', 'camera', 'light' ] as const;
export type SpinTarget = typeof SPIN_TARGETS[ number ];

export const FLEX_NAMES = [ 'none', 'wave', 'sway' ] as const;

/** fitted: the sample's measured shading parameters (where it has them); fixed: the viewer's own defaults. */
export const MATERIAL_SOURCES = [ 'fitted', 'fixed' ] as const;
export type MaterialSource = typeof MATERIAL_SOURCES[ number ];
export type FlexName = typeof FLEX_NAMES[ number ];

/** Where the camera is: it looks at the origin with world +y up. */
export interface CameraPose {
	/** Degrees about world +y, from +z toward +x. */
	azimuth: number;
	/** Degrees up toward +y, in [−89, 89]. */
	elevation: number;
	/** Distance from the origin, mm. */
	distance: number;
}

export interface ViewState {
	model: ModelName;
	shading: ShadingName;
	light: LightKind;
	/** Light tilt, degrees, world frame, in [0, 360). */
	tilt: number;
	/** Light slant, degrees, world frame, in [0, 180]. */
	slant: number;
	/** The point light's distance from the origin, mm. */
	lightDistance: number;
	/** Light intensity, in [0, 20]. */
	intensity: number;
	/** Ambient level, in [0, 1]. */
	ambient: number;
	/** Light colour, '#rrggbb' (lower case). */
	color: string;
	/** Blinn-Phong specular exponent, in [1, 1000]; the default (40) gives way to the sample's fitted power. */
	power: number;
	/** Whether the shadings use the sample's fitted material or the fixed defaults. */
	material: MaterialSource;
	/** null: the model's default framing. */
	camera: CameraPose | null;
	/** Model orientation quaternion x, y, z, w (unit length). */
	rotation: [ number, number, number, number ];
	spin: SpinTarget;
	inertia: boolean;
	flex: FlexName;
}

/**
 * Accepted ranges of the numeric fields; values outside are clamped (and reported by
 * `parseViewState`). Distances start at 1 mm because the URL form rounds them to whole millimetres.
 */
export const VIEW_STATE_RANGES = {
	slant: [ 0, 180 ],
	lightDistance: [ 1, 100000 ],
	intensity: [ 0, 20 ],
	ambient: [ 0, 1 ],
	power: [ 1, 1000 ],
	cameraElevation: [ - 89, 89 ],
	cameraDistance: [ 1, 100000 ],
} as const;

/**
 * The view a page opens with when its URL says nothing: the flat swatch under a directional white
 * light from the right at 45° slant (the capture rigs' usual slant), default framing, no motion
 * but with inertia after drags.
 */
export function defaultViewState(): ViewState {

	return {
		model: 'swatch',
		shading: 'classic',
		light: 'dir',
		tilt: 0,
		slant: 45,
		lightDistance: 600,
		intensity: 1,
		ambient: 0.15,
		color: '#ffffff',
		power: 40,
		material: 'fitted',
		camera: null,
		rotation: [ 0, 0, 0, 1 ],
		spin: 'none',
		inertia: true,
		flex: 'none',
	};

}

/** URL parameter names, by field. */
const PARAM = {
	model: 'model',
	shading: 'shading',
	light: 'light',
	tilt: 'tilt',
	slant: 'slant',
	lightDistance: 'dist',
	intensity: 'intensity',
	ambient: 'ambient',
	color: 'color',
	power: 'power',
	material: 'material',
	camera: 'cam',
	rotation: 'rot',
	spin: 'spin',
	inertia: 'inertia',
	flex: 'flex',
} as const satisfies Record<keyof ViewState, string>;

// A plain decimal number: no hex, no empty string, no 'Infinity' (which Number() would all accept).
const NUMBER = /^[+-]?(\d+\.?\d*|\.\d+)(e[+-]?\d+)?$/i;
const HEX_COLOR = /^#?([0-9a-f]{6}|[0-9a-f]{3})$/i;

/** A URL value as it appears in a message: quoted, and cut short if someone pasted a novel. */
function quote( value: string ): string {

	return JSON.stringify( value.length > 40 ? value.slice( 0, 40 ) + '…' : value );

}

function toNumber( text: string ): number | null {

	const trimmed = text.trim();
	if ( ! NUMBER.test( trimmed ) ) return null;
	const value = Number( trimmed );
	return Number.isFinite( value ) ? value : null;

}

function clamp( value: number, min: number, max: number ): number {

	return Math.min( max, Math.max( min, value ) );

}

/** Degrees into [0, 360). */
function wrapDegrees360( degrees: number ): number {

	const wrapped = degrees % 360;
	// `+ 0` turns −0 into 0; a tiny negative can round up to exactly 360.
	const result = ( wrapped < 0 ? wrapped + 360 : wrapped ) + 0;
	return result >= 360 ? 0 : result;

}

/** Degrees into [−180, 180). */
function wrapDegrees180( degrees: number ): number {

	// In range already: leave it exactly as it is (the shift by 180° would add rounding noise).
	if ( degrees >= - 180 && degrees < 180 ) return degrees + 0;
	return wrapDegrees360( degrees + 180 ) - 180;

}

/** '#rrggbb' in lower case, or null when `text` is not a hex colour. */
function toHexColor( text: string ): string | null {

	const match = HEX_COLOR.exec( text.trim() );
	if ( match === null ) return null;
	const digits = match[ 1 ].toLowerCase();
	return '#' + ( digits.length === 3 ? digits.replace( /./g, '$&$&' ) : digits );

}

/** A number in the URL's form: rounded to `decimals`, no trailing zeros, never '-0'. */
function formatNumber( value: number, decimals: number ): string {

	return String( Number( value.toFixed( decimals ) ) + 0 );

}

function formatList( values: readonly number[], decimals: number ): string {

	return values.map( ( v ) => formatNumber( v, decimals ) ).join( ',' );

}

/** Rounding of the URL form, in decimals. */
const DECIMALS = { angle: 1, distance: 0, level: 2, power: 1, quaternion: 4 } as const;

/**
 * Reads a view state from a URL query.
 *
 * Parameters
 * ----------
 * query
 *     The query string, with or without its leading '?', or parsed parameters.
 *
 * Returns
 * -------
 * state
 *     The view state: every missing, unknown or invalid value is the default's. Out-of-range numbers
 *     are clamped into range, the tilt and camera azimuth are wrapped (to [0, 360) and [−180, 180)),
 *     the rotation quaternion normalised.
 * problems
 *     One readable message per rejected or clamped value, naming the parameter and what it accepts,
 *     e.g. 'tilt: "abc" is not a number of degrees'. Parameters this module doesn't know are not
 *     problems: the page may carry others.
 */
export function parseViewState( query: string | URLSearchParams ): { state: ViewState; problems: string[] } {

	const params = typeof query === 'string' ? new URLSearchParams( query ) : query;
	const state = defaultViewState();
	const problems: string[] = [];

	const readChoice = <T extends string>( name: string, choices: readonly T[], what: string, fallback: T ): T => {

		const text = params.get( name );
		if ( text === null ) return fallback;
		const value = text.trim().toLowerCase();
		if ( ( choices as readonly string[] ).includes( value ) ) return value as T;
		problems.push( `${ name }: ${ quote( text ) } is not ${ what }; expected one of ${ choices.join( ', ' ) }` );
		return fallback;

	};

	/**
	 * A number, clamped into `range` when given (a problem when it had to be), or the fallback when
	 * not a number.
	 */
	const readNumber = ( name: string, what: string, range: readonly [ number, number ] | null, fallback: number ): number => {

		const text = params.get( name );
		if ( text === null ) return fallback;
		const value = toNumber( text );
		if ( value === null ) {

			const expected = range === null ? '' : `; expected a number in [${ range[ 0 ] }, ${ range[ 1 ] }]`;
			problems.push( `${ name }: ${ quote( text ) } is not ${ what }${ expected }` );
			return fallback;

		}

		return range === null ? value : clampReported( name, value, range );

	};

	const clampReported = ( name: string, value: number, range: readonly [ number, number ] ): number => {

		const clamped = clamp( value, range[ 0 ], range[ 1 ] );
		if ( clamped !== value ) problems.push( `${ name }: ${ value } is outside [${ range[ 0 ] }, ${ range[ 1 ] }]; using ${ clamped }` );
		return clamped;

	};

	/** Comma-separated numbers, exactly `count` of them, or null (with a problem) when not. */
	const readList = ( name: string, count: number, form: string ): number[] | null => {

		const text = params.get( name );
		if ( text === null ) return null;
		const values = text.split( ',' ).map( toNumber );
		if ( values.length === count && values.every( ( v ) => v !== null ) ) return values as number[];
		problems.push( `${ name }: ${ quote( text ) } is not ${ form }` );
		return null;

	};

	const R = VIEW_STATE_RANGES;

	state.model = readChoice( PARAM.model, MODEL_NAMES, 'a model', state.model );
	state.shading = readChoice( PARAM.shading, SHADINGS, 'a shading', state.shading );
	state.light = readChoice( PARAM.light, LIGHT_KINDS, 'a light kind', state.light );

	// Any tilt is an angle: wrap it rather than complain.
	state.tilt = wrapDegrees360( readNumber( PARAM.tilt, 'a number of degrees', null, state.tilt ) );
	state.slant = readNumber( PARAM.slant, 'a number of degrees', R.slant, state.slant );
	state.lightDistance = readNumber( PARAM.lightDistance, 'a distance in mm', R.lightDistance, state.lightDistance );
	state.intensity = readNumber( PARAM.intensity, 'a light intensity', R.intensity, state.intensity );
	state.ambient = readNumber( PARAM.ambient, 'an ambient level', R.ambient, state.ambient );
	state.power = readNumber( PARAM.power, 'a specular exponent', R.power, state.power );
	state.material = readChoice( PARAM.material, MATERIAL_SOURCES, 'a material source', state.material );

	const colorText = params.get( PARAM.color );
	if ( colorText !== null ) {

		const color = toHexColor( colorText );
		if ( color !== null ) state.color = color;
		else problems.push( `${ PARAM.color }: ${ quote( colorText ) } is not a colour; expected hex rrggbb, e.g. ff8800` );

	}

	const cam = readList( PARAM.camera, 3, 'a camera pose; expected azimuth,elevation,distance (degrees, degrees, mm)' );
	if ( cam !== null ) {

		state.camera = {
			azimuth: wrapDegrees180( cam[ 0 ] ),
			elevation: clampReported( `${ PARAM.camera } elevation`, cam[ 1 ], R.cameraElevation ),
			distance: clampReported( `${ PARAM.camera } distance`, cam[ 2 ], R.cameraDistance ),
		};

	}

	const rotationForm = 'a rotation; expected a quaternion x,y,z,w';
	const rot = readList( PARAM.rotation, 4, rotationForm );
	if ( rot !== null ) {

		const length = Math.hypot( rot[ 0 ], rot[ 1 ], rot[ 2 ], rot[ 3 ] );
		if ( length > 1e-6 ) {

			state.rotation = [ rot[ 0 ] / length, rot[ 1 ] / length, rot[ 2 ] / length, rot[ 3 ] / length ];

		} else {

			problems.push( `${ PARAM.rotation }: ${ quote( params.get( PARAM.rotation ) ?? '' ) } is not ${ rotationForm } of non-zero length` );

		}

	}

	state.spin = readChoice( PARAM.spin, SPIN_TARGETS, 'a spin target', state.spin );

	const inertiaText = params.get( PARAM.inertia );
	if ( inertiaText !== null ) {

		const value = inertiaText.trim().toLowerCase();
		if ( value === 'on' || value === 'true' || value === '1' ) state.inertia = true;
		else if ( value === 'off' || value === 'false' || value === '0' ) state.inertia = false;
		else problems.push( `${ PARAM.inertia }: ${ quote( inertiaText ) } is not on or off` );

	}

	state.flex = readChoice( PARAM.flex, FLEX_NAMES, 'a flex motion', state.flex );

	return { state, problems };

}

/**
 * Writes a view state as URL parameters, only those that differ from the defaults.
 *
 * Values are rounded (angles to 0.1°, distances to 1 mm, intensity and ambient to 0.01, the specular
 * exponent to 0.1, the quaternion to 4 decimals) and a value that rounds to the default's is left out,
 * so an untouched view gives an empty query. `parseViewState` reads the result back to the same state
 * up to that rounding.
 *
 * Parameters
 * ----------
 * state
 *     The view state. A colour that is not hex is left out (the default is then used).
 * into
 *     Parameters to update: this module's parameters are set, or deleted when at their default; any
 *     other parameter is kept as it is. Default: new, empty parameters.
 *
 * Returns
 * -------
 * `into`, updated.
 */
export function serializeViewState( state: ViewState, into: URLSearchParams = new URLSearchParams() ): URLSearchParams {

	const defaults = defaultViewState();

	const write = ( name: string, value: string, defaultValue: string ): void => {

		if ( value === defaultValue ) into.delete( name );
		else into.set( name, value );

	};

	const angle = ( v: number ) => formatNumber( v, DECIMALS.angle );
	// Wrap after rounding: 359.96° rounds to 360.0°, which reads back as 0°.
	const tilt = ( v: number ) => angle( wrapDegrees360( Number( v.toFixed( DECIMALS.angle ) ) ) );
	const distance = ( v: number ) => formatNumber( v, DECIMALS.distance );
	const level = ( v: number ) => formatNumber( v, DECIMALS.level );
	const hex = ( color: string ) => toHexColor( color )?.slice( 1 ) ?? defaults.color.slice( 1 );

	write( PARAM.model, state.model, defaults.model );
	write( PARAM.shading, state.shading, defaults.shading );
	write( PARAM.light, state.light, defaults.light );
	write( PARAM.tilt, tilt( state.tilt ), tilt( defaults.tilt ) );
	write( PARAM.slant, angle( state.slant ), angle( defaults.slant ) );
	write( PARAM.lightDistance, distance( state.lightDistance ), distance( defaults.lightDistance ) );
	write( PARAM.intensity, level( state.intensity ), level( defaults.intensity ) );
	write( PARAM.ambient, level( state.ambient ), level( defaults.ambient ) );
	write( PARAM.color, hex( state.color ), hex( defaults.color ) );
	write( PARAM.power, formatNumber( state.power, DECIMALS.power ), formatNumber( defaults.power, DECIMALS.power ) );
	write( PARAM.material, state.material, defaults.material );

	const camera = state.camera;
	if ( camera === null ) {

		into.delete( PARAM.camera );

	} else {

		const azimuth = wrapDegrees180( Number( camera.azimuth.toFixed( DECIMALS.angle ) ) );
		into.set( PARAM.camera, `${ angle( azimuth ) },${ angle( camera.elevation ) },${ distance( camera.distance ) }` );

	}

	write( PARAM.rotation, formatList( state.rotation, DECIMALS.quaternion ), formatList( defaults.rotation, DECIMALS.quaternion ) );
	write( PARAM.spin, state.spin, defaults.spin );
	write( PARAM.inertia, state.inertia ? 'on' : 'off', defaults.inertia ? 'on' : 'off' );
	write( PARAM.flex, state.flex, defaults.flex );

	return into;

}
