import { Vector3, type Camera, type Mesh, type SphereGeometry } from 'three';

/** The smallest radius on screen a press on the marker may land within, NDC: about a fingertip. */
const MIN_HIT_RADIUS = 0.04;
/** A press counts within this many times the marker's radius on screen. */
const HIT_SLACK = 1.5;

const _centre = /*@__PURE__*/ new Vector3();
const _edge = /*@__PURE__*/ new Vector3();

/**
 * Whether normalised device coordinates (x, y) fall on the light's marker as `camera` sees it: within
 * 1.5 × its radius on screen of its centre (at least `MIN_HIT_RADIUS`), the marker being visible and
 * in front of the camera. The marker's position is taken as world (the light rig sits at the origin).
 * No allocation.
 */
export function hitsMarker( marker: Mesh<SphereGeometry>, camera: Camera, x: number, y: number ): boolean {

	if ( ! marker.visible ) return false;
	const centre = _centre.copy( marker.position ).project( camera );
	const radiusMm = marker.geometry.parameters.radius * marker.scale.x;
	const edge = _edge.copy( marker.position ).addScaledVector( camera.up, radiusMm ).project( camera );
	const radius = Math.max( Math.hypot( edge.x - centre.x, edge.y - centre.y ), MIN_HIT_RADIUS );
	return centre.z < 1 && Math.hypot( x - centre.x, y - centre.y ) <= HIT_SLACK * radius;

}
