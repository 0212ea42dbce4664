#pragma once
// The structure of a DICOM file checked before GDCM parses it (docs/dicom.md, "Damaged
// files"): Debian's GDCM keeps its assertions, so a damaged length, value representation or
// sequence nesting would abort the program inside GDCM instead of being one error. The walk
// covers the meta group, the data set in its transfer syntax (a deflated one inflated first),
// nested sequences and items, and encapsulated pixel data fragments.
#include <filesystem>

namespace voxflow::dicom {

// Throws voxflow::Error naming the file, the element and its byte offset at the first element
// whose header or value does not fit where it lies.
void checkDicomStructure(const std::filesystem::path& file);

}  // namespace voxflow::dicom
