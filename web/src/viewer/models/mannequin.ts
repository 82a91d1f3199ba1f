import { Box3, Vector3 } from 'three';

import { PatchModel } from '../geometry/PatchModel.js';
import { PatchSurface } from '../geometry/PatchSurface.js';
import { hermiteNet, ringAngle, weldCoincident } from './controlNets.js';

export interface MannequinOptions {
	name?: string;
}

/**
 * A torso section: its height above the hip line, half-width (x), depth in front of and behind its centre
 * (z), squareness (0 an ellipse; the armhole band is flatter in front) and the centre's z (mm).
 */
interface Section { y: number; a: number; front: number; back: number; square: number; z: number }

/**
 * An adult size-38 dress form, hip line to neck base 560 mm, bust 880 mm round (nodes of the torso's
 * sections, base first; between them the surface is a Catmull–Rom-like Hermite interpolation). The base
 * under the hip line and the neck stub end in rounded caps (sections that are a point), so the form is
 * closed: no view looks into it.
 */
const SECTIONS: Section[] = [
	{ y: - 8, a: 0, front: 0, back: 0, square: 0, z: - 6 }, // centre of the base
	{ y: 0, a: 166, front: 116, back: 136, square: 0.06, z: - 6 }, // hip
	{ y: 95, a: 152, front: 104, back: 116, square: 0.05, z: - 4 }, // high hip
	{ y: 185, a: 126, front: 90, back: 90, square: 0.04, z: 0 }, // waist
	{ y: 265, a: 136, front: 100, back: 96, square: 0.05, z: 0 }, // under the bust
	{ y: 330, a: 139, front: 121, back: 95, square: 0.1, z: 0 }, // bust
	{ y: 395, a: 134, front: 112, back: 102, square: 0.08, z: 0 }, // armpits
	{ y: 490, a: 180, front: 70, back: 76, square: 0.05, z: - 8 }, // shoulder points
	{ y: 560, a: 58, front: 50, back: 56, square: 0, z: - 12 }, // neck base
	{ y: 622, a: 52, front: 46, back: 50, square: 0, z: - 10 }, // top of the neck stub
	{ y: 630, a: 0, front: 0, back: 0, square: 0, z: - 10 }, // centre of its cap
];

/**
 * The torso's column boundaries around, as angles (× π) from the centre front toward +x: the seam at the
 * centre back, the centre front a boundary (the print's origin), and one 45° column centred on each side
 * for the armholes of this patch row.
 */
const COLUMNS = [ - 1, - 13 / 16, - 5 / 8, - 3 / 8, - 3 / 16, 0, 3 / 16, 3 / 8, 5 / 8, 13 / 16, 1 ];
const AROUND = COLUMNS.length - 1;
const FRONT = COLUMNS.indexOf( 0 );
const ARMHOLE_ROW = 6;
const LEFT_ARMHOLE = COLUMNS.indexOf( - 5 / 8 ), RIGHT_ARMHOLE = COLUMNS.indexOf( 3 / 8 );

/**
 * The upper arm, from just under the shoulder to above the elbow: the ring centre's offset from the
 * torso's side at the armpit, radii along it, and its direction (outward from vertical, forward).
 */
const ARM = {
	gapMm: 4,
	dropMm: 10, // the first ring's centre below the armpit line
	lengthMm: 190, // to the cut, above the elbow
	capMm: 9,
	radiiMm: [ 42, 40, 37 ],
	outwardDegrees: 9,
	forward: 0.06,
	/** Cross-boundary handles out of the armhole: continuing the torso across its edge, by this fraction. */
	continueShoulder: 0.8,
	continueSides: 0.5,
	continueArmpit: 0.1,
};

/**
 * A dress form: torso from the hip line to a neck stub, sloped shoulders and both upper arms cut off
 * above the elbow, front facing +z, y up, sizes in mm (`SECTIONS`), centred on the origin.
 *
 * Seven grids (a PatchModel), because one grid cannot make a torso with arms. The torso is one C¹ control
 * net (10 patches around × 10 up, Hermite interpolation of the sections) cut into five grids that share
 * its points: base and hip → armpits; the front, the right back and the left back between the armholes
 * (the back in two, at the seam); shoulders → neck cap. All five measure their uv on the uncut torso,
 * from the centre front, so the print runs straight down the centre front and on across the cuts. The two
 * armhole patches are left out, and each arm is a closed grid whose first ring of control points *is*
 * that hole's boundary (the same `Vector3`s), so arm and torso cannot part. Out of the armhole the arm's
 * second ring continues the torso across the hole's edge (G¹ along the shoulder and the sides; nearly a
 * crease at the armpit, where a body folds), then the arm's own rings follow its axis to a rounded cut.
 *
 * Every grid has u around (seam at the centre back, and under each arm) and v up the torso or down the
 * arm, normals outward; at the front u → +x, v → +y, normal +z as on the flat swatch. Joined grids must
 * be tessellated with equal segments in u and v (the armhole's edges run along u on one side, v on the
 * other).
 */
export function mannequin( options: MannequinOptions = {} ): PatchModel {

	const { name = 'mannequin' } = options;
	const rows = SECTIONS.length - 1;
	const width = 3 * AROUND; // closed around: no repeated column

	const section = { y: 0, a: 0, front: 0, back: 0, square: 0, z: 0 };
	// Welded: the rings of the base's and the neck's caps collapse to single points.
	const net = weldCoincident( hermiteNet( rows, AROUND, ( s, t, target ) => {

		interpolateSection( t * rows, section );
		// φ = 0 at the front, growing toward +x; linear between the columns' boundaries (the Hermite
		// derivative there is the mean of both sides'), continued periodically past the seam.
		const turns = Math.floor( s ), f = ( s - turns ) * AROUND, k = Math.min( Math.floor( f ), AROUND - 1 );
		const phi = Math.PI * ( COLUMNS[ k ] + ( f - k ) * ( COLUMNS[ k + 1 ] - COLUMNS[ k ] ) + 2 * turns );
		const q = section.square;
		const depth = 0.5 * ( section.front + section.back ) + 0.5 * ( section.front - section.back ) * Math.cos( phi );
		// A rounded rectangle: the sin 3φ, cos 3φ terms flatten the front, back and sides, keep the extremes.
		target.set(
			section.a * ( Math.sin( phi ) + q * Math.sin( 3 * phi ) ) / ( 1 - q ),
			section.y,
			section.z + depth * ( Math.cos( phi ) - q * Math.cos( 3 * phi ) ) / ( 1 - q ),
		);

	}, true ) );

	const at = ( row: number, col: number ) => net[ row * width + ( ( col % width ) + width ) % width ];
	const slice = ( r0: number, r1: number, c0: number, c1: number ) => {

		const out: Vector3[] = [];
		for ( let r = r0; r <= r1; r ++ ) for ( let c = c0; c <= c1; c ++ ) out.push( at( r, c ) );
		return out;

	};

	// The uncut torso: not drawn, but every torso grid measures its uv on it.
	const torso = PatchSurface.fromControlNet( net, { name, rows, cols: AROUND, closedU: true, uvOriginU: FRONT } );
	const cut = ( label: string, row0: number, row1: number, col0: number, col1: number ) => {

		const closed = col0 === 0 && col1 === AROUND;
		const points = closed ? net.slice( 3 * row0 * width, ( 3 * row1 + 1 ) * width ) : slice( 3 * row0, 3 * row1, 3 * col0, 3 * col1 );
		return PatchSurface.fromControlNet( points, {
			name: `${ name }: ${ label }`, rows: row1 - row0, cols: col1 - col0, closedU: closed,
			uvParent: { surface: torso, offsetU: col0, offsetV: row0 },
		} );

	};

	const surfaces = [
		cut( 'base to armpits', 0, ARMHOLE_ROW, 0, AROUND ),
		cut( 'front between the arms', ARMHOLE_ROW, ARMHOLE_ROW + 1, LEFT_ARMHOLE + 1, RIGHT_ARMHOLE ),
		cut( 'back, right of the seam', ARMHOLE_ROW, ARMHOLE_ROW + 1, RIGHT_ARMHOLE + 1, AROUND ),
		cut( 'back, left of the seam', ARMHOLE_ROW, ARMHOLE_ROW + 1, 0, LEFT_ARMHOLE ),
		cut( 'shoulders and neck', ARMHOLE_ROW + 1, rows, 0, AROUND ),
		arm( at, RIGHT_ARMHOLE, 1, `${ name }: right arm` ),
		arm( at, LEFT_ARMHOLE, - 1, `${ name }: left arm` ),
	];

	const model = new PatchModel( surfaces, { name } );
	// Centred on the origin: every point moves once, the uncut torso's own (the armholes' insides) too.
	const centre = model.computeBoundingBox( new Box3() ).getCenter( new Vector3() );
	for ( const p of new Set( [ ...model.controlPoints, ...torso.controlPoints ] ) ) p.sub( centre );
	return model;

}

/** The section at parameter T (0 = the base, rows = the neck cap), linear between nodes and beyond the ends. */
function interpolateSection( T: number, out: Section ): void {

	const k = Math.min( Math.max( Math.floor( T ), 0 ), SECTIONS.length - 2 );
	const f = T - k;
	const a = SECTIONS[ k ], b = SECTIONS[ k + 1 ];
	out.y = a.y + f * ( b.y - a.y );
	out.a = a.a + f * ( b.a - a.a );
	out.front = a.front + f * ( b.front - a.front );
	out.back = a.back + f * ( b.back - a.back );
	out.square = a.square + f * ( b.square - a.square );
	out.z = a.z + f * ( b.z - a.z );

}

/**
 * One arm: a closed grid of 4 patches around × 4 along, starting on the armhole of torso column `col`.
 * `side` is +1 for the arm on +x, −1 on −x.
 */
function arm( at: ( row: number, col: number ) => Vector3, col: number, side: number, name: string ): PatchSurface {

	const r0 = 3 * ARMHOLE_ROW, r1 = r0 + 3, c0 = 3 * col, c1 = c0 + 3;

	// The hole's boundary as the arm's first ring, running so that the arm's ∂u × ∂v points out of it:
	// along the armpit edge with the torso's u, up one side, back along the shoulder edge, down the other.
	// Per ring point, the torso's control point across the edge (for the second ring) and that edge's kind.
	const ring: Vector3[] = [], across: Vector3[][] = [], weight: number[][] = [];
	const add = ( p: Vector3, neighbours: Vector3[], weights: number[] ) => { ring.push( p ); across.push( neighbours ); weight.push( weights ); };
	const { continueArmpit: wa, continueSides: ws, continueShoulder: wt } = ARM;

	add( at( r0, c0 ), [ at( r0 - 1, c0 ), at( r0, c0 - 1 ) ], [ wa, ws ] );
	add( at( r0, c0 + 1 ), [ at( r0 - 1, c0 + 1 ) ], [ wa ] );
	add( at( r0, c0 + 2 ), [ at( r0 - 1, c0 + 2 ) ], [ wa ] );
	add( at( r0, c1 ), [ at( r0 - 1, c1 ), at( r0, c1 + 1 ) ], [ wa, ws ] );
	add( at( r0 + 1, c1 ), [ at( r0 + 1, c1 + 1 ) ], [ ws ] );
	add( at( r0 + 2, c1 ), [ at( r0 + 2, c1 + 1 ) ], [ ws ] );
	add( at( r1, c1 ), [ at( r1 + 1, c1 ), at( r1, c1 + 1 ) ], [ wt, ws ] );
	add( at( r1, c1 - 1 ), [ at( r1 + 1, c1 - 1 ) ], [ wt ] );
	add( at( r1, c1 - 2 ), [ at( r1 + 1, c1 - 2 ) ], [ wt ] );
	add( at( r1, c0 ), [ at( r1 + 1, c0 ), at( r1, c0 - 1 ) ], [ wt, ws ] );
	add( at( r1 - 1, c0 ), [ at( r1 - 1, c0 - 1 ) ], [ ws ] );
	add( at( r1 - 2, c0 ), [ at( r1 - 2, c0 - 1 ) ], [ ws ] );

	// Start both arms' rings at the armpit's back corner, so each arm's seam runs down its inside back,
	// where a sleeve's seam is (the right arm's hole starts at its front corner: turn it one edge on).
	if ( side > 0 ) for ( const list of [ ring, across, weight ] as unknown[][] ) list.push( ...list.splice( 0, 3 ) );

	// Second ring: P + w (P − Q), the torso's handle across the edge mirrored (a corner takes the mean).
	const second = ring.map( ( p, k ) => {

		const q = new Vector3();
		across[ k ].forEach( ( n, m ) => q.addScaledVector( new Vector3().subVectors( p, n ), weight[ k ][ m ] / across[ k ].length ) );
		return q.add( p );

	} );

	// The arm's own rings: a straight axis from under the shoulder, down and a little out and forward.
	const armpit = at( r0, c0 + 1 ).clone().lerp( at( r0, c0 + 2 ), 0.5 );
	const beta = ARM.outwardDegrees * Math.PI / 180;
	const down = new Vector3( side * Math.sin( beta ), - Math.cos( beta ), ARM.forward ).normalize();
	const out = new Vector3( side * Math.cos( beta ), Math.sin( beta ), 0 ).normalize();
	const forward = new Vector3().crossVectors( out, down ).multiplyScalar( - side ).normalize();
	const start = new Vector3( armpit.x + side * ( ARM.gapMm + ARM.radiiMm[ 0 ] ), armpit.y - ARM.dropMm, 0 );
	const along = [ 0, ARM.lengthMm / 2, ARM.lengthMm, ARM.lengthMm + ARM.capMm ];
	const radii = [ ...ARM.radiiMm, 0 ];

	const tube = weldCoincident( hermiteNet( 3, 4, ( s, t, target ) => {

		// Nodes 0..3 along (the first ring, halfway, the cut, the cap's centre), linear between them.
		const T = 3 * t, k = Math.min( Math.max( Math.floor( T ), 0 ), 2 ), f = T - k;
		const d = along[ k ] + f * ( along[ k + 1 ] - along[ k ] );
		const r = radii[ k ] + f * ( radii[ k + 1 ] - radii[ k ] );
		// Ring angle from the outside toward the front; node 0 of the ring sits at the armpit's back corner,
		// like the hole's first point, and runs the hole's way round.
		const psi = 1.25 * Math.PI + side * ringAngle( s, 4 );
		target.copy( start ).addScaledVector( down, d )
			.addScaledVector( out, r * Math.cos( psi ) ).addScaledVector( forward, r * Math.sin( psi ) );

	}, true ) ); // the cap's centre: one point

	// Third ring: the tube's first handle mirrored (G¹ into the tube), shortened on the inside so the arm
	// leaves the armpit downward instead of looping up into the hole.
	const third = tube.slice( 0, 12 ).map( ( p, k ) => {

		const handle = new Vector3().subVectors( tube[ 12 + k ], p );
		const outside = 0.5 * ( 1 + Math.cos( ( 5 / 4 + side * k / 6 ) * Math.PI ) );
		return p.clone().addScaledVector( handle, - ( 0.15 + 0.85 * outside ) );

	} );

	// The print's origin: the arm's front, halfway between the ring nodes on either side of ψ = 90°.
	return PatchSurface.fromControlNet( [ ...ring, ...second, ...third, ...tube ], {
		name, rows: 4, cols: 4, closedU: true, uvOriginU: side > 0 ? 2.5 : 1.5,
	} );

}
