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

// Where along the segment the ray leaves the box [lo, hi) of brick-grid space, from the ray's
// origin g0 and the reciprocal of its direction (per ray: no division per node).
float boxExit(vec3 g0, vec3 invGd, bvec3 moving, bvec3 positive, vec3 lo, vec3 hi) {
  vec3 t = (mix(lo, hi, positive) - g0) * invGd;
  t = mix(vec3(3.0e38), t, moving);  // axes the ray does not move along
  return min(min(t.x, t.y), t.z);
}

#ifdef CLIPPED_MARCH
// Where along the ray g(s) = o + s * d (s in [0, len)) the first node that is not skipped
// begins: len when every node on the way is inactive. A ray that runs out of visits, or a
// corner where the walk cannot advance, stops the search there: marching from an earlier point
// is never wrong, only slower.
float firstOccupied(vec3 o, vec3 d, float len, inout int visits) {
  vec3 ahead = sign(d) * 1.0e-3;
  bvec3 moving = notEqual(d, vec3(0.0)), positive = greaterThan(d, vec3(0.0));
  vec3 invD = 1.0 / mix(vec3(1.0), d, moving);
  ivec3 leafMax = leafGridDims - 1;
  float s = 0.0;
  while (s < len) {
    if (visits >= octreeMaxVisits) return s;
    ++visits;
    ivec3 leaf = clamp(ivec3(floor(o + s * d + ahead)), ivec3(0), leafMax);
    uint code = leafCode(leaf);
    if (code >= kMarched) return s;
    int level = int(code);
    ivec3 cell = leaf >> level;
    float sx = boxExit(o, invD, moving, positive, vec3(cell << level), vec3((cell + 1) << level));
    if (!(sx > s)) return s;
    s = sx;
  }
  return len;
}
#endif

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
#ifdef CLIPPED_MARCH
    // Dense volumes (marchAboveOccupancy): every sample between the first node that is not
    // skipped and the last one, found by walking in from both ends of the segment. The samples
    // left out lie in inactive bricks, so the image is brute force's.
    float sFront = firstOccupied(g0, gd, seg.len, visits);
    float sBack = sFront;
    if (sFront < seg.len) {
      sBack = seg.len - firstOccupied(g0 + seg.len * gd, -gd, seg.len - sFront, visits);
    }
    int from = max(int(ceil((sFront - seg.s0) / seg.dt)), seg.first);
    int to = min(int(ceil((sBack - seg.s0) / seg.dt)), seg.samples);
    if (from < to) leaves = 1;
    bool done = takeRun(st, seg, from, to, samplesTaken);
#else
    // Which node holds g(s) is decided a thousandth of a brick ahead along the ray, so a
    // position on a face belongs to the node being entered. Half a voxel of error is harmless:
    // a brick's bitmask covers the cells of its one-voxel apron.
    vec3 ahead = sign(gd) * 1.0e-3;
    bvec3 moving = notEqual(gd, vec3(0.0)), positive = greaterThan(gd, vec3(0.0));
    vec3 invGd = 1.0 / mix(vec3(1.0), gd, moving);
    ivec3 leafMax = leafGridDims - 1;
    float s = 0.0;
    int jNext = seg.first;  // the first sample index not yet in a window: each taken at most once
    // An active stretch of sample indices [from, to) that did not fit the last window.
    int pendingFrom = 0, pendingTo = 0;
    bool traversed = false;  // the walk has reached the exit
    bool done = false;
    float activeEnd = -1.0;  // where the last marched node along the ray ends
    // Walk and sample in turns, a window of samples at a time (lib/raycasting.glsl).
    while (!done && (pendingFrom < pendingTo || !traversed)) {
      int w = -1;  // the window's first index
      uint mask = 0u;
      bool full = false;
      if (pendingFrom < pendingTo) {
        w = pendingFrom;
        addStretch(pendingFrom, pendingTo, w, mask, pendingFrom, pendingTo, full);
      }
      while (!full && !traversed) {
        if (!(s < seg.len && (jNext < seg.samples || kToTheExit))) {
          traversed = true;
          break;
        }
        ++visits;
        ivec3 leaf = clamp(ivec3(floor(g0 + s * gd + ahead)), ivec3(0), leafMax);
        uint code = leafCode(leaf);
        bool occupied = code >= kMarched;
        int level = int(code & ~kMarched);
        ivec3 cell = leaf >> level;
        float sx = boxExit(g0, invGd, moving, positive, vec3(cell << level),
                           vec3((cell + 1) << level));
        // No progress (rounding at a corner, or the clamp at the far side), or a ray that has
        // used up its visits: march one step (or the rest) as brute force does. Never wrong,
        // only slower.
        if (visits > octreeMaxVisits) {
          sx = seg.len;
          occupied = true;
        } else if (!(sx > s)) {
          sx = s + seg.dt;
          occupied = true;
        }
        if (occupied) {
          ++leaves;
          activeEnd = max(activeEnd, sx);
          // The samples in [s, sx) on the global phase.
          int from = max(jNext, int(ceil((s - seg.s0) / seg.dt)));
          int to = min(int(ceil((sx - seg.s0) / seg.dt)), seg.samples);
#ifdef PREINTEGRATED
          // Pre-integrated, the stretch from the last sample here into skipped space belongs to
          // the next sample (whatever its brick), so it is taken too: what stays skipped is only
          // stretches that lie wholly in inactive bricks, which are transparent
          // (docs/accuracy.md).
          to = min(to + 1, seg.samples);
#endif
          if (from < to) {
            if (w < 0) w = from;
            addStretch(from, to, w, mask, pendingFrom, pendingTo, full);
            jNext = to;
          }
        }
        s = sx;
      }
      done = takeWindow(st, seg, w, mask, samplesTaken);
    }
#ifdef PREINTEGRATED
    // The stretch after the last sample: brute force integrates it; it matters only if it was
    // sampled up to (the last sample taken) or a marched node lies on it.
    float sLast = lastSampleOffset(seg);
    bool lastTaken = seg.samples > 0 && st.lastIndex == seg.samples - 1;
    if (!done && seg.ownsExit && (lastTaken || activeEnd > sLast)) integrateExit(st, seg);
#endif
#endif  // CLIPPED_MARCH
  }
#ifdef TRAVERSAL_STATISTICS
  imageStore(statisticsImage, px, vec4(float(visits), float(samplesTaken), float(leaves), 1.0));
#endif
  storePixel(px, st.acc);
}
