// Placeholder sample page, served by the Python server at /samples/{id}: the viewer comes later.

const app = document.getElementById( 'app' ) ?? document.body;
const id = /^\/samples\/([^/]+)\/?$/.exec( window.location.pathname )?.[ 1 ];
const heading = document.createElement( 'h1' );
heading.textContent = id ? `Sample ${ decodeURIComponent( id ) }` : 'Sample';
app.replaceChildren( heading );
