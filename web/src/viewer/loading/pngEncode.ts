// A PNG encoder for pictures the page makes (the map previews): RGBA8 as it is, no filters, the
// browser's deflate (CompressionStream). Encoding through a canvas (`toBlob`) would need a 2D canvas,
// which Chromium backs with a GPU context: on a software renderer that is the GPU process's slowest
// work, and it is shared with the 3D view.

const SIGNATURE = [ 0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a ];

const CRC_TABLE = ( () => {

	const table = new Uint32Array( 256 );
	for ( let n = 0; n < 256; n ++ ) {

		let c = n;
		for ( let k = 0; k < 8; k ++ ) c = c & 1 ? 0xedb88320 ^ ( c >>> 1 ) : c >>> 1;
		table[ n ] = c >>> 0;

	}

	return table;

} )();

function crc32( bytes: Uint8Array ): number {

	let c = 0xffffffff;
	for ( let i = 0; i < bytes.length; i ++ ) c = CRC_TABLE[ ( c ^ bytes[ i ] ) & 255 ] ^ ( c >>> 8 );
	return ( c ^ 0xffffffff ) >>> 0;

}

/** A chunk: length, type, data, CRC of type and data. */
function chunk( type: string, data: Uint8Array ): Uint8Array {

	const out = new Uint8Array( 12 + data.length );
	const view = new DataView( out.buffer );
	view.setUint32( 0, data.length );
	for ( let i = 0; i < 4; i ++ ) out[ 4 + i ] = type.charCodeAt( i );
	out.set( data, 8 );
	view.setUint32( 8 + data.length, crc32( out.subarray( 4, 8 + data.length ) ) );
	return out;

}

/** Deflates (zlib format) with the browser's compressor. */
async function deflate( data: Uint8Array ): Promise<Uint8Array> {

	const stream = new CompressionStream( 'deflate' );
	const writer = stream.writable.getWriter();
	void writer.write( data as Uint8Array<ArrayBuffer> ).then( () => writer.close() ).catch( () => undefined );
	const parts: Uint8Array[] = [];
	const reader = stream.readable.getReader();
	for ( let next = await reader.read(); ! next.done; next = await reader.read() ) parts.push( next.value );
	const out = new Uint8Array( parts.reduce( ( n, p ) => n + p.length, 0 ) );
	let at = 0;
	for ( const part of parts ) {

		out.set( part, at );
		at += part.length;

	}

	return out;

}

/** RGBA8 texels (`width × height`, top row first) as a PNG file (colour type 6, 8 bits, no interlace). */
export async function encodePng( rgba: ArrayLike<number>, width: number, height: number ): Promise<Uint8Array> {

	const stride = width * 4;
	const raw = new Uint8Array( height * ( stride + 1 ) ); // each row: filter 0 (none), then the row
	for ( let y = 0; y < height; y ++ ) {

		const row = y * ( stride + 1 ) + 1;
		for ( let i = 0; i < stride; i ++ ) raw[ row + i ] = rgba[ y * stride + i ];

	}

	const header = new Uint8Array( 13 );
	const view = new DataView( header.buffer );
	view.setUint32( 0, width );
	view.setUint32( 4, height );
	header.set( [ 8, 6, 0, 0, 0 ], 8 ); // depth 8, RGBA, deflate, no filter method choice, no interlace
	const pieces = [ new Uint8Array( SIGNATURE ), chunk( 'IHDR', header ), chunk( 'IDAT', await deflate( raw ) ), chunk( 'IEND', new Uint8Array( 0 ) ) ];
	const out = new Uint8Array( pieces.reduce( ( n, p ) => n + p.length, 0 ) );
	let at = 0;
	for ( const piece of pieces ) {

		out.set( piece, at );
		at += piece.length;

	}

	return out;

}
