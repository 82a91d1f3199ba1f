import { Vector3 } from 'three';

/**
 * A bicubic Bézier patch: 16 control points, row-major `[v][u]`, i.e. point (i, j) — the i-th along u,
 * the j-th along v — is `controlPoints[ 4 * j + i ]`.
 *
 * The patch keeps the `Vector3` objects it is given (it does not copy them), so patches built from one
 * control net share the points of their common edges, and moving a point (see `Flex`) moves every
 * patch that uses it. Parameters outside [0, 1] are not clamped (the polynomials extend).
 *
 * Orientation: the normal is normalize(∂P/∂u × ∂P/∂v), so a patch with u → +x and v → +y faces +z.
 */
export class BezierPatch {

	readonly isBezierPatch = true;

	/** 16 points, row-major [v][u]: index 4 * j + i. */
	readonly controlPoints: Vector3[];

	constructor( controlPoints: Vector3[] ) {

		if ( controlPoints.length !== 16 ) {

			throw new RangeError( `BezierPatch: needs 16 control points (4×4), got ${ controlPoints.length }` );

		}

		this.controlPoints = controlPoints;

	}

	/** Control point i along u, j along v. */
	getControlPoint( i: number, j: number ): Vector3 {

		return this.controlPoints[ 4 * j + i ];

	}

	/** P(u, v). */
	evaluate( u: number, v: number, target: Vector3 ): Vector3 {

		bernstein3( u, _bu );
		bernstein3( v, _bv );

		const cp = this.controlPoints;
		let x = 0, y = 0, z = 0;

		for ( let j = 0; j < 4; j ++ ) {

			for ( let i = 0; i < 4; i ++ ) {

				const p = cp[ 4 * j + i ];
				const w = _bv[ j ] * _bu[ i ];
				x += w * p.x; y += w * p.y; z += w * p.z;

			}

		}

		return target.set( x, y, z );

	}

	/**
	 * Analytic first derivatives (the Bernstein derivative basis on control-point differences, so
	 * exactly zero components stay exactly zero). `position` may be null.
	 */
	derivatives( u: number, v: number, position: Vector3 | null, dPdu: Vector3, dPdv: Vector3 ): this {

		bernstein3( u, _bu );
		bernstein3( v, _bv );
		bernstein2( u, _du );
		bernstein2( v, _dv );

		const cp = this.controlPoints;

		if ( position !== null ) this.evaluate( u, v, position );

		// ∂P/∂u = 3 Σ_j B3_j(v) Σ_i B2_i(u) (P[j][i+1] − P[j][i])
		let x = 0, y = 0, z = 0;

		for ( let j = 0; j < 4; j ++ ) {

			for ( let i = 0; i < 3; i ++ ) {

				const a = cp[ 4 * j + i ], b = cp[ 4 * j + i + 1 ];
				const w = 3 * _bv[ j ] * _du[ i ];
				x += w * ( b.x - a.x ); y += w * ( b.y - a.y ); z += w * ( b.z - a.z );

			}

		}

		dPdu.set( x, y, z );

		// ∂P/∂v = 3 Σ_j B2_j(v) Σ_i B3_i(u) (P[j+1][i] − P[j][i])
		x = 0; y = 0; z = 0;

		for ( let j = 0; j < 3; j ++ ) {

			for ( let i = 0; i < 4; i ++ ) {

				const a = cp[ 4 * j + i ], b = cp[ 4 * ( j + 1 ) + i ];
				const w = 3 * _dv[ j ] * _bu[ i ];
				x += w * ( b.x - a.x ); y += w * ( b.y - a.y ); z += w * ( b.z - a.z );

			}

		}

		dPdv.set( x, y, z );

		return this;

	}

	/** Analytic second derivatives ∂²P/∂u², ∂²P/∂u∂v, ∂²P/∂v² (any of them may be null). */
	secondDerivatives( u: number, v: number, dPduu: Vector3 | null, dPduv: Vector3 | null, dPdvv: Vector3 | null ): this {

		const cp = this.controlPoints;

		bernstein3( u, _bu );
		bernstein3( v, _bv );
		bernstein2( u, _du );
		bernstein2( v, _dv );
		bernstein1( u, _eu );
		bernstein1( v, _ev );

		if ( dPduu !== null ) {

			let x = 0, y = 0, z = 0;

			for ( let j = 0; j < 4; j ++ ) {

				for ( let i = 0; i < 2; i ++ ) {

					const a = cp[ 4 * j + i ], b = cp[ 4 * j + i + 1 ], c = cp[ 4 * j + i + 2 ];
					const w = 6 * _bv[ j ] * _eu[ i ];
					x += w * ( c.x - 2 * b.x + a.x ); y += w * ( c.y - 2 * b.y + a.y ); z += w * ( c.z - 2 * b.z + a.z );

				}

			}

			dPduu.set( x, y, z );

		}

		if ( dPduv !== null ) {

			let x = 0, y = 0, z = 0;

			for ( let j = 0; j < 3; j ++ ) {

				for ( let i = 0; i < 3; i ++ ) {

					const a = cp[ 4 * j + i ], b = cp[ 4 * j + i + 1 ];
					const c = cp[ 4 * ( j + 1 ) + i ], d = cp[ 4 * ( j + 1 ) + i + 1 ];
					const w = 9 * _dv[ j ] * _du[ i ];
					x += w * ( d.x - c.x - b.x + a.x ); y += w * ( d.y - c.y - b.y + a.y ); z += w * ( d.z - c.z - b.z + a.z );

				}

			}

			dPduv.set( x, y, z );

		}

		if ( dPdvv !== null ) {

			let x = 0, y = 0, z = 0;

			for ( let j = 0; j < 2; j ++ ) {

				for ( let i = 0; i < 4; i ++ ) {

					const a = cp[ 4 * j + i ], b = cp[ 4 * ( j + 1 ) + i ], c = cp[ 4 * ( j + 2 ) + i ];
					const w = 6 * _ev[ j ] * _bu[ i ];
					x += w * ( c.x - 2 * b.x + a.x ); y += w * ( c.y - 2 * b.y + a.y ); z += w * ( c.z - 2 * b.z + a.z );

				}

			}

			dPdvv.set( x, y, z );

		}

		return this;

	}

	/**
	 * The unit normal normalize(∂P/∂u × ∂P/∂v), with degenerate points (a collapsed edge, a cone apex,
	 * parallel derivatives) replaced by the limit from inside the patch. Always finite and unit length.
	 */
	normalAt( u: number, v: number, target: Vector3 ): Vector3 {

		return this.frame( u, v, null, _frameU, _frameV, target );

	}

	/**
	 * Position, first derivatives and unit normal in one go, for tessellation and tangent frames.
	 *
	 * Where the surface is regular, `dPdu` and `dPdv` are the true derivatives and the normal is
	 * normalize(dPdu × dPdv). Where one of them vanishes (a collapsed row or column: the pole of a
	 * dome, a cone's apex), it is replaced by its limiting *direction* from inside the patch — first
	 * from the mixed second derivative (∂P/∂u(u, v ± δ) ≈ ±δ ∂²P/∂u∂v), then, for higher-order
	 * collapses or parallel derivatives, by stepping a tiny δ inward — and the normal is the limit of
	 * the normals just inside. The replaced vector's length is then not meaningful (only its
	 * direction); the unreplaced one stays exact. If no limit exists (all 16 points equal), the normal
	 * is +z and the tangents +x, +y.
	 */
	frame( u: number, v: number, position: Vector3 | null, dPdu: Vector3, dPdv: Vector3, normal: Vector3 ): Vector3 {

		this.derivatives( u, v, position, dPdu, dPdv );

		if ( regularNormal( dPdu, dPdv, normal ) ) return normal;

		const lu = dPdu.length(), lv = dPdv.length();
		const m = Math.max( lu, lv );
		const uVanishes = lu <= REL_EPS * m;
		const vVanishes = lv <= REL_EPS * m;

		// Inward directions: along v when ∂P/∂u vanishes (a collapsed row), along u when ∂P/∂v does.
		const sv = v < 0.5 ? 1 : - 1;
		const su = u < 0.5 ? 1 : - 1;

		if ( uVanishes !== vVanishes ) {

			// First order: the vanishing derivative grows linearly with the mixed derivative.
			this.secondDerivatives( u, v, null, _mixed, null );

			if ( uVanishes ) {

				_a.copy( _mixed ).multiplyScalar( sv );
				_b.copy( dPdv );

			} else {

				_a.copy( dPdu );
				_b.copy( _mixed ).multiplyScalar( su );

			}

			if ( regularNormal( _a, _b, normal ) ) {

				dPdu.copy( _a );
				dPdv.copy( _b );
				return normal;

			}

		}

		// Higher-order degeneracy or parallel derivatives: the limit of the frame just inside. Step
		// across the collapsed edge only (so the limit is taken along the same u or v line), or
		// towards the patch centre when both or neither derivative vanishes.
		const stepU = vVanishes || ! uVanishes;
		const stepV = uVanishes || ! vVanishes;

		for ( let k = 0; k < INWARD_STEPS.length; k ++ ) {

			const d = INWARD_STEPS[ k ];
			this.derivatives( stepU ? u + su * d : u, stepV ? v + sv * d : v, null, _a, _b );

			if ( regularNormal( _a, _b, normal ) ) {

				if ( uVanishes || ! vVanishes ) dPdu.copy( _a );
				if ( vVanishes || ! uVanishes ) dPdv.copy( _b );
				return normal;

			}

		}

		// Fully collapsed patch: no limit exists.
		if ( lu === 0 ) dPdu.set( 1, 0, 0 );
		if ( lv === 0 ) dPdv.set( 0, 1, 0 );
		return normal.set( 0, 0, 1 );

	}

	/** Copies the positions of `source`'s control points into this patch's own points. */
	copy( source: BezierPatch ): this {

		for ( let k = 0; k < 16; k ++ ) this.controlPoints[ k ].copy( source.controlPoints[ k ] );
		return this;

	}

	/** A patch with its own copies of the control points. */
	clone(): BezierPatch {

		return new BezierPatch( this.controlPoints.map( ( p ) => p.clone() ) );

	}

}

/** A derivative is treated as vanishing below this fraction of the other one. */
const REL_EPS = 1e-7;
/** Derivatives count as parallel when sin(angle) is below this. */
const SIN_EPS = 1e-9;
/** Parameter steps tried, in order, to take a limit from inside the patch. */
const INWARD_STEPS = [ 1e-6, 1e-5, 1e-4, 1e-3, 1e-2 ];

const _bu = new Float64Array( 4 );
const _bv = new Float64Array( 4 );
const _du = new Float64Array( 3 );
const _dv = new Float64Array( 3 );
const _eu = new Float64Array( 2 );
const _ev = new Float64Array( 2 );

const _frameU = /*@__PURE__*/ new Vector3();
const _frameV = /*@__PURE__*/ new Vector3();
const _mixed = /*@__PURE__*/ new Vector3();
const _a = /*@__PURE__*/ new Vector3();
const _b = /*@__PURE__*/ new Vector3();

function bernstein3( t: number, out: Float64Array ): void {

	const s = 1 - t;
	out[ 0 ] = s * s * s;
	out[ 1 ] = 3 * t * s * s;
	out[ 2 ] = 3 * t * t * s;
	out[ 3 ] = t * t * t;

}

function bernstein2( t: number, out: Float64Array ): void {

	const s = 1 - t;
	out[ 0 ] = s * s;
	out[ 1 ] = 2 * t * s;
	out[ 2 ] = t * t;

}

function bernstein1( t: number, out: Float64Array ): void {

	out[ 0 ] = 1 - t;
	out[ 1 ] = t;

}

/**
 * normal = normalize(a × b) if a and b are both non-vanishing and not parallel; false otherwise.
 * Normalises by division so an axis-aligned result is exact (e.g. (0, 0, 1), not 0.9999999999999999).
 */
function regularNormal( a: Vector3, b: Vector3, normal: Vector3 ): boolean {

	const la = a.length(), lb = b.length();
	const m = Math.max( la, lb );

	if ( ! ( la > REL_EPS * m && lb > REL_EPS * m ) ) return false;

	const x = a.y * b.z - a.z * b.y;
	const y = a.z * b.x - a.x * b.z;
	const z = a.x * b.y - a.y * b.x;
	const ln = Math.sqrt( x * x + y * y + z * z );

	if ( ! ( ln > SIN_EPS * la * lb ) || ! Number.isFinite( ln ) ) return false;

	normal.set( x / ln, y / ln, z / ln );
	return true;

}
