import { PatchSurface } from '../geometry/PatchSurface.js';
import { hermiteNet } from './controlNets.js';

export interface DrapeOptions {
	/** Hanging width along x (the folds make the cloth itself wider). Default 300 mm. */
	widthMm?: number;
	/** Drop along y. Default 400 mm. */
	heightMm?: number;
	/** Whole folds (sine periods) across the width. Default 3. */
	folds?: number;
	/** Fold depth (sine amplitude along z) at the hem; the top has 40 % of it. Default 18 mm. */
	foldDepthMm?: number;
	/** How far the middle sags below the corners it hangs from. Default 12 mm. */
	droopMm?: number;
	/** Patch rows (along v). Default 3. */
	rows?: number;
	/** Patch columns (along u). Default 2 · folds (one per half fold). */
	cols?: number;
	name?: string;
}

/**
 * A cloth hanging in vertical folds, centred on the origin, facing +z: u → +x across the folds,
 * v → +y up the drop. The folds (z = depth · sin(2π · folds · s)) deepen from the top to the hem and the
 * whole cloth droops gently (a parabola) between its two top corners. C¹ across patches.
 */
export function drape( options: DrapeOptions = {} ): PatchSurface {

	const {
		widthMm = 300,
		heightMm = 400,
		folds = 3,
		foldDepthMm = 18,
		droopMm = 12,
		rows = 3,
		cols = Math.max( 2, Math.round( 2 * folds ) ),
		name = 'drape',
	} = options;

	const net = hermiteNet( rows, cols, ( s, t, target ) => {

		const depth = foldDepthMm * ( 0.4 + 0.6 * ( 1 - t ) );
		target.set(
			widthMm * ( s - 0.5 ),
			heightMm * ( t - 0.5 ) - droopMm * 4 * s * ( 1 - s ),
			depth * Math.sin( 2 * Math.PI * folds * s ),
		);

	} );

	return PatchSurface.fromControlNet( net, { name, rows, cols } );

}
