#include <gtest/gtest.h>

#include "voxflow/core/error.hpp"
#include "voxflow/core/light_field_camera.hpp"
#include "voxflow/core/property.hpp"

using namespace voxflow;

namespace {

LightFieldCamera portraitLike() {
  LightFieldCamera lf;
  lf.centre.lookFrom = {0.3, 0.2, 2.5};
  lf.centre.lookTo = {0.0, 0.05, 0.0};
  lf.centre.fovY = 14.0;
  lf.cols = 8;
  lf.rows = 6;
  lf.viewCone = 40.0;
  return lf;
}

// Normalised device coordinates of world point p in `c` for an image of `aspect`.
glm::dvec2 project(const Camera& c, double aspect, const glm::dvec3& p) {
  const glm::dvec4 clip = c.projectionMatrix(aspect) * c.viewMatrix() * glm::dvec4(p, 1.0);
  return glm::dvec2(clip) / clip.w;
}

}  // namespace

TEST(LightFieldCamera, FocalPlanePointsLandOnTheSamePixelInEveryView) {
  for (Parallax parallax : {Parallax::Horizontal, Parallax::Full}) {
    for (ViewSpread spread : {ViewSpread::ViewCone, ViewSpread::Baseline}) {
      LightFieldCamera lf = portraitLike();
      lf.parallax = parallax;
      lf.spread = spread;
      lf.baseline = 0.4;
      lf.validate();
      const Camera& c = lf.centre;
      const glm::dvec3 f = c.forward();
      const glm::dvec3 r = glm::normalize(glm::cross(f, c.up));
      const glm::dvec3 u = glm::cross(r, f);
      const double aspect = 0.75;
      const glm::dvec3 focal = c.lookFrom + f * lf.focalPlaneDistance();
      for (const glm::dvec2 at :
           {glm::dvec2(0.0), glm::dvec2(0.1, -0.07), glm::dvec2(-0.2, 0.15)}) {
        const glm::dvec3 p = focal + r * at.x + u * at.y;
        const glm::dvec2 first = project(lf.view(0), aspect, p);
        for (int v = 1; v < lf.viewCount(); ++v) {
          const Camera view = lf.view(v);
          EXPECT_NEAR(glm::length(project(view, aspect, p) - first), 0.0, 1e-9) << v;
          EXPECT_NEAR(glm::length(view.forward() - f), 0.0, 1e-12) << "no toe-in";
          // The ray through that pixel passes through p (ray and matrices agree, shift included).
          const Camera::Ray ray = view.ray(first.x, first.y, aspect);
          const glm::dvec3 toP = p - ray.origin;
          EXPECT_NEAR(glm::length(glm::cross(ray.direction, glm::normalize(toP))), 0.0, 1e-9);
        }
      }
    }
  }
}

TEST(LightFieldCamera, DisparityChangesSignAtTheFocalPlane) {
  const LightFieldCamera lf = portraitLike();
  const Camera& c = lf.centre;
  const double d = lf.focalPlaneDistance();
  auto disparity = [&](double depth) {
    const glm::dvec3 p = c.lookFrom + c.forward() * depth;
    return project(lf.view(lf.viewCount() - 1), 1.0, p).x - project(lf.view(0), 1.0, p).x;
  };
  EXPECT_GT(std::abs(disparity(0.7 * d)), 1e-3);
  EXPECT_GT(std::abs(disparity(1.4 * d)), 1e-3);
  EXPECT_LT(disparity(0.7 * d) * disparity(1.4 * d), 0.0);
  EXPECT_NEAR(disparity(d), 0.0, 1e-12);
}

TEST(LightFieldCamera, ViewOrderAndSpread) {
  LightFieldCamera lf = portraitLike();
  // Horizontal: all 48 eyes on one line, left to right, the outermost a baseline apart.
  EXPECT_NEAR(lf.eyeOffset(0).x, -0.5 * lf.baselineWorld(), 1e-12);
  EXPECT_NEAR(lf.eyeOffset(47).x, 0.5 * lf.baselineWorld(), 1e-12);
  EXPECT_EQ(lf.eyeOffset(20).y, 0.0);
  EXPECT_LT(lf.eyeOffset(20).x, lf.eyeOffset(21).x);
  EXPECT_NEAR(lf.baselineWorld(), 2.0 * lf.focalPlaneDistance() * std::tan(glm::radians(20.0)),
              1e-12);
  // Full parallax: view v = row * cols + col, row 0 at the bottom.
  lf.parallax = Parallax::Full;
  EXPECT_LT(lf.eyeOffset(0).y, 0.0);
  EXPECT_GT(lf.eyeOffset(47).y, 0.0);
  EXPECT_EQ(lf.eyeOffset(8).x, lf.eyeOffset(0).x);
  // One view: the centre camera itself.
  LightFieldCamera one = portraitLike();
  one.cols = one.rows = 1;
  EXPECT_EQ(one.view(0), one.centre);
  EXPECT_THROW(lf.view(48), Error);
}

// Eye spacing: evenly in angle (as HoloPlay and Looking Glass's tools place their cameras: view
// i of n looks from angle (i / (n - 1) - 0.5) * viewCone at the focal point), or evenly along
// the baseline; the outermost eyes are the same either way.
TEST(LightFieldCamera, EyesAreSpacedEvenlyInAngleOrAlongTheBaseline) {
  LightFieldCamera lf = portraitLike();  // 48 views over a 40 degree cone
  ASSERT_EQ(lf.eyeSpacing, EyeSpacing::Angle);
  const double d = lf.focalPlaneDistance();
  for (int i = 0; i < 48; ++i) {
    const double angle = glm::radians((i / 47.0 - 0.5) * 40.0);
    EXPECT_NEAR(std::atan2(lf.eyeOffset(i).x, d), angle, 1e-12) << i;
  }
  LightFieldCamera even = lf;
  even.eyeSpacing = EyeSpacing::Baseline;
  for (int i = 0; i < 48; ++i) {
    EXPECT_NEAR(even.eyeOffset(i).x, (i / 47.0 - 0.5) * lf.baselineWorld(), 1e-12) << i;
  }
  EXPECT_NEAR(even.eyeOffset(0).x, lf.eyeOffset(0).x, 1e-12);
  EXPECT_NEAR(even.eyeOffset(47).x, lf.eyeOffset(47).x, 1e-12);
  EXPECT_GT(std::abs(even.eyeOffset(12).x - lf.eyeOffset(12).x), 1e-3 * lf.baselineWorld());
  // Full parallax spaces rows the same way; the YAML names the choice.
  lf.parallax = Parallax::Full;
  lf.cols = 8;
  lf.rows = 6;
  EXPECT_NEAR(std::atan2(lf.eyeOffset(0).y, d), glm::radians(-20.0), 1e-12);
  const YAML::Node n = ValueCodec<LightFieldCamera>::encode(even);
  EXPECT_EQ(n["eyeSpacing"].Scalar(), "baseline");
  EXPECT_EQ(ValueCodec<LightFieldCamera>::decode(n), even);
  YAML::Node bad = n;
  bad["eyeSpacing"] = "random";
  EXPECT_THROW(ValueCodec<LightFieldCamera>::decode(bad), std::exception);
}

TEST(LightFieldCamera, RejectsBadSettingsAndRoundTripsThroughYaml) {
  LightFieldCamera lf = portraitLike();
  lf.cols = 0;
  EXPECT_THROW(lf.validate(), Error);
  lf = portraitLike();
  lf.centre.projection = Projection::Orthographic;
  EXPECT_THROW(lf.validate(), Error);
  lf = portraitLike();
  lf.viewCone = 180.0;
  EXPECT_THROW(lf.validate(), Error);
  lf = portraitLike();
  lf.parallax = Parallax::Full;
  lf.spread = ViewSpread::Baseline;
  lf.baseline = 0.25;
  lf.focalDistance = 2.0;
  const LightFieldCamera back =
      ValueCodec<LightFieldCamera>::decode(ValueCodec<LightFieldCamera>::encode(lf));
  EXPECT_EQ(back, lf);
  EXPECT_THROW(ValueCodec<LightFieldCamera>::decode(YAML::Load("{views: [2, 2], nope: 1}")),
               std::exception);
  EXPECT_THROW(parallaxFromString("diagonal"), Error);
  // An orthographic camera cannot be shifted.
  Camera c;
  c.projection = Projection::Orthographic;
  c.shift = {0.1, 0.0};
  EXPECT_THROW(c.validate(), Error);
}
