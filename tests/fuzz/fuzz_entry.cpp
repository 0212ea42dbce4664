// One libFuzzer target (VOXFLOW_FUZZ_TARGET names it); built by the fuzz preset, run by
// `make fuzz` (tests/fuzz/README.md).
#include <cstdlib>

#include "fuzz_inputs.hpp"
#include "voxflow/core/sizes.hpp"
#if VOXFLOW_FUZZ_WITH_VTK
#include "voxflow/vtk/readers.hpp"
#endif
#if VOXFLOW_FUZZ_WITH_GDCM
#include "voxflow/dicom/dicom_reader.hpp"
#endif
#if VOXFLOW_FUZZ_WITH_VDB
#include "voxflow/vdb/openvdb_reader.hpp"
#endif

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  // Inputs may claim any size: the budget is what keeps a claim from becoming an allocation,
  // and libFuzzer's -rss_limit_mb sits above it.
  voxflow::setMemoryBudget(std::uint64_t{256} << 20);
#if VOXFLOW_FUZZ_WITH_VTK
  voxflow::vtk::registerReaders();
#endif
#if VOXFLOW_FUZZ_WITH_GDCM
  voxflow::dicom::registerReaders();
#endif
#if VOXFLOW_FUZZ_WITH_VDB
  voxflow::vdb::registerReaders();
#endif
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  voxflow::fuzz::runOne(VOXFLOW_FUZZ_TARGET, data, size);
  return 0;
}
