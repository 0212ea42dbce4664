#include "voxflow/io/gzip.hpp"

#include <zlib.h>

#include <algorithm>

#include "voxflow/core/error.hpp"

namespace voxflow::io {

std::string gzipBytes(const void* data, std::size_t size) {
  z_stream zs{};
  if (deflateInit2(&zs, 9, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK) {
    throw Error("zlib initialisation failed");
  }
  std::string out;
  const auto* in = static_cast<const Bytef*>(data);
  std::size_t consumed = 0;
  constexpr std::size_t kChunk = std::size_t{1} << 30;  // zlib counts in uInt
  char buf[1 << 16];
  int rc = Z_OK;
  do {
    if (zs.avail_in == 0 && consumed < size) {
      zs.next_in = const_cast<Bytef*>(in + consumed);
      zs.avail_in = static_cast<uInt>(std::min(kChunk, size - consumed));
      consumed += zs.avail_in;
    }
    zs.next_out = reinterpret_cast<Bytef*>(buf);
    zs.avail_out = sizeof buf;
    rc = deflate(&zs, consumed < size || zs.avail_in > 0 ? Z_NO_FLUSH : Z_FINISH);
    out.append(buf, sizeof buf - zs.avail_out);
  } while (rc != Z_STREAM_END);
  deflateEnd(&zs);
  return out;
}

}  // namespace voxflow::io
