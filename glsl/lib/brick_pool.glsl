// Sampling through a brick pool and its page table (voxflow::gl::BrickPool). Returns the
// normalised value the dense texture would give at texture coordinate p, or NaN (transparent)
// when p's brick is not resident. Define POOL_INVALID_VOXELS for RG32F pools (value, validity),
// FULL_PRECISION for trilinear weights in float from texelFetch (as the dense path does), and
// NEAREST_VOXEL for the voxel p falls in (by texelFetch, at either precision).
#include "lib/compositing.glsl"

uniform sampler3D brickPool;
uniform isampler3D pageTable;
uniform ivec3 poolVolumeDims;
uniform int poolBrickSize;
uniform vec3 poolInvSize;
uniform vec2 poolValueMap;

#ifdef POOL_FIXED_BRICK
// For a caller whose every sample lies in one pool brick (the light-field caster's brick passes,
// unshaded and pointwise, pool bricks a multiple of the ESS bricks: a sample's trilinear
// footprint then lies in that brick's slot, aprons included): its page-table entry is looked up
// once per invocation (poolFixBrick), not per sample. Linear filtering only.
ivec3 poolFixedFirst;  // the brick's first voxel, minus one (the slot's lower apron)
ivec4 poolFixedEntry;
void poolFixBrick(ivec3 brick) {
  poolFixedFirst = brick * poolBrickSize - 1;
  poolFixedEntry = texelFetch(pageTable, brick, 0);
}
#endif

#ifdef POOL_INVALID_VOXELS
float poolValue(vec2 s) { return mappedValue(s, poolValueMap, true); }
#else
float poolValue(vec2 s) { return mappedValue(s, poolValueMap, false); }
#endif

float samplePoolNormalised(vec3 p) {
#if defined(NEAREST_VOXEL)
  // The voxel p falls in, fetched from its brick's slot, whatever the precision: through a
  // nearest sampler the slot's texel coordinate (the slot's place plus p's offset, rounded in
  // float) could round across a voxel face where the dense texture's does not, and a label
  // volume's neighbouring voxel is another colour.
  ivec3 voxel = clamp(ivec3(floor(p * vec3(poolVolumeDims))), ivec3(0), poolVolumeDims - 1);
  ivec3 brick = voxel / poolBrickSize;
  ivec4 entry = texelFetch(pageTable, brick, 0);
  if (entry.w <= 0) return uintBitsToFloat(0x7fc00000u);
  ivec3 texel = entry.xyz * (poolBrickSize + 2) + voxel - (brick * poolBrickSize - 1);
  return poolValue(texelFetch(brickPool, texel, 0).rg);
#else
  // Voxel-centre coordinate, clamped as CLAMP_TO_EDGE clamps the dense texture.
  vec3 u = clamp(p * vec3(poolVolumeDims) - 0.5, vec3(0.0), vec3(poolVolumeDims - 1));
  // The brick of the lower voxel of the footprint: its slot's apron holds the upper one.
  ivec3 lower = min(ivec3(floor(u)), poolVolumeDims - 1);
  // Where the slot's voxels start (its lower apron): lower - first is the footprint's first
  // texel in the slot, 0 to poolBrickSize (the upper texel at most poolBrickSize + 1).
#ifdef POOL_FIXED_BRICK
  ivec3 first = poolFixedFirst;
  ivec4 entry = poolFixedEntry;
#else
  ivec3 brick = lower / poolBrickSize;
  ivec3 first = brick * poolBrickSize - 1;
  ivec4 entry = texelFetch(pageTable, brick, 0);
#endif
  if (entry.w <= 0) return uintBitsToFloat(0x7fc00000u);
  int side = poolBrickSize + 2;
#ifdef FULL_PRECISION
  ivec3 t0 = entry.xyz * side + lower - first;
  vec3 f = u - vec3(lower);
  vec2 s = vec2(0.0);
  for (int c = 0; c < 8; ++c) {
    ivec3 o = ivec3(c & 1, (c >> 1) & 1, (c >> 2) & 1);
    vec3 w3 = mix(1.0 - f, f, vec3(o));
    float w = w3.x * w3.y * w3.z;
    if (w > 0.0) s += w * texelFetch(brickPool, t0 + o, 0).rg;
  }
  return poolValue(s);
#else
  vec3 local = u - vec3(first);  // in [0, poolBrickSize + 1]
  vec3 q = (vec3(entry.xyz * side) + local + 0.5) * poolInvSize;
  return poolValue(texture(brickPool, q).rg);
#endif
#endif
}

#if defined(GRADIENT_TEXTURE) && !defined(FULL_PRECISION)
// The pool's gradient slots (gl::BrickPool with gradients: the dense gradient texture's texels
// in the value slots' layout), filtered at p as samplePoolNormalised filters the values; zero
// (unlit) where p's brick is not resident.
layout(binding = TEX_GRADIENT) uniform sampler3D gradientPool;
vec3 samplePoolGradient(vec3 p) {
  vec3 u = clamp(p * vec3(poolVolumeDims) - 0.5, vec3(0.0), vec3(poolVolumeDims - 1));
#ifdef POOL_FIXED_BRICK
  ivec3 first = poolFixedFirst;
  ivec4 entry = poolFixedEntry;
#else
  ivec3 brick = min(ivec3(floor(u)), poolVolumeDims - 1) / poolBrickSize;
  ivec3 first = brick * poolBrickSize - 1;
  ivec4 entry = texelFetch(pageTable, brick, 0);
#endif
  if (entry.w <= 0) return vec3(0.0);
  vec3 q = (vec3(entry.xyz * (poolBrickSize + 2)) + u - vec3(first) + 0.5) * poolInvSize;
  return texture(gradientPool, q).xyz;
}
#endif
