#version 450 core
// Clustered-BVH empty-space-skipping ray caster (thesis chapter 6): the active bricks are
// clustered into disjoint boxes with a BVH over them. Each ray asks the BVH for the next box
// it enters after the distance it has reached ("next box after s", as the thesis did with
// OptiX), marches the samples inside that box with the global sample phase, and continues from
// the box's exit. Samples are brute force's own (same index j, same position formula) minus
// those outside every box, which lie in inactive bricks and are transparent.
layout(local_size_x = 8, local_size_y = 8) in;

#include "lib/raycasting.glsl"

// voxflow::bvh::BvhNode: (lo, leftOrFirst) and (hi, count) in cell (brick-grid) space.
struct BvhNode {
  vec4 loFirst;
  vec4 hiCount;
};
layout(std430, binding = SSBO_BVH_NODES) readonly buffer BvhNodes { BvhNode bvhNodes[]; };
layout(std430, binding = SSBO_BVH_BOXES) readonly buffer BvhBoxes { vec4 bvhBoxes[]; };  // lo, hi per box
uniform int bvhBoxCount;
uniform vec3 gridScale;  // texture coordinates to brick-grid coordinates (volume dims / brick)
uniform vec3 gridLimit;  // just inside the grid's far faces

#ifdef TRAVERSAL_STATISTICS
layout(binding = IMG_STATISTICS, rgba32f) uniform writeonly image2D statisticsImage;
#endif

const float kFar = 3.0e38;
const int kStackSize = 64;

// Where g(s) = g0 + s * gd is inside the box [lo, hi]: (enter, leave), empty when leave <=
// enter. Each plane's distance is the same expression in every box that has the plane, so
// neighbouring boxes meet at exactly the same s.
vec2 slab(vec3 g0, vec3 gd, vec3 lo, vec3 hi) {
  float enter = -kFar, leave = kFar;
  for (int a = 0; a < 3; ++a) {
    if (gd[a] != 0.0) {
      float t1 = (lo[a] - g0[a]) / gd[a];
      float t2 = (hi[a] - g0[a]) / gd[a];
      enter = max(enter, min(t1, t2));
      leave = min(leave, max(t1, t2));
    } else if (g0[a] < lo[a] || g0[a] >= hi[a]) {
      return vec2(1.0, 0.0);
    }
  }
  return vec2(enter, leave);
}

// Whether interval iv, cut to start at s, still holds something before `best`.
bool worthVisiting(vec2 iv, float s, float best) {
  return iv.y > s && iv.y > iv.x && max(iv.x, s) < best;
}

// How many boxes one traversal collects: the next kBatch boxes along the ray, in order.
#ifndef BVH_BATCH
#define BVH_BATCH 4
#endif
const int kBatch = BVH_BATCH;

// The boxes the ray enters first after s (within the segment, length len), nearest first: their
// enter (at least s) and leave distances, `count` of them. Boxes are disjoint, so their
// intervals along the ray are too, and the kBatch smallest enter distances are the next kBatch
// boxes in order.
int nextBoxes(vec3 g0, vec3 gd, float s, float len, out vec2 found[kBatch], inout int visits) {
  int count = 0;
  float best = len;  // enter distance a box must beat: the segment's end, then the batch's last
  int stack[kStackSize];
  int sp = 0;
  int node = 0;
  if (!worthVisiting(slab(g0, gd, bvhNodes[0].loFirst.xyz, bvhNodes[0].hiCount.xyz), s, best)) {
    return 0;
  }
  while (true) {
    ++visits;
    BvhNode n = bvhNodes[node];
    int first = floatBitsToInt(n.loFirst.w);
    int boxes = floatBitsToInt(n.hiCount.w);
    if (boxes > 0) {
      for (int k = 0; k < boxes; ++k) {
        int b = 2 * (first + k);
        vec2 iv = slab(g0, gd, bvhBoxes[b].xyz, bvhBoxes[b + 1].xyz);
        if (!worthVisiting(iv, s, best)) continue;
        iv.x = max(iv.x, s);
        // Insertion into the sorted batch (dropping the last when full).
        int i = min(count, kBatch - 1);
        while (i > 0 && found[i - 1].x > iv.x) {
          found[i] = found[i - 1];
          --i;
        }
        found[i] = iv;
        count = min(count + 1, kBatch);
        if (count == kBatch) best = found[kBatch - 1].x;
      }
    } else {
      vec2 a = slab(g0, gd, bvhNodes[first].loFirst.xyz, bvhNodes[first].hiCount.xyz);
      vec2 c = slab(g0, gd, bvhNodes[first + 1].loFirst.xyz, bvhNodes[first + 1].hiCount.xyz);
      bool hitA = worthVisiting(a, s, best);
      bool hitC = worthVisiting(c, s, best);
      if (hitA && hitC) {
        // Nearer child first; the other waits on the stack.
        bool aFirst = max(a.x, s) <= max(c.x, s);
        if (sp < kStackSize) stack[sp++] = aFirst ? first + 1 : first;
        node = aFirst ? first : first + 1;
        continue;
      }
      if (hitA || hitC) {
        node = hitA ? first : first + 1;
        continue;
      }
    }
    // Pop the next waiting node that can still hold something nearer than best.
    bool next = false;
    while (sp > 0 && !next) {
      node = stack[--sp];
      next = worthVisiting(slab(g0, gd, bvhNodes[node].loFirst.xyz, bvhNodes[node].hiCount.xyz),
                           s, best);
    }
    if (!next) break;
  }
  return count;
}

void main() {
  ivec2 px = ivec2(gl_GlobalInvocationID.xy);
  if (any(greaterThanEqual(px, imageSize(outputImage)))) return;
  RayState st = startRay();
  int visits = 0, boxesEntered = 0, samplesTaken = 0;
  RaySegment seg;
  if (bvhBoxCount > 0 && raySegment(px, seg) && (seg.samples > 0 || kToTheExit)) {
    vec3 g0 = seg.start * gridScale;
    vec3 gd = seg.dirTex * gridScale;
    // A ray lying in the volume's far face (brute force samples it there) belongs to the last
    // cells: the boxes are half-open.
    g0 = mix(g0, min(g0, gridLimit), equal(gd, vec3(0.0)));
    float s = 0.0;
    int j = 0;  // next sample index: every index is taken at most once, in order
    bool done = false;
    vec2 batch[kBatch];
    float activeEnd = -1.0;  // where the last box entered ends
    while (!done && (j < seg.samples || kToTheExit) && boxesEntered < bvhBoxCount) {
      int count = nextBoxes(g0, gd, s, seg.len, batch, visits);
      if (count == 0) break;
      for (int k = 0; k < count && !done; ++k) {
        vec2 box = batch[k];
        ++boxesEntered;
        activeEnd = max(activeEnd, box.y);
        // The samples whose position lies in [enter, leave), by the same expression at both
        // ends, so that boxes sharing a face split the samples between them exactly.
        j = max(j, int(floor((box.x - seg.s0) / seg.dt)));
        while (j < seg.samples && seg.s0 + float(j) * seg.dt < box.x) ++j;
        for (; j < seg.samples; ++j) {
          if (seg.s0 + float(j) * seg.dt >= box.y) break;
          ++samplesTaken;
          if (integrateSample(st, seg, j)) {
            done = true;
            break;
          }
        }
#ifdef PREINTEGRATED
        // Pre-integrated, the stretch from the last sample here into skipped space belongs to the
        // next sample (whatever its brick), so it is taken now: what stays skipped is only stretches
        // that lie wholly in inactive bricks, which are transparent (docs/accuracy.md).
        if (!done && j < seg.samples) {
          ++samplesTaken;
          done = integrateSample(st, seg, j);
          ++j;
        }
#endif
        s = box.y;
      }
      // A batch that did not fill holds every box left along the segment: no need to look again.
      if (count < kBatch) break;
    }
#ifdef PREINTEGRATED
    // The stretch after the last sample, as in the octree caster.
    float sLast = lastSampleOffset(seg);
    bool lastTaken = seg.samples > 0 && st.lastIndex == seg.samples - 1;
    if (!done && (lastTaken || activeEnd > sLast)) integrateExit(st, seg);
#endif
  }
#ifdef TRAVERSAL_STATISTICS
  imageStore(statisticsImage, px,
             vec4(float(boxesEntered), float(visits), float(samplesTaken), 1.0));
#endif
  storePixel(px, st.acc);
}
