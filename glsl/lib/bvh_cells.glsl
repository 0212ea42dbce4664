// The BVH ray caster's grid traversal (voxflow::bvh::boxCellCodes): one code per cell of the
// brick grid, x fastest. A cell in a box holds kInBox and the box's extent around the cell (five
// bits for each face: cells below the cell on x, y, z, then above); a cell outside every box the
// level of the largest octree node around it that meets no box (bits 0-4) and the radius r of
// the empty cube of cells [cell - r, cell + r] around it (from bit 5). The walk crosses
// whichever of the two the ray leaves later: the node where the cell lies deep inside it, the
// cube where the cell lies near the node's far faces. The walk (lib/grid_walk.glsl) then
// crosses a box or an empty node per step, one fetch each, and finds the boxes the ray crosses
// in order with no tree. Shared with the walk's test probe (glsl/tests/grid_walk_probe.comp).
layout(binding = TEX_BVH_NODES) uniform usamplerBuffer bvhCellCodes;
uniform ivec3 cellGridDims;
const uint kInBox = 0x80000000u;

// The region the walk crosses from `cell`: its box (marched), or the empty node its code names.
void walkRegion(ivec3 cell, out ivec3 lo, out ivec3 hi, out bool marched) {
  uint code =
      texelFetch(bvhCellCodes, (cell.z * cellGridDims.y + cell.y) * cellGridDims.x + cell.x).r;
  marched = code >= kInBox;
  if (marched) {
    // One fetch a step, boxes too: their bounds are in the code (voxflow::bvh::boxCellCode).
    lo = cell - ivec3(uvec3(code, code >> 5, code >> 10) & 31u);
    hi = cell + 1 + ivec3(uvec3(code >> 15, code >> 20, code >> 25) & 31u);
  } else {
    int level = int(code & 31u);
    lo = (cell >> level) << level;
    hi = lo + (1 << level);
    int r = int(code >> 5);
    ivec3 cubeLo = max(cell - r, ivec3(0)), cubeHi = min(cell + r + 1, cellGridDims);
    // The exits along the ray's direction (lib/grid_walk.glsl's walk state): the later one wins.
    vec3 nodeFar = (vec3(mix(lo, hi, walkPositive)) - walkOrigin) * walkInvDir;
    vec3 cubeFar = (vec3(mix(cubeLo, cubeHi, walkPositive)) - walkOrigin) * walkInvDir;
    nodeFar = mix(vec3(3.0e38), nodeFar, walkMoving);
    cubeFar = mix(vec3(3.0e38), cubeFar, walkMoving);
    if (min(min(cubeFar.x, cubeFar.y), cubeFar.z) > min(min(nodeFar.x, nodeFar.y), nodeFar.z)) {
      lo = cubeLo;
      hi = cubeHi;
    }
  }
}
