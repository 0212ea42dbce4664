#include "voxflow/io/image_io.hpp"


#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include "voxflow/core/error.hpp"
#include "voxflow/core/sizes.hpp"
#include "voxflow/core/workspace.hpp"

namespace voxflow::io {

namespace fs = std::filesystem;
namespace OIIO = OIIO_NAMESPACE;

const std::vector<std::string>& imageWriteExtensions() {
  static const std::vector<std::string> e{".png", ".exr", ".tif", ".tiff"};
  return e;
}

void writeImage(const Image& image, const fs::path& file) {
  ErrorContext c;
  c.file = file.string();
  std::string ext = file.extension().string();
  for (char& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  OIIO::TypeDesc type;
  if (ext == ".png") {
    type = OIIO::TypeDesc::UINT8;
  } else if (ext == ".exr" || ext == ".tif" || ext == ".tiff") {
    type = OIIO::TypeDesc::FLOAT;
  } else {
    throw Error("unsupported image extension '" + ext + "' (supported: .png, .exr, .tif, .tiff)", c,
                ErrorKind::Output);
  }
  checkWritable(file);
  auto out = OIIO::ImageOutput::create(file.string());
  if (!out) {
    throw Error("OpenImageIO cannot write this format: " + OIIO::geterror(), c, ErrorKind::Output);
  }
  const glm::ivec2 size = image.size();
  OIIO::ImageSpec spec(size.x, size.y, 4, type);
  spec.attribute("Software", "voxflow");
  if (ext == ".exr") spec.attribute("compression", "zip");
  // Encode into memory, then write whole-or-not-at-all (the output rule, output_file.hpp).
  std::vector<unsigned char> encoded;
  OIIO::Filesystem::IOVecOutput proxy(encoded);
  auto failWith = [&](const std::string& why) {
    throw Error("writing failed: " + why, c, ErrorKind::Output);
  };
  if (!out->set_ioproxy(&proxy)) failWith("OpenImageIO cannot encode " + ext + " in memory");
  if (!out->open(file.string(), spec)) failWith(out->geterror());
  const std::vector<float>& px = image.color();
  const auto rowBytes = static_cast<OIIO::stride_t>(size.x) * 4 * sizeof(float);
  // Rows are stored bottom-up; image files are top-down: start at the last row, stride back.
  const float* last = px.data() + static_cast<std::size_t>(size.y - 1) * size.x * 4;
  if (!out->write_image(OIIO::TypeDesc::FLOAT, last, OIIO::AutoStride, -rowBytes)) {
    failWith(out->geterror());
  }
  if (!out->close()) failWith(out->geterror());
  writeFileAtomically(file, encoded.data(), encoded.size());
}

std::shared_ptr<Image> readImage(const fs::path& file) {
  ErrorContext c;
  c.file = file.string();
  auto in = OIIO::ImageInput::open(file.string());
  if (!in) {
    throw Error(fs::exists(file) ? "cannot read image: " + OIIO::geterror() : "image not found", c);
  }
  const OIIO::ImageSpec& spec = in->spec();
  const int channels = spec.nchannels;
  if (spec.width <= 0 || spec.height <= 0 || channels <= 0) {
    throw Error("the image has no pixels (" + std::to_string(spec.width) + " x " +
                    std::to_string(spec.height) + ", " + std::to_string(channels) + " channels)",
                c);
  }
  const std::uint64_t rawBytes =
      checkedProduct({spec.width, spec.height, channels, 4}, file.string() + ": the image size");
  requireMemory(rawBytes + checkedProduct({spec.width, spec.height, 32}, file.string()),
                "the image '" + file.string() + "' (" + std::to_string(spec.width) + " x " +
                    std::to_string(spec.height) + " x " + std::to_string(channels) + ")");
  std::vector<float> raw(static_cast<std::size_t>(spec.width) * spec.height * channels);
  if (!in->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, raw.data())) {
    throw Error("cannot read image: " + in->geterror(), c);
  }
  // An 8-bit file stays an 8-bit image (its values are k/255 either way).
  const PixelFormat format =
      spec.format == OIIO::TypeDesc::UINT8 ? PixelFormat::RGBA8 : PixelFormat::RGBA32F;
  auto image = std::make_shared<Image>(glm::ivec2(spec.width, spec.height), format);
  std::vector<float> rgba(static_cast<std::size_t>(spec.width) * spec.height * 4, 1.0f);
  for (int y = 0; y < spec.height; ++y) {
    for (int x = 0; x < spec.width; ++x) {
      const std::size_t src = (static_cast<std::size_t>(y) * spec.width + x) * channels;
      const std::size_t dst = (static_cast<std::size_t>(spec.height - 1 - y) * spec.width + x) * 4;
      for (int k = 0; k < 4; ++k) {
        if (k < channels && (channels != 2 || k == 0)) {
          rgba[dst + k] = raw[src + k];
        } else if (k < 3) {
          rgba[dst + k] = raw[src];  // grey
        }
      }
      if (channels == 2) rgba[dst + 3] = raw[src + 1];
    }
  }
  image->setColor(std::move(rgba));
  return image;
}

}  // namespace voxflow::io
