// One entry for every page: the server answers all front-end paths with this document, and the path
// picks the page. Pages are separate chunks, so the catalogue never loads three.js.

import './styles/base.css';

import { createViewerCanvas } from './viewer/viewerCanvas.js';

const app = document.getElementById( 'app' ) ?? document.body;
const path = window.location.pathname;
const sample = /^\/samples\/([^/]+)\/?$/.exec( path );

if ( sample ) {

	const id = decodeURIComponent( sample[ 1 ] );
	// The sample's record is asked for now, while the page's code (three.js among it) loads: the maps'
	// addresses are in it, and the first frame waits for them.
	const response = fetch( `/api/samples/${ encodeURIComponent( id ) }` );
	response.catch( () => undefined ); // the page reports a failure when it reads the answer
	const page = import( './pages/samplePage.js' );
	// With both on their way, the view's WebGL context is made (it waits on the GPU process meanwhile).
	const canvas = createViewerCanvas();
	void page.then( ( module ) => module.mountSamplePage( app, id, { response, canvas } ) );

} else if ( /^\/compare\/?$/.test( path ) ) {

	void import( './pages/comparePage.js' ).then( ( page ) => page.mountComparePage( app ) );

} else {

	void import( './pages/catalogueIndex.js' ).then( ( page ) => page.mountCatalogueIndex( app ) );

}
