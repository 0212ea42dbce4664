#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>
#include <random>

#include "voxflow/core/light_field_camera.hpp"
#include "voxflow/lightfield/brick_schedule.hpp"

using namespace voxflow;
using namespace voxflow::lightfield;

namespace {

// A brick grid without voxels (scheduling needs only its shape).
ess::BrickStatistics gridOf(glm::ivec3 volumeDims, int brick) {
  ess::BrickStatistics g;
  g.volumeDims = volumeDims;
  g.brickSize = brick;
  g.gridDims = (volumeDims + brick - 1) / brick;
  const std::size_t n = static_cast<std::size_t>(g.gridDims.x) * g.gridDims.y * g.gridDims.z;
  g.minValue.assign(n, 0.0f);
  g.maxValue.assign(n, 1.0f);
  return g;
}

ViewLayout layoutOf(const LightFieldCamera& lf, glm::ivec2 tile) {
  ViewLayout l;
  l.tiles = {lf.cols, lf.rows};
  l.tileSize = tile;
  for (int v = 0; v < lf.viewCount(); ++v) l.cameras.push_back(lf.view(v));
  return l;
}

// A volume of longest side 1 centred on the origin, like the generators make.
glm::dmat4 textureToWorld(glm::ivec3 dims) {
  const glm::dvec3 extent =
      glm::dvec3(dims) / static_cast<double>(std::max({dims.x, dims.y, dims.z}));
  glm::dmat4 m(1.0);
  m[0][0] = extent.x;
  m[1][1] = extent.y;
  m[2][2] = extent.z;
  m[3] = glm::dvec4(-0.5 * extent, 1.0);
  return m;
}

struct RandomCase {
  ess::BrickStatistics grid;
  std::vector<std::uint8_t> active;
  LightFieldCamera lf;
  ViewLayout layout;
  glm::dmat4 t2w;
};

RandomCase randomCase(std::mt19937& rng, int trial) {
  std::uniform_int_distribution<int> dim(8, 70), brick(4, 16);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  RandomCase c;
  const glm::ivec3 dims(dim(rng), dim(rng), dim(rng));
  c.grid = gridOf(dims, brick(rng));
  std::bernoulli_distribution on(trial % 3 == 0 ? 0.9 : 0.3);
  for (std::size_t i = 0; i < c.grid.brickCount(); ++i) c.active.push_back(on(rng));
  c.t2w = textureToWorld(dims);
  c.lf.cols = 1 + trial % 4;
  c.lf.rows = 1 + (trial / 4) % 3;
  c.lf.parallax = trial % 2 ? Parallax::Full : Parallax::Horizontal;
  c.lf.centre.fovY = 40.0;
  // Eyes outside at various distances, or inside the box (every fourth case).
  const double dist = trial % 4 == 3 ? 0.15 : 1.2 + 2.0 * (u(rng) + 1.0);
  glm::dvec3 dir(u(rng), u(rng), u(rng));
  if (glm::length(dir) < 0.1) dir = {0.3, 0.2, 1.0};
  c.lf.centre.lookFrom = glm::normalize(dir) * dist;
  c.lf.centre.lookTo = glm::dvec3(0.05 * u(rng), 0.05 * u(rng), 0.05 * u(rng));
  if (glm::length(c.lf.centre.lookTo - c.lf.centre.lookFrom) < 0.05)
    c.lf.centre.lookTo = {0.3, 0, 0};
  c.lf.viewCone = trial % 4 == 3 ? 8.0 : 35.0;
  c.layout = layoutOf(c.lf, {17 + trial % 5, 13 + trial % 7});
  return c;
}

}  // namespace

TEST(BrickSchedule, RenderListsAreVisibilityOrdersAndProjectionsAreConservative) {
  // Rays marched finely through the volume meet their active bricks in list order, and each
  // brick's rectangle holds the pixel.
  std::mt19937 rng(11);
  for (int trial = 0; trial < 40; ++trial) {
    const RandomCase c = randomCase(rng, trial);
    const BrickSchedule s = scheduleBricks(c.grid, c.active, c.t2w, c.layout, 1.0, PassOrder::View);
    const glm::dmat4 w2t = glm::inverse(c.t2w);
    for (int v = 0; v < c.layout.viewCount(); ++v) {
      const ViewSchedule& vs = s.views[static_cast<std::size_t>(v)];
      std::vector<int> place(c.grid.brickCount(), -1);
      for (std::size_t i = 0; i < vs.bricks.size(); ++i) place[vs.bricks[i]] = static_cast<int>(i);
      const Camera& cam = c.layout.cameras[static_cast<std::size_t>(v)];
      for (int y = 0; y < c.layout.tileSize.y; y += 3) {
        for (int x = 0; x < c.layout.tileSize.x; x += 3) {
          const auto ray = cam.ray((x + 0.5) / c.layout.tileSize.x * 2 - 1,
                                   (y + 0.5) / c.layout.tileSize.y * 2 - 1, c.layout.aspect());
          int last = -1;
          std::size_t lastBrick = ~std::size_t{0};
          for (double t = ray.tNear; t < std::min(ray.tFar, 12.0); t += 0.004) {
            const glm::dvec3 p(w2t * glm::dvec4(ray.origin + t * ray.direction, 1.0));
            if (glm::any(glm::lessThan(p, glm::dvec3(0.0))) ||
                glm::any(glm::greaterThanEqual(p, glm::dvec3(1.0)))) {
              continue;
            }
            const glm::ivec3 b = glm::ivec3(p * glm::dvec3(c.grid.volumeDims)) / c.grid.brickSize;
            const std::size_t bi = c.grid.index(glm::min(b, c.grid.gridDims - 1));
            if (bi == lastBrick || !c.active[bi]) continue;
            lastBrick = bi;
            ASSERT_GE(place[bi], 0) << "trial " << trial << " view " << v << ": a brick the ray "
                                    << "crosses is missing from the list";
            const PixelRect& r = vs.rects[static_cast<std::size_t>(place[bi])];
            ASSERT_TRUE(x >= r.lo.x && x < r.hi.x && y >= r.lo.y && y < r.hi.y)
                << "trial " << trial << " view " << v << " pixel " << x << "," << y;
            ASSERT_GT(place[bi], last) << "trial " << trial << " view " << v << ": out of order";
            last = place[bi];
          }
        }
      }
    }
  }
}

// The rectangles against the exact rays: every pixel whose centre ray (in double, as the entry
// points are made) crosses a brick's box lies in the brick's rectangle, and the rectangle is no
// wider than the pixel centres within the box's projected bounds: every row and column at its
// edges holds a pixel within a hundredth of a pixel of those bounds. Orthographic views along
// the axes put pixel centres on the bricks' faces.
TEST(BrickSchedule, ProjectionsHoldEveryPixelWhoseRayCrossesTheBrickAndLittleMore) {
  std::mt19937 rng(29);
  std::size_t crossings = 0, rectPixels = 0, crossingPixels = 0;
  for (int trial = 0; trial < 30; ++trial) {
    RandomCase c = randomCase(rng, trial);
    if (trial % 6 == 5) {
      // Orthographic along z, its pixel centres on a lattice that meets the bricks' faces.
      for (Camera& cam : c.layout.cameras) {
        cam.projection = Projection::Orthographic;
        cam.lookFrom = {0.0, 0.0, 3.0};
        cam.lookTo = {0.0, 0.0, 0.0};
        cam.up = {0.0, 1.0, 0.0};
        cam.orthoHeight = 1.0;
      }
      c.layout.tileSize = {c.grid.volumeDims.y, c.grid.volumeDims.y};  // a pixel per voxel
    }
    const glm::dmat4 w2t = glm::inverse(c.t2w);
    for (int v = 0; v < c.layout.viewCount(); ++v) {
      const Camera& cam = c.layout.cameras[static_cast<std::size_t>(v)];
      const glm::ivec2 tile = c.layout.tileSize;
      for (std::size_t b = 0; b < c.grid.brickCount(); ++b) {
        const PixelRect r = projectBrick(c.grid, b, c.t2w, c.layout, v);
        const glm::ivec3 cell = c.grid.coord(b);
        const glm::dvec3 lo = glm::dvec3(cell * c.grid.brickSize) / glm::dvec3(c.grid.volumeDims);
        const glm::dvec3 hi =
            glm::dvec3(glm::min((cell + 1) * c.grid.brickSize, c.grid.volumeDims)) /
            glm::dvec3(c.grid.volumeDims);
        int hits = 0;
        for (int y = 0; y < tile.y; ++y) {
          for (int x = 0; x < tile.x; ++x) {
            const auto ray =
                cam.ray((x + 0.5) / tile.x * 2 - 1, (y + 0.5) / tile.y * 2 - 1, c.layout.aspect());
            const glm::dvec3 o(w2t * glm::dvec4(ray.origin, 1.0));
            const glm::dvec3 d(w2t * glm::dvec4(ray.direction, 0.0));
            // The ray's stretch in the closed box (a ray in a face plane counts: its samples
            // may fall in this brick).
            double t0 = ray.tNear, t1 = ray.tFar;
            for (int a = 0; a < 3; ++a) {
              if (d[a] == 0.0) {
                if (o[a] < lo[a] || o[a] > hi[a]) t0 = t1 + 1.0;
                continue;
              }
              const double ta = (lo[a] - o[a]) / d[a], tb = (hi[a] - o[a]) / d[a];
              t0 = std::max(t0, std::min(ta, tb));
              t1 = std::min(t1, std::max(ta, tb));
            }
            if (t0 > t1) continue;
            ++hits;
            ASSERT_TRUE(x >= r.lo.x && x < r.hi.x && y >= r.lo.y && y < r.hi.y)
                << "trial " << trial << " view " << v << " brick " << b << ": pixel " << x << ","
                << y << " crosses the brick outside its rectangle [" << r.lo.x << "," << r.lo.y
                << ")-(" << r.hi.x << "," << r.hi.y << ")";
          }
        }
        crossings += hits > 0;
        crossingPixels += static_cast<std::size_t>(hits);
        if (r.empty() || r.hi - r.lo == tile) continue;  // off screen, or the whole tile
        rectPixels += static_cast<std::size_t>(r.hi.x - r.lo.x) * (r.hi.y - r.lo.y);
      }
    }
  }
  EXPECT_GT(crossings, 1000u);
  // Tight: the rectangles hold not many more pixels than the rays that cross their bricks (a
  // margin of a pixel each side had made them about 4x at small footprints).
  EXPECT_LT(static_cast<double>(rectPixels), 2.0 * static_cast<double>(crossingPixels));
  std::cout << crossings << " brick projections crossed by " << crossingPixels
            << " pixels; rectangles hold " << rectPixels << "\n";
}

TEST(BrickSchedule, SubBuffersNeverBreakFrontToBackOrder) {
  // Each brick gets a random premultiplied colour over its rectangle. Compositing brick by
  // brick in the view's list order must equal what the GPU does: the passes in order, the jobs
  // of one pass in any order (they run at once: here shuffled), each behind what its
  // sub-buffer holds, then the sub-buffers in order. For every pass order and plan.
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  std::size_t listed[2] = {0, 0}, subBuffers[2] = {0, 0}, passes[2] = {0, 0};
  std::size_t activeBricks = 0;
  for (int trial = 0; trial < 90; ++trial) {
    const RandomCase c = randomCase(rng, trial);
    // Every growth limit keeps the order (it only forbids joins).
    const double growth[] = {1.0, 2.0, 1e30};
    const PassOrder order = trial % 2 ? PassOrder::Brick : PassOrder::View;
    const int o = order == PassOrder::View ? 0 : 1;
    const BrickSchedule s =
        scheduleBricks(c.grid, c.active, c.t2w, c.layout, growth[trial / 2 % 3], order);
    ASSERT_EQ(s.order, order);
    // Any cell size keeps the order; by brick, also one pass per brick.
    const PassPlan plan = order == PassOrder::Brick && trial % 6 == 5
                              ? onePassPerBrick(s)
                              : planPasses(s, 1 + trial % 9);
    ASSERT_EQ(plan.passOf.size(), s.views.size());
    // The jobs of each pass: (view, list entry).
    std::vector<std::vector<std::pair<int, std::size_t>>> passJobs(plan.passes);
    std::vector<std::uint32_t> brickPass(c.grid.brickCount(), ~0u);
    for (std::size_t v = 0; v < s.views.size(); ++v) {
      ASSERT_EQ(plan.passOf[v].size(), s.views[v].bricks.size());
      for (std::size_t i = 0; i < s.views[v].bricks.size(); ++i) {
        const std::uint32_t p = plan.passOf[v][i];
        ASSERT_LT(p, plan.passes);
        passJobs[p].emplace_back(static_cast<int>(v), i);
        if (order == PassOrder::Brick) {
          // By brick, a brick's views share its pass.
          std::uint32_t& bp = brickPass[s.views[v].bricks[i]];
          ASSERT_TRUE(bp == ~0u || bp == p) << "trial " << trial << ": a brick in two passes";
          bp = p;
        }
      }
    }
    for (auto& jobs : passJobs) std::shuffle(jobs.begin(), jobs.end(), rng);
    passes[o] += plan.passes;
    activeBricks += s.renderOrder.size();
    std::vector<glm::vec4> colour(c.grid.brickCount());
    for (auto& col : colour) {
      const float a = u01(rng);
      col = glm::vec4(u01(rng) * a, u01(rng) * a, u01(rng) * a, a);
    }
    auto under = [](glm::vec4& acc, const glm::vec4& add) { acc += (1.0f - acc.a) * add; };
    const glm::ivec2 tile = c.layout.tileSize;
    for (int v = 0; v < c.layout.viewCount(); ++v) {
      const ViewSchedule& vs = s.views[static_cast<std::size_t>(v)];
      listed[o] += vs.bricks.size();
      subBuffers[o] += vs.subBuffers.size();
      std::vector<glm::vec4> expected(static_cast<std::size_t>(tile.x * tile.y), glm::vec4(0.0f));
      for (std::size_t i = 0; i < vs.bricks.size(); ++i) {
        const PixelRect& r = vs.rects[i];
        for (int y = r.lo.y; y < r.hi.y; ++y)
          for (int x = r.lo.x; x < r.hi.x; ++x)
            under(expected[static_cast<std::size_t>(y * tile.x + x)], colour[vs.bricks[i]]);
      }
      // The GPU's way.
      std::vector<std::uint32_t> runOf(vs.bricks.size());
      for (std::uint32_t k = 0; k < vs.subBuffers.size(); ++k) {
        const SubBuffer& sb = vs.subBuffers[k];
        ASSERT_EQ(sb.first, k == 0 ? 0u : vs.subBuffers[k - 1].first + vs.subBuffers[k - 1].count);
        for (std::uint32_t i = sb.first; i < sb.first + sb.count; ++i) {
          runOf[i] = k;
          ASSERT_TRUE(sb.rect.lo.x <= vs.rects[i].lo.x && sb.rect.hi.x >= vs.rects[i].hi.x &&
                      sb.rect.lo.y <= vs.rects[i].lo.y && sb.rect.hi.y >= vs.rects[i].hi.y);
        }
      }
      std::vector<std::vector<glm::vec4>> buffers(
          vs.subBuffers.size(),
          std::vector<glm::vec4>(static_cast<std::size_t>(tile.x * tile.y), glm::vec4(0.0f)));
      for (const auto& jobs : passJobs) {
        // A pass writes each sub-buffer pixel at most once.
        std::vector<std::uint8_t> written(buffers.size() * expected.size(), 0);
        for (const auto& [view, i] : jobs) {
          if (view != v) continue;
          const PixelRect& r = vs.rects[i];
          for (int y = r.lo.y; y < r.hi.y; ++y) {
            for (int x = r.lo.x; x < r.hi.x; ++x) {
              const std::size_t p = static_cast<std::size_t>(y * tile.x + x);
              ASSERT_EQ(written[runOf[i] * expected.size() + p]++, 0)
                  << "trial " << trial << ": two jobs of one pass write view " << v << " pixel "
                  << p;
              under(buffers[runOf[i]][p], colour[vs.bricks[i]]);
            }
          }
        }
      }
      for (std::size_t p = 0; p < expected.size(); ++p) {
        glm::vec4 got(0.0f);
        for (const auto& buf : buffers) under(got, buf[p]);
        ASSERT_NEAR(glm::length(got - expected[p]), 0.0f, 1e-5f)
            << "trial " << trial << " view " << v << " pixel " << p;
      }
    }
  }
  // By view, memory alone limits sharing: fewer sub-buffers than by brick.
  EXPECT_LT(subBuffers[1], listed[1]);
  EXPECT_LT(subBuffers[0], subBuffers[1]);
  EXPECT_LT(passes[0] + passes[1], activeBricks);
  std::cout << "by view / by brick: " << subBuffers[0] << " / " << subBuffers[1]
            << " sub-buffers for " << listed[0] << " / " << listed[1] << " listed bricks; "
            << passes[0] << " / " << passes[1] << " passes; " << activeBricks
            << " active bricks in all\n";
}

TEST(BrickSchedule, APlanarCameraArraySharesSubBuffers) {
  // Thesis Figure 5.4's situation: a dense 4x4x4 grid seen by a horizontal light field. The
  // centre view of an odd array sees the overall order itself, so one sub-buffer holds all its
  // bricks; the others need more, never one per brick.
  const glm::ivec3 dims(128);
  const ess::BrickStatistics grid = gridOf(dims, 32);
  LightFieldCamera lf;
  lf.centre.lookFrom = {0.3, 0.4, 3.0};
  lf.centre.fovY = 30.0;
  lf.cols = 9;
  lf.rows = 1;
  const auto schedule = [&](double growth) {
    return scheduleBricks(grid, std::vector<std::uint8_t>(64, 1), textureToWorld(dims),
                          layoutOf(lf, {64, 80}), growth, PassOrder::Brick);
  };
  const BrickSchedule s = schedule(1e30);  // joins whenever the order allows
  // Growth limits trade sub-buffers for memory: 1 keeps the atlas within one buffer per brick.
  const BrickSchedule tight = schedule(1.0), usual = schedule(2.0);
  std::size_t perBrick = 0;
  for (const ViewSchedule& v : tight.views) {
    for (const PixelRect& r : v.rects) {
      perBrick += static_cast<std::size_t>(r.hi.x - r.lo.x) * (r.hi.y - r.lo.y);
    }
  }
  EXPECT_LE(tight.subBufferPixels(), perBrick);
  EXPECT_LE(s.subBufferCount(), usual.subBufferCount());
  EXPECT_LE(usual.subBufferCount(), tight.subBufferCount());
  std::cout << "growth 1 / 2 / unlimited: " << tight.subBufferCount() << " / "
            << usual.subBufferCount() << " / " << s.subBufferCount() << " sub-buffers, "
            << tight.subBufferPixels() << " / " << usual.subBufferPixels() << " / "
            << s.subBufferPixels() << " pixels (one per brick: " << perBrick << ")\n";
  std::size_t worst = 0;
  for (const ViewSchedule& v : s.views) {
    EXPECT_EQ(v.bricks.size(), 64u);
    worst = std::max(worst, v.subBuffers.size());
  }
  EXPECT_EQ(s.views[4].subBuffers.size(), 1u);
  EXPECT_LT(s.subBufferCount(), s.listedBricks() / 2);
  // One pass per brick along the deepest chain of overlapping projections, not one per brick.
  const PassPlan plan = planPasses(s, 8);
  EXPECT_LT(plan.passes, 64u / 2);
  std::cout << "passes: " << plan.passes << " for 64 bricks\n";
  std::cout << "9x1 views, 64 bricks: " << s.subBufferCount() << " sub-buffers in all ("
            << static_cast<double>(s.subBufferCount()) / 9.0 << " per view, at most " << worst
            << "), against " << s.listedBricks() << " brick projections\n";
  // By view, at growth 1, every view's 64 overlapping projections take more pixels than their
  // bounding rectangle: one buffer per view, within one buffer per brick, and the passes follow
  // the deepest pile of bricks under one pixel.
  const BrickSchedule byView =
      scheduleBricks(grid, std::vector<std::uint8_t>(64, 1), textureToWorld(dims),
                     layoutOf(lf, {64, 80}), 1.0, PassOrder::View);
  EXPECT_EQ(byView.subBufferCount(), 9u);
  EXPECT_LE(byView.subBufferPixels(), perBrick);
  const PassPlan viewPlan = planPasses(byView, 1);
  EXPECT_LT(viewPlan.passes, 64u / 2);
  std::cout << "by view: " << byView.subBufferCount() << " sub-buffers, "
            << byView.subBufferPixels() << " pixels, " << viewPlan.passes << " passes\n";
}
