// Sampling through a brick pool and its page table (voxflow::gl::BrickPool). Returns the
// normalised value the dense texture would give at texture coordinate p, or NaN (transparent)
// when p's brick is not resident. Define POOL_INVALID_VOXELS for RG32F pools (value, validity).
uniform sampler3D brickPool;
uniform isampler3D pageTable;
uniform ivec3 poolVolumeDims;
uniform int poolBrickSize;
uniform vec3 poolInvSize;
uniform vec2 poolValueMap;

float samplePoolNormalised(vec3 p) {
  // Voxel-centre coordinate, clamped as CLAMP_TO_EDGE clamps the dense texture.
  vec3 u = clamp(p * vec3(poolVolumeDims) - 0.5, vec3(0.0), vec3(poolVolumeDims - 1));
  // The brick of the lower voxel of the footprint: its slot's apron holds the upper one.
  ivec3 lower = min(ivec3(floor(u)), poolVolumeDims - 1);
  ivec3 brick = lower / poolBrickSize;
  ivec4 entry = texelFetch(pageTable, brick, 0);
  if (entry.w <= 0) return uintBitsToFloat(0x7fc00000u);
  int side = poolBrickSize + 2;
  vec3 local = u - vec3(brick * poolBrickSize - 1);  // in [1, poolBrickSize + 1]
  vec3 q = (vec3(entry.xyz * side) + local + 0.5) * poolInvSize;
#ifdef POOL_INVALID_VOXELS
  vec2 s = texture(brickPool, q).rg;
  if (s.g < 1.0 - 1.0 / 512.0) return uintBitsToFloat(0x7fc00000u);
  return (s.r / s.g) * poolValueMap.x + poolValueMap.y;
#else
  return texture(brickPool, q).r * poolValueMap.x + poolValueMap.y;
#endif
}
