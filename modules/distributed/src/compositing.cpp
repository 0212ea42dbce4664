#include "voxflow/distributed/compositing.hpp"

#include <algorithm>
#include <array>

namespace voxflow::distributed {

PixelRect PixelRect::intersect(const PixelRect& o) const {
  PixelRect r{std::max(x0, o.x0), std::max(y0, o.y0), std::min(x1, o.x1), std::min(y1, o.y1)};
  if (r.empty()) return PixelRect{};
  return r;
}

PixelRect nonEmptyRect(const std::vector<float>& rgba, glm::ivec2 size) {
  return nonEmptyRectInRows(rgba, size, 0, size.y);
}

std::pair<int, int> rowsAfterSwap(int rank, int ranks, int height) {
  int y0 = 0, y1 = height;
  for (int bit = 1; bit < ranks; bit <<= 1) {
    const int mid = y0 + (y1 - y0) / 2;
    if ((rank & bit) == 0) {
      y1 = mid;
    } else {
      y0 = mid;
    }
  }
  return {y0, y1};
}

PixelRect nonEmptyRectInRows(const std::vector<float>& rgba, glm::ivec2 size, int y0, int y1) {
  PixelRect r{size.x, size.y, 0, 0};
  for (int y = y0; y < y1; ++y) {
    const float* row = rgba.data() + static_cast<std::size_t>(y) * size.x * 4;
    for (int x = 0; x < size.x; ++x) {
      const float* p = row + static_cast<std::size_t>(x) * 4;
      if (p[0] != 0.0f || p[1] != 0.0f || p[2] != 0.0f || p[3] != 0.0f) {
        r.x0 = std::min(r.x0, x);
        r.x1 = std::max(r.x1, x + 1);
        r.y0 = std::min(r.y0, y);
        r.y1 = std::max(r.y1, y + 1);
      }
    }
  }
  if (r.empty()) return PixelRect{};
  return r;
}

unsigned negativeAxes(const glm::vec4& entry, const glm::vec4& exit) {
  if (!(entry.w >= 0.0f)) return 0u;
  unsigned bits = 0u;
  for (int a = 0; a < 3; ++a) {
    if (exit[a] - entry[a] < 0.0f) bits |= 1u << a;
  }
  return bits;
}

std::vector<float> compositeRows(const std::vector<PartialRect>& partials,
                                 const KdPartition& partition, const std::vector<float>& entry,
                                 const std::vector<float>& exit, glm::ivec2 size, int y0, int y1,
                                 glm::vec4 background, float ertThreshold) {
  std::array<std::vector<int>, 8> orders;
  for (unsigned c = 0; c < 8; ++c) orders[c] = partition.order(c);
  std::vector<float> out(static_cast<std::size_t>(std::max(y1 - y0, 0)) * size.x * 4, 0.0f);
  for (int y = y0; y < y1; ++y) {
    for (int x = 0; x < size.x; ++x) {
      const std::size_t at = (static_cast<std::size_t>(y) * size.x + x) * 4;
      const glm::vec4 en(entry[at], entry[at + 1], entry[at + 2], entry[at + 3]);
      const glm::vec4 ex(exit[at], exit[at + 1], exit[at + 2], exit[at + 3]);
      glm::vec4 acc(0.0f);
      for (int rank : orders[negativeAxes(en, ex)]) {
        if (acc.a >= ertThreshold) break;
        const PartialRect& p = partials[static_cast<std::size_t>(rank)];
        if (x < p.rect.x0 || x >= p.rect.x1 || y < p.rect.y0 || y >= p.rect.y1) continue;
        const std::size_t in =
            (static_cast<std::size_t>(y - p.rect.y0) * (p.rect.x1 - p.rect.x0) + (x - p.rect.x0)) *
            4;
        const glm::vec4 c(p.rgba[in], p.rgba[in + 1], p.rgba[in + 2], p.rgba[in + 3]);
        acc += (1.0f - acc.a) * c;
      }
      acc += (1.0f - acc.a) * background;
      float* o = out.data() + (static_cast<std::size_t>(y - y0) * size.x + x) * 4;
      for (int c = 0; c < 4; ++c) o[c] = acc[c];
    }
  }
  return out;
}

std::pair<int, int> stripOf(int rank, int ranks, int height) {
  const auto at = [&](int r) {
    return static_cast<int>(static_cast<long long>(height) * r / ranks);
  };
  return {at(rank), at(rank + 1)};
}

}  // namespace voxflow::distributed
