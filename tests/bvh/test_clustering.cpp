// Region clustering covers exactly the active cells, without overlap, by both methods.
#include <gtest/gtest.h>

#include <random>

#include "voxflow/bvh/clustering.hpp"
#include "voxflow/core/error.hpp"

using namespace voxflow;
using namespace voxflow::bvh;

namespace {

std::size_t cellIndex(glm::ivec3 d, int x, int y, int z) {
  return (static_cast<std::size_t>(z) * d.y + y) * d.x + x;
}

// Empty when `boxes` cover exactly the active cells once each; else what is wrong.
std::string checkExactCover(glm::ivec3 d, const std::vector<std::uint8_t>& active,
                            const std::vector<CellBox>& boxes) {
  std::vector<int> covered(active.size(), 0);
  for (const CellBox& b : boxes) {
    if (glm::any(glm::lessThan(b.lo, glm::ivec3(0))) || glm::any(glm::greaterThan(b.hi, d)) ||
        glm::any(glm::lessThanEqual(b.hi, b.lo))) {
      return "a box outside the grid or empty";
    }
    for (int z = b.lo.z; z < b.hi.z; ++z)
      for (int y = b.lo.y; y < b.hi.y; ++y)
        for (int x = b.lo.x; x < b.hi.x; ++x) {
          const std::size_t i = cellIndex(d, x, y, z);
          if (!active[i]) return "an inactive cell covered";
          if (++covered[i] > 1) return "a cell covered twice (overlap)";
        }
  }
  for (std::size_t i = 0; i < active.size(); ++i) {
    if (active[i] && !covered[i]) return "an active cell not covered, index " + std::to_string(i);
  }
  return "";
}

// Random masks: blobs of active cells (clustered like real occupancy) plus noise.
std::vector<std::uint8_t> randomMask(std::mt19937& rng, glm::ivec3 d, double density) {
  std::vector<std::uint8_t> m(static_cast<std::size_t>(d.x) * d.y * d.z, 0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int blobs = 1 + static_cast<int>(u(rng) * 4);
  for (int b = 0; b < blobs; ++b) {
    const glm::dvec3 c(u(rng) * d.x, u(rng) * d.y, u(rng) * d.z);
    const double r = (0.2 + 0.5 * u(rng)) * std::min({d.x, d.y, d.z});
    for (int z = 0; z < d.z; ++z)
      for (int y = 0; y < d.y; ++y)
        for (int x = 0; x < d.x; ++x)
          if (glm::length(glm::dvec3(x, y, z) + 0.5 - c) < r) m[cellIndex(d, x, y, z)] = 1;
  }
  for (auto& a : m)
    if (u(rng) < density) a = static_cast<std::uint8_t>(!a);
  return m;
}

}  // namespace

TEST(Clustering, BothMethodsCoverRandomMasksExactly) {
  std::mt19937 rng(21);
  std::size_t runs = 0, cubes = 0, active = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const glm::ivec3 d(1 + static_cast<int>(rng() % 23), 1 + static_cast<int>(rng() % 17),
                       1 + static_cast<int>(rng() % 19));
    const auto mask = randomMask(rng, d, trial % 3 == 0 ? 0.0 : 0.05 * (trial % 4));
    ClusterStatistics sr, sc;
    const auto r = clusterRuns(d, mask, &sr);
    const auto c = clusterGreedyCubes(d, mask, &sc);
    ASSERT_EQ(checkExactCover(d, mask, r), "") << "runs, trial " << trial;
    ASSERT_EQ(checkExactCover(d, mask, c), "") << "greedy cubes, trial " << trial;
    EXPECT_EQ(sr.boxes, r.size());
    EXPECT_EQ(sr.activeCells, sc.activeCells);
    EXPECT_EQ(sr.cells, mask.size());
    runs += r.size();
    cubes += c.size();
    active += sr.activeCells;
  }
  // Boxes of any shape need fewer than cubes.
  EXPECT_LT(runs, cubes);
  std::cout << active << " active cells: " << cubes << " cubes (greedy), " << runs
            << " boxes (runs)\n";
}

TEST(Clustering, TheFarSlabsOfEachAxisAreCovered) {
  // The thesis's loop bounds skip the last window position on each axis; a grid whose active
  // cells are only the far slabs catches that.
  const glm::ivec3 d(9, 7, 5);
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<std::uint8_t> mask(static_cast<std::size_t>(d.x) * d.y * d.z, 0);
    for (int z = 0; z < d.z; ++z)
      for (int y = 0; y < d.y; ++y)
        for (int x = 0; x < d.x; ++x) {
          const glm::ivec3 p(x, y, z);
          if (p[axis] >= d[axis] - 2) mask[cellIndex(d, x, y, z)] = 1;
        }
    EXPECT_EQ(checkExactCover(d, mask, clusterGreedyCubes(d, mask)), "") << axis;
    const auto r = clusterRuns(d, mask);
    EXPECT_EQ(checkExactCover(d, mask, r), "") << axis;
    EXPECT_EQ(r.size(), 1u) << axis;  // one slab is one box
  }
  // All active: one box; the greedy method needs cubes, and its largest fits the shortest side.
  std::vector<std::uint8_t> all(static_cast<std::size_t>(d.x) * d.y * d.z, 1);
  EXPECT_EQ(clusterRuns(d, all).size(), 1u);
  const auto c = clusterGreedyCubes(d, all);
  EXPECT_EQ(checkExactCover(d, all, c), "");
  EXPECT_EQ(c.front().hi - c.front().lo, glm::ivec3(5));
  // Nothing active: no boxes.
  std::vector<std::uint8_t> none(all.size(), 0);
  EXPECT_TRUE(clusterRuns(d, none).empty());
  EXPECT_TRUE(clusterGreedyCubes(d, none).empty());
  EXPECT_EQ(boxPerCell(d, all).size(), all.size());
}

TEST(Clustering, RejectsAMaskOfTheWrongSize) {
  EXPECT_THROW(clusterRuns({4, 4, 4}, std::vector<std::uint8_t>(63, 1)), Error);
  EXPECT_THROW(clusterGreedyCubes({4, 4, 0}, {}), Error);
}
