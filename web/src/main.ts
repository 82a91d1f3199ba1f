// One entry for every page: the server answers all front-end paths with this document, and the path
// picks the page. Pages are separate chunks, so the catalogue never loads three.js.

import './styles/base.css';

import { MipLoader } from './viewer/loading/MipLoader.js';

const app = document.getElementById( 'app' ) ?? document.body;
const path = window.location.pathname;
const sample = /^\/samples\/([^/]+)\/?$/.exec( path );

if ( sample ) {

	const id = decodeURIComponent( sample[ 1 ] );
	// The sample's record is asked for now, while the page's code (three.js among it) loads: the maps'
	// addresses are in it, and the first frame waits for them.
	const response = fetch( `/api/samples/${ encodeURIComponent( id ) }` );
	response.catch( () => undefined ); // the page reports a failure when it reads the answer
	// The map worker starts too: it fetches and decodes the first maps while this thread makes the view.
	MipLoader.get();
	void import( './pages/samplePage.js' ).then( ( page ) => page.mountSamplePage( app, id, { response } ) );

} else if ( /^\/compare\/?$/.test( path ) ) {

	void import( './pages/comparePage.js' ).then( ( page ) => page.mountComparePage( app ) );

} else {

	void import( './pages/catalogueIndex.js' ).then( ( page ) => page.mountCatalogueIndex( app ) );

}
