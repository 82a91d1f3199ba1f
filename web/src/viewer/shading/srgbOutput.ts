import { ColorManagement, LinearSRGBColorSpace, SRGBColorSpace } from 'three';

// The sRGB encoding of a fragment's linear colour for an 8-bit target, without `pow`. three.js's
// `linearToOutputTexel` computes 1.055 x^(1/2.4) − 0.055 per channel as exp2( log2( x ) / 2.4 ): two
// transcendental functions per channel, which software GL (SwiftShader) evaluates as polynomials on the
// CPU, for every fragment. Square roots are single instructions there, and a sum of x^(1/2), x^(1/4),
// their product x^(3/4), x and 1 fits the curve above the linear segment to within 0.009 of an 8-bit
// level (two square roots per channel; coefficients from a minimax fit over [0.0031308, 1]): the stored
// values are three's but for the rare value that lies within 0.009 of a rounding boundary, which moves
// by one level. Values above 1 stay above 1 (the target clamps them), as three's do.

/** The curve's coefficients of x^(1/2), x^(1/4), x^(3/4), x and 1, for x above the linear segment. */
export const FAST_SRGB_COEFFICIENTS = [ 1.1226765, 0.1961383, - 0.3354974, 0.0813289, - 0.0646119 ] as const;
const [ c1, c2, c3, c4, c5 ] = FAST_SRGB_COEFFICIENTS.map( ( c ) => c.toFixed( 7 ) ); // GLSL float literals

/** `vec4 sRGBOutputFast( vec4 linear )`. */
export const FAST_SRGB_OUTPUT_GLSL = /* glsl */`
	vec4 sRGBOutputFast( vec4 value ) {

		vec3 x = max( value.rgb, 0.0 );
		vec3 s1 = sqrt( x );
		vec3 s2 = sqrt( s1 );
		vec3 curve = ( ${ c1 } ) * s1 + ( ${ c2 } ) * s2 + ( ${ c3 } ) * ( s1 * s2 ) + ( ${ c4 } ) * x + ( ${ c5 } );
		return vec4( mix( curve, 12.92 * x, lessThanEqual( x, vec3( 0.0031308 ) ) ), value.a );

	}
`;

/**
 * Whether a program writing to `outputColorSpace` can use `sRGBOutputFast` instead of three's
 * `linearToOutputTexel`: the target is sRGB and the working space linear sRGB (so there is no change of
 * primaries to apply first).
 */
export function canEncodeSRGBFast( outputColorSpace: string ): boolean {

	return outputColorSpace === SRGBColorSpace && ColorManagement.workingColorSpace === LinearSRGBColorSpace;

}
