import { Box3, Vector3 } from 'three';

import { BezierPatch } from './BezierPatch.js';

export interface PatchSurfaceOptions {
	/** Shown in tools and used as the mesh name. Default 'surface'. */
	name?: string;
	/** Patch rows (along v). Default 1. */
	rows?: number;
	/** Patch columns (along u). Default patches.length / rows. */
	cols?: number;
	/** The u = cols edge is the u = 0 edge (a tube around u). Default false. */
	closedU?: boolean;
	/** The v = rows edge is the v = 0 edge. Default false. */
	closedV?: boolean;
	/** The U where uv.x (arc length along the rows) is 0, e.g. a garment's centre front. Default 0. */
	uvOriginU?: number;
	/**
	 * A grid cut out of a larger surface measures its uv on that surface (rows from the parent's
	 * `uvOriginU`, columns from its V = 0), so the print runs on across the cuts. `offsetU`, `offsetV`:
	 * where this grid's (0, 0) is in the parent's parameters (this grid's patches are the parent's there).
	 */
	uvParent?: UVParent;
}

export interface UVParent {
	surface: PatchSurface;
	offsetU: number;
	offsetV: number;
}

export interface ControlNetOptions {
	name?: string;
	rows: number;
	cols: number;
	closedU?: boolean;
	closedV?: boolean;
	uvOriginU?: number;
	uvParent?: UVParent;
}

/**
 * A surface made of a grid of bicubic Bézier patches, rows × cols, row-major: `patches[ row * cols + col ]`.
 * Columns follow u, rows follow v; the surface parameters are U ∈ [0, cols], V ∈ [0, rows], and patch
 * (row, col) covers U ∈ [col, col + 1], V ∈ [row, row + 1] with its own u = U − col, v = V − row.
 *
 * Build one with `PatchSurface.fromControlNet` so neighbouring patches share the `Vector3`s of their
 * common edge (no cracks, whatever moves the points). Sizes are in millimetres.
 */
export class PatchSurface {

	readonly isPatchSurface = true;

	name: string;

	readonly rows: number;
	readonly cols: number;
	readonly closedU: boolean;
	readonly closedV: boolean;
	/** See PatchSurfaceOptions. */
	readonly uvOriginU: number;
	readonly uvParent: UVParent | null;

	/** rows × cols patches, row-major. */
	readonly patches: BezierPatch[];

	/** Every distinct control point `Vector3` (shared ones once), in first-use order. */
	readonly controlPoints: Vector3[];

	/**
	 * For each of `controlPoints`, the surface parameters (U, V) of its Greville point (the parameter its
	 * influence peaks at: patch (row, col), point (i, j) → (col + i / 3, row + j / 3)): [U0, V0, U1, V1, …].
	 */
	readonly controlPointParameters: Float64Array;

	constructor( patches: BezierPatch[], options: PatchSurfaceOptions = {} ) {

		const {
			name = 'surface',
			rows = 1,
			cols = patches.length / rows,
			closedU = false,
			closedV = false,
			uvOriginU = 0,
			uvParent = null,
		} = options;

		if ( ! Number.isInteger( rows ) || ! Number.isInteger( cols ) || rows < 1 || cols < 1 || rows * cols !== patches.length ) {

			throw new RangeError( `PatchSurface: ${ patches.length } patches do not make a ${ rows } × ${ cols } grid` );

		}

		this.name = name;
		this.rows = rows;
		this.cols = cols;
		this.closedU = closedU;
		this.closedV = closedV;
		this.uvOriginU = uvOriginU;
		this.uvParent = uvParent;
		this.patches = patches;

		const seen = new Map<Vector3, number>();
		const points: Vector3[] = [];
		const parameters: number[] = [];

		for ( let r = 0; r < rows; r ++ ) {

			for ( let c = 0; c < cols; c ++ ) {

				const cp = patches[ r * cols + c ].controlPoints;

				for ( let k = 0; k < 16; k ++ ) {

					if ( seen.has( cp[ k ] ) ) continue;
					seen.set( cp[ k ], points.length );
					points.push( cp[ k ] );
					parameters.push( c + ( k % 4 ) / 3, r + Math.floor( k / 4 ) / 3 );

				}

			}

		}

		this.controlPoints = points;
		this.controlPointParameters = Float64Array.from( parameters );

	}

	/**
	 * A surface whose patches reference the points of one control net, so shared edges share `Vector3`s.
	 *
	 * The net is row-major (along u first), (3 · rows + 1) rows of (3 · cols + 1) points; a closed
	 * direction omits its last row or column, which wraps to the first (the same `Vector3`s, so the seam
	 * is exact). C¹ across patch boundaries needs the three points either side of a boundary collinear
	 * and equally spaced — the model factories build nets that way.
	 */
	static fromControlNet( net: Vector3[], options: ControlNetOptions ): PatchSurface {

		const { rows, cols, closedU = false, closedV = false, uvOriginU, uvParent } = options;
		const width = 3 * cols + ( closedU ? 0 : 1 );
		const height = 3 * rows + ( closedV ? 0 : 1 );

		if ( net.length !== width * height ) {

			throw new RangeError( `PatchSurface.fromControlNet: a ${ rows } × ${ cols } net needs ${ width } × ${ height } points, got ${ net.length }` );

		}

		const patches: BezierPatch[] = [];

		for ( let r = 0; r < rows; r ++ ) {

			for ( let c = 0; c < cols; c ++ ) {

				const cp: Vector3[] = [];

				for ( let j = 0; j < 4; j ++ ) {

					const row = ( 3 * r + j ) % height;

					for ( let i = 0; i < 4; i ++ ) cp.push( net[ row * width + ( 3 * c + i ) % width ] );

				}

				patches.push( new BezierPatch( cp ) );

			}

		}

		return new PatchSurface( patches, { name: options.name, rows, cols, closedU, closedV, uvOriginU, uvParent } );

	}

	getPatch( row: number, col: number ): BezierPatch {

		return this.patches[ row * this.cols + col ];

	}

	/** The patch holding surface parameter U (the lower-index patch's u = 1 edge is the next one's u = 0). */
	patchColumnAt( U: number ): number {

		return Math.min( Math.max( Math.floor( U ), 0 ), this.cols - 1 );

	}

	patchRowAt( V: number ): number {

		return Math.min( Math.max( Math.floor( V ), 0 ), this.rows - 1 );

	}

	/** P(U, V). */
	evaluate( U: number, V: number, target: Vector3 ): Vector3 {

		const c = this.patchColumnAt( U ), r = this.patchRowAt( V );
		return this.patches[ r * this.cols + c ].evaluate( U - c, V - r, target );

	}

	/** ∂P/∂U, ∂P/∂V (the same as the patch's ∂P/∂u, ∂P/∂v). */
	derivatives( U: number, V: number, position: Vector3 | null, dPdU: Vector3, dPdV: Vector3 ): this {

		const c = this.patchColumnAt( U ), r = this.patchRowAt( V );
		this.patches[ r * this.cols + c ].derivatives( U - c, V - r, position, dPdU, dPdV );
		return this;

	}

	/** See BezierPatch.frame: position, regularised derivatives and unit normal. */
	frame( U: number, V: number, position: Vector3 | null, dPdU: Vector3, dPdV: Vector3, normal: Vector3 ): Vector3 {

		const c = this.patchColumnAt( U ), r = this.patchRowAt( V );
		return this.patches[ r * this.cols + c ].frame( U - c, V - r, position, dPdU, dPdV, normal );

	}

	normalAt( U: number, V: number, target: Vector3 ): Vector3 {

		const c = this.patchColumnAt( U ), r = this.patchRowAt( V );
		return this.patches[ r * this.cols + c ].normalAt( U - c, V - r, target );

	}

	/** Box of the control points; it holds the whole surface (convex hull property). */
	computeBoundingBox( target: Box3 ): Box3 {

		target.makeEmpty();
		for ( let k = 0; k < this.controlPoints.length; k ++ ) target.expandByPoint( this.controlPoints[ k ] );
		return target;

	}

}
