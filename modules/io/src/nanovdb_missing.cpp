// Built when NanoVDB's headers are missing: .nvdb files give one clear error.
#include "reader_util.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/io/volume_readers.hpp"

namespace voxflow::io {

bool isNanoVdbFile(const std::filesystem::path& file) {
  return detail::hasSuffix(file, ".nvdb");
}

std::shared_ptr<Volume> readNanoVdbVolume(const std::filesystem::path& file, const ReadOptions&) {
  throw Error("this voxflow was built without NanoVDB (install libnanovdb-dev and rebuild)",
              detail::fileAt(file));
}

}  // namespace voxflow::io
