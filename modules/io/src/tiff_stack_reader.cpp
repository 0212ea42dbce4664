// TIFF stacks through OpenImageIO (issue 8): a multi-page TIFF (one page per slice, as
// microscopes and ImageJ write them) or a folder of single-page TIFF slices sorted by name.
#include <algorithm>
#include <cstring>

#include <OpenImageIO/imageio.h>

#include "reader_util.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/core/output_file.hpp"
#include "voxflow/core/sizes.hpp"
#include "voxflow/io/stored_voxels.hpp"
#include "voxflow/io/volume_readers.hpp"

namespace voxflow::io {

namespace fs = std::filesystem;

using detail::fileAt;
namespace OIIO = OIIO_NAMESPACE;

namespace {

bool isTiffName(const fs::path& p) {
  return detail::hasSuffix(p, ".tif") || detail::hasSuffix(p, ".tiff");
}

// The voxel format of a slice's pixel type (first channel).
VoxelFormat formatOf(const OIIO::TypeDesc& t, const fs::path& file) {
  if (t == OIIO::TypeDesc::UINT8) return VoxelFormat::U8;
  if (t == OIIO::TypeDesc::UINT16) return VoxelFormat::U16;
  if (t == OIIO::TypeDesc::INT16) return VoxelFormat::I16;
  if (t == OIIO::TypeDesc::FLOAT || t == OIIO::TypeDesc::HALF || t == OIIO::TypeDesc::DOUBLE ||
      t == OIIO::TypeDesc::INT32 || t == OIIO::TypeDesc::UINT32 || t == OIIO::TypeDesc::INT8) {
    return VoxelFormat::F32;
  }
  throw Error(std::string("TIFF pixel type ") + t.c_str() + " is not supported", fileAt(file));
}

OIIO::TypeDesc readType(VoxelFormat f) {
  switch (f) {
    case VoxelFormat::U8:
      return OIIO::TypeDesc::UINT8;
    case VoxelFormat::U16:
      return OIIO::TypeDesc::UINT16;
    case VoxelFormat::I16:
      return OIIO::TypeDesc::INT16;
    case VoxelFormat::F32:
      return OIIO::TypeDesc::FLOAT;
  }
  return OIIO::TypeDesc::FLOAT;
}

// The most bytes `fileBytes` of a TIFF can decode to under its compression: a page's header
// promises width x height x channels samples, and a small file that cannot hold them would
// otherwise be allocated and decoded in full before the codec runs dry (a 362-byte deflate
// TIFF claiming 1028 x 65535 pixels took seconds). Ratios are the codecs' limits: deflate 1032,
// PackBits 64, LZW 2730 (a 12-bit code for at most 4094 bytes), uncompressed 1; others
// (JPEG, ...) are not bounded here.
double maxExpansion(const std::string& compression) {
  if (compression.empty() || compression == "none") return 1.0;
  if (compression == "zip" || compression == "deflate") return 1032.0;
  if (compression == "packbits") return 64.0;
  if (compression == "lzw") return 2730.0;
  return 0.0;  // unbounded
}

void requireDecodable(const OIIO::ImageSpec& spec, std::uintmax_t fileBytes, std::size_t pages,
                      const fs::path& file) {
  const std::string compression(spec.get_string_attribute("compression"));
  const double ratio = maxExpansion(compression);
  if (!(ratio > 0.0)) return;
  const double decoded = static_cast<double>(spec.image_bytes()) * static_cast<double>(pages);
  // Headers and tags take room too: allow the decoded pages a margin of 4 KiB of file.
  if (decoded > (static_cast<double>(fileBytes) + 4096.0) * ratio) {
    throw Error("holds " + std::to_string(fileBytes) + " bytes, which cannot decode to the " +
                    formatBytes(static_cast<std::uint64_t>(decoded)) + " its header states (" +
                    std::to_string(spec.width) + " x " + std::to_string(spec.height) + " x " +
                    std::to_string(pages) + " pixels, compression '" +
                    (compression.empty() ? std::string("none") : compression) + "')",
                fileAt(file));
  }
}

}  // namespace

bool isTiffStack(const fs::path& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    for (const auto& e : fs::directory_iterator(path, ec)) {
      if (e.is_regular_file() && isTiffName(e.path())) return true;
    }
    return false;
  }
  return isTiffName(path);
}

std::shared_ptr<Volume> readTiffStack(const fs::path& path, const ReadOptions& options) {
  // The slices: (file, subimage) pairs, bottom (z = 0) first.
  std::vector<std::pair<fs::path, int>> slices;
  if (fs::is_directory(path)) {
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(path)) {
      if (e.is_regular_file() && isTiffName(e.path())) files.push_back(e.path());
    }
    std::sort(files.begin(), files.end());
    for (const auto& f : files) slices.emplace_back(f, 0);
    if (slices.empty()) throw Error("no .tif or .tiff slices in the folder", fileAt(path));
  } else {
    auto in = OIIO::ImageInput::open(path.string());
    if (!in) {
      throw Error(fs::exists(path) ? "cannot read the TIFF: " + OIIO::geterror() : "not found",
                  fileAt(path));
    }
    for (int s = 0; in->seek_subimage(s, 0); ++s) slices.emplace_back(path, s);
  }
  glm::ivec2 size(0);
  int channels = 1;
  VoxelFormat format = VoxelFormat::U8;
  std::vector<std::byte> data;
  glm::dvec2 pixelSize(1.0);
  for (std::size_t z = 0; z < slices.size(); ++z) {
    const auto& [file, sub] = slices[z];
    auto in = OIIO::ImageInput::open(file.string());
    if (!in || !in->seek_subimage(sub, 0)) {
      throw Error("cannot read the TIFF: " + OIIO::geterror(), fileAt(file));
    }
    const OIIO::ImageSpec& spec = in->spec();
    // Before anything is allocated: a multi-page file must hold every page, a folder's slice
    // its own.
    if (const bool folder = fs::is_directory(path); z == 0 || folder) {
      std::error_code ec;
      const std::uintmax_t fileBytes = fs::file_size(file, ec);
      if (!ec) requireDecodable(spec, fileBytes, folder ? 1 : slices.size(), file);
    }
    if (z == 0) {
      size = {spec.width, spec.height};
      format = formatOf(spec.format, file);
      channels = std::max(spec.nchannels, 1);
      // Several channels (RGB, RGBA, a multi-channel microscope stack) are read whole; the
      // source's 'component' chooses what becomes the scalar (never the first one silently).
      options.component.requireFits(channels, fileAt(file));
      const std::uint64_t bytes =
          checkedProduct({size.x, size.y, static_cast<std::int64_t>(bytesPerVoxel(format)),
                          channels, static_cast<std::int64_t>(slices.size())},
                         file.string() + ": the stack's size");
      requireMemory(bytes, "the TIFF stack '" + file.string() + "' (" + std::to_string(size.x) +
                               " x " + std::to_string(size.y) + " x " +
                               std::to_string(slices.size()) + " voxels)");
      data.resize(bytes);
      // Resolution tags (pixels per unit) give the slices' pixel size when present.
      const float xr = spec.get_float_attribute("XResolution", 0.0f);
      const float yr = spec.get_float_attribute("YResolution", 0.0f);
      if (xr > 0.0f && yr > 0.0f) pixelSize = glm::dvec2(1.0 / xr, 1.0 / yr);
    } else if (spec.nchannels != channels) {
      throw Error("slice " + std::to_string(z) + " has " + std::to_string(spec.nchannels) +
                      " channels, the first one " + std::to_string(channels),
                  fileAt(file));
    } else if (glm::ivec2(spec.width, spec.height) != size) {
      throw Error("slice " + std::to_string(z) + " is " + std::to_string(spec.width) + " x " +
                      std::to_string(spec.height) + ", the first one " + std::to_string(size.x) +
                      " x " + std::to_string(size.y),
                  fileAt(file));
    }
    // Every channel, rows bottom to top (voxflow's y goes up, TIFF rows go down).
    const std::size_t row = static_cast<std::size_t>(size.x) * bytesPerVoxel(format) *
                            static_cast<std::size_t>(channels);
    std::vector<std::byte> slice(row * static_cast<std::size_t>(size.y));
    if (!in->read_image(sub, 0, 0, channels, readType(format), slice.data())) {
      throw Error("cannot read slice " + std::to_string(z) + ": " + in->geterror(), fileAt(file));
    }
    std::byte* dst = data.data() + z * slice.size();
    for (int y = 0; y < size.y; ++y) {
      std::memcpy(dst + static_cast<std::size_t>(size.y - 1 - y) * row,
                  slice.data() + static_cast<std::size_t>(y) * row, row);
    }
  }
  const glm::ivec3 dims(size, static_cast<int>(slices.size()));
  std::shared_ptr<Volume> volume;
  if (channels == 1) {
    volume = std::make_shared<Volume>(dims, format, std::move(data));
  } else {
    const StoredType stored = format == VoxelFormat::U8    ? StoredType::U8
                              : format == VoxelFormat::U16 ? StoredType::U16
                              : format == VoxelFormat::I16 ? StoredType::I16
                                                           : StoredType::F32;
    const std::size_t count = static_cast<std::size_t>(dims.x) * static_cast<std::size_t>(dims.y) *
                              static_cast<std::size_t>(dims.z);
    ConvertedVoxels c =
        convertComponent(data.data(), count, channels, static_cast<std::size_t>(channels), 1,
                         stored, false, {}, options.component, path);
    std::vector<std::byte>().swap(data);
    volume = makeVolume(dims, std::move(c));
    volume->mutableSource().components = channels;
    volume->mutableSource().notes.push_back(options.component.describe(channels));
  }
  // The slice distance is unknown to TIFF: the pixels' mean size (isotropic voxels).
  volume->setSpacing({pixelSize.x, pixelSize.y, 0.5 * (pixelSize.x + pixelSize.y)});
  volume->computeRanges();
  return volume;
}

void writeTiffStack(const Volume& volume, const fs::path& file) {
  // OpenImageIO 2.4 writes multi-page TIFF only to a path: write the temporary, read it back
  // whole as the check that it is complete, then rename (the output rule, output_file.hpp).
  const glm::ivec3 d = volume.dimensions();
  const OIIO::TypeDesc type = readType(volume.format());
  auto write = [&](const fs::path& tmp) {
    auto out = OIIO::ImageOutput::create("tiff");
    if (!out)
      throw Error("cannot write TIFF: " + OIIO::geterror(), fileAt(file), ErrorKind::Output);
    std::vector<OIIO::ImageSpec> specs(static_cast<std::size_t>(d.z),
                                       OIIO::ImageSpec(d.x, d.y, 1, type));
    if (!out->open(tmp.string(), d.z, specs.data())) {
      throw Error("cannot write TIFF: " + out->geterror(), fileAt(file), ErrorKind::Output);
    }
    const std::size_t row = static_cast<std::size_t>(d.x) * bytesPerVoxel(volume.format());
    std::vector<std::byte> slice(row * static_cast<std::size_t>(d.y));
    for (int z = 0; z < d.z; ++z) {
      if (z > 0 && !out->open(tmp.string(), specs[static_cast<std::size_t>(z)],
                              OIIO::ImageOutput::AppendSubimage)) {
        throw Error("cannot append a TIFF page: " + out->geterror(), fileAt(file),
                    ErrorKind::Output);
      }
      const std::byte* src = volume.data() + static_cast<std::size_t>(z) * slice.size();
      for (int y = 0; y < d.y; ++y) {
        std::memcpy(slice.data() + static_cast<std::size_t>(d.y - 1 - y) * row,
                    src + static_cast<std::size_t>(y) * row, row);
      }
      if (!out->write_image(type, slice.data())) {
        throw Error("cannot write a TIFF page: " + out->geterror(), fileAt(file),
                    ErrorKind::Output);
      }
    }
    if (!out->close()) {
      throw Error("cannot write TIFF: " + out->geterror(), fileAt(file), ErrorKind::Output);
    }
  };
  auto verify = [&](const fs::path& tmp) {
    const auto back = readTiffStack(tmp);
    if (back->dimensions() != d || back->byteSize() != volume.byteSize() ||
        std::memcmp(back->data(), volume.data(), volume.byteSize()) != 0) {
      throw Error("the TIFF read back differs from what was written (disk full?)", fileAt(file),
                  ErrorKind::Output);
    }
  };
  writeFileAtomicallyVia(file, write, verify);
}

}  // namespace voxflow::io
