import { BufferAttribute, BufferGeometry, Vector2, Vector3 } from 'three';

import type { PatchSurface } from './PatchSurface.js';

export interface PatchGeometryOptions {
	/** Quads along u in each patch. Default 16. */
	segmentsU?: number;
	/** Quads along v in each patch. Default 16. */
	segmentsV?: number;
}

/**
 * Tessellates a PatchSurface into one vertex grid ((cols · segmentsU + 1) × (rows · segmentsV + 1),
 * row-major along u, v = 0 first) with attributes:
 *
 * - `position` (mm), `normal` — normalize(∂P/∂u × ∂P/∂v), with the limit taken on collapsed edges;
 * - `tangent` (vec4) — xyz: ∂P/∂u orthonormalised against the normal; w: ±1 so that
 *   w · (normal × tangent) points along ∂P/∂v. This is three.js's convention (its shaders build the
 *   bitangent as cross(normal, tangent.xyz) · w), and it ties the normal map to the surface: texture
 *   +x (image right) ↔ +u, texture +y (image up) ↔ +v, i.e. the capture frame on the flat swatch;
 * - `uv` in millimetres — arc length along u (the row's own length from U = 0) and along v (the
 *   column's own length from V = 0), integrated numerically and accumulated across patches, so a
 *   material tiles a repeat of R mm with uv / R (e.g. texture.repeat = 1 / R) and a texel covers
 *   the same physical size everywhere along rows and columns;
 * - an index (two counter-clockwise triangles per quad, front face on the normal's side).
 *
 * Vertices on a boundary between patches are single vertices, so there are no cracks and uv is
 * continuous across the seam. On a closed direction the last row / column repeats the first one's
 * position, normal and tangent exactly, with the uv continuing (0 → the full length), as a texture
 * seam needs.
 *
 * `update()` re-evaluates position, normal and tangent from the surface's current control points into
 * the existing arrays (no allocation) for animation; uv stays (cloth doesn't stretch with its print).
 */
export class PatchGeometry extends BufferGeometry {

	readonly isPatchGeometry = true;

	override readonly type: string = 'PatchGeometry';

	readonly surface: PatchSurface;
	readonly segmentsU: number;
	readonly segmentsV: number;

	/** Vertices along u and along v. */
	readonly verticesU: number;
	readonly verticesV: number;

	/** Largest uv in mm (the longest row's and column's length). */
	readonly uvMax = new Vector2();

	/** Per vertex: the patch evaluated, and its local (u, v). */
	private readonly _patchIndex: Uint32Array;
	private readonly _patchUV: Float64Array;

	constructor( surface: PatchSurface, options: PatchGeometryOptions = {} ) {

		super();

		const { segmentsU = 16, segmentsV = 16 } = options;

		if ( ! Number.isInteger( segmentsU ) || ! Number.isInteger( segmentsV ) || segmentsU < 1 || segmentsV < 1 ) {

			throw new RangeError( `PatchGeometry: segments must be positive integers, got ${ segmentsU } × ${ segmentsV }` );

		}

		this.name = surface.name;
		this.surface = surface;
		this.segmentsU = segmentsU;
		this.segmentsV = segmentsV;

		const nu = surface.cols * segmentsU + 1;
		const nv = surface.rows * segmentsV + 1;
		const count = nu * nv;
		this.verticesU = nu;
		this.verticesV = nv;

		// Which patch and local parameters each vertex is evaluated with: a vertex on a patch boundary
		// belongs to the higher-index patch (u = 0), the last one to the last patch (u = 1).
		this._patchIndex = new Uint32Array( count );
		this._patchUV = new Float64Array( 2 * count );

		for ( let j = 0; j < nv; j ++ ) {

			const r = Math.min( Math.floor( j / segmentsV ), surface.rows - 1 );
			const v = ( j - r * segmentsV ) / segmentsV;

			for ( let i = 0; i < nu; i ++ ) {

				const c = Math.min( Math.floor( i / segmentsU ), surface.cols - 1 );
				const u = ( i - c * segmentsU ) / segmentsU;
				const k = j * nu + i;
				this._patchIndex[ k ] = r * surface.cols + c;
				this._patchUV[ 2 * k ] = u;
				this._patchUV[ 2 * k + 1 ] = v;

			}

		}

		const quads = ( nu - 1 ) * ( nv - 1 );
		const index = count > 65535 ? new Uint32Array( 6 * quads ) : new Uint16Array( 6 * quads );
		let n = 0;

		for ( let j = 0; j < nv - 1; j ++ ) {

			for ( let i = 0; i < nu - 1; i ++ ) {

				const a = j * nu + i, b = a + 1, d = a + nu, c = d + 1;
				index[ n ++ ] = a; index[ n ++ ] = b; index[ n ++ ] = d;
				index[ n ++ ] = b; index[ n ++ ] = c; index[ n ++ ] = d;

			}

		}

		this.setIndex( new BufferAttribute( index, 1 ) );
		this.setAttribute( 'position', new BufferAttribute( new Float32Array( 3 * count ), 3 ) );
		this.setAttribute( 'normal', new BufferAttribute( new Float32Array( 3 * count ), 3 ) );
		this.setAttribute( 'tangent', new BufferAttribute( new Float32Array( 4 * count ), 4 ) );
		this.setAttribute( 'uv', new BufferAttribute( new Float32Array( 2 * count ), 2 ) );

		this.update( true );
		this.computeArcLengthUVs();

	}

	/** Vertex index of grid vertex i (along u), j (along v). */
	vertexIndex( i: number, j: number ): number {

		return j * this.verticesU + i;

	}

	/**
	 * Re-evaluates position, normal and tangent from the surface's current control points, in place
	 * (the same typed arrays; `needsUpdate` set). Allocation-free: call it every frame after moving
	 * control points. `updateBounds` recomputes the bounding sphere (and box, if one was computed).
	 */
	update( updateBounds = true ): this {

		const position = this.getAttribute( 'position' ) as BufferAttribute;
		const normal = this.getAttribute( 'normal' ) as BufferAttribute;
		const tangent = this.getAttribute( 'tangent' ) as BufferAttribute;
		const pa = position.array as Float32Array;
		const na = normal.array as Float32Array;
		const ta = tangent.array as Float32Array;
		const patches = this.surface.patches;
		const count = this.verticesU * this.verticesV;

		for ( let k = 0; k < count; k ++ ) {

			patches[ this._patchIndex[ k ] ].frame( this._patchUV[ 2 * k ], this._patchUV[ 2 * k + 1 ], _p, _du, _dv, _n );
			tangentFrame( _n, _du, _dv, _t );

			pa[ 3 * k ] = _p.x; pa[ 3 * k + 1 ] = _p.y; pa[ 3 * k + 2 ] = _p.z;
			na[ 3 * k ] = _n.x; na[ 3 * k + 1 ] = _n.y; na[ 3 * k + 2 ] = _n.z;
			ta[ 4 * k ] = _t.x; ta[ 4 * k + 1 ] = _t.y; ta[ 4 * k + 2 ] = _t.z; ta[ 4 * k + 3 ] = _t.w;

		}

		this._closeSeams( pa, na, ta );

		position.needsUpdate = true;
		normal.needsUpdate = true;
		tangent.needsUpdate = true;

		if ( updateBounds ) {

			this.computeBoundingSphere();
			if ( this.boundingBox !== null ) this.computeBoundingBox();

		}

		return this;

	}

	/**
	 * Recomputes `uv` (mm) as arc length from the surface's current control points: uv.x of vertex
	 * (i, j) is the length of row j from U = 0 to vertex i, uv.y the length of column i from V = 0 to
	 * vertex j (Gauss–Legendre on |∂P/∂u|, |∂P/∂v| between neighbouring vertices). Done once by the
	 * constructor; `update()` leaves uv alone.
	 */
	computeArcLengthUVs(): this {

		const uv = this.getAttribute( 'uv' ) as BufferAttribute;
		const ua = uv.array as Float32Array;
		const patches = this.surface.patches;
		const nu = this.verticesU, nv = this.verticesV;
		const su = this.segmentsU, sv = this.segmentsV;
		const cols = this.surface.cols, rows = this.surface.rows;
		let maxU = 0, maxV = 0;

		// Along u, row by row.
		for ( let j = 0; j < nv; j ++ ) {

			const k0 = j * nu;
			const r = Math.floor( this._patchIndex[ k0 ] / cols );
			const v = this._patchUV[ 2 * k0 + 1 ];
			let s = 0;
			ua[ 2 * k0 ] = 0;

			for ( let i = 0; i < nu - 1; i ++ ) {

				const c = Math.floor( i / su );
				const patch = patches[ r * cols + c ];
				const a = ( i - c * su ) / su, b = a + 1 / su;

				for ( let g = 0; g < GAUSS_X.length; g ++ ) {

					patch.derivatives( a + ( b - a ) * GAUSS_X[ g ], v, null, _du, _dv );
					s += ( b - a ) * GAUSS_W[ g ] * _du.length();

				}

				ua[ 2 * ( k0 + i + 1 ) ] = s;

			}

			maxU = Math.max( maxU, s );

		}

		// Along v, column by column.
		for ( let i = 0; i < nu; i ++ ) {

			const c = this._patchIndex[ i ] % cols;
			const u = this._patchUV[ 2 * i ];
			let s = 0;
			ua[ 2 * i + 1 ] = 0;

			for ( let j = 0; j < nv - 1; j ++ ) {

				const r = Math.min( Math.floor( j / sv ), rows - 1 );
				const patch = patches[ r * cols + c ];
				const a = ( j - r * sv ) / sv, b = a + 1 / sv;

				for ( let g = 0; g < GAUSS_X.length; g ++ ) {

					patch.derivatives( u, a + ( b - a ) * GAUSS_X[ g ], null, _du, _dv );
					s += ( b - a ) * GAUSS_W[ g ] * _dv.length();

				}

				ua[ 2 * ( ( j + 1 ) * nu + i ) + 1 ] = s;

			}

			maxV = Math.max( maxV, s );

		}

		this.uvMax.set( maxU, maxV );
		uv.needsUpdate = true;
		return this;

	}

	/** A new geometry of the same surface (sharing its control points) and segments. */
	override clone(): this {

		return new PatchGeometry( this.surface, { segmentsU: this.segmentsU, segmentsV: this.segmentsV } ) as this;

	}

	/** Copies the last row / column of a closed direction from the first (the seam is exact). */
	private _closeSeams( pa: Float32Array, na: Float32Array, ta: Float32Array ): void {

		const nu = this.verticesU, nv = this.verticesV;

		if ( this.surface.closedU ) {

			for ( let j = 0; j < nv; j ++ ) copyVertex( j * nu + nu - 1, j * nu, pa, na, ta );

		}

		if ( this.surface.closedV ) {

			for ( let i = 0; i < nu; i ++ ) copyVertex( ( nv - 1 ) * nu + i, i, pa, na, ta );

		}

	}

}

// 5-point Gauss–Legendre on [0, 1].
const GAUSS_X = [ 0.04691007703066800, 0.23076534494715845, 0.5, 0.76923465505284155, 0.95308992296933200 ];
const GAUSS_W = [ 0.11846344252809454, 0.23931433524968324, 0.28444444444444444, 0.23931433524968324, 0.11846344252809454 ];

const _p = /*@__PURE__*/ new Vector3();
const _du = /*@__PURE__*/ new Vector3();
const _dv = /*@__PURE__*/ new Vector3();
const _n = /*@__PURE__*/ new Vector3();
const _c = /*@__PURE__*/ new Vector3();
const _t = { x: 1, y: 0, z: 0, w: 1 };

/**
 * t.xyz = dPdu orthonormalised against n (Gram–Schmidt), t.w = the sign that makes w · (n × t) point
 * along dPdv. Normalises by division so axis-aligned frames are exact.
 */
function tangentFrame( n: Vector3, dPdu: Vector3, dPdv: Vector3, t: { x: number; y: number; z: number; w: number } ): void {

	const d = n.dot( dPdu );
	let x = dPdu.x - d * n.x, y = dPdu.y - d * n.y, z = dPdu.z - d * n.z;
	let l = Math.sqrt( x * x + y * y + z * z );

	if ( ! ( l > 0 ) ) {

		// dPdu along the normal (cannot happen for a frame from BezierPatch.frame): any perpendicular.
		_c.set( 0, 1, 0 ).cross( n );
		if ( _c.lengthSq() < 1e-12 ) _c.set( 1, 0, 0 ).cross( n );
		x = _c.x; y = _c.y; z = _c.z;
		l = Math.sqrt( x * x + y * y + z * z );

	}

	t.x = x / l; t.y = y / l; t.z = z / l;

	// (n × t) · dPdv
	const h = ( n.y * t.z - n.z * t.y ) * dPdv.x + ( n.z * t.x - n.x * t.z ) * dPdv.y + ( n.x * t.y - n.y * t.x ) * dPdv.z;
	t.w = h < 0 ? - 1 : 1;

}

function copyVertex( to: number, from: number, pa: Float32Array, na: Float32Array, ta: Float32Array ): void {

	pa[ 3 * to ] = pa[ 3 * from ]; pa[ 3 * to + 1 ] = pa[ 3 * from + 1 ]; pa[ 3 * to + 2 ] = pa[ 3 * from + 2 ];
	na[ 3 * to ] = na[ 3 * from ]; na[ 3 * to + 1 ] = na[ 3 * from + 1 ]; na[ 3 * to + 2 ] = na[ 3 * from + 2 ];
	ta[ 4 * to ] = ta[ 4 * from ]; ta[ 4 * to + 1 ] = ta[ 4 * from + 1 ];
	ta[ 4 * to + 2 ] = ta[ 4 * from + 2 ]; ta[ 4 * to + 3 ] = ta[ 4 * from + 3 ];

}
