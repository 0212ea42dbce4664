// Looking Glass calibration: parsing visual.json, the derived uniforms against the worked
// example in docs/lookingglass.md, presets, their cameras, and quilt file names.
#include <gtest/gtest.h>

#include <cmath>

#include "voxflow/core/error.hpp"
#include "voxflow/lookingglass/calibration.hpp"

using namespace voxflow;
using namespace voxflow::lookingglass;

namespace {

const char* kPortraitJson = R"({
  "configVersion": "3.0",
  "serial": "LKG-P00000",
  "pitch": {"value": 52.58013153076172},
  "slope": {"value": -7.145165920257568},
  "center": {"value": 0.15018756687641144},
  "viewCone": {"value": 40.0},
  "invView": {"value": 1.0},
  "verticalAngle": {"value": 0.0},
  "DPI": {"value": 324.0},
  "screenW": {"value": 1536.0},
  "screenH": {"value": 2048.0},
  "flipImageX": {"value": 0.0},
  "flipImageY": {"value": 0.0},
  "flipSubp": {"value": 0.0}
})";

// The view of sub-pixel k of pixel (px, py) (py from the bottom), straight from the formulas.
double viewFraction(const Calibration& c, int px, int py, int k) {
  const double w = c.screenW, h = c.screenH;
  const double pitchU = c.pitch * w / c.dpi * std::cos(std::atan(1.0 / c.slope));
  const double tiltU = h / (w * c.slope);
  const double u = (px + 0.5) / w, v = (py + 0.5) / h;
  const double a = (u + k / (3.0 * w) + v * tiltU) * pitchU - c.center;
  const double p = a - std::floor(a);
  return c.invView ? 1.0 - p : p;
}

}  // namespace

TEST(Calibration, DerivedUniformsMatchTheWorkedExample) {
  const Calibration c = parseCalibration(kPortraitJson);
  EXPECT_EQ(c.serial, "LKG-P00000");
  EXPECT_TRUE(c.invView);
  const DerivedUniforms u = deriveUniforms(c);
  EXPECT_NEAR(u.pitchU, 246.8628039, 1e-6);
  EXPECT_NEAR(u.tiltU, -0.1866063501, 1e-9);
  EXPECT_NEAR(u.subp, 2.17013889e-4, 1e-12);
  EXPECT_EQ(u.ri, 0);
  EXPECT_EQ(u.bi, 2);
  EXPECT_DOUBLE_EQ(u.displayAspect, 0.75);
  // Pixel (0, 0): t = 0.081075 (R), 0.027503 (G), 0.973930 (B): views 3, 1, 46 of 48.
  const double t[3] = {0.081075, 0.027503, 0.973930};
  const int view[3] = {3, 1, 46};
  for (int k = 0; k < 3; ++k) {
    const double f = viewFraction(c, 0, 0, k);
    EXPECT_NEAR(f, t[k], 2e-6) << k;
    EXPECT_EQ(std::min(static_cast<int>(std::floor(f * 48)), 47), view[k]) << k;
  }
  // The Portrait preset carries the same calibration.
  const Calibration& p = devicePreset("portrait").calibration;
  EXPECT_DOUBLE_EQ(deriveUniforms(p).pitchU, u.pitchU);
  // flipSubp swaps red and blue; flipImageX negates the tilt.
  Calibration f = c;
  f.flipSubp = true;
  f.flipImageX = true;
  EXPECT_EQ(deriveUniforms(f).ri, 2);
  EXPECT_EQ(deriveUniforms(f).bi, 0);
  EXPECT_DOUBLE_EQ(deriveUniforms(f).tiltU, -u.tiltU);
}

TEST(Calibration, ParsesPlainValuesDefaultsAndGen3Cells) {
  const Calibration c = parseCalibration(R"({"pitch": 44.72, "slope": -6.9, "center": 0.5,
      "DPI": 283, "screenW": 3840, "screenH": 2160, "CellPatternMode": {"value": 2},
      "subpixelCells": [{"ROffsetX": -0.31, "ROffsetY": 0.25, "GOffsetX": 0.28, "GOffsetY": 0.25,
                         "BOffsetX": 0, "BOffsetY": -0.25},
                        {"ROffsetX": -0.31, "ROffsetY": -0.25, "GOffsetX": 0.28,
                         "GOffsetY": -0.25, "BOffsetX": 0, "BOffsetY": 0.25}],
      "somethingNew": {"value": 7}})");
  EXPECT_DOUBLE_EQ(c.viewCone, 40.0);  // defaulted
  EXPECT_TRUE(c.invView);
  EXPECT_FALSE(c.flipImageX);
  EXPECT_EQ(c.cellPatternMode, 2);
  ASSERT_EQ(c.subpixelCells.size(), 2u);
  EXPECT_DOUBLE_EQ(c.subpixelCells[1].blue.y, 0.25);
  // Written back and read again: the same calibration.
  EXPECT_EQ(parseCalibration(calibrationJson(c)), c);
  EXPECT_EQ(parseCalibration(calibrationJson(devicePreset("16-gen3").calibration)),
            devicePreset("16-gen3").calibration);
}

TEST(Calibration, RejectsMalformedAndOutOfRangeValues) {
  const std::string ok =
      R"("slope": -7, "center": 0.1, "DPI": 324, "screenW": 1536, "screenH": 2048)";
  auto fails = [](const std::string& json, const std::string& needle) {
    try {
      parseCalibration(json, "my.json");
    } catch (const Error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(needle), std::string::npos) << what;
      EXPECT_NE(what.find("my.json"), std::string::npos) << what;
      return;
    }
    ADD_FAILURE() << "accepted: " << json;
  };
  fails("{\"pitch\": 52, " + ok.substr(0, ok.size()), "");  // missing closing brace
  fails("[1, 2]", "not a JSON object");
  fails("{" + ok + "}", "'pitch' is missing");
  fails("{\"pitch\": -3, " + ok + "}", "pitch must be positive");
  fails("{\"pitch\": \"abc\", " + ok + "}", "'pitch' is not a finite number");
  fails(R"({"pitch": 52, "slope": 0, "center": 0.1, "DPI": 324, "screenW": 1536, "screenH": 2048})",
        "slope must not be 0");
  fails(R"({"pitch": 52, "slope": -7, "center": 0.1, "DPI": 324, "screenW": -5, "screenH": 2048})",
        "screenW and screenH");
  fails(
      R"({"pitch": 52, "slope": -7, "center": 0.1, "DPI": 324, "screenW": 1536.5, "screenH": 2048})",
      "whole number");
  fails("{\"pitch\": 52, \"invView\": {\"value\": 2}, " + ok + "}", "'invView' must be 0 or 1");
  fails("{\"pitch\": 52, \"viewCone\": 200, " + ok + "}", "viewCone");
  fails("{\"pitch\": 52, \"CellPatternMode\": 5, " + ok + "}", "CellPatternMode");
  fails("{\"pitch\": 52, \"CellPatternMode\": 3, " + ok + "}", "needs subpixelCells");
  fails("{\"pitch\": {\"val\": 52}, " + ok + "}", "'pitch' is not a number");
  EXPECT_THROW(readCalibration("/nonexistent/visual.json"), Error);
  EXPECT_THROW(devicePreset("portrait2"), Error);
}

TEST(Calibration, PresetCamerasShareOneFocalPlaneWindow) {
  for (const DevicePreset& p : devicePresets()) {
    EXPECT_NO_THROW(p.calibration.validate()) << p.id;
    Camera centre;
    centre.lookFrom = {0.2, 0.3, 5.0};
    centre.lookTo = {0.0, 0.1, 0.0};
    const LightFieldCamera lf = deviceCamera(p, centre);
    ASSERT_NO_THROW(lf.validate()) << p.id;
    EXPECT_EQ(lf.viewCount(), p.quilt.views());
    EXPECT_EQ(lf.parallax, Parallax::Horizontal);
    EXPECT_DOUBLE_EQ(lf.centre.fovY, 14.0);
    EXPECT_DOUBLE_EQ(lf.viewCone, p.calibration.viewCone);
    const double aspect = p.quilt.aspect;
    auto project = [&](const Camera& c, const glm::dvec3& x) {
      const glm::dvec4 clip = c.projectionMatrix(aspect) * c.viewMatrix() * glm::dvec4(x, 1.0);
      return glm::dvec2(clip) / clip.w;
    };
    const glm::dvec3 f = lf.centre.forward();
    const glm::dvec3 r = glm::normalize(glm::cross(f, lf.centre.up));
    const glm::dvec3 up = glm::cross(r, f);
    const glm::dvec3 onPlane =
        lf.centre.lookFrom + f * lf.focalPlaneDistance() + 0.05 * r - 0.04 * up;
    const glm::dvec2 first = project(lf.view(0), onPlane);
    for (int v = 1; v < lf.viewCount(); ++v) {
      EXPECT_NEAR(glm::length(project(lf.view(v), onPlane) - first), 0.0, 1e-9) << p.id << " " << v;
    }
    // The outermost eyes subtend the view cone at the focal point.
    const glm::dvec3 a = lf.view(0).lookFrom, b = lf.view(lf.viewCount() - 1).lookFrom;
    const glm::dvec3 focal = lf.centre.lookFrom + f * lf.focalPlaneDistance();
    const double cone =
        glm::degrees(std::acos(glm::dot(glm::normalize(a - focal), glm::normalize(b - focal))));
    EXPECT_NEAR(cone, p.calibration.viewCone, 1e-6) << p.id;
  }
}

TEST(Calibration, QuiltFileNames) {
  EXPECT_EQ(quiltSuffix(8, 6, 0.75), "_qs8x6a0.75");
  EXPECT_EQ(quiltSuffix(5, 9, 1.77778), "_qs5x9a1.77778");
  const auto q = parseQuiltName("shot_qs11x6a0.5625.png");
  ASSERT_TRUE(q);
  EXPECT_EQ(q->cols, 11);
  EXPECT_EQ(q->rows, 6);
  EXPECT_DOUBLE_EQ(q->aspect, 0.5625);
  EXPECT_FALSE(parseQuiltName("shot.png"));
  EXPECT_FALSE(parseQuiltName("shot_qs0x6a1.png"));
  EXPECT_EQ(parseQuiltName("a_qs2x2a1_qs8x6a0.75.png")->cols, 8);  // the last one counts
  const QuiltSettings go = devicePreset("go").quilt;
  EXPECT_EQ(go.tileSize(), glm::ivec2(372, 682));
  EXPECT_DOUBLE_EQ(go.usedPortion().x, 1.0);
  const QuiltSettings padded{1000, 1000, 3, 3, 1.0};
  EXPECT_NEAR(padded.usedPortion().x, 999.0 / 1000.0, 1e-12);
}
