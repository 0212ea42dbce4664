#include "ess/ess_info_generator.hpp"
#include "gl/gl_test_util.hpp"
#include "octree/octree_raycaster.hpp"
#include "processors/processor_test_util.hpp"
#include "raycasting/entry_exit_points.hpp"
#include "raycasting/multi_view_entry_exit_points.hpp"
#include "raycasting/volume_raycaster.hpp"
#include "voxflow/io/volume_generators.hpp"
#include "voxflow/reference/reference_renderer.hpp"

using namespace voxflow;
using namespace voxflow::test;

namespace {

LightFieldCamera lightField(int cols, int rows, Parallax parallax) {
  LightFieldCamera lf;
  lf.centre.lookFrom = {0.4, 0.3, 2.2};
  lf.centre.fovY = 30.0;
  lf.cols = cols;
  lf.rows = rows;
  lf.parallax = parallax;
  lf.viewCone = 30.0;
  return lf;
}

}  // namespace

class MultiViewEntryExitPointsTest : public BackendTest {};

TEST_P(MultiViewEntryExitPointsTest, EachTileIsItsViewsSingleViewEntryExitPoints) {
  auto vol = io::generateVolume(io::VolumeGenerator::Blob, {16, 12, 10}, VoxelFormat::U8, 1);
  for (const LightFieldCamera& lf :
       {lightField(4, 3, Parallax::Horizontal), lightField(3, 2, Parallax::Full)}) {
    Network net;
    net.add("source", std::make_unique<FixedVolume>(vol));
    auto& mv = static_cast<MultiViewEntryExitPoints&>(
        net.add("mv", std::make_unique<MultiViewEntryExitPoints>()));
    auto& single =
        static_cast<EntryExitPoints&>(net.add("eep", std::make_unique<EntryExitPoints>()));
    auto& keepMv =
        static_cast<KeepEntryExit&>(net.add("keepMv", std::make_unique<KeepEntryExit>()));
    auto& keepOne =
        static_cast<KeepEntryExit&>(net.add("keepOne", std::make_unique<KeepEntryExit>()));
    net.connect("source.volume", "mv.volume");
    net.connect("source.volume", "eep.volume");
    net.connect("mv.entry", "keepMv.entry");
    net.connect("mv.exit", "keepMv.exit");
    net.connect("eep.entry", "keepOne.entry");
    net.connect("eep.exit", "keepOne.exit");
    mv.lightFieldCamera.set(lf);
    const glm::ivec2 tile(20, 16);
    mv.tileSize.set(tile);
    single.imageSize.set(tile);
    Evaluator ev(net);
    for (int v = 0; v < lf.viewCount(); ++v) {
      single.camera.set(lf.view(v));
      ev.evaluate(*ctx_);
      const auto& layout = keepMv.entryImage->viewLayout();
      ASSERT_TRUE(layout);
      EXPECT_EQ(layout->tiles, glm::ivec2(lf.cols, lf.rows));
      EXPECT_EQ(keepMv.entryImage->size(), tile * glm::ivec2(lf.cols, lf.rows));
      EXPECT_EQ(layout->cameras[static_cast<std::size_t>(v)], lf.view(v));
      const glm::ivec2 o = layout->tileOrigin(v);
      int hits = 0;
      for (int y = 0; y < tile.y; ++y) {
        for (int x = 0; x < tile.x; ++x) {
          for (const auto& [quilt, one] : {std::pair{keepMv.entryImage, keepOne.entryImage},
                                           std::pair{keepMv.exitImage, keepOne.exitImage}}) {
            const glm::vec4 a = quilt->pixel(o.x + x, o.y + y), b = one->pixel(x, y);
            ASSERT_NEAR(glm::length(a - b), 0.0f, 1e-6f)
                << "view " << v << " pixel " << x << "," << y;
          }
          hits += keepOne.entryImage->pixel(x, y).w >= 0.0f;
        }
      }
      EXPECT_GT(hits, 0) << "view " << v << " sees the volume";
    }
  }
}

TEST_P(MultiViewEntryExitPointsTest, RayCastersRenderTheWholeQuiltAsTheReferenceDoes) {
  // One dispatch per ray caster for all views; the reference renders each tile with its camera.
  auto vol = io::generateVolume(io::VolumeGenerator::Noise, {20, 18, 16}, VoxelFormat::U8, 2);
  for (bool shading : {false, true}) {
    for (bool octree : {false, true}) {
      for (bool inside : {false, true}) {
        Network net;
        net.add("source", std::make_unique<FixedVolume>(vol));
        auto& mv = static_cast<MultiViewEntryExitPoints&>(
            net.add("eep", std::make_unique<MultiViewEntryExitPoints>()));
        RaycasterBase* rc = nullptr;
        if (octree) {
          rc = static_cast<RaycasterBase*>(
              &net.add("raycaster", std::make_unique<OctreeRaycaster>()));
          addEssInfoFor(net, "raycaster", 4);
        } else {
          rc = static_cast<RaycasterBase*>(
              &net.add("raycaster", std::make_unique<VolumeRaycaster>()));
        }
        auto& keep = static_cast<KeepImage&>(net.add("keep", std::make_unique<KeepImage>()));
        net.connect("source.volume", "eep.volume");
        net.connect("source.volume", "raycaster.volume");
        net.connect("eep.entry", "raycaster.entry");
        net.connect("eep.exit", "raycaster.exit");
        net.connect("raycaster.image", "keep.image");
        LightFieldCamera lf = lightField(3, 2, Parallax::Full);
        if (inside) {
          lf.centre.lookFrom = {0.1, 0.05, 0.2};  // every eye inside the volume's box
          lf.viewCone = 10.0;
          lf.focalDistance = 0.3;
        }
        mv.lightFieldCamera.set(lf);
        mv.tileSize.set({18, 14});
        rc->shading.set(shading);
        Evaluator(net).evaluate(*ctx_);
        const RenderDescription scene = rc->renderDescription();
        ASSERT_TRUE(scene.views);
        EXPECT_EQ(scene.views->viewCount(), 6);
        const auto ref = reference::renderReference(scene, reference::optionsMatching(scene));
        const ImageStats st = compare(keep.image->color(), ref);
        EXPECT_FALSE(st.anyNaN);
        const auto& px = keep.image->color();
        std::size_t lit = 0;
        for (std::size_t i = 0; i < px.size(); i += 4) lit += px[i] + px[i + 1] + px[i + 2] > 0.02f;
        EXPECT_GT(lit, px.size() / 4 / 10) << "the volume shows in the quilt";
        // The same bounds as the single-view reference test (8-bit GPU filtering weights).
        EXPECT_LE(st.maxAbs, (shading ? 5.0 : 1.5) / 255.0)
            << (octree ? "octree" : "brute force") << (shading ? ", shaded" : "")
            << (inside ? ", eyes inside" : "");
      }
    }
  }
}

VOXFLOW_INSTANTIATE_BACKENDS(MultiViewEntryExitPointsTest);
