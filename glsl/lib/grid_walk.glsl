// A ray's walk over a grid of cells (the ESS brick grid) in regions: each step is in one cell,
// the caster names the region around it that the ray crosses whole (an octree node, a BVH box,
// the cell itself) and the walk leaves that region through its exit face into the neighbouring
// cell (docs/design-decisions.md, "Walking the brick grid").
//
// The next cell is found by the face the ray leaves through, not by looking up a point a little
// ahead: a point nudged by a fixed amount on every axis lands in a cell the ray enters only
// later when it runs close to a plane, and a step taken from there crosses a region the ray is
// not in. On the exit axes (several at an edge or corner, and any whose plane rounding put
// behind the ray) the walk steps over the face; on the others it keeps the ray's cell, inside
// the region and never back against the ray's direction. So every step advances one cell at
// least on some axis, and the walk ends within the grid's size in steps.
//
// g(s) = walkOrigin + s * walkDir in cell coordinates, s the distance along the segment.
vec3 walkOrigin, walkDir;
vec3 walkInvDir;  // 1 / walkDir on the axes the ray moves along
bvec3 walkMoving, walkPositive;
ivec3 walkCell;   // the cell the ray is in
ivec3 walkDims;   // the grid's size in cells

// Starts the walk at g(s), in the cell the ray enters there: a point on a plane belongs to the
// cell beyond it along the ray's direction (ceil - 1 on the axes the ray moves down), and the
// cell is clamped into the grid (an entry point on the far face belongs to the last cells).
void walkStart(vec3 origin, vec3 dir, ivec3 dims, float s) {
  walkOrigin = origin;
  walkDir = dir;
  walkMoving = notEqual(dir, vec3(0.0));
  walkPositive = greaterThan(dir, vec3(0.0));
  walkInvDir = 1.0 / mix(vec3(1.0), dir, walkMoving);
  walkDims = dims;
  vec3 g = origin + s * dir;
  ivec3 cell = mix(ivec3(ceil(g)) - 1, ivec3(floor(g)), bvec3(greaterThanEqual(dir, vec3(0.0))));
  walkCell = clamp(cell, ivec3(0), dims - 1);
}

// Whether the walk's cell is still in the grid.
bool walkInGrid() {
  return all(greaterThanEqual(walkCell, ivec3(0))) && all(lessThan(walkCell, walkDims));
}

// Leaves the region of cells [lo, hi), which holds walkCell, from distance s: returns where the
// ray leaves it (at least s) and moves walkCell into the cell beyond its exit face; `enter` is
// where the ray enters the region (its near planes, possibly before s).
float walkLeave(ivec3 lo, ivec3 hi, float s, out float enter) {
  vec3 tFar = (vec3(mix(lo, hi, walkPositive)) - walkOrigin) * walkInvDir;
  vec3 tNear = (vec3(mix(hi, lo, walkPositive)) - walkOrigin) * walkInvDir;
  tFar = mix(vec3(3.0e38), tFar, walkMoving);  // axes the ray does not move along
  tNear = mix(vec3(-3.0e38), tNear, walkMoving);
  enter = max(max(tNear.x, tNear.y), tNear.z);
  float exit = max(min(min(tFar.x, tFar.y), tFar.z), s);
  bvec3 crossed = lessThanEqual(tFar, vec3(exit));
  ivec3 at = clamp(ivec3(floor(walkOrigin + exit * walkDir)), lo, hi - 1);
  at = mix(min(at, walkCell), max(at, walkCell), walkPositive);
  at = mix(walkCell, at, walkMoving);
  walkCell = mix(at, mix(lo - 1, hi, walkPositive), crossed);
  return exit;
}
float walkLeave(ivec3 lo, ivec3 hi, float s) {
  float enter;
  return walkLeave(lo, hi, s, enter);
}

