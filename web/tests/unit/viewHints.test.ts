import { describe, expect, it } from 'vitest';

import { clampSlant, wrapTilt } from '../../src/pages/ViewSettingsForm.js';
import { applyTransform } from '../../src/sample/mapPreviews.js';
import { describeGestures, GESTURES } from '../../src/viewer/controls/gestures.js';
import { GestureHints } from '../../src/viewer/controls/GestureHints.js';
import { maxSlantFor, parseBackLighting, writeBackLighting } from '../../src/viewer/state/backLighting.js';
import { asHtml, installMiniDom, MiniEvent, type MiniElement } from './miniDom.js';

class MemoryStorage {

	readonly items = new Map<string, string>();
	getItem( key: string ): string | null { return this.items.get( key ) ?? null; }
	setItem( key: string, value: string ): void { this.items.set( key, value ); }

}

describe( 'GestureHints', () => {

	it( 'lists the one set of gestures, hides for good when dismissed, and comes back with "?"', () => {

		const document = installMiniDom();
		const storage = new MemoryStorage();
		const container = document.createElement( 'section' );
		const hints = new GestureHints( asHtml( container ), { storage } );
		const box = hints.element as unknown as MiniElement;
		expect( hints.shown ).toBe( true );
		expect( box.querySelectorAll( 'li' ).length ).toBe( GESTURES.length );
		expect( box.querySelector( 'strong' )!.textContent ).toBe( GESTURES[ 0 ].input );
		expect( hints.openButton.hidden ).toBe( true );

		( box.querySelector( 'button' ) as MiniElement ).dispatchEvent( new MiniEvent( 'click' ) );
		expect( hints.shown ).toBe( false );
		expect( hints.openButton.hidden ).toBe( false );
		expect( storage.getItem( 'selvedge.viewHints.dismissed' ) ).toBe( '1' );

		// A later page, same storage: hidden from the start; "?" shows them again.
		const again = new GestureHints( asHtml( document.createElement( 'section' ) ), { storage } );
		expect( again.shown ).toBe( false );
		( again.openButton as unknown as MiniElement ).dispatchEvent( new MiniEvent( 'click' ) );
		expect( again.shown ).toBe( true );

	} );

	it( 'shows the hints when storage refuses', () => {

		const document = installMiniDom();
		const refusing = { getItem: () => { throw new Error( 'denied' ); }, setItem: () => { throw new Error( 'denied' ); } };
		const hints = new GestureHints( asHtml( document.createElement( 'section' ) ), { storage: refusing } );
		expect( hints.shown ).toBe( true );
		( hints.element as unknown as MiniElement ).querySelector( 'button' )!.dispatchEvent( new MiniEvent( 'click' ) );
		expect( hints.shown ).toBe( false );

	} );

	it( 'the aria-label says what the hints say', () => {

		const label = describeGestures();
		for ( const gesture of GESTURES ) expect( label ).toContain( `${ gesture.input }: ${ gesture.action }.` );
		expect( label.toLowerCase() ).toContain( 'middle-drag' );

	} );

} );

describe( 'back-lighting in the URL', () => {

	it( 'reads back=on/off, implies it from an old link\'s slant, and says when it cannot', () => {

		const p = ( q: string ) => new URLSearchParams( q );
		expect( parseBackLighting( p( '' ), 45 ) ).toEqual( { on: false, problem: null } );
		expect( parseBackLighting( p( 'back=on' ), 45 ) ).toEqual( { on: true, problem: null } );
		expect( parseBackLighting( p( '' ), 125 ) ).toEqual( { on: true, problem: null } );
		expect( parseBackLighting( p( 'back=off' ), 125 ).on ).toBe( false );
		expect( parseBackLighting( p( 'back=off' ), 125 ).problem ).toContain( '89' );
		expect( parseBackLighting( p( 'back=maybe' ), 45 ) ).toEqual( { on: false, problem: 'back: "maybe" is not on or off' } );
		expect( writeBackLighting( true, p( 'tilt=3' ) ).toString() ).toBe( 'tilt=3&back=on' );
		expect( writeBackLighting( false, p( 'tilt=3&back=on' ) ).toString() ).toBe( 'tilt=3' );
		expect( maxSlantFor( false ) ).toBe( 89 );
		expect( maxSlantFor( true ) ).toBe( 180 );

	} );

} );

describe( 'the light fields', () => {

	it( 'clamp the slant and wrap the tilt, saying so', () => {

		expect( clampSlant( 45, false ) ).toEqual( [ 45, '' ] );
		const [ kept, message ] = clampSlant( 125, false );
		expect( kept ).toBe( 89 );
		expect( message ).toMatch( /89°.*back-lighting/ );
		expect( clampSlant( 125, true ) ).toEqual( [ 125, '' ] );
		expect( clampSlant( 200, true )[ 0 ] ).toBe( 180 );
		expect( clampSlant( - 5, false )[ 0 ] ).toBe( 0 );
		expect( wrapTilt( 357 ) ).toEqual( [ 357, '' ] );
		expect( wrapTilt( 400 )[ 0 ] ).toBe( 40 );
		expect( wrapTilt( 400 )[ 1 ] ).toContain( '40°' );
		expect( wrapTilt( - 90 )[ 0 ] ).toBe( 270 );

	} );

} );

describe( 'map preview pixels', () => {

	it( 'make the normal map opaque with its RGB kept, and gloss and height grey', () => {

		const rgba = () => new Uint8ClampedArray( [ 120, 130, 250, 18, 7, 8, 9, 0 ] );
		const opaque = rgba();
		applyTransform( opaque, 'opaque' );
		expect( [ ...opaque ] ).toEqual( [ 120, 130, 250, 255, 7, 8, 9, 255 ] );
		const red = rgba();
		applyTransform( red, 'grey-red' );
		expect( [ ...red ] ).toEqual( [ 120, 120, 120, 255, 7, 7, 7, 255 ] );
		const alpha = rgba();
		applyTransform( alpha, 'grey-alpha' );
		expect( [ ...alpha ] ).toEqual( [ 18, 18, 18, 255, 0, 0, 0, 255 ] );

	} );

} );
