import {
	Color, DoubleSide, EventDispatcher, FrontSide, Group, Mesh, PerspectiveCamera, Quaternion, Scene, Texture, Vector2, Vector3,
	type WebGLRenderer,
} from 'three';

import { placeCamera } from './controls/cameraOrbit.js';
import { ViewControls, type Pose } from './controls/ViewControls.js';
import { clampLightSlant } from './controls/lightArcball.js';
import { createRenderer, type RendererOptions } from './createRenderer.js';
import { FrameStats } from './FrameStats.js';
import { standInGeometry } from './geometry/standInGeometry.js';
import { framingDistance, mmPerCssPixel, oneToOneDistance, zoomLimits } from './framing.js';
import { LightRig } from './lights/LightRig.js';
import { mapInfo, type MapInfo } from './loading/mapInfo.js';
import { hitsMarker } from './lights/markerPicking.js';
import { isClosedModel, type ModelName } from './models/catalogueModels.js';
import { ModelShelf, type ModelEntry } from './models/ModelShelf.js';
import type { ShadingFit, ShadingParams } from './shading/fittedMaterial.js';
import { ViewerMaterials } from './shading/ViewerMaterials.js';
import { PoseSnapshot } from './PoseSnapshot.js';
import { maxSlantFor } from './state/backLighting.js';
import { defaultViewState, type CameraPose, type ViewState } from './state/ViewState.js';

export { ViewerUnavailableError } from './createRenderer.js';

/** The renderer's options (`createRenderer.ts`: antialias, pixel-ratio cap, anisotropy) and the view's. */
export interface ViewerOptions extends RendererOptions {
	/** Background colour. Default #e9e8e4. */
	background?: Color;
	/** The state to start from; missing fields take the defaults. */
	state?: Partial<ViewState>;
	/**
	 * A pose to share with other viewers (the compare page): whichever viewer's controls move it, all
	 * of them draw it. Default: a pose of its own. When shared, let one viewer's controls spin it.
	 */
	pose?: Pose;
	/** The light may go behind the fabric (slant above 89°). Default false. */
	backLighting?: boolean;
	/**
	 * The sample's fitted shading (as `setMaterial`), known before the shaders are compiled: it decides
	 * the cloth shader's variant. Default none (the fixed defaults).
	 */
	material?: ShadingFit | null;
}


/** Where the light's marker and its hemisphere are on screen (`Viewer.lightOnScreen`), CSS pixels. */
export interface LightOnScreen {
	/** The marker's centre, client coordinates. */
	markerX: number;
	markerY: number;
	/** The canvas's box, client coordinates. */
	left: number;
	top: number;
	width: number;
	height: number;
	/** The hemisphere a drag moves the light on: its radius (mm) and the camera it is seen by. */
	sphereRadiusMm: number;
	cameraDistanceMm: number;
	verticalFovDeg: number;
	tilt: number;
	slant: number;
}

const FIELD_OF_VIEW = 35;
/** The frame loop's own numbers, kept in a typed array: stores there never allocate. */
const LAST_CHANGE = 0;
/** How long the view must rest before 'change' reports it (so a drag writes the URL once, at the end). */
const SETTLE_MS = 300;

/**
 * The sample viewer: one textile on one model, relit per pixel in real time while the user moves the
 * model, the camera and the light independently (`ViewControls`). The whole view is a `ViewState`
 * (`getState`/`setState`), which the page keeps in the URL; 'change' fires when the view has changed
 * and come to rest.
 *
 * Frames are drawn only when something moved (input, inertia, spin, flex, new maps), so an idle view
 * costs nothing; the frame loop allocates nothing.
 */
export class Viewer extends EventDispatcher<{ change: object; contextlost: object }> {

	readonly canvas: HTMLCanvasElement;
	readonly renderer: WebGLRenderer;
	readonly scene = new Scene();
	readonly camera = new PerspectiveCamera( FIELD_OF_VIEW, 1, 5, 50000 );
	readonly lights = new LightRig();
	readonly pose: Pose;
	readonly controls: ViewControls;
	readonly frameStats = new FrameStats();

	readonly materials: ViewerMaterials;

	private readonly container: HTMLElement;
	private readonly modelGroup = new Group();
	private readonly models = new ModelShelf();
	private current: ModelEntry;
	private state: ViewState;
	/** One texel of the full-resolution map, mm (0: not known); the canvas's height, CSS pixels. */
	private texelMm = 0;
	private viewHeightCss = 1;
	/** The pose is this viewer's own (not shared with others: then the default framing may follow the maps). */
	private readonly ownPose: boolean;

	/** Called after every frame drawn (an overlay following the camera: the scale bar); must not allocate. */
	afterRender: ( () => void ) | null = null;

	private needsRender = true;
	/** The camera pose last placed (azimuth, elevation, distance); NaN: never. */
	private readonly placed = new Float64Array( [ NaN, NaN, NaN ] );
	/** The pose last drawn. */
	private readonly drawnPose = new PoseSnapshot();
	/** The light rig must be recomputed (its settings changed). */
	private lightsDirty = true;
	private readonly clock = new Float64Array( [ - 1 ] );
	private firstFrameDrawn = false;
	private renderWaiters: ( () => void )[] = [];
	private readonly resizeObserver: ResizeObserver;
	private readonly settleTimer: ReturnType<typeof setInterval>;
	private readonly onControlsChange = (): void => this.viewChanged();
	private readonly onContextLost = ( event: Event ): void => {

		event.preventDefault();
		this.dispatchEvent( { type: 'contextlost' } );

	};

	constructor( container: HTMLElement, options: ViewerOptions = {} ) {

		super();
		this.container = container;
		this.canvas = document.createElement( 'canvas' );
		this.canvas.className = 'viewer-canvas';
		const { renderer, anisotropy } = createRenderer( this.canvas, options );
		this.renderer = renderer;
		this.canvas.addEventListener( 'webglcontextlost', this.onContextLost );
		container.append( this.canvas );
		// The drawing buffer at its size now, before the shaders are compiled: resizing it waits for the GPU
		// process, which would then be busy compiling.
		this.sizeCanvas();

		this.scene.background = options.background ?? new Color( 0xe9e8e4 );
		this.scene.add( this.modelGroup, this.lights );

		this.materials = new ViewerMaterials( anisotropy, options.material ?? null );
		this.ownPose = ! options.pose;
		this.state = { ...defaultViewState(), ...options.state };
		this.compileFirst();
		this.current = this.modelEntry( this.state.model );
		this.modelGroup.add( this.current.mesh );
		this.fitModel();

		this.pose = options.pose ?? {
			rotation: new Quaternion(),
			camera: { azimuth: 0, elevation: 0, distance: this.defaultDistance( this.current ) },
			light: { tilt: this.state.tilt, slant: this.state.slant, distance: this.state.lightDistance },
		};
		this.controls = new ViewControls( this.canvas, this.camera, this.pose, {
			hitLight: ( x: number, y: number ) => hitsMarker( this.lights.marker, this.camera, x, y ),
			lightRadius: () => this.lightSphereRadius(),
			maxLightSlant: maxSlantFor( options.backLighting ?? false ),
		} );
		this.controls.addEventListener( 'change', this.onControlsChange );
		this.updateZoomLimits();
		this.applyState( this.state );

		this.resizeObserver = new ResizeObserver( () => this.resize() );
		this.resizeObserver.observe( container );
		this.resize();
		this.settleTimer = setInterval( () => this.reportSettled(), 100 );
		this.renderer.setAnimationLoop( this.frame );

	}

	/**
	 * Starts compiling the shaders the first frame draws with, before the model is built: the GPU process
	 * compiles them (in parallel where KHR_parallel_shader_compile is) while this thread tessellates the
	 * model and the maps load, instead of in the first frame. They are compiled as they will be drawn: the
	 * state's shading with the sample's fit (it decides the cloth shader's variant), its light kind (which
	 * lights a lit shader is made for), the model's sides (a closed model culls its back faces), and a
	 * stand-in mesh with the model's attributes (position, normal, tangent, uv: a shader's variant follows
	 * them). The marker is compiled with it.
	 */
	private compileFirst(): void {

		const state = this.state;
		this.applyShading();
		this.lights.kind = state.light;
		this.lights.update();
		this.materials.setSide( isClosedModel( state.model ) ? FrontSide : DoubleSide );
		const standIn = new Mesh( standInGeometry(), this.materials.for( state.shading ) );
		this.modelGroup.add( standIn );
		this.renderer.compileAsync( this.scene, this.camera ).catch( () => undefined );
		this.modelGroup.remove( standIn );
		standIn.geometry.dispose();

	}

	// ------------------------------------------------------------------ state

	/** The current view (a fresh object). */
	getState(): ViewState {

		const { camera, rotation, light } = this.pose;
		const isDefaultCamera = this.isDefaultCamera();
		return {
			...this.state,
			tilt: light.tilt,
			slant: light.slant,
			lightDistance: light.distance,
			camera: isDefaultCamera ? null : { azimuth: camera.azimuth, elevation: camera.elevation, distance: camera.distance },
			rotation: [ rotation.x, rotation.y, rotation.z, rotation.w ],
			spin: this.controls.spin,
			inertia: this.controls.inertia,
		};

	}

	/** Whether the camera is at the default view of the current model. */
	private isDefaultCamera(): boolean {

		const camera = this.pose.camera;
		return Math.abs( camera.azimuth ) < 1e-6 && Math.abs( camera.elevation ) < 1e-6 &&
			Math.abs( camera.distance - this.defaultDistance( this.current ) ) < 1e-3;

	}

	/**
	 * The size of one texel of the full-resolution map, mm: the flat swatch's default camera shows it
	 * as about one CSS pixel, and the closest zoom is a few texels across (`framing.ts`).
	 */
	setTexelSize( texelMm: number ): void {

		const wasDefault = this.isDefaultCamera();
		this.texelMm = texelMm > 0 && Number.isFinite( texelMm ) ? texelMm : 0;
		this.updateZoomLimits();
		if ( wasDefault ) this.setCamera( null );
		this.invalidate();

	}

	/** mm per CSS pixel at the model's centre (the origin) as the camera now stands: the scale bar's scale. */
	mmPerPixel(): number {

		return mmPerCssPixel( this.pose.camera.distance, this.viewHeightCss, this.camera.fov );

	}

	/** Changes part of the view; 'change' follows once it has settled. */
	setState( partial: Partial<ViewState> ): void {

		this.applyState( { ...this.getState(), ...partial } );
		this.viewChanged();

	}

	private applyState( next: ViewState ): void {

		this.state = { ...next };
		if ( next.model !== this.current.model.name ) this.showModel( next.model );
		this.setCamera( next.camera );
		this.pose.rotation.set( next.rotation[ 0 ], next.rotation[ 1 ], next.rotation[ 2 ], next.rotation[ 3 ] ).normalize();
		this.pose.light.tilt = next.tilt;
		this.pose.light.slant = next.slant;
		this.pose.light.distance = next.lightDistance;
		clampLightSlant( this.pose.light, this.controls.maxLightSlant );
		this.controls.spin = next.spin;
		this.controls.inertia = next.inertia;

		const lights = this.lights;
		lights.kind = next.light;
		lights.intensity = next.intensity;
		lights.ambient = next.ambient;
		lights.color.set( next.color );
		this.lightsDirty = true;
		this.applyShading();
		this.current.mesh.material = this.materials.for( next.shading );
		lights.marker.visible = next.shading !== 'normals';
		const flex = this.current.flex;
		if ( next.flex === 'none' ) {

			flex.reset().pause();
			this.current.model.geometry.update();

		} else {

			flex.mode = next.flex;

		}
		this.invalidate();

	}

	/** Sets the sample's fitted shading (GET /api/samples/{id}'s `material`; null: none, the fixed defaults). */
	setMaterial( fit: ShadingFit | null ): void {

		this.materials.setFit( fit );
		this.applyShading();
		this.invalidate();

	}

	/** What the shadings draw with now (for tests and the page). */
	shadingParams(): Readonly<ShadingParams> {

		return this.materials.shading();

	}

	private applyShading(): void {

		this.materials.resolve( this.state.material, this.state.power );

	}

	/** Whether the light may go behind the fabric; turning it off brings a light behind to 89°. */
	get backLighting(): boolean {

		return this.controls.maxLightSlant > 90;

	}

	set backLighting( on: boolean ) {

		this.controls.maxLightSlant = maxSlantFor( on );
		if ( clampLightSlant( this.pose.light, this.controls.maxLightSlant ) ) this.viewChanged();

	}

	/**
	 * The light's marker and hemisphere on screen, as last drawn (for tests and tools; it allocates).
	 */
	lightOnScreen(): LightOnScreen {

		const rect = this.canvas.getBoundingClientRect();
		const p = scratchVector.copy( this.lights.marker.position ).project( this.camera );
		return {
			markerX: rect.left + ( p.x + 1 ) / 2 * rect.width,
			markerY: rect.top + ( 1 - p.y ) / 2 * rect.height,
			left: rect.left, top: rect.top, width: rect.width, height: rect.height,
			sphereRadiusMm: this.lightSphereRadius(),
			cameraDistanceMm: this.camera.position.length(),
			verticalFovDeg: this.camera.fov,
			tilt: this.pose.light.tilt,
			slant: this.pose.light.slant,
		};

	}

	/** The radius of the hemisphere a drag moves the light on: where its marker is drawn. */
	private lightSphereRadius(): number {

		return this.lights.kind === 'point' ? this.pose.light.distance : this.lights.markerDistance;

	}

	private setCamera( camera: CameraPose | null ): void {

		const pose = this.pose.camera;
		if ( camera ) {

			pose.azimuth = camera.azimuth;
			pose.elevation = camera.elevation;
			pose.distance = camera.distance;

		} else {

			pose.azimuth = 0;
			pose.elevation = 0;
			pose.distance = this.defaultDistance( this.current );

		}

	}

	// ------------------------------------------------------------------ maps

	/**
	 * Shows these maps (the viewer owns them from now and disposes the ones they replace): albedo
	 * (sRGB, alpha = transparency) and normal (linear, alpha = gloss), one texture repeat being
	 * `repeatXMm × repeatYMm` on every model.
	 */
	setMaps( albedo: Texture, normal: Texture, repeatXMm: number, repeatYMm: number ): void {

		this.materials.setMaps( albedo, normal, repeatXMm, repeatYMm );
		this.applyShading();
		this.invalidate();

	}

	/** The maps drawn now (for tests and tools; it allocates). */
	mapsInfo(): { shown: boolean; albedo: MapInfo; normal: MapInfo } {

		return this.materials.mapsInfo();

	}

	/** Whether maps are shown yet (nothing is drawn of the model before). */
	get hasMaps(): boolean {

		return this.materials.mapsShown;

	}

	// ------------------------------------------------------------------ frames

	/** Draws a frame at the next opportunity. */
	invalidate(): void {

		this.needsRender = true;

	}

	/** Resolves once the next frame has been drawn. */
	whenRendered(): Promise<void> {

		this.invalidate();
		return new Promise( ( resolve ) => this.renderWaiters.push( resolve ) );

	}

	/** Frames drawn and the mean interval between back-to-back frames, ms. */
	stats(): { frames: number; meanFrameMs: number } {

		const s = this.frameStats;
		return { frames: s.frames, meanFrameMs: s.meanIntervalMs };

	}

	private readonly frame = ( time: number ): void => {

		// Timestamps go to the controls and flex as they come (computing a step here and passing it on
		// would box a number every frame).
		const moved = this.controls.updateAt( time );
		// A glide ends somewhere worth keeping (in the URL); a spin never rests, so it does not count.
		if ( moved && this.controls.gliding ) this.clock[ LAST_CHANGE ] = time;

		const mapsShown = this.materials.mapsShown;
		const flexing = this.state.flex !== 'none' && mapsShown;
		if ( flexing ) {

			this.current.flex.updateAt( time );
			this.current.model.geometry.update();

		}

		// A pose unlike the one drawn: another viewer sharing it moved it.
		if ( ! moved && ! flexing && ! this.needsRender && ! this.drawnPose.differs( this.pose ) ) return;
		if ( ! mapsShown ) return; // nothing to show yet: keep the spinner, not an untextured model
		this.needsRender = false;

		this.applyPose();
		this.renderer.render( this.scene, this.camera );
		this.afterRender?.();
		this.frameStats.record( time );

		if ( ! this.firstFrameDrawn ) {

			this.firstFrameDrawn = true;
			// Once only (it allocates): what the first frame was drawn with, for tests and the benchmark.
			performance.mark( 'selvedge:first-frame', { detail: { mipmaps: mapInfo( this.materials.albedo ).mipmaps } } );

		}

		if ( this.renderWaiters.length > 0 ) {

			const waiters = this.renderWaiters;
			this.renderWaiters = [];
			for ( const resolve of waiters ) resolve();

		}

	};

	private applyPose(): void {

		const { camera, rotation, light } = this.pose;
		this.drawnPose.record( this.pose );
		this.modelGroup.quaternion.copy( rotation );

		// Camera and light are recomputed only when they moved (a spinning model moves neither).
		const placed = this.placed;
		if ( placed[ 0 ] !== camera.azimuth || placed[ 1 ] !== camera.elevation || placed[ 2 ] !== camera.distance ) {

			placed[ 0 ] = camera.azimuth;
			placed[ 1 ] = camera.elevation;
			placed[ 2 ] = camera.distance;
			placeCamera( this.camera, camera );
			this.fitMarker( camera.distance );

		}

		const lights = this.lights;
		if ( this.lightsDirty || lights.tilt !== light.tilt || lights.slant !== light.slant || lights.distance !== light.distance ) {

			this.lightsDirty = false;
			lights.tilt = light.tilt;
			lights.slant = light.slant;
			lights.distance = light.distance;
			lights.update();
			lights.applyTo( this.materials.classic );

		}

	}

	// ------------------------------------------------------------------ models

	private modelEntry( name: ModelName ): ModelEntry {

		return this.models.get( name, this.materials.for( this.state?.shading ?? 'classic' ) );

	}

	private showModel( name: ModelName ): void {

		const previous = this.current;
		previous.flex.reset().pause();
		previous.model.geometry.update();
		this.modelGroup.remove( previous.mesh );
		this.current = this.modelEntry( name );
		this.modelGroup.add( this.current.mesh );
		this.fitModel();
		this.updateZoomLimits();

	}

	/** The camera's zoom range for the model and the map (`framing.ts`). */
	private updateZoomLimits(): void {

		const { min, max } = zoomLimits( this.texelMm, FIELD_OF_VIEW, this.current.model.radiusMm );
		this.controls.minDistance = min;
		this.controls.maxDistance = max;
		this.camera.near = Math.min( 5, 0.25 * min );
		this.camera.updateProjectionMatrix();

	}

	/**
	 * A directional light's marker sits at 1.3 × the model's radius, or half the camera's distance
	 * when the camera is closer than that (zoomed onto the fabric), shrunk in proportion so it stays
	 * in front of the camera at the same size on screen. No allocation.
	 */
	private fitMarker( cameraDistance: number ): void {

		const full = 1.3 * this.current.model.radiusMm;
		const distance = Math.min( full, 0.5 * cameraDistance );
		if ( distance === this.lights.markerDistance ) return;
		this.lights.markerDistance = distance;
		this.lights.marker.scale.setScalar( distance / full );
		this.lightsDirty = true;

	}

	/** Light marker and depth range for the current model's size. */
	private fitModel(): void {

		// A closed model's inside is never seen: its back faces are culled (the materials flip normals on
		// back faces for the open ones, seen from either side).
		this.materials.setSide( this.current.model.closed ? FrontSide : DoubleSide );

		this.fitMarker( this.pose ? this.pose.camera.distance : Infinity );
		this.lightsDirty = true;
		this.camera.far = 50 * this.current.model.radiusMm;
		this.camera.updateProjectionMatrix();

	}

	/**
	 * The camera distance of the default view: the flat swatch with its texels about 1:1 on screen (one
	 * texel of the full-resolution map ≈ one CSS pixel at the canvas's height, `oneToOneDistance`), but
	 * never farther than framing the whole swatch (a coarse capture would only shrink in the view); every
	 * other model, and viewers sharing a pose (the compare page), framed whole.
	 */
	private defaultDistance( entry: ModelEntry ): number {

		const framing = framingDistance( entry.model.radiusMm, FIELD_OF_VIEW );
		if ( entry.model.name !== 'swatch' || ! this.ownPose || this.texelMm <= 0 ) return framing;
		return Math.min( framing, oneToOneDistance( this.texelMm, this.viewHeightCss, FIELD_OF_VIEW ) );

	}

	// ------------------------------------------------------------------ housekeeping

	private resize(): void {

		const wasDefault = this.isDefaultCamera();
		const { width, height } = this.sizeCanvas();
		this.viewHeightCss = height;
		if ( wasDefault ) this.setCamera( null );
		this.camera.aspect = width / height;
		this.camera.updateProjectionMatrix();
		this.invalidate();

	}

	/**
	 * Sizes the drawing buffer to the container (CSS pixels × the pixel ratio), only when that changed:
	 * setting a canvas's size reallocates its buffer even to the same size (and the resize observer's
	 * first call repeats the constructor's).
	 */
	private sizeCanvas(): { width: number; height: number } {

		const width = Math.max( 1, this.container.clientWidth ), height = Math.max( 1, this.container.clientHeight );
		const size = this.renderer.getSize( scratchSize );
		if ( size.x !== width || size.y !== height || this.canvas.width !== Math.floor( width * this.renderer.getPixelRatio() ) ) {

			this.renderer.setSize( width, height, false );

		}

		return { width, height };

	}

	private viewChanged(): void {

		this.clock[ LAST_CHANGE ] = performance.now();
		this.invalidate();

	}

	/** Reports a change once the view has rested, outside the frame loop (listeners may allocate). */
	private reportSettled(): void {

		const last = this.clock[ LAST_CHANGE ];
		if ( last >= 0 && performance.now() - last > SETTLE_MS && ! this.controls.dragging && ! this.controls.gliding ) {

			this.clock[ LAST_CHANGE ] = - 1;
			this.dispatchEvent( { type: 'change' } );

		}

	}

	/** Stops drawing and frees the GPU resources, listeners and the canvas. */
	dispose(): void {

		this.renderer.setAnimationLoop( null );
		clearInterval( this.settleTimer );
		this.resizeObserver.disconnect();
		this.controls.removeEventListener( 'change', this.onControlsChange );
		this.controls.dispose();
		this.canvas.removeEventListener( 'webglcontextlost', this.onContextLost );
		this.models.dispose();
		this.materials.dispose();
		this.lights.dispose();
		this.renderer.dispose();
		this.canvas.remove();
		for ( const resolve of this.renderWaiters ) resolve();
		this.renderWaiters = [];

	}

}

const scratchVector = new Vector3();
const scratchSize = new Vector2();

