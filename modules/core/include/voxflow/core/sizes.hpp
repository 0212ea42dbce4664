#pragma once
// Sizes that come from files, and the memory they may claim (docs/user-guide.md, "Bad input").
//
// Every byte count a reader derives from a header goes through checkedProduct/checkedSum, so a
// wrapped product can never pass a size check; every allocation whose size a file or a
// property decides goes through requireMemory first, so a 1 KB file cannot ask for 512 GiB.
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <istream>
#include <string>

namespace voxflow {

// The product of `factors`, each >= 0; throws voxflow::Error "WHAT: A x B x ... overflows 64
// bits" (or "is negative") instead of wrapping.
std::uint64_t checkedProduct(std::initializer_list<std::int64_t> factors, const std::string& what);
// a + b without wrapping; throws naming `what` otherwise.
std::uint64_t checkedSum(std::uint64_t a, std::uint64_t b, const std::string& what);

// The most bytes one data object (a volume, an image, a decompressed stream, a buffer read
// from a file) may take. Set by --max-memory or VOXFLOW_MAX_MEMORY ("8G", "512MiB", bytes);
// default: three quarters of the machine's physical memory.
std::uint64_t memoryBudget();
void setMemoryBudget(std::uint64_t bytes);
// Parses "123", "64k", "512M", "8G", "1.5GiB", "2T" (binary units); throws Error otherwise.
std::uint64_t parseByteSize(const std::string& text);
// "1.50 GiB", "512 B", for messages.
std::string formatBytes(std::uint64_t bytes);

// Throws ErrorKind::Resource "WHAT needs N bytes, more than the memory budget of M (raise it
// with --max-memory or VOXFLOW_MAX_MEMORY)" when `bytes` exceeds the budget.
void requireMemory(std::uint64_t bytes, const std::string& what);

// std::getline for text headers, bounded: past `maxBytes` read in all (a FIFO, a device or a
// binary file given as a header) it throws "the header is longer than N KiB" instead of
// growing a string without end. `readSoFar` counts across calls.
bool getlineBounded(std::istream& in, std::string& line, std::size_t& readSoFar,
                    std::size_t maxBytes = std::size_t{1} << 20);
// A whole text file (workspace, calibration) of at most `maxBytes`; errors name the file and
// say "not found", "is a folder", "cannot be read" or "is larger than N".
std::string readTextFile(const std::filesystem::path& file, std::uint64_t maxBytes,
                         const std::string& what);

}  // namespace voxflow
