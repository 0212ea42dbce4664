// Caches key on identities that are never reused (issue 16, core/identity.hpp): a network that
// frees its volume and makes another of the same size (so the allocator hands out the freed
// addresses again) must render exactly what a fresh network renders for the new data. Every
// cache that once keyed on an address (the octree nodes on the BrickInfo's, the BVH, the brick
// pool, the LUT and entry/exit textures on the context's) is in one of these pipelines.
#include "processors/processor_test_util.hpp"
#include "voxflow/core/workspace.hpp"

using namespace voxflow;
using namespace voxflow::test;

namespace {

// The strands ESS workspace, small, with `caster` as the ray caster and `extra` properties on it.
std::string essWorkspace(const std::string& caster, const std::string& extra) {
  std::string ws = readFile(sourceDir() / "workspaces" / "strands_octree.vfw");
  ws.replace(ws.find("type: OctreeRaycaster"), std::string("type: OctreeRaycaster").size(),
             "type: " + caster);
  ws.replace(ws.find("      samplingRate: 2\n"), std::string("      samplingRate: 2\n").size(),
             "      samplingRate: 2\n" + extra);
  return ws;
}

std::vector<float> render(Network& net, Evaluator& ev, EvaluationContext& ctx) {
  ev.evaluate(ctx);
  auto& keep = static_cast<KeepImage&>(net.get("keep"));
  return keep.image->color();
}

std::unique_ptr<Network> load(const TempDir& dir, const std::string& text) {
  writeFile(dir / "w.vfw", text);
  auto net = loadWorkspace(dir / "w.vfw");
  net->remove("export");
  net->add("keep", std::make_unique<KeepImage>());
  net->connect("raycaster.image", "keep.image");
  applyPropertyAssignment(*net, "eep.imageSize=[48, 48]");
  applyPropertyAssignment(*net, "source.dimensions=[40, 40, 40]");
  return net;
}

}  // namespace

TEST(CacheIdentity, NewDataOfTheSameSizeIsNeverTakenForTheOld) {
  TempDir dir;
  auto ctx = glEvaluationContext(gl::Backend::Auto);
  for (const auto& [caster, extra] : std::vector<std::pair<std::string, std::string>>{
           {"OctreeRaycaster", ""},
           {"BvhRaycaster", ""},
           {"BrickLightFieldRaycaster", ""},
           {"OctreeRaycaster", "      volumeSampling: pool\n"},
           {"OctreeRaycaster",
            "      classification: preintegrated\n      volumeFilter: nearest\n"}}) {
    SCOPED_TRACE(caster + " " + extra);
    const std::string ws = essWorkspace(caster, extra);
    auto net = load(dir, ws);
    Evaluator ev(*net);
    render(*net, ev, *ctx);
    for (int seed : {8, 9, 10}) {
      // A new volume of the same size and format, and so a new BrickInfo of the same size.
      applyPropertyAssignment(*net, "source.seed=" + std::to_string(seed));
      const std::vector<float> reused = render(*net, ev, *ctx);
      auto fresh = load(dir, ws);
      applyPropertyAssignment(*fresh, "source.seed=" + std::to_string(seed));
      Evaluator freshEv(*fresh);
      const std::vector<float> expected = render(*fresh, freshEv, *ctx);
      ASSERT_EQ(reused.size(), expected.size());
      float worst = 0.0f;
      for (std::size_t i = 0; i < reused.size(); ++i)
        worst = std::max(worst, std::abs(reused[i] - expected[i]));
      // Through the brick pool (LFDVR's default, and the pool row), a pool rebuilt with room to
      // grow or streamed puts bricks in other slots than a fresh one, and its float gradient
      // slots are filtered in float: the coordinate's rounding moves a pixel by up to about 3e-5.
      // Stale data would move it by tenths.
      const bool pooled = caster == "BrickLightFieldRaycaster" ||
                          extra.find("volumeSampling: pool") != std::string::npos;
      EXPECT_LE(worst, pooled ? 1e-4f : 0.0f) << "seed " << seed;
    }
  }
}

TEST(CacheIdentity, IdentitiesAreNeverReused) {
  std::uint64_t last = 0;
  for (int i = 0; i < 100; ++i) {
    auto v = std::make_shared<Volume>(glm::ivec3(4), VoxelFormat::U8, std::vector<std::byte>(64));
    EXPECT_GT(v->identity(), last);
    last = v->identity();
    ess::BrickInfo info;
    EXPECT_GT(info.identity, last);
    last = info.identity;
  }
}
