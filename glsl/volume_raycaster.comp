#version 450 core
// Brute-force ray caster (docs/conventions.md §5): global sample phase, exact opacity correction,
// front-to-back premultiplied compositing, early ray termination; shading only with SHADING.
layout(local_size_x = 8, local_size_y = 8) in;

#include "lib/raycasting.glsl"

#ifdef TRAVERSAL_STATISTICS
layout(binding = IMG_STATISTICS, rgba32f) uniform writeonly image2D statisticsImage;
#endif

void main() {
  ivec2 px = ivec2(gl_GlobalInvocationID.xy);
  if (any(greaterThanEqual(px, imageSize(outputImage)))) return;
  RayState st = startRay();
  RaySegment seg;
  int samplesTaken = 0;
  if (raySegment(px, seg)) {
    bool done = false;
    for (int j = 0; j < seg.samples && !done; ++j) {
      done = integrateSample(st, seg, j);
      ++samplesTaken;
    }
#ifdef PREINTEGRATED
    if (!done) integrateExit(st, seg);
#endif
  }
#ifdef TRAVERSAL_STATISTICS
  imageStore(statisticsImage, px, vec4(float(samplesTaken), 0.0, 0.0, 1.0));
#endif
  storePixel(px, st.acc);
}
