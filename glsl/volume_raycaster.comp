#version 450 core
// Brute-force ray caster (docs/conventions.md §5): global sample phase, exact opacity correction,
// front-to-back premultiplied compositing, early ray termination; shading only with SHADING.
layout(local_size_x = 8, local_size_y = 8) in;

#include "lib/raycasting.glsl"

void main() {
  ivec2 px = ivec2(gl_GlobalInvocationID.xy);
  if (any(greaterThanEqual(px, imageSize(outputImage)))) return;
  RayState st = startRay();
  RaySegment seg;
  if (raySegment(px, seg)) {
    bool done = false;
    for (int j = 0; j < seg.samples && !done; ++j) done = integrateSample(st, seg, j);
#ifdef PREINTEGRATED
    if (!done) integrateExit(st, seg);
#endif
  }
  storePixel(px, st.acc);
}
