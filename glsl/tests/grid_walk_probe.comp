#version 450 core
// Test probe (tests/gl/test_grid_walk.cpp): walks rays through the BVH's cell codes with the ESS
// casters' walk (lib/grid_walk.glsl, lib/bvh_cells.glsl) and records every step: where it
// starts and ends along the ray and the region it crosses, so the test can check the walk
// against an exact model in double.
layout(local_size_x = 64) in;

#include "lib/grid_walk.glsl"
#include "lib/bvh_cells.glsl"

uniform int count;
uniform int maxSteps;
// Per ray: (origin, length), (direction, 0), in cell coordinates.
layout(std430, binding = SSBO_PROBE_POSITIONS) readonly buffer Rays { vec4 rays[]; };
// Per ray, 1 + 3 * maxSteps entries: (steps, where the walk stopped, whether it is still in the
// grid, 0), then per step (start, end, marched, 0), (lo, 0), (hi, 0).
layout(std430, binding = SSBO_PROBE_VALUES) writeonly buffer Steps { vec4 steps[]; };

void main() {
  int i = int(gl_GlobalInvocationID.x);
  if (i >= count) return;
  vec3 origin = rays[2 * i].xyz;
  float len = rays[2 * i].w;
  vec3 dir = rays[2 * i + 1].xyz;
  int base = i * (1 + 3 * maxSteps);
  walkStart(origin, dir, cellGridDims, 0.0);
  float s = 0.0;
  int n = 0;
  while (s < len && walkInGrid() && n < maxSteps) {
    ivec3 lo, hi;
    bool marched;
    walkRegion(walkCell, lo, hi, marched);
    float sx = walkLeave(lo, hi, s);
    steps[base + 1 + 3 * n] = vec4(s, sx, marched ? 1.0 : 0.0, 0.0);
    steps[base + 2 + 3 * n] = vec4(vec3(lo), 0.0);
    steps[base + 3 + 3 * n] = vec4(vec3(hi), 0.0);
    s = sx;
    ++n;
  }
  steps[base] = vec4(float(n), s, walkInGrid() ? 1.0 : 0.0, 0.0);
}
