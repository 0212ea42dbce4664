#include <gtest/gtest.h>

#include "test_util.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/io/image_io.hpp"

using namespace voxflow;
using namespace voxflow::test;

namespace {
Image gradientImage() {
  Image img({5, 3}, PixelFormat::RGBA32F);
  std::vector<float> px(5 * 3 * 4);
  for (int y = 0; y < 3; ++y) {
    for (int x = 0; x < 5; ++x) {
      float* p = &px[(y * 5 + x) * 4];
      p[0] = x / 4.0f;
      p[1] = y / 2.0f;
      p[2] = 0.25f;
      p[3] = 1.0f;
    }
  }
  img.setColor(px);
  return img;
}
}  // namespace

TEST(ImageIO, PngAndExrRoundTripKeepOrientation) {
  TempDir dir;
  const Image img = gradientImage();
  for (const char* name : {"a.png", "a.exr", "a.tif"}) {
    io::writeImage(img, dir / name);
    auto back = io::readImage(dir / name);
    ASSERT_EQ(back->size(), img.size());
    const float tol = std::string(name) == "a.png" ? 0.5f / 255.0f + 1e-6f : 1e-6f;
    for (int y = 0; y < 3; ++y) {
      for (int x = 0; x < 5; ++x) {
        for (int c = 0; c < 4; ++c) {
          EXPECT_NEAR(back->pixel(x, y)[c], img.pixel(x, y)[c], tol) << name;
        }
      }
    }
  }
  EXPECT_TRUE(filesContaining(dir.path(), ".tmp").empty());
}

TEST(ImageIO, UnwritablePathLeavesNoFile) {
  TempDir dir;
  const Image img = gradientImage();
  EXPECT_THROW(io::writeImage(img, dir / "no-such-folder" / "x.png"), Error);
  EXPECT_THROW(io::writeImage(img, dir / "x.bmpx"), Error);
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}
