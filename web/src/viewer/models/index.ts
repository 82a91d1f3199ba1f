export { flatSwatch, type FlatSwatchOptions } from './flatSwatch.js';
export { drape, type DrapeOptions } from './drape.js';
export { sleeve, type SleeveOptions } from './sleeve.js';
export { mannequin, type MannequinOptions } from './mannequin.js';
export { Flex, type FlexMode, type FlexOptions } from './Flex.js';
export { hermiteNet, hermiteProfile, revolutionNet, ringAngle, weldCoincident, QUARTER_CIRCLE_KAPPA, type ProfilePoint } from './controlNets.js';
export { createCatalogueModel, MODEL_NAMES, type CatalogueModel, type ModelName } from './catalogueModels.js';
