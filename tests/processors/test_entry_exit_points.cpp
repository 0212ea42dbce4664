#include "gl/gl_test_util.hpp"
#include "processors/processor_test_util.hpp"
#include "raycasting/entry_exit_points.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/io/volume_generators.hpp"

using namespace voxflow;
using namespace voxflow::test;

class EntryExitPointsTest : public BothBackends {};

TEST_P(EntryExitPointsTest, MatchesCpuRayBoxIntersection) {
  auto ctx = glEvaluationContext(GetParam());
  auto vol = io::generateVolume(io::VolumeGenerator::SphereShell, {10, 20, 30}, VoxelFormat::U8, 1);
  for (const glm::dvec3& eye : {glm::dvec3(0.8, 0.5, 2.0), glm::dvec3(0.05, -0.1, 0.2)}) {
    Network net;
    net.add("src", std::make_unique<FixedVolume>(vol));
    auto& eep = static_cast<EntryExitPoints&>(net.add("eep", std::make_unique<EntryExitPoints>()));
    auto& keep = static_cast<KeepEntryExit&>(net.add("keep", std::make_unique<KeepEntryExit>()));
    net.connect("src.volume", "eep.volume");
    net.connect("eep.entry", "keep.entry");
    net.connect("eep.exit", "keep.exit");
    Camera cam;
    cam.lookFrom = eye;
    eep.camera.set(cam);
    eep.imageSize.set({33, 17});
    Evaluator(net).evaluate(*ctx);
    const glm::dmat4 w2t = glm::inverse(vol->textureToWorld());
    int hits = 0, misses = 0;
    for (int y = 0; y < 17; ++y) {
      for (int x = 0; x < 33; ++x) {
        const auto ray = cam.ray((x + 0.5) / 33 * 2 - 1, (y + 0.5) / 17 * 2 - 1, 33.0 / 17.0);
        const glm::dvec3 o(w2t * glm::dvec4(ray.origin, 1)), d(w2t * glm::dvec4(ray.direction, 0));
        double t0 = ray.tNear, t1 = ray.tFar;
        for (int a = 0; a < 3; ++a) {
          const double ta = -o[a] / d[a], tb = (1 - o[a]) / d[a];
          t0 = std::max(t0, std::min(ta, tb));
          t1 = std::min(t1, std::max(ta, tb));
        }
        const glm::vec4 en = keep.entry.data()->pixel(x, y);
        const glm::vec4 ex = keep.exit.data()->pixel(x, y);
        if (t1 > t0 + 1e-4) {
          ++hits;
          EXPECT_NEAR(en.w, t0, 1e-4);
          EXPECT_NEAR(ex.w, t1, 1e-4);
          const glm::dvec3 pe = o + t0 * d;
          EXPECT_NEAR(en.x, pe.x, 1e-4);
          EXPECT_NEAR(en.z, pe.z, 1e-4);
        } else if (t1 < t0 - 1e-4) {
          ++misses;
          EXPECT_LT(en.w, 0.0f);
        }
      }
    }
    EXPECT_GT(hits, 0);
    if (eye.z > 1.0) {
      EXPECT_GT(misses, 0);
    } else {
      // Camera inside the volume: every ray enters on the near plane.
      EXPECT_EQ(misses, 0);
      EXPECT_NEAR(keep.entry.data()->pixel(16, 8).w,
                  cam.ray((16.5 / 33) * 2 - 1, (8.5 / 17) * 2 - 1, 33.0 / 17.0).tNear, 1e-5);
    }
  }
}

namespace {
// A source whose volume the test swaps between evaluations.
class SwappableVolume : public Processor {
 public:
  SwappableVolume() { addPort(out); }
  const ProcessorInfo& info() const override {
    static ProcessorInfo i{"SwappableVolume", "", "test", "", false, false};
    return i;
  }
  void process(EvaluationContext&) override { out.setData(volume); }
  DataOutport<Volume> out{"volume", ""};
  std::shared_ptr<Volume> volume;
};
}  // namespace

// A new volume with the same box (a sequence frame) republishes the same images; another box or
// camera recomputes them.
TEST_P(EntryExitPointsTest, ANewVolumeWithTheSameBoxReusesTheImages) {
  auto ctx = glEvaluationContext(GetParam());
  Network net;
  auto& src = static_cast<SwappableVolume&>(net.add("src", std::make_unique<SwappableVolume>()));
  auto& eep = static_cast<EntryExitPoints&>(net.add("eep", std::make_unique<EntryExitPoints>()));
  auto& keep = static_cast<KeepEntryExit&>(net.add("keep", std::make_unique<KeepEntryExit>()));
  net.connect("src.volume", "eep.volume");
  net.connect("eep.entry", "keep.entry");
  net.connect("eep.exit", "keep.exit");
  eep.imageSize.set({24, 16});
  src.volume = io::generateVolume(io::VolumeGenerator::Blob, {16, 16, 16}, VoxelFormat::U8, 1);
  Evaluator(net).evaluate(*ctx);
  const auto first = keep.entryImage;
  src.volume = io::generateVolume(io::VolumeGenerator::Noise, {16, 16, 16}, VoxelFormat::U8, 2);
  net.get("src").invalidate(InvalidationLevel::Output);
  Evaluator(net).evaluate(*ctx);
  EXPECT_EQ(keep.entryImage, first);  // same box, same camera: the same images
  auto stretched = io::generateVolume(io::VolumeGenerator::Noise, {16, 16, 16}, VoxelFormat::U8, 2);
  stretched->setSpacing({0.1, 0.05, 0.05});
  src.volume = stretched;
  net.get("src").invalidate(InvalidationLevel::Output);
  Evaluator(net).evaluate(*ctx);
  EXPECT_NE(keep.entryImage, first);
  const auto second = keep.entryImage;
  Camera cam = eep.camera.get();
  ASSERT_EQ(cam.fit, CameraFit::Volume);  // the default frames the volume
  cam.azimuth += 10.0;
  eep.camera.set(cam);
  Evaluator(net).evaluate(*ctx);
  EXPECT_NE(keep.entryImage, second);
  const auto third = keep.entryImage;
  cam.fit = CameraFit::None;  // an explicit camera
  cam.lookFrom = {0.1, 0.0, 3.0};
  eep.camera.set(cam);
  Evaluator(net).evaluate(*ctx);
  EXPECT_NE(keep.entryImage, third);
}

VOXFLOW_INSTANTIATE_BACKENDS(EntryExitPointsTest);

TEST_P(EntryExitPointsTest, GeometryDepthEndsTheRaysWhereTheGeometryIs) {
  // A tilted plane inside the volume drawn into a depth buffer with the camera's own projection
  // (as a host application's geometry would be): exit points stop on it, entry points stay.
  auto ctx = glEvaluationContext(GetParam());
  auto vol = io::generateVolume(io::VolumeGenerator::SphereShell, {16, 16, 16}, VoxelFormat::U8, 1);
  const glm::ivec2 size(24, 18);
  const double aspect = double(size.x) / size.y;
  for (Projection projection : {Projection::Perspective, Projection::Orthographic}) {
    Camera cam;
    cam.projection = projection;
    cam.lookFrom = {0.3, 0.2, 2.5};
    cam.nearPlane = 0.5;
    cam.farPlane = 10.0;
    const glm::dmat4 viewProj = cam.projectionMatrix(aspect) * cam.viewMatrix();
    // The plane n.p = c, crossing the volume's middle; half the pixels see the far plane only.
    const glm::dvec3 n = glm::normalize(glm::dvec3(0.2, 0.1, 1.0));
    const double c = 0.05;
    auto depthImage = std::make_shared<Image>(size, PixelFormat::RGBA32F);
    std::vector<float> depth(std::size_t(size.x) * size.y, 1.0f);
    std::vector<double> tPlane(depth.size(), 1e30);
    for (int y = 0; y < size.y; ++y) {
      for (int x = 0; x < size.x / 2; ++x) {
        const auto ray = cam.ray((x + 0.5) / size.x * 2 - 1, (y + 0.5) / size.y * 2 - 1, aspect);
        const double t = (c - glm::dot(n, ray.origin)) / glm::dot(n, ray.direction);
        const glm::dvec4 clip = viewProj * glm::dvec4(ray.origin + t * ray.direction, 1.0);
        const std::size_t i = std::size_t(y) * size.x + x;
        depth[i] = static_cast<float>(0.5 * (clip.z / clip.w) + 0.5);
        tPlane[i] = t;
      }
    }
    depthImage->setDepth(depth);

    Network net;
    net.add("src", std::make_unique<FixedVolume>(vol));
    net.add("depth", std::make_unique<FixedImage>(depthImage));
    auto& eep = static_cast<EntryExitPoints&>(net.add("eep", std::make_unique<EntryExitPoints>()));
    auto& keep = static_cast<KeepEntryExit&>(net.add("keep", std::make_unique<KeepEntryExit>()));
    auto& plain =
        static_cast<EntryExitPoints&>(net.add("plain", std::make_unique<EntryExitPoints>()));
    auto& keepPlain =
        static_cast<KeepEntryExit&>(net.add("keepPlain", std::make_unique<KeepEntryExit>()));
    net.connect("src.volume", "eep.volume");
    net.connect("depth.image", "eep.geometryDepth");
    net.connect("eep.entry", "keep.entry");
    net.connect("eep.exit", "keep.exit");
    net.connect("src.volume", "plain.volume");
    net.connect("plain.entry", "keepPlain.entry");
    net.connect("plain.exit", "keepPlain.exit");
    for (EntryExitPoints* p : {&eep, &plain}) {
      p->camera.set(cam);
      p->imageSize.set(size);
    }
    Evaluator(net).evaluate(*ctx);
    int clipped = 0;
    for (int y = 0; y < size.y; ++y) {
      for (int x = 0; x < size.x; ++x) {
        const std::size_t i = std::size_t(y) * size.x + x;
        const glm::vec4 en = keep.entry.data()->pixel(x, y);
        const glm::vec4 ex = keep.exit.data()->pixel(x, y);
        const glm::vec4 en0 = keepPlain.entry.data()->pixel(x, y);
        const glm::vec4 ex0 = keepPlain.exit.data()->pixel(x, y);
        if (en0.w < 0) continue;  // misses the box either way
        const double expected = std::min<double>(ex0.w, tPlane[i]);
        if (expected <= en0.w) {
          EXPECT_LT(en.w, 0.0f) << x << "," << y;  // the geometry is in front of the volume
          continue;
        }
        EXPECT_NEAR(en.w, en0.w, 1e-6);
        EXPECT_NEAR(ex.w, expected, 2e-4) << x << "," << y;
        if (tPlane[i] < ex0.w - 1e-3) ++clipped;
      }
    }
    EXPECT_GT(clipped, 20) << "projection " << int(projection);
  }
}
