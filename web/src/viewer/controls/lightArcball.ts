import { MathUtils, Vector3, type PerspectiveCamera } from 'three';

import { tiltSlantFromDirection } from './lightDirection.js';
import type { LightPose } from './Pose.js';

/**
 * The highest slant a directional light takes without back-lighting, degrees. At 90° the light grazes
 * the fabric and beyond it lights the back: the front goes black, which reads as a broken viewer.
 */
export const FRONT_MAX_SLANT = 89;

const _origin = /*@__PURE__*/ new Vector3();
const _ray = /*@__PURE__*/ new Vector3();
const _axis = /*@__PURE__*/ new Vector3();
const _side = /*@__PURE__*/ new Vector3();
const _point = /*@__PURE__*/ new Vector3();

/**
 * The point of the light's hemisphere under the pointer, arcball style: the sphere of `radius` about
 * the model's centre (the world origin) is seen as a disc; a pointer inside the disc maps to the point
 * of the sphere's near side under it, a pointer outside to the sphere's outline (the tangent point seen
 * from the camera) in the pointer's direction, so the light follows the pointer along the rim.
 *
 * Parameters
 * ----------
 * ndcX, ndcY
 *     The pointer in normalised device coordinates (−1 … 1, y up).
 * camera
 *     The camera the pointer looks through; its world matrix is brought up to date here.
 * radius
 *     The sphere's radius (the marker's distance from the centre). Clamped inside the camera's
 *     distance: a camera inside the sphere would see no outline.
 * out
 *     Receives the point (world).
 *
 * Returns
 * -------
 * True when the pointer is inside the outline (`out` is under the pointer), false when `out` is on
 * the rim.
 */
export function pointOnLightSphere( ndcX: number, ndcY: number, camera: PerspectiveCamera, radius: number, out: Vector3 ): boolean {

	camera.updateMatrixWorld();
	const origin = _origin.setFromMatrixPosition( camera.matrixWorld );
	const ray = _ray.set( ndcX, ndcY, 0.5 ).unproject( camera ).sub( origin ).normalize();
	const distance = origin.length();
	const r = Math.min( radius, 0.95 * distance );

	// |origin + t ray|² = r²: t² + 2 b t + c = 0 with b = origin·ray, c = |origin|² − r².
	const b = origin.dot( ray );
	const discriminant = b * b - ( distance * distance - r * r );
	if ( discriminant >= 0 ) {

		const t = - b - Math.sqrt( discriminant );
		if ( t > 0 ) {

			out.copy( origin ).addScaledVector( ray, t );
			return true;

		}

	}

	// The rim: in the plane of the camera, the centre and the ray, the tangent point from the camera,
	// at angle α from the camera's direction with cos α = r / distance.
	_axis.copy( origin ).divideScalar( distance );
	_side.copy( ray ).addScaledVector( _axis, - ray.dot( _axis ) );
	if ( _side.lengthSq() < 1e-24 ) _side.set( 1, 0, 0 ).applyQuaternion( camera.quaternion );
	_side.normalize();
	const cos = r / distance, sin = Math.sqrt( Math.max( 0, 1 - cos * cos ) );
	out.copy( _axis ).multiplyScalar( r * cos ).addScaledVector( _side, r * sin );
	return false;

}

/**
 * Keeps a light's slant at or below `maxSlant` (the tilt stays). No allocation.
 *
 * Returns
 * -------
 * Whether the slant had to change.
 */
export function clampLightSlant( light: { slant: number }, maxSlant: number ): boolean {

	const limit = MathUtils.clamp( maxSlant, 0, 180 );
	if ( light.slant <= limit ) return false;
	light.slant = limit;
	return true;

}

/**
 * Puts the light under the pointer: its direction from the model's centre toward the point of the
 * light's hemisphere under the pointer (`pointOnLightSphere`), then back to tilt and slant, the slant
 * clamped to `maxSlant` (`FRONT_MAX_SLANT` unless back-lighting is allowed: 180).
 *
 * Parameters
 * ----------
 * light
 *     Changed in place (tilt and slant; the distance stays). At the pole its tilt is kept.
 * ndcX, ndcY, camera, radius
 *     As for `pointOnLightSphere`.
 * maxSlant
 *     Degrees.
 *
 * Returns
 * -------
 * True when the pointer was inside the hemisphere's outline, false when the light went to the rim.
 */
export function moveLightToPointer(
	light: LightPose, ndcX: number, ndcY: number, camera: PerspectiveCamera, radius: number, maxSlant: number,
): boolean {

	const inside = pointOnLightSphere( ndcX, ndcY, camera, radius, _point );
	tiltSlantFromDirection( _point, light.tilt, light );
	clampLightSlant( light, maxSlant );
	return inside;

}
