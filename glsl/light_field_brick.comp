#version 450 core
// One pass of the brick-based light-field ray caster (thesis §5.3 step 5): each invocation ray
// casts one pixel of one job (a brick in one view it shows in), compositing behind what its
// sub-buffer pixel already holds; a work group takes 64 consecutive job pixels of the pass. The jobs of a pass never write the same sub-buffer pixel
// and every earlier brick a pixel sees was in an earlier pass (lightfield::planPasses). A sample
// belongs to the brick its position falls in (the same float arithmetic in every brick's pass), so
// the bricks partition each ray's samples exactly: brute force's samples, indices and positions,
// split by brick.
layout(local_size_x = 64) in;

#include "lib/raycasting.glsl"

// Per job (one view of one brick), three ivec4: (first pixel number, rect lo x, rect lo y, brick),
// (rect width, rect height, sub-buffer offset, sub-buffer width),
// (sub-buffer lo x, sub-buffer lo y, tile origin x, tile origin y).
layout(std430, binding = SSBO_LF_JOBS) readonly buffer Jobs { ivec4 jobs[]; };
layout(std430, binding = SSBO_LF_SUB_BUFFERS) buffer SubBuffers { vec4 subBufferPixels[]; };
// Per work group (chunk): the job of its first pixel. This pass: chunks
// [chunkOffset, + chunkCount), pixel numbers [pixelStart, pixelEnd).
layout(std430, binding = SSBO_LF_CHUNKS) readonly buffer Chunks { int chunks[]; };
// Per job pixel (numbered over all passes), a byte packed four to a word: its job's place after
// its chunk's first job (a chunk's 64 pixels span at most 64 jobs). One load finds a pixel's
// job; a search over the chunk's jobs had cost a fifth of a pass at many views.
layout(std430, binding = SSBO_LF_JOB_OFFSETS) readonly buffer JobOffsets { uint jobOffsets[]; };
uniform int chunkOffset;
uniform int chunkCount;
uniform int pixelStart;
uniform int pixelEnd;
ivec3 brick = ivec3(0);  // this invocation's brick (from its job)
uniform ivec3 gridDims;
uniform vec3 gridScale;  // texture coordinates to brick-grid coordinates
uniform int essBrickSize;
#ifdef PREINTEGRATED
// Active flag per brick, bit b % 32 of word b / 32: pre-integrated, a brick's pass also takes the
// sample after its last one when that sample's brick is inactive (no pass of its own takes it).
layout(std430, binding = SSBO_LF_ACTIVE_BRICKS) readonly buffer ActiveBricks { uint activeBits[]; };
#include "lib/grid_walk.glsl"
bool brickActive(ivec3 b) {
  int n = (b.z * gridDims.y + b.y) * gridDims.x + b.x;
  return ((activeBits[n >> 5] >> uint(n & 31)) & 1u) != 0u;
}

// True when this pass's brick is the first active brick the ray passes through on (a, b) of s.
// Every pass for a pixel walks the same cells with the same arithmetic (lib/grid_walk.glsl:
// cell to cell through exit faces), so exactly one of them takes a stretch that no sample's own
// pass covers (one that ends in an inactive brick, or the stretch to the exit).
bool firstActiveAlong(vec3 g0, vec3 gd, float a, float b) {
  walkStart(g0, gd, gridDims, a);
  float t = a;
  for (int step = 0; step < 24 && t < b && walkInGrid(); ++step) {
    if (brickActive(walkCell)) return walkCell == brick;
    t = walkLeave(walkCell, walkCell + 1, t);
  }
  return false;
}
#endif

// The ESS brick that holds sample j.
ivec3 sampleBrick(RaySegment seg, int j) {
  return clamp(ivec3(floor(samplePosition(seg, j) * gridScale)), ivec3(0), gridDims - 1);
}

void main() {
  int chunk = int(gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x);
  if (chunk >= chunkCount) return;
  int pixel = pixelStart + chunk * 64 + int(gl_LocalInvocationIndex);
  if (pixel >= pixelEnd) return;
  int job = chunks[chunkOffset + chunk] +
            int((jobOffsets[pixel >> 2] >> (8u * uint(pixel & 3))) & 0xffu);
  ivec4 a = jobs[3 * job], b = jobs[3 * job + 1], c = jobs[3 * job + 2];
  brick = ivec3(a.w % gridDims.x, (a.w / gridDims.x) % gridDims.y, a.w / (gridDims.x * gridDims.y));
#ifdef POOL_FIXED_BRICK
  // Every sample this job takes lies in its ESS brick, so in one pool brick.
  poolFixBrick(brick * essBrickSize / poolBrickSize);
#endif
  int inJob = pixel - a.x;
  ivec2 local = ivec2(inJob % b.x, inJob / b.x);
  ivec2 tilePixel = a.yz + local;
  RaySegment seg;
  if (!raySegment(c.zw + tilePixel, seg) || (seg.samples == 0 && !kToTheExit)) return;
  // The ray's stretch through the brick's box (a little wider, for rounding), in s.
  vec3 g0 = seg.start * gridScale;
  vec3 gd = seg.dirTex * gridScale;
  vec3 lo = vec3(brick) - 1.0e-3, hi = vec3(brick + 1) + 1.0e-3;
  float sa = 0.0, sb = seg.len;
  for (int k = 0; k < 3; ++k) {
    if (gd[k] == 0.0) {
      if (g0[k] < lo[k] || g0[k] > hi[k]) return;
    } else {
      float t0 = (lo[k] - g0[k]) / gd[k], t1 = (hi[k] - g0[k]) / gd[k];
      sa = max(sa, min(t0, t1));
      sb = min(sb, max(t0, t1));
    }
  }
  if (sb < sa) return;
  int j0 = max(0, int(floor((sa - seg.s0) / seg.dt)) - 1);
  int j1 = min(seg.samples - 1, int(ceil((sb - seg.s0) / seg.dt)) + 1);
  int at = b.z + (tilePixel.y - c.y) * b.w + (tilePixel.x - c.x);
  RayState st = startRay();
  st.acc = subBufferPixels[at];
  if (st.acc.a >= ertThreshold) return;  // early termination within the sub-buffer
  int lastOwned = -1;
  bool done = false;
#ifdef VISIBLE_WINDOWS
  // The samples this brick owns are one run of indices: along a line each coordinate's brick
  // index is monotone in j, so the indices where all three equal the brick's are an interval.
  // Found from both ends of [j0, j1], the run goes in filtering windows (lib/raycasting.glsl).
  while (j0 <= j1 && sampleBrick(seg, j0) != brick) ++j0;
  while (j1 >= j0 && sampleBrick(seg, j1) != brick) --j1;
  int taken = 0;
  done = takeRun(st, seg, j0, j1 + 1, taken);
#else
  for (int j = j0; j <= j1; ++j) {
    if (sampleBrick(seg, j) != brick) continue;
    lastOwned = j;
    if (integrateSample(st, seg, j)) {
      done = true;
      break;
    }
  }
#endif
#ifdef PREINTEGRATED
  // The sample after this brick (after its last own sample; with none, the first past the
  // middle of its stretch) stands for a stretch that passes through it: when that sample's brick
  // is inactive, no pass of its own takes it, and the first active brick along the stretch does.
  int t = lastOwned >= 0 ? lastOwned + 1
                         : max(0, int(ceil((0.5 * (sa + sb) - seg.s0) / seg.dt)));
  if (!done && t < seg.samples) {
    ivec3 owner = clamp(ivec3(floor(samplePosition(seg, t) * gridScale)), ivec3(0), gridDims - 1);
    float from = t == 0 ? 0.0 : seg.s0 + float(t - 1) * seg.dt;
    if (owner != brick && !brickActive(owner) &&
        firstActiveAlong(g0, gd, from, seg.s0 + float(t) * seg.dt)) {
      done = integrateSample(st, seg, t);
    }
  }
  // The stretch from the last sample to the exit, once per ray.
  if (!done && firstActiveAlong(g0, gd, max(lastSampleOffset(seg), 0.0), seg.len)) {
    integrateExit(st, seg);
  }
#endif
  subBufferPixels[at] = st.acc;
}
