#version 450 core
// The sampling loop of a ray caster alone (voxflow::RaycasterBase::measureSamplingLoop,
// docs/performance.md): the same sample work as the caster's variant (integrateSample, with its
// shading, classification and storage), on rays that need no entry/exit points, no traversal
// and never terminate early. Every ray runs along the volume's z axis through the centre of one
// texel column, so all lanes of a SIMD group take the same number of samples at neighbouring
// positions: the most this driver does per second for this work. LOOP_STAGE cuts the work short
// to split its cost: 1 fetches the value only, 2 also classifies it, 3 is the whole sample.
layout(local_size_x = 8, local_size_y = 8) in;

#include "lib/raycasting.glsl"

uniform vec3 loopDirection;  // texture space per world unit, along +z
uniform int loopSamples;     // samples per ray

void main() {
  ivec2 px = ivec2(gl_GlobalInvocationID.xy);
  ivec2 size = imageSize(outputImage);
  if (any(greaterThanEqual(px, size))) return;
  RaySegment seg;
  seg.start = vec3((vec2(px) + 0.5) / vec2(size), 0.0);
  seg.dirTex = loopDirection;
  seg.len = float(loopSamples) * float(stepSize);
  seg.dt = float(stepSize);
  seg.s0 = 0.5 * seg.dt;
  seg.samples = loopSamples;
  seg.toEye = vec3(0.0, 0.0, -1.0);
  RayState st = startRay();
#if LOOP_STAGE == 3
  for (int j = 0; j < seg.samples; ++j) integrateSample(st, seg, j);
#else
  // The sums keep the compiler from dropping the work it cannot see used.
  for (int j = 0; j < seg.samples; ++j) {
    float v = sampleNormalised(samplePosition(seg, j));
#if LOOP_STAGE == 1
    st.acc.r += v;
#else
    st.acc += classify(v);
#endif
  }
#endif
  imageStore(outputImage, px, st.acc);
}
