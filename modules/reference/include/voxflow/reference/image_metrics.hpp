#pragma once
// Image differences on linear premultiplied RGBA (all four channels), computed with
// OpenImageIO's ImageBufAlgo::compare.
#include <memory>
#include <string>

#include "voxflow/core/image.hpp"

namespace voxflow::reference {

struct ImageMetrics {
  double rmse = 0.0;     // root mean square error over all channels
  double psnr = 0.0;     // 20 log10(1 / rmse), dB; infinite for identical images
  double maxAbs = 0.0;   // largest absolute channel difference
  double meanAbs = 0.0;  // mean absolute channel difference
  std::size_t pixels = 0;
  std::size_t failPixels = 0;  // pixels with a channel differing by more than `threshold`
  double threshold = 1.0 / 255.0;
  double failFraction() const {
    return pixels ? static_cast<double>(failPixels) / static_cast<double>(pixels) : 0.0;
  }
  // One line: "RMSE 0.0012  PSNR 58.4 dB  max 0.0071 (1.8/255)  over 1/255: 0.52% (1365 px)"
  std::string summary() const;
};

// Throws voxflow::Error when the sizes differ or `threshold` is negative.
ImageMetrics compareImages(const Image& a, const Image& b, double threshold = 1.0 / 255.0);

// |a - b| * amplify per colour channel, opaque, for looking at where images differ.
std::shared_ptr<Image> amplifiedDifference(const Image& a, const Image& b, double amplify);

}  // namespace voxflow::reference
