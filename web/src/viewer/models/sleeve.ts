import { PatchSurface } from '../geometry/PatchSurface.js';
import { revolutionNet, type ProfilePoint } from './controlNets.js';

export interface SleeveOptions {
	/** Along the axis (y). Default 420 mm. */
	lengthMm?: number;
	/** Radius at the top (armhole end, +y). Default 55 mm. */
	radiusMm?: number;
	/** Radius at the cuff (−y). Default 42 mm; equal to radiusMm for a cylinder. */
	cuffRadiusMm?: number;
	name?: string;
}

/**
 * A slightly tapered tube around the y axis, centred on the origin: 4 patches around (cubic quarter
 * circles) × 2 along, closed in u with the seam at the back (−z). At the front (+z) u → +x, v → +y
 * and the normal points out, as on the flat swatch; uv.x runs around (the circumference in mm).
 */
export function sleeve( options: SleeveOptions = {} ): PatchSurface {

	const { lengthMm = 420, radiusMm = 55, cuffRadiusMm = 42, name = 'sleeve' } = options;
	const profile: ProfilePoint[] = [];

	for ( let B = 0; B <= 6; B ++ ) {

		const r = cuffRadiusMm + ( radiusMm - cuffRadiusMm ) * ( B / 6 );
		profile.push( { y: lengthMm * ( B / 6 - 0.5 ), rx: r, rz: r } );

	}

	return PatchSurface.fromControlNet( revolutionNet( profile, 4 ), { name, rows: 2, cols: 4, closedU: true } );

}
