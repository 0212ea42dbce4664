#version 450 core
// Test probe (tests/gl/test_brick_pool.cpp): the dense gradient texture and the brick pool's
// gradient slots at the same positions, so the test can compare them.
layout(local_size_x = 64) in;

#define GRADIENT_TEXTURE 1
#include "lib/brick_pool.glsl"

uniform sampler3D denseGradient;
uniform int count;
layout(std430, binding = SSBO_PROBE_POSITIONS) readonly buffer Positions { vec4 positions[]; };
// Per position: the dense texture's gradient, then the pool's.
layout(std430, binding = SSBO_PROBE_VALUES) writeonly buffer Values { vec4 values[]; };

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= uint(count)) return;
  vec3 p = positions[i].xyz;
  values[2 * i] = vec4(texture(denseGradient, p).xyz, 0.0);
  values[2 * i + 1] = vec4(samplePoolGradient(p), 0.0);
}
