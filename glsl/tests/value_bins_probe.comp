#version 450 core
// Test probe (tests/gl/test_value_bins.cpp): per value, the opacity the ray casters' LUT lookup
// gives and whether the value's bin may contribute (VALUE_BINS), so the test can check that no
// visible sample is ever skipped.
layout(local_size_x = 64) in;

#define VALUE_BINS 1
#include "lib/transfer_function.glsl"

uniform int count;
layout(std430, binding = SSBO_PROBE_POSITIONS) readonly buffer Values { float probeValues[]; };
layout(std430, binding = SSBO_PROBE_VALUES) writeonly buffer Results { vec2 results[]; };

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= uint(count)) return;
  float v = probeValues[i];
  results[i] = vec2(classify(v).a, mayContribute(v) ? 1.0 : 0.0);
}
