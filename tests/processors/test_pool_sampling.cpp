// Every ray caster through the brick pool renders what it renders from the dense texture, for
// each filter and with and without shading, on a sparse transfer function (most bricks left out
// of the pool). Tests that compare a caster with brute force through the same pool cannot see a
// pool that samples wrongly: both read it alike.
#include "bvh/bvh_raycaster.hpp"
#include "ess/ess_info_generator.hpp"
#include "gl/gl_test_util.hpp"
#include "lightfield/brick_light_field_raycaster.hpp"
#include "octree/octree_raycaster.hpp"
#include "processors/processor_test_util.hpp"
#include "raycasting/entry_exit_points.hpp"
#include "raycasting/multi_view_entry_exit_points.hpp"
#include "raycasting/volume_raycaster.hpp"
#include "voxflow/core/light_field_camera.hpp"
#include "voxflow/io/volume_generators.hpp"

using namespace voxflow;
using namespace voxflow::test;

namespace {

// The caster's image through the pool against brute force's from the dense texture: the
// largest channel difference over the filters and shading, with `tag` in the failure messages.
template <class Caster>
double poolAgainstDense(EvaluationContext& ctx, const std::shared_ptr<Volume>& vol,
                        const char* tag) {
  double worst = 0.0;
  // The sparse function, and one whose low, visible values put many samples' voxels next to
  // transparent ones (a nearest sample that rounds to the neighbour voxel shows).
  const TransferFunction functions[] = {sparseTf(),
                                        TransferFunction({{0.0, {0.0, 0.0, 0.0, 0.0}},
                                                          {0.2, {0.2, 0.7, 0.3, 0.0}},
                                                          {0.45, {0.3, 0.85, 0.35, 0.5}},
                                                          {1.0, {1.0, 0.95, 0.6, 1.0}}})};
  for (const TransferFunction& tf : functions) {
    for (const char* filter : {"linear", "nearest"}) {
      for (bool shaded : {false, true}) {
        std::vector<float> images[2];
        for (const char* sampling : {"dense", "pool"}) {
          CasterAgainstBruteForce<Caster> rig(vol);
          rig.ess->brickSize.set(8);
          rig.brute->transferFunction.set(tf);
          rig.brute->volumeFilter.set(filter);
          rig.brute->shading.set(shaded);
          rig.brute->volumeSampling.set(sampling);  // linked: both casters
          rig.brute->poolBrickSize.set(8);
          rig.render(ctx);
          const bool pool = sampling[0] == 'p';
          // Dense: brute force's picture; through the pool: the caster's.
          images[pool] = pool ? rig.casterImage->image->color() : rig.bruteImage->image->color();
        }
        const ImageStats st = compare(images[1], images[0]);
        EXPECT_FALSE(st.anyNaN) << tag;
        // The same texels through the same filter, with the pool's coordinate rounding (8-bit
        // filter weights on llvmpipe) and float compositing.
        EXPECT_LE(st.maxAbs, 0.5 / 255.0)
            << tag << ", " << filter << (shaded ? ", shaded" : ", unshaded");
        worst = std::max(worst, st.maxAbs);
      }
    }
  }
  return worst;
}

}  // namespace

class PoolSampling : public BackendTest {};

TEST_P(PoolSampling, EveryCasterThroughThePoolRendersTheDensePicture) {
  auto vol = io::generateVolume(io::VolumeGenerator::Strands, {48, 40, 36}, VoxelFormat::U8, 3);
  // The test needs bricks left out of the pool (a sample whose brick is missing is NaN,
  // transparent): under the sparse transfer function a quarter of the bricks of 8 are inactive.
  const auto stats = ess::computeBrickStatistics(*vol, 8);
  const auto active = ess::activeBricks(*stats, ess::contributesMask(sparseTf(), 64));
  std::size_t count = 0;
  for (auto a : active) count += a;
  ASSERT_GT(count, 0u);
  ASSERT_LT(count, active.size() * 4 / 5);
  double worst = 0.0;
  worst = std::max(worst, poolAgainstDense<VolumeRaycaster>(*ctx_, vol, "brute force"));
  worst = std::max(worst, poolAgainstDense<OctreeRaycaster>(*ctx_, vol, "octree"));
  worst = std::max(worst, poolAgainstDense<BvhRaycaster>(*ctx_, vol, "BVH"));
  worst = std::max(worst, poolAgainstDense<BrickLightFieldRaycaster>(*ctx_, vol, "LFDVR"));
  std::cout << "largest |pool - dense| over casters, filters and shading: " << worst * 255.0
            << "/255\n";
}

// Nearest through the pool picks the voxel the dense texture picks, also for samples within a
// rounding of a voxel face (a sample that rounds to the neighbour voxel takes another value,
// which a label volume shows as another colour): the light-field bench's strands and views.
TEST_P(PoolSampling, NearestVoxelsAreTheDenseTexturesOnTheirFaces) {
  auto vol = io::generateVolume(io::VolumeGenerator::Strands, {64, 64, 64}, VoxelFormat::U8, 7);
  std::vector<float> images[2];
  for (const char* sampling : {"dense", "pool"}) {
    Network net;
    net.add("source", std::make_unique<FixedVolume>(vol));
    auto& eep = static_cast<MultiViewEntryExitPoints&>(
        net.add("eep", std::make_unique<MultiViewEntryExitPoints>()));
    auto& rc =
        static_cast<OctreeRaycaster&>(net.add("raycaster", std::make_unique<OctreeRaycaster>()));
    auto& keep = static_cast<KeepImage&>(net.add("keep", std::make_unique<KeepImage>()));
    connectRayCastingPorts(net);
    addEssInfoFor(net, "raycaster", 8);
    LightFieldCamera lf;
    lf.centre.lookFrom = {0.9, 0.5, 4.4};
    lf.centre.fovY = 20.0;
    lf.centre.nearPlane = 0.05;
    lf.centre.farPlane = 20.0;
    lf.cols = 2;
    lf.rows = 2;
    lf.parallax = Parallax::Full;
    lf.viewCone = 30.0;
    eep.lightFieldCamera.set(lf);
    eep.tileSize.set({64, 64});
    rc.samplingRate.set(2.0);
    rc.ertThreshold.set(1.0);
    rc.volumeFilter.set("nearest");
    rc.volumeSampling.set(sampling);
    rc.transferFunction.set(TransferFunction({{0.0, {0.0, 0.0, 0.0, 0.0}},
                                              {0.2, {0.2, 0.7, 0.3, 0.0}},
                                              {0.45, {0.3, 0.85, 0.35, 0.5}},
                                              {1.0, {1.0, 0.95, 0.6, 1.0}}}));
    Evaluator(net).evaluate(*ctx_);
    images[sampling[0] == 'p'] = keep.image->color();
  }
  const ImageStats st = compare(images[1], images[0]);
  EXPECT_FALSE(st.anyNaN);
  EXPECT_LE(st.maxAbs, 1e-5) << "largest |pool - dense| " << st.maxAbs * 255.0 << "/255";
}

VOXFLOW_INSTANTIATE_BACKENDS(PoolSampling);
