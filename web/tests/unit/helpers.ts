import { BufferAttribute, Vector3 } from 'three';

import { BezierPatch } from '../../src/viewer/geometry/BezierPatch.js';
import type { PatchGeometry } from '../../src/viewer/geometry/PatchGeometry.js';

/** Deterministic PRNG (mulberry32) in [0, 1). */
export function random( seed: number ): () => number {

	let a = seed >>> 0;
	return () => {

		a = ( a + 0x6d2b79f5 ) >>> 0;
		let t = a;
		t = Math.imul( t ^ ( t >>> 15 ), t | 1 );
		t ^= t + Math.imul( t ^ ( t >>> 7 ), t | 61 );
		return ( ( t ^ ( t >>> 14 ) ) >>> 0 ) / 4294967296;

	};

}

/** A wavy, non-degenerate patch over roughly [0, 90] × [0, 90] mm with random z relief. */
export function randomPatch( seed: number ): BezierPatch {

	const rnd = random( seed );
	const cp: Vector3[] = [];
	for ( let j = 0; j < 4; j ++ ) {

		for ( let i = 0; i < 4; i ++ ) {

			cp.push( new Vector3( 30 * i + 8 * ( rnd() - 0.5 ), 30 * j + 8 * ( rnd() - 0.5 ), 40 * ( rnd() - 0.5 ) ) );

		}

	}

	return new BezierPatch( cp );

}

/** de Casteljau: reduce each row along u, then the four results along v. */
export function deCasteljau( cp: Vector3[], u: number, v: number ): Vector3 {

	const curve = ( pts: Vector3[], t: number ): Vector3 => {

		let q = pts.map( ( p ) => p.clone() );
		while ( q.length > 1 ) {

			const next: Vector3[] = [];
			for ( let k = 0; k < q.length - 1; k ++ ) next.push( q[ k ].clone().lerp( q[ k + 1 ], t ) );
			q = next;

		}

		return q[ 0 ];

	};

	const rows = [ 0, 1, 2, 3 ].map( ( j ) => curve( cp.slice( 4 * j, 4 * j + 4 ), u ) );
	return curve( rows, v );

}

export function parameterGrid( n: number ): number[] {

	return Array.from( { length: n + 1 }, ( _, k ) => k / n );

}

export function attr( geometry: PatchGeometry, name: string ): BufferAttribute {

	return geometry.getAttribute( name ) as BufferAttribute;

}

export function vec3( a: BufferAttribute, k: number ): Vector3 {

	return new Vector3( a.getX( k ), a.getY( k ), a.getZ( k ) );

}

/** Bitangent w · (n × t) of vertex k. */
export function bitangent( geometry: PatchGeometry, k: number ): Vector3 {

	const n = vec3( attr( geometry, 'normal' ), k );
	const t = vec3( attr( geometry, 'tangent' ), k );
	return n.cross( t ).multiplyScalar( attr( geometry, 'tangent' ).getW( k ) );

}
