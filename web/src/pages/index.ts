// Placeholder catalogue page: the real page comes later.

const app = document.getElementById( 'app' ) ?? document.body;
const heading = document.createElement( 'h1' );
heading.textContent = 'Selvedge catalogue';
app.replaceChildren( heading );
