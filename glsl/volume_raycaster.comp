#version 450 core
// Brute-force ray caster (docs/conventions.md §5): global sample phase, exact opacity correction,
// front-to-back premultiplied compositing, early ray termination; shading only with SHADING.
layout(local_size_x = 16, local_size_y = 16) in;

#include "lib/raycasting.glsl"

#ifdef TRAVERSAL_STATISTICS
layout(binding = IMG_STATISTICS, rgba32f) uniform writeonly image2D statisticsImage;
// The channel of the samples: R for VolumeRaycaster, the ESS caster's own channel when one
// renders through this shader (RaycasterBase::marchIfDense).
#ifndef SAMPLES_CHANNEL
#define SAMPLES_CHANNEL 0
#endif
#endif

void main() {
  ivec2 px = rayPixel();
  if (any(greaterThanEqual(px, imageSize(outputImage)))) return;
  RayState st = startRay();
  RaySegment seg;
  int samplesTaken = 0;
  if (raySegment(px, seg)) {
    bool done = false;
#ifdef VISIBLE_WINDOWS
    // Point samples go in filtering windows, so only the visible ones are integrated
    // (takeWindow, lib/raycasting.glsl).
    done = takeRun(st, seg, seg.first, seg.samples, samplesTaken);
#else
    for (int j = seg.first; j < seg.samples && !done; ++j) {
      done = integrateSample(st, seg, j);
      ++samplesTaken;
    }
#endif
#ifdef PREINTEGRATED
    if (!done && seg.ownsExit) integrateExit(st, seg);
#endif
  }
#ifdef TRAVERSAL_STATISTICS
  vec4 counts = vec4(0.0, 0.0, 0.0, 1.0);
  counts[SAMPLES_CHANNEL] = float(samplesTaken);
  imageStore(statisticsImage, px, counts);
#endif
  storePixel(px, st.acc);
}
