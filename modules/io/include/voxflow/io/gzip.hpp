#pragma once
// One gzip encoder for the writers (NRRD's gzip encoding) and the tests and fuzz seeds that make
// gzip files; reading is ByteSource's.
#include <cstddef>
#include <string>

namespace voxflow::io {

// `size` bytes at `data` as one gzip stream (zlib level 9), in chunks so any size works.
std::string gzipBytes(const void* data, std::size_t size);
inline std::string gzipBytes(const std::string& bytes) {
  return gzipBytes(bytes.data(), bytes.size());
}

}  // namespace voxflow::io
