#pragma once
// Deterministic synthetic volumes of any size, mimicking the characters of the thesis's data
// sets: a sphere shell, smooth noise turbulence, thin branching strands (like a micro-CT of a
// flower) and a dense supernova-like blob. Same parameters and seed give the same voxels on
// every machine (no std:: distributions, whose output is implementation-defined).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "voxflow/core/volume.hpp"

namespace voxflow::io {

enum class VolumeGenerator { SphereShell, Noise, Strands, Blob };

std::string toString(VolumeGenerator g);
VolumeGenerator volumeGeneratorFromString(const std::string& s);
const std::vector<std::string>& volumeGeneratorNames();

// Values lie in [0,1] before quantisation to `format` (u8: 0..255, u16: 0..65535,
// i16: 0..32767, f32: 0..1). The value range is set to that full nominal range, so a transfer
// function means the same at every size.
std::shared_ptr<Volume> generateVolume(VolumeGenerator generator, glm::ivec3 dims,
                                       VoxelFormat format, std::uint32_t seed = 1);

// Time-varying synthetic volumes, one frame at a time.
enum class SequenceGenerator { ExpandingBlob };
std::string toString(SequenceGenerator g);
SequenceGenerator sequenceGeneratorFromString(const std::string& s);
// Frame `frame` (0-based) of `frameCount`, quantised like generateVolume. Throws voxflow::Error
// for a frame outside the sequence.
std::shared_ptr<Volume> generateSequenceFrame(SequenceGenerator generator, glm::ivec3 dims,
                                              VoxelFormat format, int frame, int frameCount,
                                              std::uint32_t seed = 1);

// Per-leaf value ranges of a generated volume of `volumeDims` voxels cut into leaves of
// `leafSize` voxels, computed without the voxels (so grids of 2048^3 and beyond are cheap), in
// the layout of ess::statisticsFromRanges. Strands: an upper bound from the distance of each
// leaf's box to each segment (min 0). Other generators: the value at the leaf's centre +/-
// `margin` (an estimate). For benchmarks of what consumes occupancy (clustering, BVH builds).
struct LeafRanges {
  glm::ivec3 gridDims{0};
  std::vector<float> minValue, maxValue;
};
LeafRanges generatorLeafRanges(VolumeGenerator generator, glm::ivec3 volumeDims, int leafSize,
                               std::uint32_t seed = 1, double margin = 0.05);

// The generator's value in [0,1] at normalised position p in [-1,1]^3 (Strands excluded: it is
// defined by rasterised segments). Exposed for tests.
double generatorValue(VolumeGenerator generator, glm::dvec3 p, std::uint32_t seed);

}  // namespace voxflow::io
