// Colour volumes (VolumeSource component: colour; docs/user-guide.md "Colour volumes"): the
// colour of every sample is the volume's RGB there and the transfer function gives its opacity.
// The GL casters against the CPU reference (an independent implementation of the same rule),
// the ESS casters against brute force, and the brick pool's refusal.
#include <numeric>

#include "bvh/bvh_raycaster.hpp"
#include "ess/ess_info_generator.hpp"
#include "gl/gl_test_util.hpp"
#include "octree/octree_raycaster.hpp"
#include "processors/processor_test_util.hpp"
#include "raycasting/entry_exit_points.hpp"
#include "raycasting/volume_raycaster.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/io/volume_generators.hpp"
#include "voxflow/reference/reference_renderer.hpp"

using namespace voxflow;
using namespace voxflow::test;

namespace {

// The blob with a colour that runs red -> cyan along x and dark -> green along y.
std::shared_ptr<Volume> colourBlob(glm::ivec3 dims) {
  auto v = io::generateVolume(io::VolumeGenerator::Blob, dims, VoxelFormat::U8, 2);
  std::vector<std::uint8_t> rgba(v->voxelCount() * 4);
  std::size_t i = 0;
  for (int z = 0; z < dims.z; ++z) {
    for (int y = 0; y < dims.y; ++y) {
      for (int x = 0; x < dims.x; ++x, ++i) {
        const double u = static_cast<double>(x) / (dims.x - 1);
        const double w = static_cast<double>(y) / (dims.y - 1);
        rgba[4 * i] = static_cast<std::uint8_t>(std::lround(255.0 * (1.0 - u)));
        rgba[4 * i + 1] = static_cast<std::uint8_t>(std::lround(255.0 * w));
        rgba[4 * i + 2] = static_cast<std::uint8_t>(std::lround(255.0 * u));
        rgba[4 * i + 3] = 255;
      }
    }
  }
  v->setColour(std::move(rgba));
  return v;
}

// A white transfer function: any colour in the picture comes from the volume.
TransferFunction whiteRamp() {
  return TransferFunction(
      {{0.0, {1, 1, 1, 0}}, {0.3, {1, 1, 1, 0}}, {0.6, {1, 1, 1, 0.5}}, {1.0, {1, 1, 1, 0.9}}});
}

}  // namespace

class ColourVolumes : public BackendTest {};

TEST_P(ColourVolumes, TheBruteForceCasterMatchesTheReferenceAndShowsTheColour) {
  auto vol = colourBlob({24, 20, 16});
  for (const char* classification : {"pointwise", "preintegrated"}) {
    for (bool shading : {false, true}) {
      SingleCasterRig<VolumeRaycaster> rig(vol);
      Camera cam;
      cam.lookFrom = {0.2, 0.3, 2.0};
      rig.eep->camera.set(cam);
      rig.eep->imageSize.set({40, 32});
      rig.rc->transferFunction.set(whiteRamp());
      rig.rc->classification.set(classification);
      rig.rc->shading.set(shading);
      rig.rc->background.set(glm::dvec4(0.0));
      const auto& px = rig.render(*ctx_);
      const RenderDescription scene = rig.rc->renderDescription();
      const auto ref = reference::renderReference(scene, reference::optionsMatching(scene));
      const ImageStats st = compare(px, ref);
      EXPECT_FALSE(st.anyNaN);
      EXPECT_LE(st.maxAbs, (shading ? 5.0 : 2.0) / 255.0)
          << classification << (shading ? " shaded" : "");
      // The colour reaches the picture: reddish pixels on the volume's -x side, bluish on +x.
      int reddish = 0, bluish = 0;
      for (std::size_t i = 0; i < px.size(); i += 4) {
        if (px[i + 3] < 0.2f) continue;
        reddish += px[i] > px[i + 2] + 0.1f;
        bluish += px[i + 2] > px[i] + 0.1f;
      }
      EXPECT_GT(reddish, 10) << classification;
      EXPECT_GT(bluish, 10) << classification;
    }
  }
}

TEST_P(ColourVolumes, EssCastersEqualBruteForceOnAColourVolume) {
  auto vol = colourBlob({32, 28, 24});
  CasterAgainstBruteForce<OctreeRaycaster> octree(vol);
  CasterAgainstBruteForce<BvhRaycaster> bvh(vol);
  // Dense is the BVH caster's default (the brick pool holds no colour).
  for (const char* classification : {"pointwise", "preintegrated"}) {
    octree.brute->transferFunction.set(whiteRamp());
    octree.brute->classification.set(classification);
    bvh.brute->transferFunction.set(whiteRamp());
    bvh.brute->classification.set(classification);
    EXPECT_LE(octree.render(*ctx_), 1.0 / 255.0) << classification;
    EXPECT_LE(bvh.render(*ctx_), 1.0 / 255.0) << classification;
  }
}

TEST_P(ColourVolumes, TheBrickPoolSaysItHoldsNoColour) {
  SingleCasterRig<VolumeRaycaster> rig(colourBlob({16, 16, 16}));
  rig.rc->volumeSampling.set("pool");
  rig.eep->imageSize.set({16, 16});
  const std::string e = errorMessage([&] { rig.render(*ctx_); });
  EXPECT_NE(e.find("volumeSampling: dense"), std::string::npos) << e;
}

VOXFLOW_INSTANTIATE_BACKENDS(ColourVolumes);
