#include "voxflow/gl/volume_texture.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include <glm/gtc/packing.hpp>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "voxflow/core/error.hpp"

namespace voxflow::gl {

namespace {
double valueWidth(const ValueRange& r) {
  return r.max > r.min ? r.max - r.min : 1.0;
}
// f32 voxels go up already normalised (in double) unless the value range is [0, 1].
bool normalisesOnUpload(const Volume& volume) {
  const ValueRange r = volume.valueRange();
  return volume.format() == VoxelFormat::F32 && !(r.min == 0.0 && valueWidth(r) == 1.0);
}
}  // namespace

glm::dvec2 normalisedValueMap(const Volume& volume) {
  // f32: normalised on the CPU in double, so the shader never subtracts two large floats
  // (values 1e6..1e6+1) nor scales by the inverse of a tiny range (a width below 1e-38 is 0 or
  // infinite in float).
  if (volume.format() == VoxelFormat::F32) return {1.0, 0.0};
  // Texel value -> data value, per upload format (UNORM/SNORM normalise on sampling).
  const double scale = fullScaleValue(volume.format());
  const ValueRange r = volume.valueRange();
  const double width = valueWidth(r);
  return {scale / width, -r.min / width};
}

TexelLayout texelLayout(const Volume& volume, bool widenU8) {
  switch (volume.format()) {
    case VoxelFormat::U8:
      if (widenU8) return {GL_R16, GL_RED, GL_UNSIGNED_SHORT, 2, false, true, true};
      return {GL_R8, GL_RED, GL_UNSIGNED_BYTE, 1, false};
    case VoxelFormat::U16:
      return {GL_R16, GL_RED, GL_UNSIGNED_SHORT, 2, false};
    case VoxelFormat::I16:
      return {GL_R16_SNORM, GL_RED, GL_SHORT, 2, false};
    case VoxelFormat::F32:
      break;
  }
  if (volume.nonFiniteCount() > 0) return {GL_RG32F, GL_RG, GL_FLOAT, 8, true, true};
  return {GL_R32F, GL_RED, GL_FLOAT, 4, false, normalisesOnUpload(volume)};
}

void writeTexel(const Volume& volume, const std::byte* voxels, const TexelLayout& layout,
                std::size_t index, std::byte* dst) {
  const std::size_t raw = bytesPerVoxel(volume.format());
  if (layout.widened) {
    // k * 257 / 65535 == k / 255: the same normalised value as the 8-bit texel.
    const auto w = static_cast<std::uint16_t>(std::to_integer<unsigned>(voxels[index]) * 257u);
    std::memcpy(dst, &w, 2);
    return;
  }
  if (!layout.normalised) {
    std::memcpy(dst, voxels + index * raw, raw);
    return;
  }
  float f;
  std::memcpy(&f, voxels + index * 4, 4);
  const bool valid = std::isfinite(f);
  const ValueRange r = volume.valueRange();
  const float value =
      valid ? static_cast<float>((static_cast<double>(f) - r.min) / valueWidth(r)) : 0.0f;
  if (!layout.invalidVoxels) {
    std::memcpy(dst, &value, 4);
    return;
  }
  const float rg[2] = {value, valid ? 1.0f : 0.0f};
  std::memcpy(dst, rg, 8);
}

bool filtersExactly(const Context& ctx) {
  if (ctx.exactFilteringProbe >= 0) return ctx.exactFilteringProbe == 1;
  static const char* kProbe = R"(#version 450 core
layout(local_size_x = 16) in;
layout(binding = 0) uniform sampler3D probe;
layout(std430, binding = 0) writeonly buffer Out { float values[]; };
void main() {
  uint i = gl_GlobalInvocationID.x;
  float x = 0.25 + 0.5 * (float(i) + 0.37) / 16.0;  // between the two texel centres
  values[i] = texture(probe, vec3(x, 0.5, 0.5)).r;
})";
  const GLuint program = glCreateShaderProgramv(GL_COMPUTE_SHADER, 1, &kProbe);
  GLint linked = 0;
  glGetProgramiv(program, GL_LINK_STATUS, &linked);
  bool exact = false;
  if (linked) {
    const std::uint16_t texels[2] = {0, 65535};
    Texture tex(GL_TEXTURE_3D, GL_R16, {2, 1, 1}, GL_LINEAR);
    tex.upload(GL_RED, GL_UNSIGNED_SHORT, texels);
    Buffer out(16 * sizeof(float));
    tex.bind(0);
    out.bindBase(GL_SHADER_STORAGE_BUFFER, 0);
    glUseProgram(program);
    glDispatchCompute(1, 1, 1);
    glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
    float values[16] = {};
    out.download(0, sizeof values, values);
    exact = true;
    for (int i = 0; i < 16; ++i) {
      const double expected = (static_cast<double>(i) + 0.37) / 16.0;  // the weight itself
      exact = exact && std::abs(values[i] - expected) < 2e-6;
    }
    glUseProgram(0);
  }
  glDeleteProgram(program);
  ctx.exactFilteringProbe = exact ? 1 : 0;
  return exact;
}

int loopIterationLimit(const Context& ctx) {
  if (ctx.loopLimitProbe >= 0) return ctx.loopLimitProbe;
  // The body reads a buffer, so no compiler can fold the loop away; the count it reaches is
  // what the driver lets one loop run.
  static const char* kProbe = R"(#version 450 core
layout(local_size_x = 1) in;
layout(std430, binding = 0) buffer Io { int n; int count; float sum; float data[16]; };
void main() {
  int c = 0;
  float s = 0.0;
  for (int i = 0; i < n; ++i) {
    s += data[i & 15];
    ++c;
  }
  count = c;
  sum = s;
})";
  constexpr int kTried = 1 << 20;
  const GLuint program = glCreateShaderProgramv(GL_COMPUTE_SHADER, 1, &kProbe);
  GLint linked = 0;
  glGetProgramiv(program, GL_LINK_STATUS, &linked);
  int limit = 0;
  if (linked) {
    std::vector<std::int32_t> io(19, 0);
    io[0] = kTried;
    Buffer buffer(io.size() * 4, io.data());
    buffer.bindBase(GL_SHADER_STORAGE_BUFFER, 0);
    glUseProgram(program);
    glDispatchCompute(1, 1, 1);
    glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
    buffer.download(0, io.size() * 4, io.data());
    glUseProgram(0);
    if (io[1] < kTried) limit = io[1];
  }
  glDeleteProgram(program);
  ctx.loopLimitProbe = limit;
  return limit;
}

std::shared_ptr<const VolumeTexture> volumeTexture(const Volume& volume, const Context& ctx,
                                                   bool widenU8) {
  const bool widen = widenU8 && volume.format() == VoxelFormat::U8;
  if (auto rep = volume.representations().get<VolumeTexture>();
      rep && rep->context == ctx.identity() && rep->widened == widen) {
    return rep;
  }
  const glm::ivec3 d = volume.dimensions();
  const int limit = ctx.max3DTextureSize();
  if (d.x > limit || d.y > limit || d.z > limit) {
    throw Error("volume of " + std::to_string(d.x) + " x " + std::to_string(d.y) + " x " +
                    std::to_string(d.z) + " voxels exceeds this GL's 3D texture limit of " +
                    std::to_string(limit) + " per side",
                {}, ErrorKind::Backend);
  }
  const TexelLayout layout = texelLayout(volume, widen);
  auto rep = std::make_shared<VolumeTexture>();
  rep->texture = std::make_shared<Texture>(GL_TEXTURE_3D, layout.internalFormat, d, GL_LINEAR);
  if (layout.normalised) {
    std::vector<std::byte> texels(volume.voxelCount() * layout.texelBytes);
    const std::byte* voxels = volume.data();
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, volume.voxelCount(), 1 << 16),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        for (std::size_t i = r.begin(); i != r.end(); ++i) {
                          writeTexel(volume, voxels, layout, i,
                                     texels.data() + i * layout.texelBytes);
                        }
                      });
    rep->texture->upload(layout.format, layout.type, texels.data());
  } else {
    rep->texture->upload(layout.format, layout.type, volume.data());  // no copy
  }
  rep->hasInvalidVoxels = layout.invalidVoxels;
  rep->widened = widen;
  rep->valueMap = glm::vec2(normalisedValueMap(volume));
  rep->context = ctx.identity();
  volume.representations().set<VolumeTexture>(rep);
  return rep;
}

void writeGradientTexel(const Volume& volume, glm::ivec3 voxel, std::uint16_t* dst) {
  const glm::ivec3 d = volume.dimensions();
  const double scale = 1.0 / valueWidth(volume.valueRange());
  const auto v = [&](glm::ivec3 p) {
    p = glm::clamp(p, glm::ivec3(0), d - 1);
    return volume.residentVoxelAsDouble((static_cast<std::size_t>(p.z) * d.y + p.y) * d.x + p.x);
  };
  for (int k = 0; k < 3; ++k) {
    glm::ivec3 e(0);
    e[k] = 1;
    dst[k] = glm::packHalf1x16(static_cast<float>((v(voxel + e) - v(voxel - e)) * scale));
  }
  dst[3] = glm::packHalf1x16(0.0f);
}

std::shared_ptr<const GradientTexture> gradientTexture(const Volume& volume, const Context& ctx) {
  if (auto rep = volume.representations().get<GradientTexture>();
      rep && rep->context == ctx.identity()) {
    return rep;
  }
  if (volume.nonFiniteCount() > 0) {
    throw Error("precomputed gradients need finite voxels: this volume has " +
                std::to_string(volume.nonFiniteCount()) + " NaN or infinite ones");
  }
  const glm::ivec3 d = volume.dimensions();
  volume.data();  // a volume read on demand: every voxel resident
  // Four halves per voxel (A unused: RGB16F is no faster to sample and pads anyway).
  std::vector<std::uint16_t> texels(volume.voxelCount() * 4);
  tbb::parallel_for(tbb::blocked_range<int>(0, d.z), [&](const tbb::blocked_range<int>& zs) {
    for (int z = zs.begin(); z < zs.end(); ++z) {
      for (int y = 0; y < d.y; ++y) {
        for (int x = 0; x < d.x; ++x) {
          writeGradientTexel(
              volume, {x, y, z},
              texels.data() + 4 * ((static_cast<std::size_t>(z) * d.y + y) * d.x + x));
        }
      }
    }
  });
  auto rep = std::make_shared<GradientTexture>();
  rep->texture = std::make_shared<Texture>(GL_TEXTURE_3D, GL_RGBA16F, d, GL_LINEAR);
  rep->texture->upload(GL_RGBA, GL_HALF_FLOAT, texels.data());
  rep->context = ctx.identity();
  volume.representations().set<GradientTexture>(rep);
  return rep;
}

std::shared_ptr<const ColourTexture> colourTexture(const Volume& volume, const Context& ctx) {
  if (!volume.hasColour()) throw Error("the volume has no colour");
  if (auto rep = volume.representations().get<ColourTexture>();
      rep && rep->context == ctx.identity()) {
    return rep;
  }
  auto rep = std::make_shared<ColourTexture>();
  rep->texture = std::make_shared<Texture>(GL_TEXTURE_3D, GL_RGBA8, volume.dimensions(), GL_LINEAR);
  rep->texture->upload(GL_RGBA, GL_UNSIGNED_BYTE, volume.colour());
  rep->context = ctx.identity();
  volume.representations().set<ColourTexture>(rep);
  return rep;
}

}  // namespace voxflow::gl
