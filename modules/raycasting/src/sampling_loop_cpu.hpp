#pragma once
// The sampling loop of glsl/sampling_loop.comp (stage 3, point-sampled, unshaded) in C++ on the
// CPU's SIMD units (docs/performance.md): what a compiler that knows the loop makes of it, next
// to what the GL driver makes of the same loop.
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace voxflow::detail {

struct CpuSamplingLoop {
  const float* values = nullptr;  // normalised voxel values, x fastest; NaN is transparent
  glm::ivec3 dims{0};
  const glm::vec4* lut = nullptr;  // colour and optical depth per reference length
  int lutSize = 0;
  float stepRatio = 1;   // dt / reference length
  float sampleStep = 0;  // texture z per sample (dt over the volume's world depth)
  int samples = 0;       // per ray
  glm::ivec2 rays{0};    // one ray per texel column centre of a rays.x x rays.y grid
};

// Runs the loop over every ray on all threads, writing premultiplied RGBA (4 floats per ray,
// row by row) to `out` when it is not null. Returns the instruction set it ran with.
std::string runCpuSamplingLoop(const CpuSamplingLoop& loop, std::vector<float>* out);

}  // namespace voxflow::detail
