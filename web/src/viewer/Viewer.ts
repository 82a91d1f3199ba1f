import {
	Color, DataTexture, DoubleSide, EventDispatcher, FrontSide, Group, Mesh, NoColorSpace, PerspectiveCamera, Quaternion, Scene,
	SRGBColorSpace, Texture, Vector2, Vector3, WebGLRenderer,
} from 'three';

import { placeCamera } from './controls/cameraOrbit.js';
import { ViewControls, type Pose } from './controls/ViewControls.js';
import { clampLightSlant } from './controls/lightArcball.js';
import { FrameStats } from './FrameStats.js';
import { standInGeometry } from './geometry/standInGeometry.js';
import { framingDistance, mmPerCssPixel, oneToOneDistance, zoomLimits } from './framing.js';
import { LightRig } from './lights/LightRig.js';
import { mapInfo, type MapInfo } from './loading/mapInfo.js';
import { hitsMarker } from './lights/markerPicking.js';
import { createCatalogueModel, isClosedModel, type CatalogueModel, type ModelName } from './models/catalogueModels.js';
import { Flex } from './models/Flex.js';
import { ClassicMaterial } from './shading/ClassicMaterial.js';
import { ClothMaterial } from './shading/ClothMaterial.js';
import { textureMeanAlpha, resolveShading, type ShadingFit, type ShadingParams } from './shading/fittedMaterial.js';
import { lodBiasOf } from './shading/mapLodBias.js';
import { NormalsMaterial } from './shading/NormalsMaterial.js';
import { PoseSnapshot } from './PoseSnapshot.js';
import { maxSlantFor } from './state/backLighting.js';
import { defaultViewState, type CameraPose, type ViewState } from './state/ViewState.js';

export interface ViewerOptions {
	/** Multisampled edges. Default true. */
	antialias?: boolean;
	/** Cap on devicePixelRatio (software GL and phones pay for every pixel). Default 2. */
	maxPixelRatio?: number;
	/** Background colour. Default #e9e8e4. */
	background?: Color;
	/** The state to start from; missing fields take the defaults. */
	state?: Partial<ViewState>;
	/**
	 * A pose to share with other viewers (the compare page): whichever viewer's controls move it, all
	 * of them draw it. Default: a pose of its own. When shared, let one viewer's controls spin it.
	 */
	pose?: Pose;
	/**
	 * Anisotropic filtering of the maps (sharp cloth at grazing angles). Default the GPU's most
	 * (`getMaxAnisotropy()`) and 1 on a software renderer (SwiftShader, llvmpipe), where 8× doubles
	 * the time of every frame.
	 */
	anisotropy?: number;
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

/** Thrown when the browser cannot draw (no WebGL 2). */
export class ViewerUnavailableError extends Error {

	constructor( reason: string ) {

		super( `This browser cannot show the 3D view: ${ reason }` );
		this.name = 'ViewerUnavailableError';

	}

}

interface ModelEntry {
	model: CatalogueModel;
	mesh: Mesh;
	flex: Flex;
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

	readonly materials: { classic: ClassicMaterial; cloth: ClothMaterial; normals: NormalsMaterial };

	private readonly container: HTMLElement;
	private readonly modelGroup = new Group();
	private readonly models = new Map<ModelName, ModelEntry>();
	private current: ModelEntry;
	private state: ViewState;
	private textures: { albedo: Texture; normal: Texture };
	private mapsShown = false;
	/** The sample's fitted shading (null: none), the mean of its gloss map, and what the shadings draw with. */
	private shadingFit: ShadingFit | null = null;
	private glossMean: number | null = null;
	private readonly shading: ShadingParams = resolveShading( null, 'fixed', 40 );
	private readonly anisotropy: number;
	private readonly repeatMm = new Vector2( 100, 100 );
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
		const context = this.canvas.getContext( 'webgl2', { antialias: options.antialias ?? true, alpha: false } );
		if ( ! context ) throw new ViewerUnavailableError( 'WebGL 2 is not available or is turned off.' );
		try {

			this.renderer = new WebGLRenderer( { canvas: this.canvas, context, antialias: options.antialias ?? true } );

		} catch ( error ) {

			throw new ViewerUnavailableError( ( error as Error ).message );

		}

		this.renderer.outputColorSpace = SRGBColorSpace;
		const maxAnisotropy = this.renderer.capabilities.getMaxAnisotropy();
		this.anisotropy = Math.min( options.anisotropy ?? ( isSoftwareRenderer( context ) ? 1 : maxAnisotropy ), maxAnisotropy );
		this.renderer.setPixelRatio( Math.min( window.devicePixelRatio || 1, options.maxPixelRatio ?? 2 ) );
		this.canvas.addEventListener( 'webglcontextlost', this.onContextLost );
		container.append( this.canvas );
		// The drawing buffer at its size now, before the shaders are compiled: resizing it waits for the GPU
		// process, which would then be busy compiling.
		this.sizeCanvas();

		this.scene.background = options.background ?? new Color( 0xe9e8e4 );
		this.scene.add( this.modelGroup, this.lights );

		this.materials = { classic: new ClassicMaterial(), cloth: new ClothMaterial(), normals: new NormalsMaterial() };
		// Stand-ins until the maps arrive, so every material has its final shader variant from the start.
		this.textures = { albedo: placeholderTexture( [ 255, 255, 255, 255 ], SRGBColorSpace ),
			normal: placeholderTexture( [ 128, 128, 255, 0 ], NoColorSpace ) };
		this.bindMaps();
		this.ownPose = ! options.pose;
		this.state = { ...defaultViewState(), ...options.state };
		this.shadingFit = options.material ?? null;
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
		const side = isClosedModel( state.model ) ? FrontSide : DoubleSide;
		for ( const material of Object.values( this.materials ) ) {

			material.side = side;
			material.needsUpdate = true;

		}

		const standIn = new Mesh( standInGeometry(), this.materials[ state.shading ] );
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
		this.current.mesh.material = this.materials[ next.shading ];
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

		this.shadingFit = fit;
		this.applyShading();
		this.invalidate();

	}

	/** What the shadings draw with now (for tests and the page). */
	shadingParams(): Readonly<ShadingParams> {

		return this.shading;

	}

	private applyShading(): void {

		resolveShading( this.shadingFit, this.state.material, this.state.power, this.shading );
		this.materials.classic.setShading( this.shading, this.glossMean );
		this.materials.cloth.setShading( this.shading );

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

		const previous = this.textures;
		this.textures = { albedo, normal };
		this.mapsShown = true;
		this.repeatMm.set( repeatXMm, repeatYMm );
		this.glossMean = textureMeanAlpha( normal ) ?? this.glossMean;
		this.bindMaps();
		this.applyShading();
		if ( previous.albedo !== albedo ) previous.albedo.dispose();
		if ( previous.normal !== normal ) previous.normal.dispose();
		this.invalidate();

	}

	private bindMaps(): void {

		const { albedo, normal } = this.textures;
		const { x, y } = this.repeatMm;
		for ( const texture of [ albedo, normal ] ) {

			texture.anisotropy = this.anisotropy;
			// The physical material reads the texture matrix; the shader materials take uvScale.
			texture.repeat.set( 1 / x, 1 / y );
			texture.updateMatrix();

		}

		const { classic, cloth, normals } = this.materials;
		classic.uniforms.albedoMap.value = albedo;
		classic.uniforms.normalMap.value = normal;
		classic.setRepeat( x, y );
		normals.uniforms.normalMap.value = normal;
		normals.setRepeat( x, y );
		cloth.map = albedo;
		cloth.normalMap = normal;
		// An opaque albedo trims nothing: the shaders then never discard, keeping the early depth test.
		const trim = albedo.userData.opaque !== true;
		classic.setAlphaTrim( trim );
		cloth.alphaTest = trim ? 0.5 : 0;
		// Each map is read at the LOD bias its mip levels were built for (`shading/mapLodBias.ts`).
		classic.setLodBias( lodBiasOf( albedo ), lodBiasOf( normal ) );
		normals.setLodBias( lodBiasOf( normal ) );
		cloth.albedoLodBias.value = lodBiasOf( albedo );
		cloth.normalLodBias.value = lodBiasOf( normal );

	}

	/** The maps drawn now (for tests and tools; it allocates). */
	mapsInfo(): { shown: boolean; albedo: MapInfo; normal: MapInfo } {

		return { shown: this.mapsShown, albedo: mapInfo( this.textures.albedo ), normal: mapInfo( this.textures.normal ) };

	}

	/** Whether maps are shown yet (nothing is drawn of the model before). */
	get hasMaps(): boolean {

		return this.mapsShown;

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

		const flexing = this.state.flex !== 'none' && this.mapsShown;
		if ( flexing ) {

			this.current.flex.updateAt( time );
			this.current.model.geometry.update();

		}

		// A pose unlike the one drawn: another viewer sharing it moved it.
		if ( ! moved && ! flexing && ! this.needsRender && ! this.drawnPose.differs( this.pose ) ) return;
		if ( ! this.mapsShown ) return; // nothing to show yet: keep the spinner, not an untextured model
		this.needsRender = false;

		this.applyPose();
		this.renderer.render( this.scene, this.camera );
		this.afterRender?.();
		this.frameStats.record( time );

		if ( ! this.firstFrameDrawn ) {

			this.firstFrameDrawn = true;
			// Once only (it allocates): what the first frame was drawn with, for tests and the benchmark.
			performance.mark( 'selvedge:first-frame', { detail: { mipmaps: mapInfo( this.textures.albedo ).mipmaps } } );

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

		let entry = this.models.get( name );
		if ( ! entry ) {

			const model = createCatalogueModel( name );
			const mesh = new Mesh( model.geometry, this.materials[ this.state?.shading ?? 'classic' ] );
			mesh.name = name;
			// Flex moves the surface within a few centimetres of its rest pose.
			mesh.frustumCulled = false;
			entry = { model, mesh, flex: new Flex( model.patches, { mode: 'wave' } ) };
			this.models.set( name, entry );

		}

		return entry;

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
		const side = this.current.model.closed ? FrontSide : DoubleSide;
		for ( const material of Object.values( this.materials ) ) {

			if ( material.side !== side ) {

				material.side = side;
				material.needsUpdate = true;

			}

		}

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
		for ( const { model } of this.models.values() ) model.geometry.dispose();
		this.models.clear();
		this.textures.albedo.dispose();
		this.textures.normal.dispose();
		this.materials.classic.dispose();
		this.materials.cloth.dispose();
		this.materials.normals.dispose();
		this.lights.dispose();
		this.renderer.dispose();
		this.canvas.remove();
		for ( const resolve of this.renderWaiters ) resolve();
		this.renderWaiters = [];

	}

}

/** A 1 × 1 texture of one texel. */
function placeholderTexture( texel: [ number, number, number, number ], colorSpace: string ): DataTexture {

	const texture = new DataTexture( new Uint8Array( texel ), 1, 1 );
	texture.colorSpace = colorSpace;
	texture.userData.opaque = texel[ 3 ] === 255 || colorSpace !== SRGBColorSpace;
	texture.needsUpdate = true;
	return texture;

}

/** Whether the context renders on the CPU (where every texel fetched costs frame time). */
function isSoftwareRenderer( gl: WebGL2RenderingContext ): boolean {

	// Firefox reports the real renderer in RENDERER (and deprecates the debug extension); Chrome still
	// says "WebKit WebGL" there and tells it through the extension.
	let name = String( gl.getParameter( gl.RENDERER ) );
	if ( /^webkit webgl$/i.test( name ) ) {

		const debug = gl.getExtension( 'WEBGL_debug_renderer_info' );
		if ( debug ) name = String( gl.getParameter( debug.UNMASKED_RENDERER_WEBGL ) );

	}

	return /swiftshader|llvmpipe|softpipe|software/i.test( name );

}

const scratchVector = new Vector3();
const scratchSize = new Vector2();

