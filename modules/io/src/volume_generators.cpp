#include "voxflow/io/volume_generators.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <tbb/parallel_for.h>

#include "voxflow/core/error.hpp"
#include "voxflow/core/sizes.hpp"

namespace voxflow::io {

namespace {

// 32-bit integer hash (lowbias32 by Chris Wellons), deterministic everywhere.
std::uint32_t hash32(std::uint32_t x) {
  x ^= x >> 16;
  x *= 0x7feb352dU;
  x ^= x >> 15;
  x *= 0x846ca68bU;
  x ^= x >> 16;
  return x;
}

double latticeValue(int x, int y, int z, std::uint32_t seed) {
  std::uint32_t h = hash32(static_cast<std::uint32_t>(x) * 0x8da6b343U ^
                           static_cast<std::uint32_t>(y) * 0xd8163841U ^
                           static_cast<std::uint32_t>(z) * 0xcb1ab31fU ^ hash32(seed));
  return static_cast<double>(h >> 8) * (2.0 / 16777216.0) - 1.0;  // [-1, 1)
}

double quintic(double t) {
  return t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
}

// Smooth value noise in [-1, 1].
double valueNoise(glm::dvec3 p, std::uint32_t seed) {
  const glm::dvec3 f = glm::floor(p);
  const glm::ivec3 i(f);
  const glm::dvec3 t = p - f;
  const glm::dvec3 w(quintic(t.x), quintic(t.y), quintic(t.z));
  double c[2][2][2];
  for (int dz = 0; dz < 2; ++dz)
    for (int dy = 0; dy < 2; ++dy)
      for (int dx = 0; dx < 2; ++dx)
        c[dz][dy][dx] = latticeValue(i.x + dx, i.y + dy, i.z + dz, seed);
  auto lerp = [](double a, double b, double s) { return a + (b - a) * s; };
  const double x00 = lerp(c[0][0][0], c[0][0][1], w.x), x10 = lerp(c[0][1][0], c[0][1][1], w.x);
  const double x01 = lerp(c[1][0][0], c[1][0][1], w.x), x11 = lerp(c[1][1][0], c[1][1][1], w.x);
  return lerp(lerp(x00, x10, w.y), lerp(x01, x11, w.y), w.z);
}

// Turbulence: sum of |noise| over octaves, roughly in [0, 1].
double turbulence(glm::dvec3 p, std::uint32_t seed, int octaves) {
  double sum = 0.0, amp = 0.5, norm = 0.0;
  for (int o = 0; o < octaves; ++o) {
    sum += amp * std::abs(valueNoise(p, seed + static_cast<std::uint32_t>(o) * 101U));
    norm += amp;
    p *= 2.03;
    amp *= 0.5;
  }
  return sum / norm;
}

double fbm(glm::dvec3 p, std::uint32_t seed, int octaves) {
  double sum = 0.0, amp = 0.5, norm = 0.0;
  for (int o = 0; o < octaves; ++o) {
    sum += amp * valueNoise(p, seed + static_cast<std::uint32_t>(o) * 131U);
    norm += amp;
    p *= 2.01;
    amp *= 0.5;
  }
  return sum / norm;  // [-1, 1]
}

struct Rng {  // xorshift-style generator over hash32: deterministic
  std::uint32_t state;
  double next() {
    state = hash32(state + 0x9e3779b9U);
    return static_cast<double>(state >> 8) / 16777216.0;  // [0, 1)
  }
};

struct Segment {
  glm::dvec3 a, b;
  double radius;
};

std::vector<Segment> strandSegments(std::uint32_t seed) {
  std::vector<Segment> segs;
  Rng rng{hash32(seed * 7919U + 17U)};
  struct Tip {
    glm::dvec3 p, dir;
    double radius;
    int depth;
  };
  std::vector<Tip> tips;
  const int stems = 7;
  for (int s = 0; s < stems; ++s) {
    const double a = 2.0 * 3.14159265358979 * (s + 0.3 * rng.next()) / stems;
    const glm::dvec3 start(0.25 * std::cos(a), -0.9, 0.25 * std::sin(a));
    tips.push_back(
        {start, glm::normalize(glm::dvec3(0.3 * std::cos(a), 1.0, 0.3 * std::sin(a))), 0.018, 0});
  }
  while (!tips.empty() && segs.size() < 4000) {
    Tip t = tips.back();
    tips.pop_back();
    const int steps = 10 + static_cast<int>(rng.next() * 10);
    for (int i = 0; i < steps; ++i) {
      glm::dvec3 jitter(rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5);
      t.dir = glm::normalize(t.dir + 0.35 * jitter);
      const glm::dvec3 next = t.p + 0.045 * t.dir;
      if (glm::any(glm::greaterThan(glm::abs(next), glm::dvec3(0.95)))) break;
      segs.push_back({t.p, next, t.radius});
      t.p = next;
      if (t.depth < 5 && rng.next() < 0.12) {
        glm::dvec3 side(rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5);
        tips.push_back({t.p, glm::normalize(t.dir + 1.2 * side), t.radius * 0.8, t.depth + 1});
      }
    }
  }
  return segs;
}

double segmentDistance(const glm::dvec3& p, const Segment& s) {
  const glm::dvec3 ab = s.b - s.a;
  const double t = std::clamp(glm::dot(p - s.a, ab) / glm::dot(ab, ab), 0.0, 1.0);
  return glm::length(p - (s.a + t * ab));
}

template <class T>
void store(std::byte* out, std::size_t i, double v, double scale) {
  const T q = static_cast<T>(std::lround(std::clamp(v, 0.0, 1.0) * scale));
  std::memcpy(out + i * sizeof(T), &q, sizeof(T));
}

}  // namespace

std::string toString(VolumeGenerator g) {
  switch (g) {
    case VolumeGenerator::SphereShell:
      return "sphereShell";
    case VolumeGenerator::Noise:
      return "noise";
    case VolumeGenerator::Strands:
      return "strands";
    case VolumeGenerator::Blob:
      return "blob";
  }
  return "?";
}

const std::vector<std::string>& volumeGeneratorNames() {
  static const std::vector<std::string> names{"sphereShell", "noise", "strands", "blob"};
  return names;
}

VolumeGenerator volumeGeneratorFromString(const std::string& s) {
  if (s == "sphereShell") return VolumeGenerator::SphereShell;
  if (s == "noise") return VolumeGenerator::Noise;
  if (s == "strands") return VolumeGenerator::Strands;
  if (s == "blob") return VolumeGenerator::Blob;
  throw Error("unknown generator '" + s + "' (expected sphereShell, noise, strands or blob)");
}

double generatorValue(VolumeGenerator g, glm::dvec3 p, std::uint32_t seed) {
  switch (g) {
    case VolumeGenerator::SphereShell: {
      const double r = glm::length(p);
      const double d = (r - 0.6) / 0.08;
      return std::exp(-d * d);
    }
    case VolumeGenerator::Noise:
      return std::clamp(1.6 * turbulence(p * 3.0 + 10.0, seed, 5), 0.0, 1.0);
    case VolumeGenerator::Blob: {
      // Dense, turbulent blob: a distorted radial profile with small-scale structure.
      const double r = glm::length(p) + 0.22 * fbm(p * 2.5, seed, 4);
      const double core = std::clamp(1.0 - r / 0.92, 0.0, 1.0);
      const double detail = 0.55 + 0.45 * turbulence(p * 6.0, seed + 7U, 4);
      return std::clamp(std::pow(core, 0.6) * detail, 0.0, 1.0);
    }
    case VolumeGenerator::Strands:
      return 0.0;
  }
  return 0.0;
}

namespace {

// Samples a value in [0,1] at every voxel centre (normalised position p in [-1,1]^3), slab by
// slab in parallel, quantises it to `format` and sets isotropic spacing (longest side 1 world
// unit) and the full nominal value range. `slabSampler(pz)` returns the sampler for slab z, so a
// generator can prepare per slab (strands keep only the segments near it).
template <class SlabSampler>
std::shared_ptr<Volume> rasterise(glm::ivec3 dims, VoxelFormat format, SlabSampler&& slabSampler) {
  const std::size_t count = checkedVoxelCount(glm::i64vec3(dims), format, "generator");
  requireMemory(count * bytesPerVoxel(format),
                "a generated " + std::to_string(dims.x) + " x " + std::to_string(dims.y) + " x " +
                    std::to_string(dims.z) + " " + toString(format) + " volume");
  std::vector<std::byte> data(count * bytesPerVoxel(format));
  const double scale = fullScaleValue(format);
  const glm::dvec3 inv = 2.0 / glm::dvec3(dims);
  tbb::parallel_for(0, dims.z, [&](int z) {
    const double pz = (z + 0.5) * inv.z - 1.0;
    auto valueAt = slabSampler(pz);
    for (int y = 0; y < dims.y; ++y) {
      const double py = (y + 0.5) * inv.y - 1.0;
      for (int x = 0; x < dims.x; ++x) {
        const double v = valueAt(glm::dvec3((x + 0.5) * inv.x - 1.0, py, pz));
        const std::size_t i = (static_cast<std::size_t>(z) * dims.y + y) * dims.x + x;
        switch (format) {
          case VoxelFormat::U8:
            store<std::uint8_t>(data.data(), i, v, scale);
            break;
          case VoxelFormat::U16:
            store<std::uint16_t>(data.data(), i, v, scale);
            break;
          case VoxelFormat::I16:
            store<std::int16_t>(data.data(), i, v, scale);
            break;
          case VoxelFormat::F32: {
            const float f = static_cast<float>(std::clamp(v, 0.0, 1.0));
            std::memcpy(data.data() + i * 4, &f, 4);
            break;
          }
        }
      }
    }
  });
  auto volume = std::make_shared<Volume>(dims, format, std::move(data));
  volume->setSpacing(glm::dvec3(1.0 / std::max({dims.x, dims.y, dims.z})));
  volume->computeRanges();
  volume->setValueRange({0.0, scale});
  return volume;
}

}  // namespace

std::shared_ptr<Volume> generateVolume(VolumeGenerator g, glm::ivec3 dims, VoxelFormat format,
                                       std::uint32_t seed) {
  if (g != VolumeGenerator::Strands) {
    return rasterise(dims, format, [&](double) {
      return [&](const glm::dvec3& p) { return generatorValue(g, p, seed); };
    });
  }
  const std::vector<Segment> segs = strandSegments(seed);
  // Strand profile width grows to at least ~0.7 voxel so strands stay visible at low resolution.
  const double voxel = 2.0 / std::max({dims.x, dims.y, dims.z});
  return rasterise(dims, format, [&](double pz) {
    std::vector<const Segment*> slab;
    for (const Segment& s : segs) {
      const double reach = 3.0 * std::max(s.radius, 0.7 * voxel);
      if (pz >= std::min(s.a.z, s.b.z) - reach && pz <= std::max(s.a.z, s.b.z) + reach) {
        slab.push_back(&s);
      }
    }
    return [slab = std::move(slab), voxel](const glm::dvec3& p) {
      double v = 0.0;
      for (const Segment* s : slab) {
        const double r = std::max(s->radius, 0.7 * voxel);
        const double d = segmentDistance(p, *s) / r;
        if (d < 3.0) v = std::max(v, std::exp(-d * d));
      }
      return v;
    };
  });
}

LeafRanges generatorLeafRanges(VolumeGenerator g, glm::ivec3 volumeDims, int leafSize,
                               std::uint32_t seed, double margin) {
  if (leafSize < 1 || glm::any(glm::lessThan(volumeDims, glm::ivec3(1)))) {
    throw Error("leaf ranges: bad volume size or leaf size");
  }
  LeafRanges out;
  const glm::ivec3 gd = (volumeDims + leafSize - 1) / leafSize;
  out.gridDims = gd;
  const std::size_t n = static_cast<std::size_t>(gd.x) * gd.y * gd.z;
  const glm::dvec3 voxelSize = 2.0 / glm::dvec3(volumeDims);  // normalised [-1, 1] coordinates
  auto leafLo = [&](glm::ivec3 l) { return glm::dvec3(l * leafSize) * voxelSize - 1.0; };
  auto leafHi = [&](glm::ivec3 l) {
    return glm::dvec3(glm::min((l + 1) * leafSize, volumeDims)) * voxelSize - 1.0;
  };
  if (g == VolumeGenerator::Strands) {
    out.minValue.assign(n, 0.0f);
    out.maxValue.assign(n, 0.0f);
    const double voxel = 2.0 / std::max({volumeDims.x, volumeDims.y, volumeDims.z});
    // Serial over segments (a leaf can take several), cheap: each touches few leaves.
    for (const Segment& s : strandSegments(seed)) {
      const double r = std::max(s.radius, 0.7 * voxel);
      const double reach = 3.0 * r;
      const glm::dvec3 lo = glm::min(s.a, s.b) - reach, hi = glm::max(s.a, s.b) + reach;
      const glm::ivec3 l0 = glm::clamp(glm::ivec3(glm::floor((lo + 1.0) / voxelSize)) / leafSize,
                                       glm::ivec3(0), gd - 1);
      const glm::ivec3 l1 = glm::clamp(glm::ivec3(glm::floor((hi + 1.0) / voxelSize)) / leafSize,
                                       glm::ivec3(0), gd - 1);
      for (int z = l0.z; z <= l1.z; ++z)
        for (int y = l0.y; y <= l1.y; ++y)
          for (int x = l0.x; x <= l1.x; ++x) {
            const glm::ivec3 l(x, y, z);
            const glm::dvec3 bl = leafLo(l), bh = leafHi(l);
            // Distance from the segment to the box, bounded below by the centre's distance
            // minus the half diagonal (with the apron's half voxel).
            const double d = std::max(
                0.0, segmentDistance(0.5 * (bl + bh), s) - 0.5 * glm::length(bh - bl + voxelSize));
            if (d >= reach) continue;
            const float v = static_cast<float>(std::exp(-(d / r) * (d / r)));
            float& m = out.maxValue[(static_cast<std::size_t>(z) * gd.y + y) * gd.x + x];
            m = std::max(m, v);
          }
    }
    return out;
  }
  out.minValue.resize(n);
  out.maxValue.resize(n);
  tbb::parallel_for(0, gd.z, [&](int z) {
    for (int y = 0; y < gd.y; ++y)
      for (int x = 0; x < gd.x; ++x) {
        const glm::ivec3 l(x, y, z);
        const double v = generatorValue(g, 0.5 * (leafLo(l) + leafHi(l)), seed);
        const std::size_t i = (static_cast<std::size_t>(z) * gd.y + y) * gd.x + x;
        out.minValue[i] = static_cast<float>(std::max(0.0, v - margin));
        out.maxValue[i] = static_cast<float>(std::min(1.0, v + margin));
      }
  });
  return out;
}

std::shared_ptr<Volume> generateSequenceFrame(SequenceGenerator g, glm::ivec3 dims,
                                              VoxelFormat format, int frame, int frameCount,
                                              std::uint32_t seed) {
  if (frameCount < 1 || frame < 0 || frame >= frameCount) {
    throw Error("frame " + std::to_string(frame) + " of a sequence of " +
                std::to_string(frameCount) + " frames");
  }
  switch (g) {
    case SequenceGenerator::ExpandingBlob: {
      // A turbulent blob whose radius grows linearly from 0.25 to 0.8 (of the half box) over
      // the sequence; outside its reach the volume stays empty, so the bricks there never
      // change and only those the front sweeps through do.
      const double t = frameCount > 1 ? static_cast<double>(frame) / (frameCount - 1) : 0.0;
      const double radius = 0.25 + 0.55 * t;
      return rasterise(dims, format, [&](double) {
        return [&](const glm::dvec3& p) {
          const double r = glm::length(p);
          if (r > radius + 0.2) return 0.0;
          // The turbulence is fixed in space, so once the front has passed a region its voxels
          // stay as they are.
          const double n = turbulence(p * 4.0, seed, 4);
          const double edge = std::clamp((radius + 0.2 * (n - 0.5) - r) / 0.08, 0.0, 1.0);
          return edge * (0.45 + 0.55 * std::clamp(1.4 * n, 0.0, 1.0));
        };
      });
    }
  }
  throw Error("unknown sequence generator");
}

std::string toString(SequenceGenerator) {
  return "expandingBlob";
}

SequenceGenerator sequenceGeneratorFromString(const std::string& s) {
  if (s == "expandingBlob") return SequenceGenerator::ExpandingBlob;
  throw Error("unknown sequence generator '" + s + "' (known: expandingBlob)");
}

}  // namespace voxflow::io
