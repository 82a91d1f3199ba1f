import { Vector3 } from 'three';

import { PatchSurface } from '../geometry/PatchSurface.js';

export interface FlatSwatchOptions {
	/** Along x (u). Default 200 mm. */
	widthMm?: number;
	/** Along y (v). Default 200 mm. */
	heightMm?: number;
	name?: string;
}

/**
 * A flat swatch, 2 × 2 patches centred on the origin in the x–y plane, facing +z. Its frame is the
 * capture frame: u → +x, v → +y, normal +z (exactly), so with the default view a normal map shows as
 * it was captured.
 */
export function flatSwatch( options: FlatSwatchOptions = {} ): PatchSurface {

	const { widthMm = 200, heightMm = 200, name = 'flat swatch' } = options;
	const net: Vector3[] = [];

	for ( let B = 0; B <= 6; B ++ ) {

		for ( let A = 0; A <= 6; A ++ ) {

			net.push( new Vector3( widthMm * ( A / 6 - 0.5 ), heightMm * ( B / 6 - 0.5 ), 0 ) );

		}

	}

	return PatchSurface.fromControlNet( net, { name, rows: 2, cols: 2 } );

}
