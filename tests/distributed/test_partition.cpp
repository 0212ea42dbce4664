// The sort-last partition and compositing without a transport (docs/distributed.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "voxflow/distributed/compositing.hpp"
#include "voxflow/distributed/distributed_render.hpp"
#include "voxflow/distributed/partition.hpp"

namespace voxflow::distributed {
namespace {

int ownerOf(const KdPartition& p, glm::ivec3 b) {
  int owner = -1;
  for (int r = 0; r < p.ranks(); ++r) {
    if (p.piece(r).contains(b)) {
      EXPECT_EQ(owner, -1) << "brick in two pieces";
      owner = r;
    }
  }
  return owner;
}

TEST(KdPartition, PiecesTileTheGridOnceForAnyRankCount) {
  for (glm::ivec3 grid :
       {glm::ivec3(1), glm::ivec3(5, 4, 3), glm::ivec3(8, 1, 1), glm::ivec3(2, 7, 2)}) {
    for (int ranks = 1; ranks <= 9; ++ranks) {
      const KdPartition p(grid, ranks);
      long long covered = 0;
      for (int r = 0; r < ranks; ++r) covered += p.piece(r).count();
      EXPECT_EQ(covered, static_cast<long long>(grid.x) * grid.y * grid.z);
      for (int z = 0; z < grid.z; ++z)
        for (int y = 0; y < grid.y; ++y)
          for (int x = 0; x < grid.x; ++x) EXPECT_GE(ownerOf(p, {x, y, z}), 0);
      // Every rank is in every order exactly once.
      for (unsigned c = 0; c < 8; ++c) {
        auto o = p.order(c);
        std::sort(o.begin(), o.end());
        ASSERT_EQ(static_cast<int>(o.size()), ranks);
        for (int r = 0; r < ranks; ++r) EXPECT_EQ(o[static_cast<std::size_t>(r)], r);
      }
    }
  }
}

TEST(KdPartition, MoreRanksThanBricksLeavesTheRestEmpty) {
  const KdPartition p({2, 1, 1}, 5);
  int empty = 0;
  for (int r = 0; r < 5; ++r) empty += p.piece(r).empty() ? 1 : 0;
  EXPECT_EQ(empty, 3);
  const PieceBounds b = pieceBounds(p, 4, {64, 32, 32}, 32);
  EXPECT_GT(b.lo.x, b.hi.x);  // owns nothing
}

TEST(KdPartition, BalancesTheWeightNotTheBricks) {
  // Only the last two slabs along x weigh anything: two ranks split them, not the grid's middle.
  const glm::ivec3 grid(8, 2, 2);
  std::vector<double> w(32, 0.0);
  for (int z = 0; z < 2; ++z)
    for (int y = 0; y < 2; ++y)
      for (int x = 6; x < 8; ++x) w[static_cast<std::size_t>((z * 2 + y) * 8 + x)] = 1.0;
  const KdPartition p(grid, 2, w);
  EXPECT_DOUBLE_EQ(p.weight(0), p.weight(1));
  EXPECT_EQ(p.piece(0).hi.x, 7);
}

TEST(KdPartition, OrderFollowsEveryRayThroughThePieces) {
  // Points along random rays, in order: their pieces must come in the partition's order for the
  // ray's direction (a rank may repeat, never come back after another).
  const glm::ivec3 grid(6, 5, 4);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int ranks : {2, 3, 4, 7}) {
    std::vector<double> w(static_cast<std::size_t>(grid.x * grid.y * grid.z));
    for (double& x : w) x = u(rng) < 0.5 ? 1.0 : 0.0;
    const KdPartition p(grid, ranks, w);
    for (int ray = 0; ray < 500; ++ray) {
      const glm::dvec3 from(u(rng) * grid.x, u(rng) * grid.y, u(rng) * grid.z);
      const glm::dvec3 dir = glm::normalize(glm::dvec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5));
      unsigned neg = 0;
      for (int a = 0; a < 3; ++a) neg |= dir[a] < 0 ? 1u << a : 0u;
      const auto order = p.order(neg);
      std::vector<int> position(static_cast<std::size_t>(ranks));
      for (std::size_t i = 0; i < order.size(); ++i)
        position[static_cast<std::size_t>(order[i])] = static_cast<int>(i);
      int last = -1;
      for (double t = 0.0; t < 20.0; t += 0.05) {
        const glm::dvec3 q = from + t * dir;
        if (glm::any(glm::lessThan(q, glm::dvec3(0.0))) ||
            glm::any(glm::greaterThanEqual(q, glm::dvec3(grid))))
          break;
        const int owner = ownerOf(p, glm::ivec3(glm::floor(q)));
        ASSERT_GE(position[static_cast<std::size_t>(owner)], last)
            << ranks << " ranks, ray " << ray;
        last = position[static_cast<std::size_t>(owner)];
      }
    }
  }
}

TEST(KdPartition, SplitAxisSeparatesBinarySwapPartners) {
  // For a power of two of ranks, round i pairs r with r ^ 2^i: the two halves of one subtree,
  // split on the axis splitAxis names (the lower ranks on its low side).
  const KdPartition p({6, 5, 4}, 8);
  for (int r = 0; r < 8; ++r) {
    for (int bit = 1; bit < 8; bit <<= 1) {
      const int partner = r ^ bit;
      const int axis = p.splitAxis(r, partner);
      ASSERT_GE(axis, 0);
      const int lowRank = std::min(r, partner), highRank = std::max(r, partner);
      EXPECT_LE(p.piece(lowRank).hi[axis], p.piece(highRank).lo[axis]) << r << " " << partner;
    }
  }
  // The rows each rank holds after the rounds tile the picture once.
  std::vector<int> owner(37, -1);
  for (int r = 0; r < 8; ++r) {
    const auto [a, b] = rowsAfterSwap(r, 8, 37);
    for (int y = a; y < b; ++y) {
      EXPECT_EQ(owner[static_cast<std::size_t>(y)], -1);
      owner[static_cast<std::size_t>(y)] = r;
    }
  }
  for (int o : owner) EXPECT_GE(o, 0);
  // Ranks that share one brick: nothing separates them.
  const KdPartition tiny({1, 1, 1}, 2);
  EXPECT_EQ(tiny.splitAxis(0, 1), -1);
}

TEST(Compositing, FrontToBackInEachPixelsOrderThenTheBackground) {
  // Two ranks split along x; pixel 0 looks along +x (rank 0 in front), pixel 1 along -x.
  const KdPartition p({2, 1, 1}, 2);
  const glm::ivec2 size(2, 1);
  const std::vector<float> entry{0.1f, 0.5f, 0.5f, 1.0f, 0.9f, 0.5f, 0.5f, 1.0f};
  const std::vector<float> exit{0.9f, 0.5f, 0.5f, 2.0f, 0.1f, 0.5f, 0.5f, 2.0f};
  const glm::vec4 red(0.5f, 0.0f, 0.0f, 0.5f), blue(0.0f, 0.0f, 0.25f, 0.25f);
  auto pixels = [](glm::vec4 a, glm::vec4 b) {
    return std::vector<float>{a.r, a.g, a.b, a.a, b.r, b.g, b.b, b.a};
  };
  std::vector<PartialRect> parts{{{0, 0, 2, 1}, pixels(red, red)},
                                 {{0, 0, 2, 1}, pixels(blue, blue)}};
  const glm::vec4 bg(0.0f, 0.1f, 0.0f, 1.0f);
  const auto out = compositeRows(parts, p, entry, exit, size, 0, 1, bg, 1.0f);
  const glm::vec4 a = red + 0.5f * blue, b = blue + 0.75f * red;
  const glm::vec4 wantA = a + (1.0f - a.a) * bg, wantB = b + (1.0f - b.a) * bg;
  for (int c = 0; c < 4; ++c) {
    EXPECT_FLOAT_EQ(out[static_cast<std::size_t>(c)], wantA[c]);
    EXPECT_FLOAT_EQ(out[static_cast<std::size_t>(4 + c)], wantB[c]);
  }
  // A partial outside its rectangle counts as transparent; early termination stops the pixel.
  parts[1].rect = PixelRect{1, 0, 2, 1};
  parts[1].rgba = {blue.r, blue.g, blue.b, blue.a};
  const auto stopped = compositeRows(parts, p, entry, exit, size, 0, 1, glm::vec4(0.0f), 0.5f);
  EXPECT_FLOAT_EQ(stopped[3], 0.5f);  // red alone reached 0.5: blue is not added
  EXPECT_FLOAT_EQ(stopped[7], 0.25f + 0.75f * 0.5f);
}

TEST(Compositing, NonEmptyRectAndStrips) {
  std::vector<float> img(4 * 5 * 3, 0.0f);
  img[(1 * 5 + 2) * 4 + 3] = 0.1f;
  img[(2 * 5 + 4) * 4 + 0] = 0.2f;
  const PixelRect r = nonEmptyRect(img, {5, 3});
  EXPECT_EQ(r.x0, 2);
  EXPECT_EQ(r.y0, 1);
  EXPECT_EQ(r.x1, 5);
  EXPECT_EQ(r.y1, 3);
  EXPECT_TRUE(nonEmptyRect(std::vector<float>(8, 0.0f), {2, 1}).empty());
  int rows = 0;
  for (int s = 0; s < 3; ++s) {
    const auto [a, b] = stripOf(s, 3, 7);
    EXPECT_EQ(a, rows);
    rows = b;
  }
  EXPECT_EQ(rows, 7);
}

}  // namespace
}  // namespace voxflow::distributed

namespace voxflow::distributed {

TEST(ViewParallel, EachViewsPixelsBelongToExactlyOneRank) {
  // A quilt of 8 x 6 tiles and a single view, over 1 to 7 ranks: every pixel is sent by one
  // rank, each rank's views differ by at most one from another's, and one view is rank 0's.
  ViewLayout quilt;
  quilt.tiles = {8, 6};
  quilt.tileSize = {5, 3};
  ViewLayout single;
  single.tileSize = {9, 4};
  for (const ViewLayout* layout : {&quilt, &single}) {
    for (int n = 1; n <= 7; ++n) {
      const glm::ivec2 size = layout->imageSize();
      std::vector<int> owners(static_cast<std::size_t>(size.x) * size.y, 0);
      std::size_t most = 0, fewest = SIZE_MAX;
      for (int r = 0; r < n; ++r) {
        const auto rects = distributed::ownedViewRects(*layout, r, n);
        most = std::max(most, rects.size());
        fewest = std::min(fewest, rects.size());
        for (const auto& rect : rects) {
          for (int y = rect.y0; y < rect.y1; ++y) {
            for (int x = rect.x0; x < rect.x1; ++x) {
              ++owners[static_cast<std::size_t>(y) * size.x + x];
            }
          }
        }
      }
      EXPECT_TRUE(std::all_of(owners.begin(), owners.end(), [](int o) { return o == 1; }))
          << n << " ranks";
      if (layout == &quilt) {
        EXPECT_LE(most - fewest, 1u) << n << " ranks";
      }
    }
    EXPECT_EQ(distributed::ownedViewRects(single, 0, 3).size(), 1u);
    EXPECT_TRUE(distributed::ownedViewRects(single, 1, 3).empty());
  }
}

}  // namespace voxflow::distributed
