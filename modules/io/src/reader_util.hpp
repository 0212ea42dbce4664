#pragma once
// Small helpers the volume readers share (private to modules/io).
#include <cctype>
#include <filesystem>
#include <istream>
#include <string>

#include "voxflow/core/error.hpp"
#include "voxflow/core/sizes.hpp"

namespace voxflow::io::detail {

inline ErrorContext fileAt(const std::filesystem::path& file, int line = 0) {
  return fileContext(file.string(), line);
}

inline std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// Whether the file name ends with `suffix` (lower case, e.g. ".nii.gz"), ignoring case.
inline bool hasSuffix(const std::filesystem::path& file, const std::string& suffix) {
  const std::string n = lower(file.filename().string());
  return n.size() >= suffix.size() &&
         n.compare(n.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// std::getline for text headers, bounded (core's getlineBounded, with the file named).
inline bool headerLine(std::istream& in, std::string& line, std::size_t& readSoFar,
                       const std::filesystem::path& file, int lineNumber,
                       std::size_t maxBytes = std::size_t{1} << 20) {
  return withErrorContext(fileAt(file, lineNumber),
                          [&] { return getlineBounded(in, line, readSoFar, maxBytes); });
}

}  // namespace voxflow::io::detail
