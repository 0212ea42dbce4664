// The BVH ray caster's grid traversal (voxflow::bvh::boxCellCodes): one code per cell of the
// brick grid, x fastest. A cell in box k holds kInBox | k; a cell outside every box the level of
// the largest octree node around it that meets no box. The walk (lib/grid_walk.glsl) then
// crosses a box or an empty node per step, one fetch each, and finds the boxes the ray crosses
// in order with no tree. Shared with the walk's test probe (glsl/tests/grid_walk_probe.comp).
layout(binding = TEX_BVH_NODES) uniform usamplerBuffer bvhCellCodes;
// The boxes, (lo, hi) per box as in the caster's box buffer, read by texelFetch (faster than
// per-lane storage loads on llvmpipe).
layout(binding = TEX_BVH_BOXES) uniform samplerBuffer bvhBoxTexels;
uniform ivec3 cellGridDims;
const uint kInBox = 0x80000000u;

// The region the walk crosses from `cell`: its box (marched), or the empty node its code names.
void walkRegion(ivec3 cell, out ivec3 lo, out ivec3 hi, out bool marched) {
  uint code =
      texelFetch(bvhCellCodes, (cell.z * cellGridDims.y + cell.y) * cellGridDims.x + cell.x).r;
  marched = code >= kInBox;
  if (marched) {
    int b = 2 * int(code & ~kInBox);
    lo = ivec3(texelFetch(bvhBoxTexels, b).xyz);
    hi = ivec3(texelFetch(bvhBoxTexels, b + 1).xyz);
  } else {
    int level = int(code);
    lo = (cell >> level) << level;
    hi = lo + (1 << level);
  }
}
