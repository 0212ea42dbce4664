#pragma once
// Siemens CSA image header (private element (0029,xx10) of creator "SIEMENS CSA HEADER"), the
// "SV10" layout: the fields a mosaic needs (docs/dicom.md, "Siemens mosaic"). Parsed here, with
// every length checked against the element, because GDCM 3.0.21's CSAHeader asserts on a
// malformed header (an abort, not an error).
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace voxflow::dicom::detail {

// name -> its items as text ("NumberOfImagesInMosaic" -> {"30"}). Empty when `bytes` is not an
// SV10 header; throws voxflow::Error (naming `what`) when it is one but damaged.
std::map<std::string, std::vector<std::string>> parseCsaHeader(std::string_view bytes,
                                                               const std::string& what);

// The first item of `name` as a number, if it has one.
std::optional<double> csaNumber(const std::map<std::string, std::vector<std::string>>& csa,
                                const std::string& name, std::size_t item = 0);

}  // namespace voxflow::dicom::detail
