#version 450 core
// Clustered-BVH empty-space-skipping ray caster (thesis chapter 6): the active bricks are
// clustered into disjoint boxes with a BVH over them. Each ray takes the boxes it crosses in
// the order it enters them, marches the samples inside each with the global sample phase, and
// continues from the box's exit. Samples are brute force's own (same index j, same position
// formula) minus those outside every box, which lie in inactive bricks and are transparent.
//
// Three traversals (docs/design-decisions.md, "The BVH's traversal", "The BVH's grid
// traversal"):
// - BVH_GRID (default): no tree; the ray walks the brick grid's cell codes (lib/bvh_cells.glsl)
//   with the octree caster's walk, a box or an empty node per step (lib/walk_and_sample.glsl).
// - frontier: nodes of up to BVH_WIDTH children with the children's bounds, and a
//   queue of the nodes and boxes the ray has met, nearest entry first. Popping the nearest
//   gives the next box exactly, since a node's descendants are entered no earlier than the
//   node; nothing restarts unless the queue overflows (then the farthest entries are dropped
//   and a descent from the root past them finds them again).
// - BVH_RESTART: the thesis's "next box after s" (as it did with OptiX) over a binary tree,
//   from the root each time, BVH_BATCH boxes per descent.
layout(local_size_x = 16, local_size_y = 16) in;

#include "lib/raycasting.glsl"

// voxflow::bvh::BvhNode, (lo, leftOrFirst) and (hi, count), or voxflow::bvh::WideChild, (lo,
// code) and (hi, siblings), in cell (brick-grid) space.
struct BvhNode {
  vec4 loFirst;
  vec4 hiCount;
};
layout(std430, binding = SSBO_BVH_NODES) readonly buffer BvhNodes { BvhNode bvhNodes[]; };
layout(std430, binding = SSBO_BVH_BOXES) readonly buffer BvhBoxes { vec4 bvhBoxes[]; };  // lo, hi per box
uniform int bvhBoxCount;
// Traversal steps a ray may take (BvhRaycaster: what the driver's loop limit leaves after the
// samples): a ray that runs out marches the rest of its segment as brute force does, never
// wrong, only slower. Each step's loop iterations are bounded (BvhRaycaster::iterationsPerStep).
uniform int bvhMaxSteps;
int traversalSteps = 0;
bool outOfSteps = false;
// Counts one step; false (and outOfSteps) once the ray has used them all.
bool takeStep() {
  if (++traversalSteps > bvhMaxSteps) outOfSteps = true;
  return !outOfSteps;
}
uniform vec3 gridScale;  // texture coordinates to brick-grid coordinates (volume dims / brick)
uniform vec3 gridLimit;  // just inside the grid's far faces

#ifdef TRAVERSAL_STATISTICS
layout(binding = IMG_STATISTICS, rgba32f) uniform writeonly image2D statisticsImage;
#endif

const float kFar = 3.0e38;
// Depth-first stacks: the processor sizes them from the tree's depth, (width - 1) * depth + 1.
#ifndef BVH_STACK
#define BVH_STACK 64
#endif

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

#if defined(BVH_GRID)
#include "lib/walk_and_sample.glsl"
#include "lib/bvh_cells.glsl"
#elif !defined(BVH_RESTART)
#ifndef BVH_WIDTH
#define BVH_WIDTH 4
#endif
const int kWidth = BVH_WIDTH;

// The ray in cell space, for the branchless slab test: an axis the ray does not move along gets
// a direction of +1e-30 (so a plane the ray lies in belongs to the box above it, the half-open
// rule, and no 0 * inf arises).
vec3 rayInvDir;
vec3 rayOriginScaled;  // g0 * rayInvDir

vec2 slabFast(vec3 lo, vec3 hi) {
  vec3 t1 = lo * rayInvDir - rayOriginScaled;
  vec3 t2 = hi * rayInvDir - rayOriginScaled;
  vec3 tmin = min(t1, t2), tmax = max(t1, t2);
  return vec2(max(max(tmin.x, tmin.y), tmin.z), min(min(tmax.x, tmax.y), tmax.z));
}

// The queue of nodes and boxes met: 4 * BVH_QUEUE entries sorted by entry distance, nearest
// first, in vectors indexed by constants only (llvmpipe keeps a dynamically indexed array in
// memory, a gather per access). Empty entries have entry kFar.
#ifndef BVH_QUEUE
#define BVH_QUEUE 2
#endif
const int kQueue = BVH_QUEUE;
vec4 qEnter[kQueue];
ivec4 qCode[kQueue];  // >= 0: a node; < 0: the box ~code
float droppedFrom;    // the nearest entry dropped from the full queue (kFar: none)

void queueReset(float enter, int code) {
  for (int v = 0; v < kQueue; ++v) qEnter[v] = vec4(kFar);
  qEnter[0].x = enter;
  qCode[0].x = code;
  droppedFrom = kFar;
}

// Sorted insertion without branches: entries at or before `enter` stay, the newcomer takes the
// first place after them, the rest move back by one; what falls off the end is dropped.
void queuePush(float enter, int code) {
  bool keptBefore = true;  // whether the entry before this vector's first stays
  vec4 lastEnter = vec4(0.0);
  ivec4 lastCode = ivec4(0);
  for (int v = 0; v < kQueue; ++v) {
    bvec4 keep = lessThanEqual(qEnter[v], vec4(enter));
    bvec4 here = bvec4(keptBefore, keep.xyz);
    vec4 e = mix(mix(vec4(lastEnter.w, qEnter[v].xyz), vec4(enter), here), qEnter[v], keep);
    ivec4 c = mix(mix(ivec4(lastCode.w, qCode[v].xyz), ivec4(code), here), qCode[v], keep);
    keptBefore = keep.w;
    lastEnter = qEnter[v];
    lastCode = qCode[v];
    qEnter[v] = e;
    qCode[v] = c;
  }
  float fallsOff = keptBefore ? enter : lastEnter.w;
  if (fallsOff < kFar) droppedFrom = min(droppedFrom, fallsOff);
}

void queuePop() {
  for (int v = 0; v < kQueue - 1; ++v) {
    qEnter[v] = vec4(qEnter[v].yzw, qEnter[v + 1].x);
    qCode[v] = ivec4(qCode[v].yzw, qCode[v + 1].x);
  }
  qEnter[kQueue - 1] = vec4(qEnter[kQueue - 1].yzw, kFar);
  qCode[kQueue - 1] = ivec4(qCode[kQueue - 1].yzw, 0);
}

// Queues node `code`'s children that hold something at or after `from` and before len.
// The same children as bvhNodes, read by texelFetch: llvmpipe gathers texels faster than it
// loads storage buffers per lane (8% of the frame on the frog).
layout(binding = TEX_BVH_NODES) uniform samplerBuffer bvhNodeTexels;

void openNode(int code, float from, float len) {
  int base = 2 * code * kWidth;  // two texels per child
  int count = floatBitsToInt(texelFetch(bvhNodeTexels, base + 1).w);
  for (int k = 0; k < kWidth; ++k) {
    if (k >= count) break;
    BvhNode c = BvhNode(texelFetch(bvhNodeTexels, base + 2 * k),
                        texelFetch(bvhNodeTexels, base + 2 * k + 1));
    vec2 iv = slabFast(c.loFirst.xyz, c.hiCount.xyz);
    if (worthVisiting(iv, from, len)) queuePush(max(iv.x, from), floatBitsToInt(c.loFirst.w));
  }
}

// The nearest box with something at or after `from` by a depth-first search that keeps only
// what can beat the best found: exact in bounded memory (BVH_STACK covers the tree's depth),
// for the rare ray whose queue keeps overflowing at one place.
bool nearestBoxFrom(float from, float len, out vec2 box, inout int visits) {
  int stack[BVH_STACK];
  int sp = 0;
  stack[sp++] = 0;
  float best = len;
  bool found = false;
  while (sp > 0) {
    if (!takeStep()) return false;
    int code = stack[--sp];
    ++visits;
    int base = code * kWidth;
    int count = floatBitsToInt(bvhNodes[base].hiCount.w);
    for (int k = 0; k < count; ++k) {
      BvhNode c = bvhNodes[base + k];
      vec2 iv = slabFast(c.loFirst.xyz, c.hiCount.xyz);
      if (!worthVisiting(iv, from, best)) continue;
      int child = floatBitsToInt(c.loFirst.w);
      if (child < 0) {
        best = max(iv.x, from);
        box = vec2(best, iv.y);
        found = true;
      } else if (sp < BVH_STACK) {
        stack[sp++] = child;
      }
    }
  }
  return found;
}

// The next box the ray enters at or after s (within the segment, length len): its enter (at
// least s) and leave distances. False when no box is left.
bool nextBox(float s, float len, out vec2 box, inout int visits) {
  float from = s;
  while (true) {
    if (!takeStep()) return false;
    if (qEnter[0].x == kFar || qEnter[0].x > droppedFrom) {
      if (droppedFrom == kFar) return false;
      // What is left may lie behind a dropped entry. Every box entered before droppedFrom had
      // its ancestors queued and opened (none was dropped), and none was found in this call, so
      // the next box starts at droppedFrom or later: descend again from the root from there.
      if (droppedFrom > from) {
        from = droppedFrom;
        queueReset(from, 0);
      } else {
        // No progress (the queue overflows at one distance): search exactly, then start afresh.
        queueReset(from, 0);
        return nearestBoxFrom(from, len, box, visits);
      }
    }
    int code = qCode[0].x;
    float enter = qEnter[0].x;
    queuePop();
    if (code < 0) {
      // Its leave, from its bounds (the queue keeps entries only, one vector less to move).
      int b = 2 * ~code;
      box = vec2(max(enter, s), slabFast(bvhBoxes[b].xyz, bvhBoxes[b + 1].xyz).y);
      if (box.y > s) return true;
      continue;
    }
    ++visits;
    openNode(code, from, len);
  }
  return false;
}
#else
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
  int stack[BVH_STACK];
  int sp = 0;
  int node = 0;
  if (!worthVisiting(slab(g0, gd, bvhNodes[0].loFirst.xyz, bvhNodes[0].hiCount.xyz), s, best)) {
    return 0;
  }
  while (true) {
    if (!takeStep()) return 0;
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
        if (sp < BVH_STACK) stack[sp++] = aFirst ? first + 1 : first;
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
#endif

// The sample indices [j, to) whose positions lie in [box.x, box.y) (j advanced to the first),
// plus, pre-integrated, the one after (see marchBox).
void boxSamples(RaySegment seg, vec2 box, inout int j, out int to) {
  j = max(j, int(ceil((box.x - seg.s0) / seg.dt)));
  to = max(min(int(ceil((box.y - seg.s0) / seg.dt)), seg.samples), j);
#ifdef PREINTEGRATED
  to = min(to + 1, seg.samples);
#endif
}

// Marches the samples whose position lies in [box.x, box.y), by the same expression at both
// ends, so that boxes sharing a face split the samples between them exactly (those of this
// rank's piece, from seg.first on). True when the ray terminated.
bool marchBox(inout RayState st, RaySegment seg, vec2 box, inout int j, inout int samplesTaken) {
  j = max(j, int(floor((box.x - seg.s0) / seg.dt)));
  while (j < seg.samples && seg.s0 + float(j) * seg.dt < box.x) ++j;
#ifdef VISIBLE_WINDOWS
  // The box's samples [j, to) in windows of 32 (takeWindow, lib/raycasting.glsl); `to` by the
  // same expression as the loop below.
  int to = clamp(int(ceil((box.y - seg.s0) / seg.dt)), j, seg.samples);
  while (to > j && seg.s0 + float(to - 1) * seg.dt >= box.y) --to;
  while (to < seg.samples && seg.s0 + float(to) * seg.dt < box.y) ++to;
  if (takeRun(st, seg, max(j, seg.first), to, samplesTaken)) return true;
  j = to;
#else
  for (; j < seg.samples; ++j) {
    if (seg.s0 + float(j) * seg.dt >= box.y) break;
    if (j < seg.first) continue;
    ++samplesTaken;
    if (integrateSample(st, seg, j)) return true;
  }
#endif
#ifdef PREINTEGRATED
  // Pre-integrated, the stretch from the last sample here into skipped space belongs to the
  // next sample (whatever its brick), so it is taken now: what stays skipped is only stretches
  // that lie wholly in inactive bricks, which are transparent (docs/accuracy.md).
  if (j < seg.samples) {
    bool done = false;
    if (j >= seg.first) {
      ++samplesTaken;
      done = integrateSample(st, seg, j);
    }
    ++j;
    return done;
  }
#endif
  return false;
}

void main() {
  ivec2 px = rayPixel();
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
    // The next sample index: every index is taken at most once, in order. It counts from 0 even
    // in a piece, which takes only those from seg.first on: the sample after a box is the next
    // one not yet taken, so j must follow the one-process walk (docs/distributed.md).
    int j = 0;
    bool done = false;
    float activeEnd = -1.0;  // where the last box entered ends
#if defined(BVH_GRID)
    // Walk and sample in one loop, a step per iteration (so lanes that find their box early do
    // not wait in a search loop for the others); the exit stretch is integrated there too.
    WalkCounts counts = WalkCounts(0, 0, 0, -1.0);
#ifdef CLIPPED_MARCH
    done = clippedMarch(st, seg, g0, gd, cellGridDims, bvhMaxSteps, counts);
#else
    done = walkAndSample(st, seg, g0, gd, cellGridDims, bvhMaxSteps, counts);
#endif
    visits = counts.steps;
    boxesEntered = counts.marched;
    samplesTaken = counts.samplesTaken;
#elif !defined(BVH_RESTART)
    rayInvDir = 1.0 / mix(gd, vec3(1e-30), equal(gd, vec3(0.0)));
    rayOriginScaled = g0 * rayInvDir;
    queueReset(0.0, 0);
    vec2 box;
    int pendingFrom = 0, pendingTo = 0;
    bool traversed = false;
    while (!done && (pendingFrom < pendingTo || !traversed)) {
      int w = -1;
      uint mask = 0u;
      bool full = false;
      if (pendingFrom < pendingTo) {
        w = pendingFrom;
        addStretch(pendingFrom, pendingTo, w, mask, pendingFrom, pendingTo, full);
      }
      // The walk gathers the boxes' samples into a window of 32 (lib/raycasting.glsl), then the
      // ray takes them, in turns: boxes of a few samples each share windows.
      while (!full && !traversed) {
        if (!((j < seg.samples || kToTheExit) && boxesEntered < bvhBoxCount &&
              nextBox(s, seg.len, box, visits))) {
          traversed = true;
          break;
        }
        ++boxesEntered;
        activeEnd = max(activeEnd, box.y);
        int to;
        boxSamples(seg, box, j, to);
        int from = max(j, seg.first);
        j = to;
        if (from < to) {
          if (w < 0) w = from;
          addStretch(from, to, w, mask, pendingFrom, pendingTo, full);
        }
        s = box.y;
      }
      done = takeWindow(st, seg, w, mask, samplesTaken);
    }
#else
    vec2 batch[kBatch];
    while (!done && (j < seg.samples || kToTheExit) && boxesEntered < bvhBoxCount) {
      int count = nextBoxes(g0, gd, s, seg.len, batch, visits);
      if (count == 0) break;
      for (int k = 0; k < count && !done; ++k) {
        ++boxesEntered;
        activeEnd = max(activeEnd, batch[k].y);
        done = marchBox(st, seg, batch[k], j, samplesTaken);
        s = batch[k].y;
      }
      // A batch that did not fill holds every box left along the segment: no need to look again.
      if (count < kBatch) break;
    }
#endif
#ifndef BVH_GRID
    // Out of steps: the rest of the segment as one box (its inactive bricks are transparent).
    if (!done && outOfSteps) {
      ++boxesEntered;
      activeEnd = seg.len;
      done = marchBox(st, seg, vec2(s, seg.len), j, samplesTaken);
    }
#ifdef PREINTEGRATED
    // The stretch after the last sample, as in the octree caster.
    float sLast = lastSampleOffset(seg);
    bool lastTaken = seg.samples > 0 && st.lastIndex == seg.samples - 1;
    if (!done && seg.ownsExit && (lastTaken || activeEnd > sLast)) integrateExit(st, seg);
#endif
#endif  // !BVH_GRID
  }
#ifdef TRAVERSAL_STATISTICS
  imageStore(statisticsImage, px,
             vec4(float(boxesEntered), float(visits), float(samplesTaken), 1.0));
#endif
  storePixel(px, st.acc);
}
