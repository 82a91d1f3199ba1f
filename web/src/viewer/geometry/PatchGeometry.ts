import { BufferAttribute, BufferGeometry, Vector2, Vector3 } from 'three';

import type { BezierPatch } from './BezierPatch.js';
import { PatchModel } from './PatchModel.js';
import type { PatchSurface } from './PatchSurface.js';

export interface PatchGeometryOptions {
	/** Quads along u in each patch. Default 16. */
	segmentsU?: number;
	/** Quads along v in each patch. Default 16. */
	segmentsV?: number;
	/**
	 * Vertices of different grids closer than this (mm) are one point of a seam: the later grid's vertex
	 * takes the earlier one's position, and their normals are averaged where they agree within 60°.
	 * Default 1e-3 mm.
	 */
	seamToleranceMm?: number;
}

/** Where one grid's vertices are in the geometry. */
export interface PatchGrid {
	readonly surface: PatchSurface;
	/** Its first vertex. */
	readonly vertexOffset: number;
	/** Vertices along u and along v. */
	readonly verticesU: number;
	readonly verticesV: number;
	/** Its longest row's and column's length in uv, mm. */
	readonly uvMax: Vector2;
}

/**
 * Tessellates a PatchSurface — or each grid of a PatchModel — into one BufferGeometry (one draw call).
 * Each grid is one vertex grid ((cols · segmentsU + 1) × (rows · segmentsV + 1), row-major along u,
 * v = 0 first; the grids one after another in the model's order) with attributes:
 *
 * - `position` (mm), `normal` — normalize(∂P/∂u × ∂P/∂v), with the limit taken on collapsed edges;
 * - `tangent` (vec4) — xyz: ∂P/∂u orthonormalised against the normal; w: ±1 so that
 *   w · (normal × tangent) points along ∂P/∂v. This is three.js's convention (its shaders build the
 *   bitangent as cross(normal, tangent.xyz) · w), and it ties the normal map to the surface: texture
 *   +x (image right) ↔ +u, texture +y (image up) ↔ +v, i.e. the capture frame on the flat swatch;
 * - `uv` in millimetres — arc length along u (the row's own length from U = `uvOriginU`, 0 unless the
 *   surface says otherwise, e.g. a garment's centre front) and along v (the column's own length from
 *   V = 0), integrated numerically and accumulated across patches, so a material tiles a repeat of R mm
 *   with uv / R (e.g. texture.repeat = 1 / R) and a texel covers the same physical size everywhere along
 *   rows and columns. A grid cut from a larger surface (`uvParent`) is measured on that surface;
 * - an index (two counter-clockwise triangles per quad, front face on the normal's side).
 *
 * Vertices on a boundary between patches of one grid are single vertices, so there are no cracks and
 * uv is continuous across the seam. On a closed direction the last row / column repeats the first one's
 * position, normal and tangent exactly, with the uv continuing (0 → the full length), as a texture
 * seam needs. Between grids, the vertices of a shared edge are separate (each grid keeps its own uv),
 * but they are found at construction (`seams`) and every `update()` gives them one position — so the
 * mesh is watertight whatever the rounding of two different patch evaluations — and, where the grids
 * meet smoothly, one normal. This needs the joined grids to put the same number of segments along the
 * shared edge (the same segments in u and v when a u edge meets a v edge).
 *
 * `update()` re-evaluates position, normal and tangent from the surfaces' current control points into
 * the existing arrays (no allocation) for animation; uv stays (cloth doesn't stretch with its print).
 */
export class PatchGeometry extends BufferGeometry {

	readonly isPatchGeometry = true;

	override readonly type: string = 'PatchGeometry';

	/** Every grid tessellated (a single surface is a model of one grid). */
	readonly model: PatchModel;
	/** The first grid (the only one of a single-surface geometry). */
	readonly surface: PatchSurface;
	readonly segmentsU: number;
	readonly segmentsV: number;
	readonly seamToleranceMm: number;

	/** The grids' vertex ranges, in the model's order. */
	readonly grids: readonly PatchGrid[];

	/** Vertices along u and along v of the first grid. */
	readonly verticesU: number;
	readonly verticesV: number;

	/** Largest uv in mm over all grids. */
	readonly uvMax = new Vector2();

	/**
	 * Seam vertex pairs [to0, from0, to1, from1, …]: vertex `to` (a later grid) is the same point as
	 * vertex `from` (an earlier one; every vertex of a seam point names that point's first vertex).
	 */
	readonly seams: Uint32Array;

	/** Every grid's patches, one list; per vertex the patch evaluated and its local (u, v). */
	private readonly _patches: BezierPatch[];
	private readonly _patchIndex: Uint32Array;
	private readonly _patchUV: Float64Array;
	/** Per seam pair: 1 if the two normals are averaged (a smooth join), 0 at a crease. */
	private readonly _seamSmooth: Uint8Array;

	constructor( source: PatchSurface | PatchModel, options: PatchGeometryOptions = {} ) {

		super();

		const { segmentsU = 16, segmentsV = 16, seamToleranceMm = 1e-3 } = options;

		if ( ! Number.isInteger( segmentsU ) || ! Number.isInteger( segmentsV ) || segmentsU < 1 || segmentsV < 1 ) {

			throw new RangeError( `PatchGeometry: segments must be positive integers, got ${ segmentsU } × ${ segmentsV }` );

		}

		const model = PatchModel.from( source );
		this.name = model.name;
		this.model = model;
		this.surface = model.surfaces[ 0 ];
		this.segmentsU = segmentsU;
		this.segmentsV = segmentsV;
		this.seamToleranceMm = seamToleranceMm;

		const grids: PatchGrid[] = [];
		this._patches = [];
		let count = 0, quads = 0;

		for ( const surface of model.surfaces ) {

			const nu = surface.cols * segmentsU + 1, nv = surface.rows * segmentsV + 1;
			grids.push( { surface, vertexOffset: count, verticesU: nu, verticesV: nv, uvMax: new Vector2() } );
			count += nu * nv;
			quads += ( nu - 1 ) * ( nv - 1 );

		}

		this.grids = grids;
		this.verticesU = grids[ 0 ].verticesU;
		this.verticesV = grids[ 0 ].verticesV;

		// Which patch and local parameters each vertex is evaluated with: a vertex on a patch boundary
		// belongs to the higher-index patch (u = 0), the last one to the last patch (u = 1).
		this._patchIndex = new Uint32Array( count );
		this._patchUV = new Float64Array( 2 * count );
		const index = count > 65535 ? new Uint32Array( 6 * quads ) : new Uint16Array( 6 * quads );
		let n = 0;

		for ( const { surface, vertexOffset, verticesU: nu, verticesV: nv } of grids ) {

			const first = this._patches.length;
			this._patches.push( ...surface.patches );

			for ( let j = 0; j < nv; j ++ ) {

				const r = Math.min( Math.floor( j / segmentsV ), surface.rows - 1 );
				const v = ( j - r * segmentsV ) / segmentsV;

				for ( let i = 0; i < nu; i ++ ) {

					const c = Math.min( Math.floor( i / segmentsU ), surface.cols - 1 );
					const u = ( i - c * segmentsU ) / segmentsU;
					const k = vertexOffset + j * nu + i;
					this._patchIndex[ k ] = first + r * surface.cols + c;
					this._patchUV[ 2 * k ] = u;
					this._patchUV[ 2 * k + 1 ] = v;

				}

			}

			for ( let j = 0; j < nv - 1; j ++ ) {

				for ( let i = 0; i < nu - 1; i ++ ) {

					const a = vertexOffset + j * nu + i, b = a + 1, d = a + nu, c = d + 1;
					index[ n ++ ] = a; index[ n ++ ] = b; index[ n ++ ] = d;
					index[ n ++ ] = b; index[ n ++ ] = c; index[ n ++ ] = d;

				}

			}

		}

		this.setIndex( new BufferAttribute( index, 1 ) );
		this.setAttribute( 'position', new BufferAttribute( new Float32Array( 3 * count ), 3 ) );
		this.setAttribute( 'normal', new BufferAttribute( new Float32Array( 3 * count ), 3 ) );
		this.setAttribute( 'tangent', new BufferAttribute( new Float32Array( 4 * count ), 4 ) );
		this.setAttribute( 'uv', new BufferAttribute( new Float32Array( 2 * count ), 2 ) );

		this.seams = new Uint32Array( 0 );
		this._seamSmooth = new Uint8Array( 0 );
		this.update( false );

		if ( grids.length > 1 ) {

			this.seams = this._findSeams();
			this._seamSmooth = new Uint8Array( this.seams.length / 2 );

		}

		this.update( true );
		this.computeArcLengthUVs();

	}

	/** Vertex index of grid vertex i (along u), j (along v) of grid `grid` (default the first). */
	vertexIndex( i: number, j: number, grid = 0 ): number {

		const g = this.grids[ grid ];
		return g.vertexOffset + j * g.verticesU + i;

	}

	/**
	 * Vertex k's point as its own patch evaluates it (before seams are joined and in double precision):
	 * for tests and tools; `update()` is what fills the attributes.
	 */
	evaluateVertex( k: number, target: Vector3 ): Vector3 {

		return this._patches[ this._patchIndex[ k ] ].evaluate( this._patchUV[ 2 * k ], this._patchUV[ 2 * k + 1 ], target );

	}

	/**
	 * Re-evaluates position, normal and tangent from the surfaces' current control points, in place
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
		const patches = this._patches;
		const count = this._patchIndex.length;

		for ( let k = 0; k < count; k ++ ) {

			patches[ this._patchIndex[ k ] ].frame( this._patchUV[ 2 * k ], this._patchUV[ 2 * k + 1 ], _p, _du, _dv, _n );
			tangentFrame( _n, _du, _dv, _t );

			pa[ 3 * k ] = _p.x; pa[ 3 * k + 1 ] = _p.y; pa[ 3 * k + 2 ] = _p.z;
			na[ 3 * k ] = _n.x; na[ 3 * k + 1 ] = _n.y; na[ 3 * k + 2 ] = _n.z;
			ta[ 4 * k ] = _t.x; ta[ 4 * k + 1 ] = _t.y; ta[ 4 * k + 2 ] = _t.z; ta[ 4 * k + 3 ] = _t.w;

		}

		this._joinSeams( pa, na, ta );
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
	 * Recomputes `uv` (mm) as arc length from the surfaces' current control points: in each grid, uv.x
	 * of vertex (i, j) is the signed length of its row from U = `uvOriginU` to the vertex, uv.y the length
	 * of its column from V = 0 to the vertex (Gauss–Legendre on |∂P/∂U|, |∂P/∂V|). A grid with a
	 * `uvParent` measures both on the parent surface it was cut from, so grids cut from one surface carry
	 * one continuous print. Done once by the constructor; `update()` leaves uv alone.
	 */
	computeArcLengthUVs(): this {

		const uv = this.getAttribute( 'uv' ) as BufferAttribute;
		const ua = uv.array as Float32Array;
		const su = this.segmentsU, sv = this.segmentsV;
		let maxAllU = 0, maxAllV = 0;

		for ( const grid of this.grids ) {

			const { surface, vertexOffset: o, verticesU: nu, verticesV: nv } = grid;
			const parent = surface.uvParent;
			const measured = parent?.surface ?? surface;
			const oU = parent?.offsetU ?? 0, oV = parent?.offsetV ?? 0;
			let minU = Infinity, maxU = - Infinity, maxV = 0;

			// Along u, row by row, from the origin.
			for ( let j = 0; j < nv; j ++ ) {

				const k0 = o + j * nu, V = oV + j / sv;
				let s = arcLength( measured, true, V, measured.uvOriginU, oU );
				ua[ 2 * k0 ] = s;

				for ( let i = 0; i < nu - 1; i ++ ) {

					s += arcLength( measured, true, V, oU + i / su, oU + ( i + 1 ) / su );
					ua[ 2 * ( k0 + i + 1 ) ] = s;

				}

				minU = Math.min( minU, ua[ 2 * k0 ] );
				maxU = Math.max( maxU, s );

			}

			// Along v, column by column, from V = 0.
			for ( let i = 0; i < nu; i ++ ) {

				const U = oU + i / su;
				let s = arcLength( measured, false, U, 0, oV );
				ua[ 2 * ( o + i ) + 1 ] = s;

				for ( let j = 0; j < nv - 1; j ++ ) {

					s += arcLength( measured, false, U, oV + j / sv, oV + ( j + 1 ) / sv );
					ua[ 2 * ( o + ( j + 1 ) * nu + i ) + 1 ] = s;

				}

				maxV = Math.max( maxV, s );

			}

			grid.uvMax.set( maxU - Math.min( minU, 0 ), maxV );
			maxAllU = Math.max( maxAllU, grid.uvMax.x );
			maxAllV = Math.max( maxAllV, maxV );

		}

		this.uvMax.set( maxAllU, maxAllV );
		uv.needsUpdate = true;
		return this;

	}

	/** A new geometry of the same surfaces (sharing their control points) and segments. */
	override clone(): this {

		return new PatchGeometry( this.model, { segmentsU: this.segmentsU, segmentsV: this.segmentsV, seamToleranceMm: this.seamToleranceMm } ) as this;

	}

	/** Copies the last row / column of each grid's closed direction from its first (the seam is exact). */
	private _closeSeams( pa: Float32Array, na: Float32Array, ta: Float32Array ): void {

		for ( const { surface, vertexOffset: o, verticesU: nu, verticesV: nv } of this.grids ) {

			if ( surface.closedU ) {

				for ( let j = 0; j < nv; j ++ ) copyVertex( o + j * nu + nu - 1, o + j * nu, pa, na, ta );

			}

			if ( surface.closedV ) {

				for ( let i = 0; i < nu; i ++ ) copyVertex( o + ( nv - 1 ) * nu + i, o + i, pa, na, ta );

			}

		}

	}

	/**
	 * Seams between grids: one position per seam point (the first vertex's), and one normal — the mean —
	 * where the grids' normals agree within 60° (a G¹ or nearly G¹ join, so the shading shows no line);
	 * across a sharper crease each side keeps its own. Tangents are re-orthonormalised against the normal,
	 * keeping their direction and handedness (the uv stays each grid's own).
	 */
	private _joinSeams( pa: Float32Array, na: Float32Array, ta: Float32Array ): void {

		const seams = this.seams, smooth = this._seamSmooth;
		const pairs = seams.length / 2;
		if ( pairs === 0 ) return;

		for ( let s = 0; s < pairs; s ++ ) {

			const a = 3 * seams[ 2 * s ], b = 3 * seams[ 2 * s + 1 ];
			smooth[ s ] = na[ a ] * na[ b ] + na[ a + 1 ] * na[ b + 1 ] + na[ a + 2 ] * na[ b + 2 ] > 0.5 ? 1 : 0;

		}

		for ( let s = 0; s < pairs; s ++ ) {

			if ( smooth[ s ] === 0 ) continue;
			const a = 3 * seams[ 2 * s ], b = 3 * seams[ 2 * s + 1 ];
			na[ b ] += na[ a ]; na[ b + 1 ] += na[ a + 1 ]; na[ b + 2 ] += na[ a + 2 ];

		}

		for ( let s = 0; s < pairs; s ++ ) {

			if ( smooth[ s ] === 0 ) continue;
			normalize3( na, 3 * seams[ 2 * s + 1 ] );

		}

		for ( let s = 0; s < pairs; s ++ ) {

			const to = seams[ 2 * s ], from = seams[ 2 * s + 1 ];
			pa[ 3 * to ] = pa[ 3 * from ]; pa[ 3 * to + 1 ] = pa[ 3 * from + 1 ]; pa[ 3 * to + 2 ] = pa[ 3 * from + 2 ];
			if ( smooth[ s ] === 0 ) continue;
			na[ 3 * to ] = na[ 3 * from ]; na[ 3 * to + 1 ] = na[ 3 * from + 1 ]; na[ 3 * to + 2 ] = na[ 3 * from + 2 ];
			orthonormalizeTangent( na, ta, to );
			orthonormalizeTangent( na, ta, from );

		}

	}

	/** Pairs of coinciding boundary vertices of different grids (a spatial hash of the boundary vertices). */
	private _findSeams(): Uint32Array {

		const pa = ( this.getAttribute( 'position' ) as BufferAttribute ).array as Float32Array;
		const tolerance = this.seamToleranceMm;
		const cell = 4 * tolerance;
		const buckets = new Map<string, number[]>();
		const gridOf = new Map<number, number>();
		const pairs: number[] = [];
		const key = ( x: number, y: number, z: number ) => `${ x },${ y },${ z }`;

		this.grids.forEach( ( { vertexOffset: o, verticesU: nu, verticesV: nv }, g ) => {

			for ( let j = 0; j < nv; j ++ ) {

				for ( let i = 0; i < nu; i ++ ) {

					if ( j !== 0 && j !== nv - 1 && i !== 0 && i !== nu - 1 ) continue;
					const k = o + j * nu + i;
					const x = pa[ 3 * k ], y = pa[ 3 * k + 1 ], z = pa[ 3 * k + 2 ];
					const cx = Math.floor( x / cell ), cy = Math.floor( y / cell ), cz = Math.floor( z / cell );
					let match = - 1;

					for ( let dz = - 1; dz <= 1 && match < 0; dz ++ ) for ( let dy = - 1; dy <= 1 && match < 0; dy ++ ) for ( let dx = - 1; dx <= 1 && match < 0; dx ++ ) {

						for ( const m of buckets.get( key( cx + dx, cy + dy, cz + dz ) ) ?? [] ) {

							if ( gridOf.get( m ) === g ) continue;
							if ( Math.hypot( pa[ 3 * m ] - x, pa[ 3 * m + 1 ] - y, pa[ 3 * m + 2 ] - z ) <= tolerance ) { match = m; break; }

						}

					}

					if ( match >= 0 ) {

						pairs.push( k, match );

					} else {

						const b = key( cx, cy, cz );
						const list = buckets.get( b );
						if ( list ) list.push( k ); else buckets.set( b, [ k ] );
						gridOf.set( k, g );

					}

				}

			}

		} );

		return Uint32Array.from( pairs );

	}

}

/**
 * Signed arc length, mm, along a row (`alongU`: U from a to b at V = `fixed`) or a column (V from a to b
 * at U = `fixed`), integrated patch by patch (split at patch boundaries, where the surface is only C¹).
 */
function arcLength( surface: PatchSurface, alongU: boolean, fixed: number, a: number, b: number ): number {

	if ( a === b ) return 0;
	if ( b < a ) return - arcLength( surface, alongU, fixed, b, a );
	let s = 0;

	for ( let lo = a; lo < b; ) {

		const hi = Math.min( b, Math.floor( lo ) + 1 );

		for ( let g = 0; g < GAUSS_X.length; g ++ ) {

			const t = lo + ( hi - lo ) * GAUSS_X[ g ];
			if ( alongU ) surface.derivatives( t, fixed, null, _du, _dv );
			else surface.derivatives( fixed, t, null, _du, _dv );
			s += ( hi - lo ) * GAUSS_W[ g ] * ( alongU ? _du : _dv ).length();

		}

		lo = hi;

	}

	return s;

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

function normalize3( a: Float32Array, o: number ): void {

	const l = Math.hypot( a[ o ], a[ o + 1 ], a[ o + 2 ] );
	if ( l > 0 ) { a[ o ] /= l; a[ o + 1 ] /= l; a[ o + 2 ] /= l; }

}

/** Tangent k made perpendicular to normal k again (Gram–Schmidt), its w (handedness) kept. */
function orthonormalizeTangent( na: Float32Array, ta: Float32Array, k: number ): void {

	const nx = na[ 3 * k ], ny = na[ 3 * k + 1 ], nz = na[ 3 * k + 2 ];
	const d = ta[ 4 * k ] * nx + ta[ 4 * k + 1 ] * ny + ta[ 4 * k + 2 ] * nz;
	const x = ta[ 4 * k ] - d * nx, y = ta[ 4 * k + 1 ] - d * ny, z = ta[ 4 * k + 2 ] - d * nz;
	const l = Math.hypot( x, y, z );
	if ( l > 0 ) { ta[ 4 * k ] = x / l; ta[ 4 * k + 1 ] = y / l; ta[ 4 * k + 2 ] = z / l; }

}
