#include "voxflow/ess/brick_info.hpp"

#include <limits>

#include "voxflow/core/block_ranges.hpp"

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "voxflow/core/error.hpp"

namespace voxflow::ess {

glm::ivec3 BrickStatistics::coord(std::size_t i) const {
  const std::size_t xy = static_cast<std::size_t>(gridDims.x) * gridDims.y;
  return {static_cast<int>(i % gridDims.x), static_cast<int>((i / gridDims.x) % gridDims.y),
          static_cast<int>(i / xy)};
}

namespace {

// Bits lo..hi (inclusive) of a multi-word mask.
void setBits(std::uint64_t* mask, int lo, int hi) {
  for (int w = lo >> 6; w <= (hi >> 6); ++w) {
    const int a = std::max(lo, w * 64) - w * 64;
    const int b = std::min(hi, w * 64 + 63) - w * 64;
    const std::uint64_t upper = b == 63 ? ~std::uint64_t{0} : ((std::uint64_t{1} << (b + 1)) - 1);
    mask[w] |= upper & ~((std::uint64_t{1} << a) - 1);
  }
}

// Runs fn(brick index) in parallel over `only`, or over every brick when it is null.
template <class Fn>
void forBricks(const BrickStatistics& s, const std::vector<std::uint32_t>* only, Fn&& fn) {
  if (only) {
    tbb::parallel_for(std::size_t{0}, only->size(), [&](std::size_t i) { fn((*only)[i]); });
  } else {
    tbb::parallel_for(std::size_t{0}, s.brickCount(), fn);
  }
}

template <class T>
void brickPass(const Volume& volume, BrickStatistics& s, const std::vector<int>* binOfRaw,
               double scale, double offset, const std::vector<std::uint32_t>* only) {
  const glm::ivec3 d = volume.dimensions();
  const T* data = reinterpret_cast<const T*>(volume.data());
  const std::size_t sy = static_cast<std::size_t>(d.x);
  const std::size_t sz = sy * static_cast<std::size_t>(d.y);
  const float inf = std::numeric_limits<float>::infinity();
  const int bins = s.bins;

  auto binOf = [&](double raw) {
    if constexpr (std::is_integral_v<T>) {
      return (*binOfRaw)[static_cast<std::size_t>(
          static_cast<long long>(raw) - static_cast<long long>(std::numeric_limits<T>::min()))];
    } else {
      const double n = raw * scale + offset;
      return static_cast<int>(std::clamp(std::floor(n * bins), 0.0, static_cast<double>(bins - 1)));
    }
  };

  forBricks(s, only, [&](std::size_t bi) {
    const glm::ivec3 b = s.coord(bi);
    // Cells whose samples can lie in the brick: voxel pairs (i, i+1) with i from one before the
    // brick to its last voxel (the apron), clamped to the volume (a border sample is clamped).
    const glm::ivec3 lo = glm::max(s.firstVoxel(b) - 1, glm::ivec3(0));
    const glm::ivec3 hi = s.lastVoxel(b);
    std::uint64_t* mask = s.masks.data() + bi * static_cast<std::size_t>(s.wordsPerBrick);
    double bmin = inf, bmax = -inf;
    for (int z = lo.z; z <= hi.z; ++z) {
      const int z1 = std::min(z + 1, d.z - 1);
      for (int y = lo.y; y <= hi.y; ++y) {
        const int y1 = std::min(y + 1, d.y - 1);
        const T* r00 = data + z * sz + y * sy;
        const T* r01 = data + z * sz + y1 * sy;
        const T* r10 = data + z1 * sz + y * sy;
        const T* r11 = data + z1 * sz + y1 * sy;
        for (int x = lo.x; x <= hi.x; ++x) {
          const int x1 = std::min(x + 1, d.x - 1);
          const T v[8] = {r00[x], r00[x1], r01[x], r01[x1], r10[x], r10[x1], r11[x], r11[x1]};
          T cmin = v[0], cmax = v[0];
          bool finite = true;
          for (int k = 0; k < 8; ++k) {
            if constexpr (std::is_floating_point_v<T>) {
              if (!std::isfinite(v[k])) {
                finite = false;
                continue;
              }
              if (!std::isfinite(cmin)) cmin = cmax = v[k];
            }
            cmin = std::min(cmin, v[k]);
            cmax = std::max(cmax, v[k]);
          }
          if constexpr (std::is_floating_point_v<T>) {
            if (!finite && !std::isfinite(cmin)) continue;  // all invalid: nothing to see
          }
          (void)finite;
          const int blo = binOf(static_cast<double>(cmin));
          const int bhi = binOf(static_cast<double>(cmax));
          if (s.wordsPerBrick == 1) {
            const std::uint64_t upper =
                bhi == 63 ? ~std::uint64_t{0} : ((std::uint64_t{1} << (bhi + 1)) - 1);
            mask[0] |= upper & ~((std::uint64_t{1} << blo) - 1);
          } else {
            setBits(mask, blo, bhi);
          }
          bmin = std::min(bmin, static_cast<double>(cmin));
          bmax = std::max(bmax, static_cast<double>(cmax));
        }
      }
    }
    s.minValue[bi] = bmin > bmax ? inf : static_cast<float>(bmin * scale + offset);
    s.maxValue[bi] = bmin > bmax ? -inf : static_cast<float>(bmax * scale + offset);
  });
}

// The same result as brickPass for volumes without non-finite voxels, computed separably: the
// cell minima and maxima come from pairwise min/max along x, then y, then z over the brick's
// block (vectorisable loops), then each cell ORs its bin range into the mask.
// For 8-bit voxels and 64 bins: per raw value, the bins at or above its bin and those at or
// below, so a cell's bin range is atLeast[min] & atMost[max].
struct ByteMaskTables {
  std::uint64_t atLeast[256];
  std::uint64_t atMost[256];
};

template <class T>
void brickPassSeparable(const Volume& volume, BrickStatistics& s, const std::vector<int>* binOfRaw,
                        double scale, double offset, const std::vector<std::uint32_t>* only,
                        const ByteMaskTables* masksOf = nullptr) {
  const glm::ivec3 d = volume.dimensions();
  const T* data = reinterpret_cast<const T*>(volume.data());
  const std::size_t sy = static_cast<std::size_t>(d.x);
  const std::size_t sz = sy * static_cast<std::size_t>(d.y);
  const int bins = s.bins;
  auto binOf = [&](T raw) {
    if constexpr (std::is_integral_v<T>) {
      return (*binOfRaw)[static_cast<std::size_t>(
          static_cast<long long>(raw) - static_cast<long long>(std::numeric_limits<T>::min()))];
    } else {
      const double v = static_cast<double>(raw) * scale + offset;
      return static_cast<int>(std::clamp(std::floor(v * bins), 0.0, static_cast<double>(bins - 1)));
    }
  };
  forBricks(s, only, [&](std::size_t bi) {
    const glm::ivec3 b = s.coord(bi);
    const glm::ivec3 lo = glm::max(s.firstVoxel(b) - 1, glm::ivec3(0));
    const glm::ivec3 hi = s.lastVoxel(b);
    const glm::ivec3 n = hi - lo + 1;  // cells per axis
    const std::size_t nx = static_cast<std::size_t>(n.x);
    const std::size_t ny = static_cast<std::size_t>(n.y);
    const std::size_t nz = static_cast<std::size_t>(n.z);
    // x pass over (ny + 1) x (nz + 1) voxel rows: pairwise min/max of x neighbours.
    std::vector<T> mn((ny + 1) * (nz + 1) * nx), mx((ny + 1) * (nz + 1) * nx);
    for (std::size_t zz = 0; zz <= nz; ++zz) {
      const auto z = static_cast<std::size_t>(std::min(lo.z + static_cast<int>(zz), d.z - 1));
      for (std::size_t yy = 0; yy <= ny; ++yy) {
        const auto y = static_cast<std::size_t>(std::min(lo.y + static_cast<int>(yy), d.y - 1));
        const T* row = data + z * sz + y * sy + lo.x;
        T* omn = &mn[(zz * (ny + 1) + yy) * nx];
        T* omx = &mx[(zz * (ny + 1) + yy) * nx];
        for (std::size_t i = 0; i + 1 < nx; ++i) {
          omn[i] = std::min(row[i], row[i + 1]);
          omx[i] = std::max(row[i], row[i + 1]);
        }
        // The last cell's right neighbour is clamped at the volume's edge.
        const T right = row[std::min(nx, static_cast<std::size_t>(d.x - 1 - lo.x))];
        omn[nx - 1] = std::min(row[nx - 1], right);
        omx[nx - 1] = std::max(row[nx - 1], right);
      }
    }
    // y pass: row (zz, yy) <- min(row (zz, yy), row (zz, yy + 1)) for yy < ny.
    for (std::size_t zz = 0; zz <= nz; ++zz) {
      for (std::size_t yy = 0; yy < ny; ++yy) {
        T* a = &mn[(zz * (ny + 1) + yy) * nx];
        const T* c = a + nx;
        T* ax = &mx[(zz * (ny + 1) + yy) * nx];
        const T* cx = ax + nx;
        for (std::size_t i = 0; i < nx; ++i) {
          a[i] = std::min(a[i], c[i]);
          ax[i] = std::max(ax[i], cx[i]);
        }
      }
    }
    // z pass: plane zz <- min(plane zz, plane zz + 1) for zz < nz (rows yy < ny only).
    const std::size_t planeStride = (ny + 1) * nx;
    for (std::size_t zz = 0; zz < nz; ++zz) {
      T* a = &mn[zz * planeStride];
      const T* c = a + planeStride;
      T* ax = &mx[zz * planeStride];
      const T* cx = ax + planeStride;
      for (std::size_t i = 0; i < ny * nx; ++i) {
        a[i] = std::min(a[i], c[i]);
        ax[i] = std::max(ax[i], cx[i]);
      }
    }
    std::uint64_t* mask = s.masks.data() + bi * static_cast<std::size_t>(s.wordsPerBrick);
    T bmin = mn[0], bmax = mx[0];
    for (std::size_t zz = 0; zz < nz; ++zz) {
      const T* pmn = &mn[zz * planeStride];
      const T* pmx = &mx[zz * planeStride];
      for (std::size_t i = 0; i < ny * nx; ++i) {
        bmin = std::min(bmin, pmn[i]);
        bmax = std::max(bmax, pmx[i]);
      }
      bool tabled = false;
      if constexpr (std::is_same_v<T, std::uint8_t>) {
        tabled = masksOf != nullptr;
      }
      if (tabled) {
        // One table load per end and an AND: no branch, no shift (dense data has no runs).
        if constexpr (std::is_same_v<T, std::uint8_t>) {
          std::uint64_t m0 = 0, m1 = 0;
          const std::size_t cells = ny * nx;
          std::size_t i = 0;
          for (; i + 1 < cells; i += 2) {
            m0 |= masksOf->atLeast[pmn[i]] & masksOf->atMost[pmx[i]];
            m1 |= masksOf->atLeast[pmn[i + 1]] & masksOf->atMost[pmx[i + 1]];
          }
          if (i < cells) m0 |= masksOf->atLeast[pmn[i]] & masksOf->atMost[pmx[i]];
          mask[0] |= m0 | m1;
        }
      } else if (s.wordsPerBrick == 1) {
        std::uint64_t m = 0;
        T lastMn = pmn[0], lastMx = pmx[0];
        bool first = true;
        for (std::size_t i = 0; i < ny * nx; ++i) {
          // Runs of equal cells (empty space above all) need one lookup.
          if (!first && pmn[i] == lastMn && pmx[i] == lastMx) continue;
          first = false;
          lastMn = pmn[i];
          lastMx = pmx[i];
          const int blo = binOf(pmn[i]);
          const int bhi = binOf(pmx[i]);
          const std::uint64_t upper =
              bhi == 63 ? ~std::uint64_t{0} : ((std::uint64_t{1} << (bhi + 1)) - 1);
          m |= upper & ~((std::uint64_t{1} << blo) - 1);
        }
        mask[0] |= m;
      } else {
        for (std::size_t i = 0; i < ny * nx; ++i) setBits(mask, binOf(pmn[i]), binOf(pmx[i]));
      }
    }
    s.minValue[bi] = static_cast<float>(static_cast<double>(bmin) * scale + offset);
    s.maxValue[bi] = static_cast<float>(static_cast<double>(bmax) * scale + offset);
  });
}

}  // namespace

namespace {

void checkBrickParameters(int brickSize, int bins) {
  if (brickSize < 4 || brickSize > 256) {
    throw Error("brick size must lie in [4, 256], got " + std::to_string(brickSize));
  }
  if (bins < 64 || bins % 64 != 0) {
    throw Error("bins must be a positive multiple of 64, got " + std::to_string(bins));
  }
}

// The voxel pass over the bricks `only` lists (every brick when null), whose masks are zero.
void runBrickPass(const Volume& volume, BrickStatistics& stats,
                  const std::vector<std::uint32_t>* only) {
  BrickStatistics* s = &stats;
  const int bins = s->bins;
  // Raw value -> normalised value, as the ray casters map it.
  const ValueRange r = volume.valueRange();
  const double width = r.max > r.min ? r.max - r.min : 1.0;
  const double scale = 1.0 / width, offset = -r.min / width;
  auto bin = [&](double raw) {
    return static_cast<int>(
        std::clamp(std::floor((raw * scale + offset) * bins), 0.0, static_cast<double>(bins - 1)));
  };
  std::vector<int> binOfRaw;
  switch (volume.format()) {
    case VoxelFormat::U8:
      for (int v = 0; v < 256; ++v) binOfRaw.push_back(bin(v));
      if (bins == 64) {
        ByteMaskTables t;
        for (int v = 0; v < 256; ++v) {
          const int b = binOfRaw[static_cast<std::size_t>(v)];
          t.atLeast[v] = ~std::uint64_t{0} << b;
          t.atMost[v] = b == 63 ? ~std::uint64_t{0} : ((std::uint64_t{1} << (b + 1)) - 1);
        }
        brickPassSeparable<std::uint8_t>(volume, *s, &binOfRaw, scale, offset, only, &t);
      } else {
        brickPassSeparable<std::uint8_t>(volume, *s, &binOfRaw, scale, offset, only);
      }
      break;
    case VoxelFormat::U16:
      for (int v = 0; v < 65536; ++v) binOfRaw.push_back(bin(v));
      brickPassSeparable<std::uint16_t>(volume, *s, &binOfRaw, scale, offset, only);
      break;
    case VoxelFormat::I16:
      for (int v = -32768; v < 32768; ++v) binOfRaw.push_back(bin(v));
      brickPassSeparable<std::int16_t>(volume, *s, &binOfRaw, scale, offset, only);
      break;
    case VoxelFormat::F32:
      // Non-finite voxels need the per-cell path, which skips them.
      if (volume.nonFiniteCount() > 0) {
        brickPass<float>(volume, *s, nullptr, scale, offset, only);
      } else {
        brickPassSeparable<float>(volume, *s, nullptr, scale, offset, only);
      }
      break;
  }
}

}  // namespace

std::shared_ptr<const BrickStatistics> computeBrickStatistics(const Volume& volume, int brickSize,
                                                              int bins) {
  checkBrickParameters(brickSize, bins);
  auto s = std::make_shared<BrickStatistics>();
  s->volumeDims = volume.dimensions();
  s->brickSize = brickSize;
  s->gridDims = (s->volumeDims + brickSize - 1) / brickSize;
  s->bins = bins;
  s->wordsPerBrick = bins / 64;
  const std::size_t n = static_cast<std::size_t>(s->gridDims.x) * s->gridDims.y * s->gridDims.z;
  s->minValue.assign(n, 0.0f);
  s->maxValue.assign(n, 0.0f);
  s->masks.assign(n * static_cast<std::size_t>(s->wordsPerBrick), 0);

  runBrickPass(volume, *s, nullptr);
  buildCoarseMasks(*s);
  return s;
}

std::vector<std::uint32_t> changedBricks(const Volume& previous, const Volume& next,
                                         const BrickStatistics& grid) {
  if (previous.dimensions() != next.dimensions() || previous.format() != next.format() ||
      next.dimensions() != grid.volumeDims) {
    throw Error(
        "changedBricks: the volumes differ in size or voxel format, or the brick grid "
        "is another volume's");
  }
  const glm::ivec3 d = next.dimensions();
  const std::size_t bytes = bytesPerVoxel(next.format());
  const std::size_t sy = static_cast<std::size_t>(d.x) * bytes;
  const std::size_t sz = sy * static_cast<std::size_t>(d.y);
  const auto* a = reinterpret_cast<const unsigned char*>(previous.data());
  const auto* b = reinterpret_cast<const unsigned char*>(next.data());
  std::vector<std::uint8_t> changed(grid.brickCount(), 0);
  tbb::parallel_for(std::size_t{0}, grid.brickCount(), [&](std::size_t bi) {
    // The voxels the brick's cells read: the brick and a one-voxel apron on every side.
    const glm::ivec3 c = grid.coord(bi);
    const glm::ivec3 lo = glm::max(grid.firstVoxel(c) - 1, glm::ivec3(0));
    const glm::ivec3 hi = glm::min(grid.lastVoxel(c) + 1, d - 1);
    const std::size_t rowBytes = static_cast<std::size_t>(hi.x - lo.x + 1) * bytes;
    for (int z = lo.z; z <= hi.z; ++z) {
      for (int y = lo.y; y <= hi.y; ++y) {
        const std::size_t at = static_cast<std::size_t>(z) * sz + static_cast<std::size_t>(y) * sy +
                               static_cast<std::size_t>(lo.x) * bytes;
        if (std::memcmp(a + at, b + at, rowBytes) != 0) {
          changed[bi] = 1;
          return;
        }
      }
    }
  });
  std::vector<std::uint32_t> list;
  for (std::size_t i = 0; i < changed.size(); ++i) {
    if (changed[i]) list.push_back(static_cast<std::uint32_t>(i));
  }
  return list;
}

std::shared_ptr<const BrickStatistics> updateBrickStatistics(const Volume& previous,
                                                             const BrickStatistics& previousStats,
                                                             const Volume& next,
                                                             std::vector<std::uint32_t>& changed) {
  const bool comparable = previous.dimensions() == next.dimensions() &&
                          previous.format() == next.format() &&
                          previousStats.volumeDims == next.dimensions() &&
                          previous.valueRange().min == next.valueRange().min &&
                          previous.valueRange().max == next.valueRange().max;
  if (!comparable) {
    // Another size, format or normalisation: every brick is new.
    auto s = computeBrickStatistics(next, previousStats.brickSize, previousStats.bins);
    changed.resize(s->brickCount());
    std::iota(changed.begin(), changed.end(), std::uint32_t{0});
    return s;
  }
  changed = changedBricks(previous, next, previousStats);
  auto s = std::make_shared<BrickStatistics>(previousStats);
  const auto words = static_cast<std::size_t>(s->wordsPerBrick);
  for (std::uint32_t bi : changed) std::fill_n(s->masks.begin() + bi * words, words, 0);
  runBrickPass(next, *s, &changed);
  buildCoarseMasks(*s);
  return s;
}

std::shared_ptr<const BrickStatistics> statisticsFromRanges(glm::ivec3 volumeDims, int brickSize,
                                                            std::vector<float> minValue,
                                                            std::vector<float> maxValue, int bins) {
  if (bins < 64 || bins % 64 != 0) {
    throw Error("bins must be a positive multiple of 64, got " + std::to_string(bins));
  }
  if (brickSize < 1 || glm::any(glm::lessThan(volumeDims, glm::ivec3(1)))) {
    throw Error("statistics from ranges: bad volume size or brick size");
  }
  auto s = std::make_shared<BrickStatistics>();
  s->volumeDims = volumeDims;
  s->brickSize = brickSize;
  s->gridDims = (volumeDims + brickSize - 1) / brickSize;
  s->bins = bins;
  s->wordsPerBrick = bins / 64;
  const std::size_t n = static_cast<std::size_t>(s->gridDims.x) * s->gridDims.y * s->gridDims.z;
  if (minValue.size() != n || maxValue.size() != n) {
    throw Error("statistics from ranges: " + std::to_string(minValue.size()) + " and " +
                std::to_string(maxValue.size()) + " ranges for " + std::to_string(n) + " bricks");
  }
  s->minValue = std::move(minValue);
  s->maxValue = std::move(maxValue);
  s->masks.assign(n * static_cast<std::size_t>(s->wordsPerBrick), 0);
  auto bin = [bins](float v) {
    return static_cast<int>(
        std::clamp(std::floor(static_cast<double>(v) * bins), 0.0, static_cast<double>(bins - 1)));
  };
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1 << 14),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t i = r.begin(); i != r.end(); ++i) {
                        if (!(s->minValue[i] <= s->maxValue[i])) continue;  // empty brick
                        std::uint64_t* m = s->masks.data() + i * s->wordsPerBrick;
                        for (int b = bin(s->minValue[i]); b <= bin(s->maxValue[i]); ++b) {
                          m[b >> 6] |= std::uint64_t{1} << (b & 63);
                        }
                      }
                    });
  buildCoarseMasks(*s);
  return s;
}

std::shared_ptr<const BrickStatistics> statisticsFromBlockRanges(const Volume& volume,
                                                                 int brickSize, int bins) {
  const auto blocks = volume.representations().get<BlockRanges>();
  if (!blocks) return nullptr;
  const glm::ivec3 dims = volume.dimensions();
  const int bs = blocks->blockSize;
  if (bs < 1 || glm::any(glm::lessThan(blocks->gridDims * bs, dims)) ||
      blocks->minValue.size() !=
          static_cast<std::size_t>(blocks->gridDims.x) * blocks->gridDims.y * blocks->gridDims.z ||
      blocks->maxValue.size() != blocks->minValue.size()) {
    throw Error("the volume's block ranges (" + blocks->source + ") do not cover its voxels");
  }
  const glm::ivec3 grid = (dims + brickSize - 1) / brickSize;
  const std::size_t n = static_cast<std::size_t>(grid.x) * grid.y * grid.z;
  const ValueRange vr = volume.valueRange();
  const double scale = vr.max > vr.min ? 1.0 / (vr.max - vr.min) : 0.0;
  std::vector<float> lo(n), hi(n);
  tbb::parallel_for(tbb::blocked_range<int>(0, grid.z), [&](const tbb::blocked_range<int>& r) {
    for (int bz = r.begin(); bz != r.end(); ++bz) {
      for (int by = 0; by < grid.y; ++by) {
        for (int bx = 0; bx < grid.x; ++bx) {
          // The brick's voxels and the apron trilinear samples reach, clamped to the volume.
          const glm::ivec3 b(bx, by, bz);
          const glm::ivec3 first = glm::max(b * brickSize - 1, glm::ivec3(0));
          const glm::ivec3 last = glm::min((b + 1) * brickSize, dims - 1);
          const glm::ivec3 f = first / bs, l = last / bs;
          float mn = std::numeric_limits<float>::infinity(), mx = -mn;
          for (int z = f.z; z <= l.z; ++z) {
            for (int y = f.y; y <= l.y; ++y) {
              for (int x = f.x; x <= l.x; ++x) {
                const std::size_t i =
                    (static_cast<std::size_t>(z) * blocks->gridDims.y + y) * blocks->gridDims.x + x;
                mn = std::min(mn, blocks->minValue[i]);
                mx = std::max(mx, blocks->maxValue[i]);
              }
            }
          }
          const std::size_t o = (static_cast<std::size_t>(bz) * grid.y + by) * grid.x + bx;
          lo[o] = static_cast<float>((mn - vr.min) * scale);
          hi[o] = static_cast<float>((mx - vr.min) * scale);
        }
      }
    }
  });
  return statisticsFromRanges(dims, brickSize, std::move(lo), std::move(hi), bins);
}

void buildCoarseMasks(BrickStatistics& s) {
  s.coarse.assign(s.brickCount(), 0);
  const int perGroup = s.bins / 16;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, s.brickCount(), 1 << 14),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t i = r.begin(); i != r.end(); ++i) {
                        const std::uint64_t* m = s.mask(i);
                        std::uint16_t c = 0;
                        for (int g = 0; g < 16; ++g) {
                          for (int b = g * perGroup; b < (g + 1) * perGroup; ++b) {
                            if ((m[b >> 6] >> (b & 63)) & 1) {
                              c = static_cast<std::uint16_t>(c | (1u << g));
                              break;
                            }
                          }
                        }
                        s.coarse[i] = c;
                      }
                    });
}

std::vector<std::uint64_t> contributesMask(const TransferFunction& tf, int bins, int lutSize) {
  if (bins < 64 || bins % 64 != 0) {
    throw Error("bins must be a positive multiple of 64, got " + std::to_string(bins));
  }
  std::vector<std::uint64_t> mask(static_cast<std::size_t>(bins / 64), 0);
  const double texel = 1.0 / std::max(lutSize - 1, 1);
  for (int b = 0; b < bins; ++b) {
    const double lo = std::max(0.0, static_cast<double>(b) / bins - texel);
    const double hi = std::min(1.0, static_cast<double>(b + 1) / bins + texel);
    if (tf.contributes(lo, hi))
      mask[static_cast<std::size_t>(b / 64)] |= std::uint64_t{1} << (b % 64);
  }
  return mask;
}

void requireClassificationCovered(const BrickInfo& info, const TransferFunction& tf, int lutSize,
                                  const std::string& consumer) {
  if (!info.stats) throw Error("brickInfo carries no brick statistics");
  requireClassificationCovered(info.visibleBins, info.stats->bins, info.madeBy, tf, lutSize,
                               consumer);
}

void requireClassificationCovered(const std::vector<std::uint64_t>& visibleBins, int bins,
                                  const std::string& madeBy, const TransferFunction& tf,
                                  int lutSize, const std::string& consumer) {
  const std::vector<std::uint64_t> seen = contributesMask(tf, bins, lutSize);
  const std::string generator = madeBy.empty() ? "the ESS info generator" : "'" + madeBy + "'";
  if (visibleBins.size() != seen.size()) {
    throw Error("the ESS info from " + generator + " does not say which transfer function it was "
                "classified for; it cannot be checked against '" + consumer + "'");
  }
  // The first and last bin the consumer sees but the generator hid, for the message.
  int first = -1, last = -1;
  for (int b = 0; b < bins; ++b) {
    const std::uint64_t bit = std::uint64_t{1} << (b % 64);
    const std::size_t w = static_cast<std::size_t>(b / 64);
    if ((seen[w] & bit) && !(visibleBins[w] & bit)) {
      if (first < 0) first = b;
      last = b;
    }
  }
  if (first < 0) return;
  char range[96];
  std::snprintf(range, sizeof range, "[%.3g, %.3g]", static_cast<double>(first) / bins,
                static_cast<double>(last + 1) / bins);
  throw Error("the ESS info from " + generator + " was classified for another transfer function: '" +
              consumer + "' can see values in " + range +
              " (normalised) that it hides, so bricks it would sample are skipped. Link the two "
              "(links: - " + consumer + ".transferFunction <-> " +
              (madeBy.empty() ? std::string("ess") : madeBy) +
              ".transferFunction), or give " + generator +
              " a transfer function at least as wide (and the same transferFunctionResolution)");
}

std::vector<std::uint8_t> activeBricks(const BrickStatistics& s,
                                       const std::vector<std::uint64_t>& tfMask) {
  std::vector<std::uint8_t> active;
  activeBricks(s, tfMask, active);
  return active;
}

void activeBricks(const BrickStatistics& s, const std::vector<std::uint64_t>& tfMask,
                  std::vector<std::uint8_t>& active) {
  if (tfMask.size() != static_cast<std::size_t>(s.wordsPerBrick)) {
    throw Error("transfer-function mask has " + std::to_string(tfMask.size() * 64) +
                " bins, the brick statistics " + std::to_string(s.bins));
  }
  active.resize(s.brickCount());
  const int words = s.wordsPerBrick;
  if (s.coarse.size() == s.brickCount()) {
    // Groups the TF touches at all, and groups it covers completely: a brick with a bit in a
    // fully covered group is active without reading its mask.
    const int perGroup = s.bins / 16;
    std::uint16_t touched = 0, full = 0;
    for (int g = 0; g < 16; ++g) {
      int set = 0;
      for (int b = g * perGroup; b < (g + 1) * perGroup; ++b) {
        set += static_cast<int>((tfMask[static_cast<std::size_t>(b >> 6)] >> (b & 63)) & 1);
      }
      if (set > 0) touched = static_cast<std::uint16_t>(touched | (1u << g));
      if (set == perGroup) full = static_cast<std::uint16_t>(full | (1u << g));
    }
    const std::uint16_t* coarse = s.coarse.data();
    std::uint8_t* out = active.data();
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, s.brickCount(), 1 << 16),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        const std::uint16_t partial = static_cast<std::uint16_t>(touched & ~full);
                        for (std::size_t i = r.begin(); i != r.end(); ++i) {
                          const std::uint16_t c = coarse[i];
                          const bool certain = (c & full) != 0;  // branch-free for the common cases
                          out[i] = certain;
                          if (!certain && (c & partial) != 0) {  // rare: a partly covered group
                            const std::uint64_t* m = s.mask(i);
                            std::uint64_t any = 0;
                            for (int w = 0; w < words; ++w)
                              any |= m[w] & tfMask[static_cast<std::size_t>(w)];
                            out[i] = any != 0;
                          }
                        }
                      });
    return;
  }
  if (words == 1) {
    const std::uint64_t m = tfMask[0];
    const std::uint64_t* masks = s.masks.data();
    std::uint8_t* out = active.data();
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, s.brickCount(), 1 << 16),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        for (std::size_t i = r.begin(); i != r.end(); ++i) {
                          out[i] = (masks[i] & m) != 0;
                        }
                      });
    return;
  }
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, s.brickCount(), 1 << 14),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t i = r.begin(); i != r.end(); ++i) {
                        const std::uint64_t* m = s.mask(i);
                        std::uint64_t any = 0;
                        for (int w = 0; w < words; ++w)
                          any |= m[w] & tfMask[static_cast<std::size_t>(w)];
                        active[i] = any != 0;
                      }
                    });
}

std::vector<std::uint8_t> dilateBricks(glm::ivec3 g, const std::vector<std::uint8_t>& flags) {
  const std::size_t n = static_cast<std::size_t>(g.x) * g.y * g.z;
  if (flags.size() != n) {
    throw Error("dilateBricks: " + std::to_string(flags.size()) + " flags for a grid of " +
                std::to_string(n) + " bricks");
  }
  std::vector<std::uint8_t> a = flags, b(n);
  const std::size_t stride[3] = {1, static_cast<std::size_t>(g.x),
                                 static_cast<std::size_t>(g.x) * g.y};
  for (int axis = 0; axis < 3; ++axis) {
    const int len = g[axis];
    tbb::parallel_for(std::size_t{0}, n, [&](std::size_t i) {
      const int c = static_cast<int>((i / stride[axis]) % static_cast<std::size_t>(len));
      std::uint8_t v = a[i];
      if (c > 0) v |= a[i - stride[axis]];
      if (c + 1 < len) v |= a[i + stride[axis]];
      b[i] = v != 0;
    });
    std::swap(a, b);
  }
  return a;
}

}  // namespace voxflow::ess
