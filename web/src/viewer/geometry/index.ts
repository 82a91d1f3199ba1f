export { BezierPatch } from './BezierPatch.js';
export { PatchSurface, type PatchSurfaceOptions, type ControlNetOptions, type UVParent } from './PatchSurface.js';
export { PatchGeometry, type PatchGeometryOptions, type PatchGrid } from './PatchGeometry.js';
export { PatchModel, type PatchModelOptions } from './PatchModel.js';
