#include "voxflow/io/image_io.hpp"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <algorithm>
#include <cstring>

#include "byte_source.hpp"
#include "reader_util.hpp"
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

namespace {
// The pixel type a file of `extension` stores; throws for an extension voxflow does not write.
OIIO::TypeDesc storedType(std::string ext, const ErrorContext& c) {
  for (char& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  if (ext == ".png") return OIIO::TypeDesc::UINT8;
  if (ext == ".exr" || ext == ".tif" || ext == ".tiff") return OIIO::TypeDesc::FLOAT;
  throw Error("unsupported image extension '" + ext + "' (supported: .png, .exr, .tif, .tiff)", c,
              ErrorKind::Output);
}
}  // namespace

void writeImage(const Image& image, const fs::path& file) {
  ErrorContext c;
  c.file = file.string();
  std::vector<unsigned char> encoded;
  try {
    storedType(file.extension().string(), c);
    checkWritable(file);
    encoded = encodeImage(image, file.extension().string());
  } catch (const Error& e) {
    throw e.withContext(c);
  }
  writeFileAtomically(file, encoded.data(), encoded.size());
}

std::vector<unsigned char> encodeImage(const Image& image, const std::string& extension) {
  ErrorContext c;
  const OIIO::TypeDesc type = storedType(extension, c);
  std::string ext = extension;
  for (char& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  const std::string name = "image" + ext;  // OpenImageIO picks its writer by the name
  auto out = OIIO::ImageOutput::create(name);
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
  if (!out->open(name, spec)) failWith(out->geterror());
  const std::vector<float>& px = image.color();
  const auto rowBytes = static_cast<OIIO::stride_t>(size.x) * 4 * sizeof(float);
  // Rows are stored bottom-up; image files are top-down: start at the last row, stride back.
  const float* last = px.data() + static_cast<std::size_t>(size.y - 1) * size.x * 4;
  if (!out->write_image(OIIO::TypeDesc::FLOAT, last, OIIO::AutoStride, -rowBytes)) {
    failWith(out->geterror());
  }
  if (!out->close()) failWith(out->geterror());
  return encoded;
}

namespace {

// OpenEXR 3.1 sizes a header attribute's buffer by the length the file states (a 50-byte file
// can ask for gigabytes). Walk the header(s) first: every attribute must fit in the file.
void checkExrHeader(const fs::path& file) {
  detail::ByteSource source(file, {}, detail::ByteSource::Encoding::Plain);
  std::vector<std::byte> b;
  source.read(b, 8);
  if (b.size() < 8 || std::to_integer<unsigned>(b[0]) != 0x76 ||
      std::to_integer<unsigned>(b[1]) != 0x2f || std::to_integer<unsigned>(b[2]) != 0x31 ||
      std::to_integer<unsigned>(b[3]) != 0x01) {
    return;  // not EXR: OpenImageIO says what it is not
  }
  const bool multipart = (std::to_integer<unsigned>(b[5]) & 0x10) != 0;
  const std::uint64_t size = source.knownSize() ? *source.knownSize() : 0;
  auto fail = [&](const std::string& why) {
    throw Error("not a valid OpenEXR file: " + why, detail::fileAt(file));
  };
  auto name = [&]() {
    std::string s;
    for (;;) {
      b.clear();
      if (source.read(b, 1) == 0) fail("the header ends early");
      const char ch = static_cast<char>(b[0]);
      if (ch == '\0') return s;
      s.push_back(ch);
      if (s.size() > 255) fail("an attribute name is longer than 255 characters");
    }
  };
  for (int part = 0;; ++part) {
    int attributes = 0;
    for (;; ++attributes) {
      const std::string attribute = name();
      if (attribute.empty()) break;
      name();  // its type
      b.clear();
      if (source.read(b, 4) < 4) fail("the header ends early");
      std::int32_t bytes = 0;
      std::memcpy(&bytes, b.data(), 4);
      if (bytes < 0 || static_cast<std::uint64_t>(bytes) > size - source.consumed()) {
        fail("attribute " + quoteExcerpt(attribute) + " claims " + std::to_string(bytes) +
             " bytes, more than the file holds");
      }
      source.skip(static_cast<std::uint64_t>(bytes));
    }
    // A single-part file has one header; a multi-part one ends with an empty header.
    if (!multipart || attributes == 0) break;
    if (part > 10000) fail("too many parts");
  }
}

// libpng and OpenImageIO trust a chunk's stated length far enough that a 173-byte PNG costs
// 1.9 GB: every chunk must fit in the file (PNG: big-endian length, type, data, CRC).
void checkPngChunks(const fs::path& file) {
  detail::ByteSource source(file, {}, detail::ByteSource::Encoding::Plain);
  std::vector<std::byte> b;
  source.read(b, 8);
  static const unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (b.size() < 8 || std::memcmp(b.data(), kSignature, 8) != 0) return;
  const std::uint64_t size = source.knownSize() ? *source.knownSize() : 0;
  for (int chunks = 0;; ++chunks) {
    b.clear();
    if (source.read(b, 8) < 8) return;  // libpng reports the missing IEND
    const std::uint64_t length = (std::to_integer<std::uint64_t>(b[0]) << 24) |
                                 (std::to_integer<std::uint64_t>(b[1]) << 16) |
                                 (std::to_integer<std::uint64_t>(b[2]) << 8) |
                                 std::to_integer<std::uint64_t>(b[3]);
    const std::string type(reinterpret_cast<const char*>(b.data()) + 4, 4);
    if (length + 4 > size - std::min(size, source.consumed())) {
      throw Error("not a valid PNG file: chunk " + quoteExcerpt(type) + " claims " +
                      std::to_string(length) + " bytes, more than the file holds",
                  detail::fileAt(file));
    }
    if (type == "IEND") return;
    source.skip(length + 4);
    if (chunks > 1000000) return;
  }
}

}  // namespace

std::shared_ptr<Image> readImage(const fs::path& file) {
  ErrorContext c;
  c.file = file.string();
  checkExrHeader(file);
  checkPngChunks(file);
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
  // voxflow's images are at most 65536 on a side (core/image.hpp); saying so before reading
  // also bounds the rows OpenImageIO buffers internally (it asked 8.8 GB for a 2M x 1 EXR).
  if (spec.width > 65536 || spec.height > 65536) {
    throw Error("the image is " + std::to_string(spec.width) + " x " + std::to_string(spec.height) +
                    "; voxflow reads images of at most 65536 on a "
                    "side",
                c);
  }
  const std::uint64_t rawBytes =
      checkedProduct({spec.width, spec.height, channels, 4}, file.string() + ": the image size");
  requireMemory(rawBytes + checkedProduct({spec.width, spec.height, 32}, file.string()),
                "the image '" + file.string() + "' (" + std::to_string(spec.width) + " x " +
                    std::to_string(spec.height) + " x " + std::to_string(channels) + ")");
  std::vector<float> raw(static_cast<std::size_t>(spec.width) * spec.height * channels);
  if (spec.tile_width == 0) {
    // Scanline files in batches of 64 rows: OpenImageIO 2.4's read_image sizes its own
    // buffer by a chunk of rows that a one-row-high, wide image does not have (8.8 GB asked
    // for a 2-million-by-1 EXR).
    const std::size_t row = static_cast<std::size_t>(spec.width) * channels;
    for (int y = spec.y; y < spec.y + spec.height; y += 64) {
      const int end = std::min(spec.y + spec.height, y + 64);
      if (!in->read_scanlines(0, 0, y, end, spec.z, 0, channels, OIIO::TypeDesc::FLOAT,
                              raw.data() + static_cast<std::size_t>(y - spec.y) * row)) {
        throw Error("cannot read image: " + in->geterror(), c);
      }
    }
  } else if (!in->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, raw.data())) {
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
