// GLSL shared by the viewer's materials: what a filtered normal map says about the relief under a pixel.
//
// A normal map's mip levels and its bilinear and anisotropic taps average the stored vectors
// without renormalising them (the encoding v = (n + 1) / 2 is affine, so averaging texels averages
// normals), so a texel of a coarse level holds the mean normal of the fine texels under it. Its
// length |n̄| is 1 where they agree and shorter where they spread. Toksvig (2005) reads that length
// as the spread of a Gaussian lobe: for a Blinn-Phong exponent s the filtered lobe has exponent
// ft · s with ft = |n̄| / (|n̄| + s (1 − |n̄|)). For a microfacet lobe the same spread is a variance
// σ² ≈ (1 − |n̄|) / |n̄| added to the squared roughness (Filament's specular anti-aliasing, after
// Kaplanyan et al. 2016, "Filtering distributions of normals for shading antialiasing").
//
// The maps are 8-bit: a stored unit normal's length is off by up to about 0.007, which would dim a
// highlight of exponent 40 by a fifth where nothing is filtered, so lengths within that of one
// count as one.

/** `float normalLength( vec3 n )`, `float toksvigFactor( vec3 n, float power )`,
 * `float varianceRoughnessOf( float perceptualRoughness, float variance )` (n: a filtered, decoded tangent
 * normal; variance: σ² = (1 − |n̄|) / |n̄| from its `normalLength`). */
export const NORMAL_VARIANCE_GLSL = /* glsl */`
	float normalLength( vec3 filteredNormal ) {

		return clamp( length( filteredNormal ) / 0.993, 1e-3, 1.0 );

	}

	float toksvigFactor( vec3 filteredNormal, float power ) {

		float len = normalLength( filteredNormal );
		return len / ( len + power * ( 1.0 - len ) );

	}

	float varianceRoughnessOf( float perceptualRoughness, float variance ) {

		float alpha = perceptualRoughness * perceptualRoughness;
		// Filament caps the added kernel roughness (0.18) so a noisy map does not turn to chalk.
		float alpha2 = clamp( alpha * alpha + min( 2.0 * variance, 0.18 ), 0.0, 1.0 );
		return sqrt( sqrt( alpha2 ) );

	}
`;
