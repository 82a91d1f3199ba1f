import { Vector3 } from 'three';

import { PatchModel } from '../geometry/PatchModel.js';
import type { PatchSurface } from '../geometry/PatchSurface.js';

export type FlexMode = 'wave' | 'sway';

const TIME = 0, LAST_FRAME = 1;

export interface FlexOptions {
	/** 'wave': a travelling wave along the surface normal; 'sway': a pendulum-like swing about the top edge. Default 'wave'. */
	mode?: FlexMode;
	/** Wave height along the rest normal. Default 5 mm. */
	amplitudeMm?: number;
	/** Wave length, measured along `direction`. Default 160 mm. */
	wavelengthMm?: number;
	/** Wave: propagation direction (normalised copy). Default +x. */
	direction?: Vector3;
	/** Seconds per wave period or sway cycle. Default 3. */
	periodSeconds?: number;
	/** Sway: swing angle at the bottom edge, radians (the top edge does not move). Default 0.1. */
	swayAngle?: number;
	/** Sway: how far the bottom edge lags behind the top, radians of phase. Default 0.8. */
	swayLag?: number;
}

/**
 * Animates the control points of a PatchSurface, or of every grid of a PatchModel, in place: `update(t)` writes rest pose + displacement at
 * time t (seconds) into the surface's own `Vector3`s (no allocation), after which
 * `PatchGeometry.update()` re-tessellates. The rest pose is recorded at construction; `reset()` puts
 * it back. Both motions are small and nearly isometric, so the rest pose's arc-length uv stays valid.
 *
 * - wave: each control point moves along the rest surface normal at its Greville point by
 *   amplitude · sin(2π (p · direction / wavelength − t / period)). A point that several grids share
 *   is one point and moves once, along the mean of their normals, so joined grids stay joined.
 * - sway: each control point turns about the horizontal x axis through `pivot` (the top of the rest
 *   pose) by swayAngle · w · sin(2π t / period − swayLag · w), w = its depth below the top over the
 *   surface's height, so the top stays put and the bottom swings most, a little behind.
 *
 * Option fields are public and may be changed between frames.
 */
export class Flex {

	readonly isFlex = true;

	/** What it was given; `model` is the same points as a PatchModel. */
	readonly surface: PatchSurface | PatchModel;
	readonly model: PatchModel;

	mode: FlexMode;
	amplitudeMm: number;
	wavelengthMm: number;
	readonly direction = new Vector3();
	periodSeconds: number;
	swayAngle: number;
	swayLag: number;

	/** Sway axis: parallel to x through this point (top of the rest pose, middle of its depth). */
	readonly pivot = new Vector3();

	/** Motion time (s) and the last frame timestamp (ms, −1: none). */
	private readonly _clock = new Float64Array( [ 0, - 1 ] );
	private readonly _rest: Float64Array;
	private readonly _restNormal: Float64Array;
	private readonly _height: number;

	constructor( surface: PatchSurface | PatchModel, options: FlexOptions = {} ) {

		const {
			mode = 'wave',
			amplitudeMm = 5,
			wavelengthMm = 160,
			direction = new Vector3( 1, 0, 0 ),
			periodSeconds = 3,
			swayAngle = 0.1,
			swayLag = 0.8,
		} = options;

		this.surface = surface;
		this.model = PatchModel.from( surface );
		this.mode = mode;
		this.amplitudeMm = amplitudeMm;
		this.wavelengthMm = wavelengthMm;
		this.direction.copy( direction ).normalize();
		this.periodSeconds = periodSeconds;
		this.swayAngle = swayAngle;
		this.swayLag = swayLag;

		const points = this.model.controlPoints;
		this._rest = new Float64Array( 3 * points.length );
		this._restNormal = this.model.controlPointNormals();

		let minY = Infinity, maxY = - Infinity, minZ = Infinity, maxZ = - Infinity;

		for ( let k = 0; k < points.length; k ++ ) {

			const p = points[ k ];
			this._rest[ 3 * k ] = p.x; this._rest[ 3 * k + 1 ] = p.y; this._rest[ 3 * k + 2 ] = p.z;
			minY = Math.min( minY, p.y ); maxY = Math.max( maxY, p.y );
			minZ = Math.min( minZ, p.z ); maxZ = Math.max( maxZ, p.z );

		}

		this._height = Math.max( maxY - minY, 1e-9 );
		this.pivot.set( 0, maxY, 0.5 * ( minZ + maxZ ) );

	}

	/** Moves the control points to their pose at `timeSeconds`. */
	update( timeSeconds: number ): this {

		this._clock[ TIME ] = timeSeconds;
		return this._pose();

	}

	/**
	 * Advances the motion by the time since the previous call, from animation-frame timestamps (ms;
	 * steps capped at 0.1 s, so a paused tab does not jump), and moves the control points. Allocates
	 * nothing: the clock lives in a typed array.
	 */
	updateAt( frameTimeMs: number ): this {

		const clock = this._clock;
		if ( clock[ LAST_FRAME ] >= 0 ) clock[ TIME ] += Math.min( frameTimeMs - clock[ LAST_FRAME ], 100 ) / 1000;
		clock[ LAST_FRAME ] = frameTimeMs;
		return this._pose();

	}

	/** Forgets the last frame time (the next updateAt() does not count the pause before it). */
	pause(): this {

		this._clock[ LAST_FRAME ] = - 1;
		return this;

	}

	private _pose(): this {

		const points = this.model.controlPoints;
		const rest = this._rest;
		const phase = ( 2 * Math.PI * this._clock[ TIME ] ) / this.periodSeconds;

		if ( this.mode === 'wave' ) {

			const nr = this._restNormal;
			const d = this.direction;
			const k = ( 2 * Math.PI ) / this.wavelengthMm;
			const a = this.amplitudeMm;

			for ( let i = 0; i < points.length; i ++ ) {

				const x = rest[ 3 * i ], y = rest[ 3 * i + 1 ], z = rest[ 3 * i + 2 ];
				const h = a * Math.sin( k * ( x * d.x + y * d.y + z * d.z ) - phase );
				points[ i ].set( x + h * nr[ 3 * i ], y + h * nr[ 3 * i + 1 ], z + h * nr[ 3 * i + 2 ] );

			}

		} else {

			const py = this.pivot.y, pz = this.pivot.z;

			for ( let i = 0; i < points.length; i ++ ) {

				const x = rest[ 3 * i ], y = rest[ 3 * i + 1 ], z = rest[ 3 * i + 2 ];
				const w = ( py - y ) / this._height;
				const angle = this.swayAngle * w * Math.sin( phase - this.swayLag * w );
				const c = Math.cos( angle ), s = Math.sin( angle );
				const dy = y - py, dz = z - pz;
				points[ i ].set( x, py + c * dy - s * dz, pz + s * dy + c * dz );

			}

		}

		return this;

	}

	/** Puts the control points back to the rest pose. */
	reset(): this {

		const points = this.model.controlPoints;
		const rest = this._rest;
		for ( let i = 0; i < points.length; i ++ ) points[ i ].set( rest[ 3 * i ], rest[ 3 * i + 1 ], rest[ 3 * i + 2 ] );
		return this;

	}

	/** Restores the rest pose (so a surface is not left mid-motion); the Flex holds nothing else. */
	dispose(): void {

		this.reset();

	}

}
