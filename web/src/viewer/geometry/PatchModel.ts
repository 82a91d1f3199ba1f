import { Box3, Vector3 } from 'three';

import type { PatchSurface } from './PatchSurface.js';

export interface PatchModelOptions {
	/** Used as the geometry's name. Default: the first grid's name. */
	name?: string;
}

/**
 * A model made of several PatchSurfaces (grids of bicubic Bézier patches), for shapes one grid cannot
 * make: a torso with arms is a sphere with four holes, which no single rectangular grid covers without
 * collapsing rows or columns in the wrong places.
 *
 * Grids that are joined share the `Vector3`s of their common edges (build them from slices of one control
 * net, or hand one grid's boundary points to the next), exactly as patches of one grid do: whatever moves
 * the control points (Flex), the joined boundary curves stay one curve, so the seam cannot open.
 * `controlPoints` lists every distinct point once, however many grids use it.
 */
export class PatchModel {

	readonly isPatchModel = true;

	name: string;

	readonly surfaces: PatchSurface[];

	/** Every distinct control point `Vector3` across the grids (shared ones once), in first-use order. */
	readonly controlPoints: Vector3[];

	/** Index of each control point in `controlPoints`. */
	private readonly _index = new Map<Vector3, number>();

	constructor( surfaces: PatchSurface[], options: PatchModelOptions = {} ) {

		if ( surfaces.length === 0 ) throw new RangeError( 'PatchModel: needs at least one surface' );

		this.name = options.name ?? surfaces[ 0 ].name;
		this.surfaces = surfaces;

		const points: Vector3[] = [];

		for ( const surface of surfaces ) {

			for ( const p of surface.controlPoints ) {

				if ( this._index.has( p ) ) continue;
				this._index.set( p, points.length );
				points.push( p );

			}

		}

		this.controlPoints = points;

	}

	/** The model of a single grid, or the model itself. */
	static from( source: PatchSurface | PatchModel ): PatchModel {

		return source instanceof PatchModel ? source : new PatchModel( [ source ] );

	}

	/** Patches in all grids. */
	get patchCount(): number {

		let n = 0;
		for ( const surface of this.surfaces ) n += surface.patches.length;
		return n;

	}

	/** Index of a control point in `controlPoints`, −1 if no grid uses it. */
	indexOf( point: Vector3 ): number {

		return this._index.get( point ) ?? - 1;

	}

	/**
	 * The unit normal at each control point's Greville point, [x0, y0, z0, x1, …] in `controlPoints`
	 * order. A point several grids share gets the mean of their normals there (on a G¹ seam they agree;
	 * on a crease the mean is the direction that moves both sides alike), so a motion along it keeps
	 * the shared point shared.
	 */
	controlPointNormals( target = new Float64Array( 3 * this.controlPoints.length ) ): Float64Array {

		target.fill( 0 );
		const n = new Vector3();

		for ( const surface of this.surfaces ) {

			const params = surface.controlPointParameters;

			for ( let k = 0; k < surface.controlPoints.length; k ++ ) {

				const index = this._index.get( surface.controlPoints[ k ] )!;
				surface.normalAt( params[ 2 * k ], params[ 2 * k + 1 ], n );
				target[ 3 * index ] += n.x; target[ 3 * index + 1 ] += n.y; target[ 3 * index + 2 ] += n.z;

			}

		}

		for ( let k = 0; k < this.controlPoints.length; k ++ ) {

			const l = Math.hypot( target[ 3 * k ], target[ 3 * k + 1 ], target[ 3 * k + 2 ] );
			if ( l > 0 ) { target[ 3 * k ] /= l; target[ 3 * k + 1 ] /= l; target[ 3 * k + 2 ] /= l; }

		}

		return target;

	}

	/** Box of the control points; it holds every grid (convex hull property). */
	computeBoundingBox( target: Box3 ): Box3 {

		target.makeEmpty();
		for ( let k = 0; k < this.controlPoints.length; k ++ ) target.expandByPoint( this.controlPoints[ k ] );
		return target;

	}

}
