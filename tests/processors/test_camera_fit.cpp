// Cameras that find the volume (issue 17): `fit: volume` frames the volume's bounding sphere
// from any direction and aspect, as VTK's ResetCamera does; `--set` on a map merges keys; and a
// source reads its file when one is set (never a silently generated picture).
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <glm/gtc/matrix_transform.hpp>

#include "test_util.hpp"
#include "voxflow/core/camera.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/core/property.hpp"
#include "voxflow/io/image_io.hpp"

using namespace voxflow;
using namespace voxflow::test;

namespace {

std::string replacedOnce(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) s.replace(pos, from.size(), to);
  return s;
}

// Normalised device coordinates of `p` seen by `c` at `aspect`.
glm::dvec3 ndc(const Camera& c, double aspect, const glm::dvec3& p) {
  const glm::dvec4 clip = c.projectionMatrix(aspect) * c.viewMatrix() * glm::dvec4(p, 1.0);
  return glm::dvec3(clip) / clip.w;
}

}  // namespace

TEST(CameraFit, FramesTheBoundingSphereFromAnyDirectionAndAspect) {
  // A head-sized box in millimetres, far from the origin, and a unit box.
  const struct {
    glm::dvec3 lo, hi;
  } boxes[] = {{{-90.5, -125.5, -71.5}, {90.5, 91.5, 109.5}},
               {{-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5}}};
  for (const auto& box : boxes) {
    const glm::dvec3 centre = 0.5 * (box.lo + box.hi);
    const double radius = 0.5 * glm::length(box.hi - box.lo);
    for (const Projection projection : {Projection::Perspective, Projection::Orthographic}) {
      for (const double aspect : {0.5, 1.0, 2.0}) {
        for (const glm::dvec2 turn :
             {glm::dvec2(0, 0), glm::dvec2(30, 20), glm::dvec2(-120, 80), glm::dvec2(90, -100)}) {
          Camera c = Camera::fitVolume();
          c.projection = projection;
          c.viewDirection = {0.2, -1.0, 0.1};
          c.up = {0, 0, 1};
          c.azimuth = turn.x;
          c.elevation = turn.y;
          const Camera placed = c.placedAround(centre, radius, aspect);
          ASSERT_EQ(placed.fit, CameraFit::None);
          EXPECT_NEAR(glm::length(placed.lookTo - centre), 0.0, 1e-9 * radius);
          double widest = 0.0;
          for (int k = 0; k < 8; ++k) {
            const glm::dvec3 corner(k & 1 ? box.hi.x : box.lo.x, k & 2 ? box.hi.y : box.lo.y,
                                    k & 4 ? box.hi.z : box.lo.z);
            const glm::dvec3 p = ndc(placed, aspect, corner);
            EXPECT_LT(std::abs(p.x), 1.0);
            EXPECT_LT(std::abs(p.y), 1.0);
            EXPECT_GT(p.z, -1.0);  // between near and far
            EXPECT_LT(p.z, 1.0);
            widest = std::max({widest, std::abs(p.x), std::abs(p.y)});
          }
          EXPECT_GT(widest, 0.5) << "the volume fills a good part of the view";
        }
      }
    }
  }
  // Azimuth turns about up as VTK's does: from +z looking down -z, azimuth 90 looks along -x.
  Camera c = Camera::fitVolume();
  c.azimuth = 90;
  const Camera placed = c.placedAround(glm::dvec3(0), 1.0, 1.0);
  EXPECT_NEAR(glm::length(placed.forward() - glm::dvec3(-1, 0, 0)), 0.0, 1e-12);
  // A distance in radii.
  c.distance = 4.0;
  EXPECT_NEAR(glm::length(c.placedAround(glm::dvec3(0), 2.0, 1.0).lookFrom), 8.0, 1e-12);
  // Degenerate settings are errors, not pictures.
  c.viewDirection = {0, 1, 0};
  EXPECT_THROW(c.validate(), Error);
  c.viewDirection = {0, 0, -1};
  EXPECT_THROW(c.placedAround(glm::dvec3(0), 0.0, 1.0), Error);
}

TEST(CameraFit, YamlSaysOnePlacementOrTheOther) {
  CameraProperty cam("camera", "Camera", Camera::fitVolume(), "help");
  cam.fromYaml(YAML::Load("{fit: volume, viewDirection: [1, 0, 0], up: [0, 0, 1], azimuth: 15}"));
  EXPECT_EQ(cam.get().fit, CameraFit::Volume);
  EXPECT_EQ(cam.get().azimuth, 15.0);
  CameraProperty back("camera", "Camera", Camera{}, "help");
  back.fromYaml(cam.toYaml());
  EXPECT_EQ(back.get(), cam.get());
  const std::string m =
      errorMessage([&] { cam.fromYaml(YAML::Load("{fit: volume, lookFrom: [0, 0, 5]}")); });
  EXPECT_NE(m.find("not both"), std::string::npos) << m;
}

TEST(CameraFit, SetMergesMapKeysAndSwitchesPlacement) {
  TempDir dir;
  writeFile(dir / "w.vfw",
            replacedOnce(smallWorkspace("out.png"), "      imageSize: [48, 48]\n",
                         "      imageSize: [48, 48]\n      camera: {lookFrom: [0, 2, 3], lookTo: "
                         "[0, 0, 0], up: [0, 1, 0], fovY: 30}\n"));
  auto saved = [&](const std::string& set) {
    const auto r =
        runCli({"save", (dir / "w.vfw").string(), "--set", set, "-o", (dir / "s.vfw").string()});
    EXPECT_EQ(r.code, 0) << r.err;
    return YAML::LoadFile((dir / "s.vfw").string())["processors"]["eep"]["properties"]["camera"];
  };
  YAML::Node c = saved("eep.camera={fovY: 18}");
  EXPECT_EQ(c["fovY"].as<double>(), 18.0);
  EXPECT_EQ(c["lookFrom"][1].as<double>(), 2.0) << "the other keys are kept";
  c = saved("eep.camera={azimuth: 30}");
  EXPECT_EQ(c["fit"].as<std::string>(), "volume") << "fit keys switch to the volume placement";
  EXPECT_FALSE(c["lookFrom"]);
  EXPECT_EQ(c["fovY"].as<double>(), 30.0);
}

TEST(CameraFit, AWorkspaceWithoutACameraFramesAFileVolumeWhole) {
  // A volume in millimetres far from the origin: the default camera (fit: volume) shows it
  // whole; the source reads the file because 'file' is set (mode auto).
  TempDir dir;
  std::string data(32 * 32 * 32, '\0');
  for (int z = 4; z < 28; ++z)
    for (int y = 4; y < 28; ++y)
      for (int x = 4; x < 28; ++x) data[static_cast<std::size_t>((z * 32 + y) * 32 + x)] = '\xc8';
  writeFile(dir / "v.nrrd",
            "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 32 32 32\nspace: RAS\nspace directions: "
            "(3,0,0) (0,3,0) (0,0,3)\nspace origin: (400,-300,250)\nencoding: raw\n\n" +
                data);
  writeFile(dir / "w.vfw", replacedOnce(smallWorkspace("out.png"), "      generator: blob\n",
                                        "      file: v.nrrd\n"));
  const auto r = runCli({"run", (dir / "w.vfw").string(), "-q"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto image = io::readImage(dir / "out.png");
  int covered = 0, edge = 0;
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 48; ++x) {
      const glm::vec4 px = image->pixel(x, y);  // over an opaque black background
      const bool on = px.r + px.g + px.b > 0.03f;
      covered += on;
      edge += on && (x == 0 || y == 0 || x == 47 || y == 47);
    }
  EXPECT_GT(covered, 48 * 48 / 10) << "the volume is in view";
  EXPECT_EQ(edge, 0) << "and whole";
  // An explicit generator with a file set is an error naming both, in validate and run.
  writeFile(dir / "g.vfw", replacedOnce(smallWorkspace("out2.png"), "      generator: blob\n",
                                        "      mode: generator\n      file: v.nrrd\n"));
  for (const char* cmd : {"validate", "run"}) {
    const auto g = runCli({cmd, (dir / "g.vfw").string()});
    EXPECT_EQ(g.code, 1) << cmd;
    EXPECT_NE(g.err.find("'file' is set"), std::string::npos) << g.err;
    EXPECT_NE(g.err.find("mode: file"), std::string::npos) << g.err;
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "out2.png"));
}
