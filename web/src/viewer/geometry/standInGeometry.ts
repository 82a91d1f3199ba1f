import { BufferAttribute, BufferGeometry } from 'three';

/**
 * A geometry with the attributes of a `PatchGeometry` (one degenerate triangle), to compile shaders for it
 * before the model is built: a shader's variant follows the attributes, so these must stay the model's
 * (tests/browser/test_first_frame.py fails when a program is linked twice).
 */
export function standInGeometry(): BufferGeometry {

	const geometry = new BufferGeometry();
	geometry.setIndex( new BufferAttribute( new Uint16Array( 3 ), 1 ) );
	geometry.setAttribute( 'position', new BufferAttribute( new Float32Array( 9 ), 3 ) );
	geometry.setAttribute( 'normal', new BufferAttribute( new Float32Array( 9 ), 3 ) );
	geometry.setAttribute( 'tangent', new BufferAttribute( new Float32Array( 12 ), 4 ) );
	geometry.setAttribute( 'uv', new BufferAttribute( new Float32Array( 6 ), 2 ) );
	return geometry;

}
