// Blinn-Phong with a headlight and central-difference gradients (on the fly, or precomputed per
// voxel with GRADIENT_TEXTURE). Included only when the ray caster is built with SHADING, so
// unshaded programs carry none of it.
uniform vec3 voxelStep;          // one voxel in texture space per axis
uniform mat3 gradientToWorld;    // inverse-transpose of the texture-to-world linear part
uniform vec4 lightCoefficients;  // ambient, diffuse, specular, shininess

float sampleNormalised(vec3 p);  // provided by the ray caster

#ifdef GRADIENT_TEXTURE
// The voxels' central differences (voxflow::gl::gradientTexture), interpolated: the same as the
// differences below, in one fetch. In the outer half voxel the texture's clamp reaches the
// border difference sooner than the clamped samples either side do: each axis there is scaled
// by what is left of its voxel's step, 1 - (distance beyond the border voxel's centre).
#ifdef VOLUME_POOL
// Through the brick pool: its gradient slots (lib/brick_pool.glsl).
#define VOLUME_GRADIENT_AT(p) samplePoolGradient(p)
#define GRADIENT_DIMS poolVolumeDims
#else
layout(binding = TEX_GRADIENT) uniform sampler3D gradientData;
#define VOLUME_GRADIENT_AT(p) texture(gradientData, VOLUME_TEXTURE_AT(p)).xyz
#define GRADIENT_DIMS VOLUME_DIMS
#endif
vec3 gradientAt(vec3 p) {
  vec3 dims = vec3(GRADIENT_DIMS);  // the whole volume's, also where the texture holds a piece
  vec3 u = p * dims - 0.5;
  vec3 inside = 1.0 - abs(u - clamp(u, vec3(0.0), dims - 1.0));
  vec3 g = VOLUME_GRADIENT_AT(p) * max(inside, vec3(0.0));
  return gradientToWorld * (g * (0.5 * dims));  // dims = 1 / voxelStep
}
#else
vec3 gradientAt(vec3 p) {
  vec3 g;
  g.x = sampleNormalised(p + vec3(voxelStep.x, 0, 0)) - sampleNormalised(p - vec3(voxelStep.x, 0, 0));
  g.y = sampleNormalised(p + vec3(0, voxelStep.y, 0)) - sampleNormalised(p - vec3(0, voxelStep.y, 0));
  g.z = sampleNormalised(p + vec3(0, 0, voxelStep.z)) - sampleNormalised(p - vec3(0, 0, voxelStep.z));
  return gradientToWorld * (g / (2.0 * voxelStep));
}
#endif

// `toEye` is the unit direction from the sample to the eye. A zero (or NaN) gradient shades as
// unlit: the colour is returned unchanged, never NaN.
vec3 shade(vec3 color, vec3 gradient, vec3 toEye) {
  float len2 = dot(gradient, gradient);
  if (isNaNBits(len2) || !(len2 > 1e-12)) return color;
  float ndotl = abs(dot(gradient, toEye)) * inversesqrt(len2);  // two-sided: light at the eye
  float spec = pow(ndotl, lightCoefficients.w);
  return color * (lightCoefficients.x + lightCoefficients.y * ndotl) + lightCoefficients.z * spec;
}
