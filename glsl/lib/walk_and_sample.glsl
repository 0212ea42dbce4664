// Walking and sampling the ESS casters' regions (the octree's nodes, the BVH's boxes and empty
// nodes): the walk of lib/grid_walk.glsl, with the marched regions' samples taken in windows.
// Include after lib/raycasting.glsl; the including shader defines walkRegion().
#include "lib/grid_walk.glsl"

// The caster's regions: the region of cells [lo, hi) around `cell` that the ray crosses whole,
// and whether its samples are taken (marched) or skipped. Defined by the including shader.
void walkRegion(ivec3 cell, out ivec3 lo, out ivec3 hi, out bool marched);

// What walkAndSample reports of a ray.
struct WalkCounts {
  int steps;         // regions visited
  int marched;       // regions marched
  int samplesTaken;  // up to the last one integrated
  float activeEnd;   // where the last marched region ends along the segment (-1: none)
};

// Walks the segment from its start (lib/raycasting.glsl's RaySegment; g(s) = g0 + s * gd in
// cell coordinates) region by region and takes the samples of the marched ones with the global
// sample phase, so the samples are brute force's own minus those in skipped regions. Walk and
// sampling alternate a window of 32 sample indices at a time (takeWindow): the walk gathers the
// marched stretches' indices until the window is full, then every lane samples at once. A ray
// that has visited maxSteps regions marches the rest of its segment (never wrong, only slower:
// the budget of the driver's loop limit). True once the ray terminated.
bool walkAndSample(inout RayState st, RaySegment seg, vec3 g0, vec3 gd, ivec3 dims, int maxSteps,
                   inout WalkCounts counts) {
  walkStart(g0, gd, dims, 0.0);
  float s = 0.0;
  int jNext = seg.first;  // the first sample index not yet in a window: each taken at most once
  // An active stretch of sample indices [from, to) that did not fit the last window.
  int pendingFrom = 0, pendingTo = 0;
  bool traversed = false;  // the walk has reached the exit
  bool done = false;
  while (!done && (pendingFrom < pendingTo || !traversed)) {
    int w = -1;  // the window's first index
    uint mask = 0u;
    bool full = false;
    if (pendingFrom < pendingTo) {
      w = pendingFrom;
      addStretch(pendingFrom, pendingTo, w, mask, pendingFrom, pendingTo, full);
    }
    while (!full && !traversed) {
      if (!(s < seg.len && walkInGrid() && (jNext < seg.samples || kToTheExit))) {
        traversed = true;
        break;
      }
      ivec3 lo, hi;
      bool marched;
      walkRegion(walkCell, lo, hi, marched);
      float sx = walkLeave(lo, hi, s);
      if (++counts.steps > maxSteps) {
        sx = seg.len;
        marched = true;
        traversed = true;
      }
      if (marched) {
        ++counts.marched;
        counts.activeEnd = max(counts.activeEnd, sx);
        // The samples in [s, sx) on the global phase.
        int from = max(jNext, int(ceil((s - seg.s0) / seg.dt)));
        int to = min(int(ceil((sx - seg.s0) / seg.dt)), seg.samples);
#ifdef PREINTEGRATED
        // Pre-integrated, the stretch from the last sample here into skipped space belongs to
        // the next sample (whatever its region), so it is taken too: what stays skipped is only
        // stretches that lie wholly in skipped regions, which are transparent (docs/accuracy.md).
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
    done = takeWindow(st, seg, w, mask, counts.samplesTaken);
  }
#ifdef PREINTEGRATED
  // The stretch after the last sample: brute force integrates it; it matters only if it was
  // sampled up to (the last sample taken) or a marched region lies on it.
  float sLast = lastSampleOffset(seg);
  bool lastTaken = seg.samples > 0 && st.lastIndex == seg.samples - 1;
  if (!done && seg.ownsExit && (lastTaken || counts.activeEnd > sLast)) {
    done = integrateExit(st, seg);
  }
#endif
  return done;
}

#ifdef CLIPPED_MARCH
// Where along the ray g(s) = o + s * d (s in [0, len)) the first marched region begins: len when
// every region on the way is skipped. A ray that has used its steps stops the search there:
// marching from an earlier point is never wrong, only slower.
float walkToFirstMarched(vec3 o, vec3 d, ivec3 dims, float len, int maxSteps, inout int steps) {
  walkStart(o, d, dims, 0.0);
  float s = 0.0;
  while (s < len && walkInGrid()) {
    if (steps >= maxSteps) return s;
    ++steps;
    ivec3 lo, hi;
    bool marched;
    walkRegion(walkCell, lo, hi, marched);
    if (marched) return s;
    s = walkLeave(lo, hi, s);
  }
  return len;
}

// Dense volumes (marchAboveOccupancy, point samples): every sample between the first marched
// region and the last, found by walking in from both ends of the segment. The samples left out
// lie in skipped regions, so the image is brute force's. True once the ray terminated.
bool clippedMarch(inout RayState st, RaySegment seg, vec3 g0, vec3 gd, ivec3 dims, int maxSteps,
                  inout WalkCounts counts) {
  float sFront = walkToFirstMarched(g0, gd, dims, seg.len, maxSteps, counts.steps);
  float sBack = sFront;
  if (sFront < seg.len) {
    sBack = seg.len - walkToFirstMarched(g0 + seg.len * gd, -gd, dims, seg.len - sFront,
                                         maxSteps, counts.steps);
  }
  int from = max(int(ceil((sFront - seg.s0) / seg.dt)), seg.first);
  int to = min(int(ceil((sBack - seg.s0) / seg.dt)), seg.samples);
  if (from < to) counts.marched = 1;
  return takeRun(st, seg, from, to, counts.samplesTaken);
}
#endif
