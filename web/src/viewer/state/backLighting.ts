import { FRONT_MAX_SLANT } from '../controls/lightArcball.js';

/**
 * Back-lighting: whether the light may go behind the fabric (slant above `FRONT_MAX_SLANT`). Off by
 * default, so that no drag or typo turns the fabric black. It lives in the URL as `back=on`, beside
 * the view state (`ViewState.ts` keeps the slant's own range, [0, 180]).
 */

/** The URL parameter. */
export const BACK_LIGHT_PARAM = 'back';

/**
 * Reads back-lighting from a URL query.
 *
 * Parameters
 * ----------
 * params
 *     The query's parameters.
 * slant
 *     The slant the view state read from the same query, degrees.
 *
 * Returns
 * -------
 * on
 *     `back=on` (or true, 1): on; `back=off` (false, 0): off; absent: on only when `slant` is above
 *     `FRONT_MAX_SLANT` — a link from before this setting asked for that light, so it is kept (and the
 *     page says back-lighting is on) rather than moved.
 * problem
 *     A message when `back` has another value (it is then read as absent) or is off under a slant
 *     above `FRONT_MAX_SLANT` (the viewer then keeps the light at that slant), else null.
 */
export function parseBackLighting( params: URLSearchParams, slant: number ): { on: boolean; problem: string | null } {

	const text = params.get( BACK_LIGHT_PARAM );
	const implied = slant > FRONT_MAX_SLANT;
	if ( text === null ) return { on: implied, problem: null };
	const value = text.trim().toLowerCase();
	if ( value === 'on' || value === 'true' || value === '1' ) return { on: true, problem: null };
	if ( value === 'off' || value === 'false' || value === '0' ) {

		// The viewer keeps the light in front; say so, as for any other value the page changed.
		return { on: false, problem: implied ? `slant: ${ slant } needs back-lighting (${ BACK_LIGHT_PARAM }=on); using ${ FRONT_MAX_SLANT }` : null };

	}
	const shown = JSON.stringify( text.length > 40 ? text.slice( 0, 40 ) + '…' : text );
	return { on: implied, problem: `${ BACK_LIGHT_PARAM }: ${ shown } is not on or off` };

}

/** Sets `back=on`, or removes it when off (the default). Returns `params`. */
export function writeBackLighting( on: boolean, params: URLSearchParams ): URLSearchParams {

	if ( on ) params.set( BACK_LIGHT_PARAM, 'on' );
	else params.delete( BACK_LIGHT_PARAM );
	return params;

}

/** The highest slant allowed, degrees. */
export function maxSlantFor( backLighting: boolean ): number {

	return backLighting ? 180 : FRONT_MAX_SLANT;

}
