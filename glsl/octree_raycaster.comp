#version 450 core
// Octree empty-space-skipping ray caster (thesis §5.3): a hierarchical DDA over the active
// flags of an octree whose leaves are the ESS bricks, each step read from its leaf's code
// (the largest node there that is not descended into). Inactive nodes are stepped over whole;
// active leaves, and inner nodes that active bricks mostly fill (marchAboveOccupancy), are
// marched with the global sample phase, so the samples taken are the
// brute-force ray caster's own (same index j, same position formula) minus those in inactive
// bricks, which the conservative ESS test guarantees are transparent.
layout(local_size_x = 16, local_size_y = 16) in;

#include "lib/raycasting.glsl"

// Leaf b's code: texel b of the brick grid in x-fastest order (voxflow::ess::octreeLeafCodes,
// one byte a leaf): the level of the largest node above b that the walk does not descend
// into, and whether that node is marched (kMarched) or skipped. One fetch a step: the walk
// never descends level by level.
layout(binding = TEX_OCTREE_NODES) uniform usamplerBuffer octreeLeafCodes;
const uint kMarched = 0x80u;
uniform ivec3 leafGridDims;  // the brick grid
uniform int octreeMaxVisits;
uniform vec3 gridScale;  // texture coordinates to brick-grid coordinates (volume dims / brick)

#ifdef TRAVERSAL_STATISTICS
layout(binding = IMG_STATISTICS, rgba32f) uniform writeonly image2D statisticsImage;
#endif

uint leafCode(ivec3 leaf) {
  return texelFetch(octreeLeafCodes, (leaf.z * leafGridDims.y + leaf.y) * leafGridDims.x + leaf.x)
      .r;
}

#include "lib/walk_and_sample.glsl"

// The node the walk crosses from leaf `cell` (lib/grid_walk.glsl): the one its code names.
void walkRegion(ivec3 cell, out ivec3 lo, out ivec3 hi, out bool marched) {
  uint code = leafCode(cell);
  marched = code >= kMarched;
  int level = int(code & ~kMarched);
  lo = (cell >> level) << level;
  hi = lo + (1 << level);
}

void main() {
  ivec2 px = rayPixel();
  if (any(greaterThanEqual(px, imageSize(outputImage)))) return;
  RayState st = startRay();
  int visits = 0, samplesTaken = 0, leaves = 0;
  RaySegment seg;
  if (raySegment(px, seg) && (seg.samples > 0 || kToTheExit)) {
    // The segment in brick-grid coordinates: g(s) = g0 + s * gd, s the world distance from the
    // entry point. Leaf b covers [b, b + 1); a node of level l covers 2^l leaves a side.
    vec3 g0 = seg.start * gridScale;
    vec3 gd = seg.dirTex * gridScale;
    WalkCounts counts = WalkCounts(0, 0, 0, -1.0);
#ifdef CLIPPED_MARCH
    clippedMarch(st, seg, g0, gd, leafGridDims, octreeMaxVisits, counts);
#else
    walkAndSample(st, seg, g0, gd, leafGridDims, octreeMaxVisits, counts);
#endif
    visits = counts.steps;
    leaves = counts.marched;
    samplesTaken = counts.samplesTaken;
  }
#ifdef TRAVERSAL_STATISTICS
  imageStore(statisticsImage, px, vec4(float(visits), float(samplesTaken), float(leaves), 1.0));
#endif
  storePixel(px, st.acc);
}
