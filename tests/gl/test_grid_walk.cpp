// The ESS casters' walk over the brick grid (glsl/lib/grid_walk.glsl), on the BVH's cell codes
// (voxflow::bvh::boxCellCodes, glsl/lib/bvh_cells.glsl), against an exact model in double: the
// walk must cross, in order and without gaps, only regions the ray is in, and every box the ray
// passes through. Rays are drawn to be hard: along planes, within a thousandth of a cell of
// them, through edges and corners, nearly parallel to an axis.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "gl/gl_test_util.hpp"
#include "voxflow/bvh/cell_codes.hpp"
#include "voxflow/bvh/clustering.hpp"
#include "voxflow/gl/bindings.hpp"
#include "voxflow/gl/objects.hpp"
#include "voxflow/gl/shader.hpp"

using namespace voxflow;
using namespace voxflow::test;

namespace {

constexpr int kMaxSteps = 160;

struct Ray {
  glm::vec3 origin;
  glm::vec3 dir;
  float len;
};

struct Step {
  float start, end;
  bool marched;
  glm::ivec3 lo, hi;
};

struct Walk {
  std::vector<Step> steps;
  float stoppedAt = 0.0f;
  bool inGrid = false;
};

std::vector<Walk> probe(glm::ivec3 dims, const std::vector<std::uint32_t>& codes,
                        const std::vector<Ray>& rays) {
  gl::ShaderCache cache;
  auto program = cache.compute("tests/grid_walk_probe.comp");
  auto codeBuffer =
      std::make_shared<gl::Buffer>(codes.size() * sizeof(std::uint32_t), codes.data());
  gl::BufferTexture codeTexels(codeBuffer, GL_R32UI);
  codeTexels.bind(gl::binding::TEX_BVH_NODES);
  std::vector<glm::vec4> in;
  for (const Ray& r : rays) {
    in.emplace_back(r.origin, r.len);
    in.emplace_back(r.dir, 0.0f);
  }
  const std::size_t perRay = 1 + 3 * kMaxSteps;
  gl::Buffer inBuffer(in.size() * sizeof(glm::vec4), in.data());
  gl::Buffer outBuffer(rays.size() * perRay * sizeof(glm::vec4));
  inBuffer.bindBase(GL_SHADER_STORAGE_BUFFER, gl::binding::SSBO_PROBE_POSITIONS);
  outBuffer.bindBase(GL_SHADER_STORAGE_BUFFER, gl::binding::SSBO_PROBE_VALUES);
  program->set("cellGridDims", dims);
  program->set("count", static_cast<int>(rays.size()));
  program->set("maxSteps", kMaxSteps);
  program->dispatchCovering({static_cast<int>(rays.size()), 1, 1}, {64, 1, 1});
  glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
  std::vector<glm::vec4> out(rays.size() * perRay);
  outBuffer.download(0, out.size() * sizeof(glm::vec4), out.data());
  std::vector<Walk> walks(rays.size());
  for (std::size_t i = 0; i < rays.size(); ++i) {
    const glm::vec4* o = &out[i * perRay];
    Walk& w = walks[i];
    const int n = static_cast<int>(o[0].x);
    w.stoppedAt = o[0].y;
    w.inGrid = o[0].z != 0.0f;
    for (int k = 0; k < n; ++k) {
      const glm::vec4 a = o[1 + 3 * k], lo = o[2 + 3 * k], hi = o[3 + 3 * k];
      w.steps.push_back(
          {a.x, a.y, a.z != 0.0f, glm::ivec3(glm::vec3(lo)), glm::ivec3(glm::vec3(hi))});
    }
  }
  return walks;
}

glm::dvec3 at(const Ray& r, double s) {
  return glm::dvec3(r.origin) + s * glm::dvec3(r.dir);
}

// Where the ray is inside [lo, hi] (an empty interval when it misses), in double.
glm::dvec2 slab(const Ray& r, glm::dvec3 lo, glm::dvec3 hi) {
  double enter = -1e300, leave = 1e300;
  for (int a = 0; a < 3; ++a) {
    const double o = r.origin[a], d = r.dir[a];
    if (d == 0.0) {
      if (o < lo[a] || o > hi[a]) return {1.0, 0.0};
      continue;
    }
    const double t1 = (lo[a] - o) / d, t2 = (hi[a] - o) / d;
    enter = std::max(enter, std::min(t1, t2));
    leave = std::min(leave, std::max(t1, t2));
  }
  return {enter, leave};
}

bool within(glm::dvec3 p, glm::dvec3 lo, glm::dvec3 hi, double tolerance) {
  return glm::all(glm::greaterThanEqual(p, lo - tolerance)) &&
         glm::all(glm::lessThanEqual(p, hi + tolerance));
}

// Active cells in a few random blobs, so that boxes of several cells and large empty nodes mix.
std::vector<std::uint8_t> blobCells(glm::ivec3 d, std::mt19937& rng) {
  std::vector<std::uint8_t> active(static_cast<std::size_t>(d.x) * d.y * d.z, 0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int b = 0; b < 5; ++b) {
    const glm::dvec3 c(u(rng) * d.x, u(rng) * d.y, u(rng) * d.z);
    const double radius = 1.0 + u(rng) * 3.0;
    for (int z = 0; z < d.z; ++z)
      for (int y = 0; y < d.y; ++y)
        for (int x = 0; x < d.x; ++x) {
          if (glm::length(glm::dvec3(x, y, z) + 0.5 - c) < radius || u(rng) < 0.03) {
            active[(static_cast<std::size_t>(z) * d.y + y) * d.x + x] = 1;
          }
        }
  }
  return active;
}

// Rays across the grid: random ones, and ones along planes, a little off them (from a
// thousandth of a cell down), through edges and corners, and nearly parallel to an axis.
std::vector<Ray> hardRays(glm::ivec3 d, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Ray> rays;
  const glm::dvec3 size(d);
  auto add = [&](glm::dvec3 origin, glm::dvec3 dir) {
    // From its entry into the grid to its exit (or a random point before it).
    Ray probeRay{glm::vec3(origin), glm::vec3(dir), 0.0f};
    const glm::dvec2 iv = slab(probeRay, glm::dvec3(0.0), size);
    if (!(iv.y > std::max(iv.x, 0.0))) return;
    const glm::dvec3 entry = origin + std::max(iv.x, 0.0) * dir;
    const double len = iv.y - std::max(iv.x, 0.0);
    const bool shorter = u(rng) < 0.2;
    rays.push_back(
        {glm::vec3(entry), glm::vec3(dir), static_cast<float>(shorter ? len * u(rng) : len)});
  };
  const double offsets[] = {0.0, 1e-3, 6e-4, 3e-4, 1e-4, -1e-4, -3e-4, -6e-4, -1e-3};
  const double small[] = {0.0, 1e-6, 1e-4, 1e-3, 1e-2};
  for (int i = 0; i < 3000; ++i) {
    glm::dvec3 dir(u(rng) * 2 - 1, u(rng) * 2 - 1, u(rng) * 2 - 1);
    glm::dvec3 origin(u(rng) * d.x, u(rng) * d.y, u(rng) * d.z);
    const int kind = i % 4;
    if (kind >= 1) {
      // Near planes: one or two coordinates at (or just off) an integer, their direction
      // components small (so the ray runs close to the planes for a long way).
      const int axes = kind == 3 ? 2 : 1;
      const int first = static_cast<int>(u(rng) * 3) % 3;
      for (int k = 0; k < axes; ++k) {
        const int a = (first + k) % 3;
        origin[a] = std::floor(u(rng) * (d[a] + 1)) + offsets[static_cast<int>(u(rng) * 9) % 9];
        if (kind != 2) dir[a] = small[static_cast<int>(u(rng) * 5) % 5] * (u(rng) < 0.5 ? -1 : 1);
      }
    }
    if (i % 50 == 0) {
      // Through a lattice point, along a diagonal of a face or of the cube.
      origin = glm::floor(origin);
      dir = glm::dvec3(1.0, u(rng) < 0.5 ? 1.0 : -1.0, i % 100 == 0 ? 1.0 : 0.0);
    }
    if (glm::length(dir) < 1e-3) dir.x = 1.0;
    // From outside the grid along the ray, so it enters through a face.
    add(origin - 3.0 * glm::length(size) * glm::normalize(dir), glm::normalize(dir) * 0.7);
  }
  return rays;
}

}  // namespace

class GridWalkTest : public BothBackends {};

TEST_P(GridWalkTest, CrossesOnlyRegionsTheRayIsInAndEveryBoxItPassesThrough) {
  auto ctx = gl::Context::create(GetParam());
  std::mt19937 rng(23);
  // Far below the old lookup's thousandth of a cell ahead, far above float rounding here.
  constexpr double kTolerance = 5e-5;
  std::size_t checkedRays = 0, boxesCrossed = 0, nearPlanes = 0;
  std::size_t piecesCut = 0;
  for (const glm::ivec3 d : {glm::ivec3(13, 9, 11), glm::ivec3(16, 16, 16), glm::ivec3(7, 20, 5),
                             glm::ivec3(75, 7, 5)}) {
    auto active = blobCells(d, rng);
    if (d.x > bvh::kMaxBoxSide) {
      // A slab along the whole long axis: its boxes are longer than a cell code holds, so they
      // are cut, and the walk crosses from piece to piece.
      for (int z = 1; z < 3; ++z)
        for (int y = 2; y < 5; ++y)
          for (int x = 0; x < d.x; ++x)
            active[(static_cast<std::size_t>(z) * d.y + y) * d.x + x] = 1;
    }
    const auto runs = bvh::clusterRuns(d, active);
    const auto boxes = bvh::splitBoxes(runs);
    piecesCut += boxes.size() - runs.size();
    const auto codes = bvh::boxCellCodes(d, boxes);
    const auto rays = hardRays(d, rng);
    const auto walks = probe(d, codes, rays);
    for (std::size_t i = 0; i < rays.size(); ++i) {
      const Ray& r = rays[i];
      const Walk& w = walks[i];
      SCOPED_TRACE("ray " + std::to_string(i) + " in a grid of " + std::to_string(d.x) + "x" +
                   std::to_string(d.y) + "x" + std::to_string(d.z));
      ASSERT_LT(w.steps.size(), static_cast<std::size_t>(kMaxSteps));
      // Every step advances a cell on some axis: at most one step per plane crossed.
      EXPECT_LE(static_cast<int>(w.steps.size()), d.x + d.y + d.z + 3);
      float expectStart = 0.0f;
      std::vector<bool> taken(boxes.size(), false);
      for (const Step& s : w.steps) {
        ASSERT_EQ(s.start, expectStart) << "a gap or overlap between steps";
        ASSERT_GE(s.end, s.start);
        expectStart = s.end;
        // A marched region is one of the boxes (an empty one is an aligned node or a cube:
        // that it skips no box is checked below).
        if (s.marched) {
          const auto it = std::find(boxes.begin(), boxes.end(), bvh::CellBox{s.lo, s.hi});
          ASSERT_NE(it, boxes.end()) << "a marched region that is no box";
          taken[static_cast<std::size_t>(it - boxes.begin())] = true;
        }
        // The ray is in the region over the whole step (a segment is in a box when its ends
        // are).
        const glm::dvec3 lo(s.lo), hi(s.hi);
        ASSERT_TRUE(within(at(r, s.start), lo, hi, kTolerance) &&
                    within(at(r, s.end), lo, hi, kTolerance))
            << "the step [" << s.start << ", " << s.end << ") crosses a region the ray is not in: ["
            << s.lo.x << "," << s.lo.y << "," << s.lo.z << ")-(" << s.hi.x << "," << s.hi.y << ","
            << s.hi.z << ")";
      }
      // The walk ends at the segment's end or where the ray leaves the grid.
      if (w.inGrid) {
        EXPECT_GE(w.stoppedAt, r.len);
      } else {
        EXPECT_FALSE(
            within(at(r, w.stoppedAt), glm::dvec3(kTolerance), glm::dvec3(d) - kTolerance, 0.0));
      }
      // Every box the ray passes through (more than the tolerance inside it) is crossed.
      for (std::size_t b = 0; b < boxes.size(); ++b) {
        const glm::dvec2 iv =
            slab(r, glm::dvec3(boxes[b].lo) + kTolerance, glm::dvec3(boxes[b].hi) - kTolerance);
        if (std::max(iv.x, 0.0) < std::min(iv.y, static_cast<double>(r.len))) {
          ++boxesCrossed;
          EXPECT_TRUE(taken[b]) << "box " << b << " passed through at [" << iv.x << ", " << iv.y
                                << ") was not crossed";
        }
      }
      for (int a = 0; a < 3; ++a) {
        const double o = r.origin[a];
        if (std::abs(r.dir[a]) < 2e-3 && std::abs(o - std::round(o)) < 2e-3) ++nearPlanes;
      }
      ++checkedRays;
    }
  }
  // The test means something only with many boxes crossed and many rays along planes.
  EXPECT_GT(boxesCrossed, checkedRays);
  EXPECT_GT(nearPlanes, checkedRays / 4);
  EXPECT_GE(piecesCut, 2u);
  std::cout << checkedRays << " rays, " << boxesCrossed << " box crossings, " << nearPlanes
            << " rays along or near a plane\n";
}

VOXFLOW_INSTANTIATE_BACKENDS(GridWalkTest);
