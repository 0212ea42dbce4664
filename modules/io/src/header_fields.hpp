#pragma once
// What the text-header readers (.dat, NRRD) share (private to modules/io): field parsing with
// the file and line in every error, and reading exactly the voxel bytes a header describes.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "byte_source.hpp"
#include "voxflow/core/volume.hpp"

namespace voxflow::io::detail {

std::string trim(const std::string& s);
void swapBytes(std::vector<std::byte>& data, std::size_t width);
// The numbers of a field ("1 2.5 3"); an error naming `field` and the line for anything else.
std::vector<double> parseNumbers(const std::string& s, const std::filesystem::path& file, int line,
                                 const std::string& field);
// The one whole number a field holds (e.g. 'dimension: 3'), within [lo, hi].
std::int64_t oneInteger(const std::string& s, const std::filesystem::path& file, int line,
                        const std::string& field, double lo, double hi);
std::string dimsText(const glm::i64vec3& d);

// Exactly `expected` voxel bytes of `dataFile` after `offset` file bytes and `byteSkip` data
// bytes (-1: the data ends the file, plain data only), read without trusting the header: the
// size is checked against the file's length and the memory budget before anything is read,
// and gzip data is inflated only as far as the header says.
std::vector<std::byte> readVoxelBytes(const std::filesystem::path& dataFile,
                                      const std::filesystem::path& header,
                                      ByteSource::Encoding encoding, std::uint64_t offset,
                                      std::int64_t byteSkip, std::uint64_t expected,
                                      const std::string& says);

// Where readVoxelBytes would read, checked as it checks (the file's length against the
// header): the file offset of the first voxel byte of plain data in a regular file, or nullopt
// for gzip data, FIFOs and devices, which cannot be read in parts.
std::optional<std::uint64_t> locateVoxelBytes(const std::filesystem::path& dataFile,
                                              const std::filesystem::path& header,
                                              ByteSource::Encoding encoding, std::uint64_t offset,
                                              std::int64_t byteSkip, std::uint64_t expected,
                                              const std::string& says);

// A volume of `bytes`, which must hold dims voxels of `format` (an error naming both files
// otherwise).
std::shared_ptr<Volume> makeVolume(const glm::i64vec3& dims, VoxelFormat format,
                                   std::vector<std::byte> bytes,
                                   const std::filesystem::path& dataFile,
                                   const std::filesystem::path& header);

}  // namespace voxflow::io::detail
