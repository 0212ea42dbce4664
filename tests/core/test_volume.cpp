#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "voxflow/core/camera.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/core/transfer_function.hpp"
#include "voxflow/core/volume.hpp"

using namespace voxflow;

TEST(Volume, CheckedVoxelCountRejectsBadDimensions) {
  EXPECT_EQ(checkedVoxelCount({2, 3, 4}, VoxelFormat::U16, "v"), 24u);
  EXPECT_THROW(checkedVoxelCount({0, 3, 4}, VoxelFormat::U8, "v"), Error);
  EXPECT_THROW(checkedVoxelCount({-2, 3, 4}, VoxelFormat::U8, "v"), Error);
  try {
    checkedVoxelCount({1LL << 40, 1LL << 40, 1LL << 40}, VoxelFormat::F32, "header");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("overflow"), std::string::npos);
  }
}

TEST(Volume, SpacingAndGeometry) {
  Volume v({4, 2, 8}, VoxelFormat::U8, std::vector<std::byte>(64));
  EXPECT_THROW(v.setSpacing({0.0, 1.0, 1.0}), Error);
  EXPECT_THROW(v.setSpacing({-1.0, 1.0, 1.0}), Error);
  v.setSpacing({0.5, 1.0, 0.25});
  EXPECT_DOUBLE_EQ(v.referenceLength(), 0.25);
  const glm::dvec4 corner = v.textureToWorld() * glm::dvec4(0, 0, 0, 1);
  const glm::dvec4 far = v.textureToWorld() * glm::dvec4(1, 1, 1, 1);
  EXPECT_DOUBLE_EQ(corner.x, -1.0);  // centred: extent 2 x 2 x 2
  EXPECT_DOUBLE_EQ(far.z, 1.0);
}

TEST(Volume, RangesSkipNonFiniteValues) {
  std::vector<float> f{1.0f,  std::numeric_limits<float>::quiet_NaN(),
                       -3.0f, std::numeric_limits<float>::infinity(),
                       2.0f,  0.0f,
                       0.5f,  0.25f};
  std::vector<std::byte> bytes(f.size() * 4);
  std::memcpy(bytes.data(), f.data(), bytes.size());
  Volume v({2, 2, 2}, VoxelFormat::F32, std::move(bytes));
  v.computeRanges();
  EXPECT_EQ(v.nonFiniteCount(), 2u);
  EXPECT_DOUBLE_EQ(v.dataRange().min, -3.0);
  EXPECT_DOUBLE_EQ(v.dataRange().max, 2.0);
}

TEST(Volume, DataSizeMustMatch) {
  EXPECT_THROW(Volume({2, 2, 2}, VoxelFormat::U16, std::vector<std::byte>(8)), Error);
}

TEST(TransferFunction, EvaluatesAndBuildsOpticalDepthLut) {
  TransferFunction tf({{0.0, {0, 0, 0, 0}}, {1.0, {1, 0.5, 0, 1}}});
  EXPECT_NEAR(tf.evaluate(0.5).a, 0.5, 1e-12);
  EXPECT_NEAR(tf.evaluate(-1.0).a, 0.0, 1e-12);
  const auto lut = tf.opticalDepthLut(5);
  ASSERT_EQ(lut.size(), 5u);
  EXPECT_FLOAT_EQ(lut[0].a, 0.0f);
  EXPECT_NEAR(lut[2].a, -std::log(0.5), 1e-6);          // alpha 0.5
  EXPECT_EQ(lut[4].a, TransferFunction::kOpaqueDepth);  // alpha 1: opaque, finite
  EXPECT_TRUE(tf.contributes(0.1, 0.2));
  EXPECT_FALSE(TransferFunction({{0.0, {1, 1, 1, 0}}, {0.5, {1, 1, 1, 0}}, {0.6, {1, 1, 1, 1}}})
                   .contributes(0.0, 0.4));
  EXPECT_THROW(TransferFunction({{0.5, {1, 1, 1, 2}}}), Error);
}

TEST(Camera, RaysMatchTheProjection) {
  Camera c;
  c.lookFrom = {0, 0, 4};
  const auto centre = c.ray(0, 0, 1.0);
  EXPECT_NEAR(centre.direction.z, -1.0, 1e-12);
  EXPECT_NEAR(centre.tNear, c.nearPlane, 1e-12);
  // A ray through NDC (1, 1) projects back to (1, 1).
  const auto r = c.ray(1.0, 1.0, 2.0);
  const glm::dvec4 p =
      c.projectionMatrix(2.0) * c.viewMatrix() * glm::dvec4(r.origin + 3.0 * r.direction, 1.0);
  EXPECT_NEAR(p.x / p.w, 1.0, 1e-9);
  EXPECT_NEAR(p.y / p.w, 1.0, 1e-9);
  c.projection = Projection::Orthographic;
  const auto o = c.ray(1.0, 0.0, 1.0);
  EXPECT_NEAR(o.origin.x, 0.5 * c.orthoHeight, 1e-12);
  EXPECT_NEAR(o.origin.z, 4.0 - c.nearPlane, 1e-12);
}
