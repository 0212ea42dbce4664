#pragma once
// Image files through OpenImageIO: PNG (8-bit), EXR (32-bit float) and TIFF (32-bit float),
// chosen by extension, written atomically (temporary file, then rename).
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "voxflow/core/image.hpp"

namespace voxflow::io {

// Supported extensions for writing: .png, .exr, .tif, .tiff.
const std::vector<std::string>& imageWriteExtensions();
// Writes premultiplied RGBA (PNG gets straight alpha, as the format wants).
void writeImage(const Image& image, const std::filesystem::path& file);
// The bytes writeImage would write to a file with `extension` (".png", ".exr", ...).
std::vector<unsigned char> encodeImage(const Image& image, const std::string& extension);
// Reads any image OpenImageIO can read, as premultiplied float RGBA, rows bottom-up.
std::shared_ptr<Image> readImage(const std::filesystem::path& file);

}  // namespace voxflow::io
