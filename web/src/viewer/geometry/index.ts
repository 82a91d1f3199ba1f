export { BezierPatch } from './BezierPatch.js';
export { PatchSurface, type PatchSurfaceOptions, type ControlNetOptions } from './PatchSurface.js';
export { PatchGeometry, type PatchGeometryOptions } from './PatchGeometry.js';
