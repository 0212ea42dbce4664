#version 450 core
// Test probe (tests/gl/test_brick_pool.cpp): samples the dense volume texture and the brick pool
// at the same positions so the test can compare them.
layout(local_size_x = 64) in;

#include "lib/brick_pool.glsl"

layout(binding = TEX_VOLUME) uniform sampler3D denseVolume;
uniform vec2 denseValueMap;
uniform int count;
layout(std430, binding = SSBO_PROBE_POSITIONS) readonly buffer Positions { vec4 positions[]; };
layout(std430, binding = SSBO_PROBE_VALUES) writeonly buffer Values { vec2 values[]; };  // dense, pool

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= uint(count)) return;
  vec3 p = positions[i].xyz;
  values[i] = vec2(texture(denseVolume, p).r * denseValueMap.x + denseValueMap.y,
                   samplePoolNormalised(p));
}
