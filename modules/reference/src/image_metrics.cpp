#include "voxflow/reference/image_metrics.hpp"

#include <cmath>
#include <cstdio>
#include <limits>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include "voxflow/core/error.hpp"

namespace voxflow::reference {

namespace OIIO = OIIO_NAMESPACE;

namespace {
void checkSizes(const Image& a, const Image& b) {
  if (a.size() != b.size()) {
    throw Error("images differ in size: " + std::to_string(a.size().x) + " x " +
                std::to_string(a.size().y) + " and " + std::to_string(b.size().x) + " x " +
                std::to_string(b.size().y));
  }
}
OIIO::ImageBuf wrap(const Image& img) {
  OIIO::ImageSpec spec(img.size().x, img.size().y, 4, OIIO::TypeDesc::FLOAT);
  return OIIO::ImageBuf(spec, const_cast<float*>(img.color().data()));
}
}  // namespace

std::string ImageMetrics::summary() const {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "RMSE %.3g  PSNR %.1f dB  max %.3g (%.2f/255)  mean %.3g  over %.2f/255: %.3f%% "
                "(%zu of %zu px)",
                rmse, psnr, maxAbs, maxAbs * 255.0, meanAbs, threshold * 255.0,
                100.0 * failFraction(), failPixels, pixels);
  return buf;
}

ImageMetrics compareImages(const Image& a, const Image& b, double threshold) {
  checkSizes(a, b);
  if (!(threshold >= 0.0)) throw Error("comparison threshold must be >= 0");
  const OIIO::ImageBuf A = wrap(a), B = wrap(b);
  const auto r = OIIO::ImageBufAlgo::compare(A, B, static_cast<float>(threshold),
                                             static_cast<float>(threshold));
  // (OpenImageIO 2.4 sets r.error whenever a pixel fails the threshold; sizes are checked above.)
  ImageMetrics m;
  m.rmse = r.rms_error;
  m.psnr = r.rms_error > 0.0 ? 20.0 * std::log10(1.0 / r.rms_error)
                             : std::numeric_limits<double>::infinity();
  m.maxAbs = r.maxerror;
  m.meanAbs = r.meanerror;
  m.pixels = a.pixelCount();
  m.failPixels = static_cast<std::size_t>(r.nfail);
  m.threshold = threshold;
  return m;
}

std::shared_ptr<Image> amplifiedDifference(const Image& a, const Image& b, double amplify) {
  checkSizes(a, b);
  const auto& pa = a.color();
  const auto& pb = b.color();
  std::vector<float> out(pa.size());
  for (std::size_t i = 0; i < pa.size(); i += 4) {
    float m = 0.0f;
    for (int c = 0; c < 3; ++c) {
      out[i + c] = static_cast<float>(std::min(1.0, std::abs(pa[i + c] - pb[i + c]) * amplify));
      m = std::max(m, std::abs(pa[i + 3] - pb[i + 3]));
    }
    // Alpha differences show up in all channels' brightness floor, the image stays opaque.
    for (int c = 0; c < 3; ++c) {
      out[i + c] = std::max(out[i + c], static_cast<float>(std::min(1.0, m * amplify)));
    }
    out[i + 3] = 1.0f;
  }
  auto img = std::make_shared<Image>(a.size(), PixelFormat::RGBA32F);
  img->setColor(std::move(out));
  return img;
}

}  // namespace voxflow::reference
