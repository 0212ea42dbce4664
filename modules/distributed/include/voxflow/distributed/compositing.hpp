#pragma once
// Sort-last compositing (docs/distributed.md): each rank's partial image holds the premultiplied
// colour and opacity of the samples in its piece, with no background. Along each pixel's ray the
// pieces come in the k-d tree's order for the ray's direction, so the picture is the partials
// composited front to back in that order, then the background behind them.
#include <glm/glm.hpp>
#include <vector>

#include "voxflow/core/image.hpp"
#include "voxflow/distributed/partition.hpp"

namespace voxflow::distributed {

// Pixels [x0, x1) x [y0, y1).
struct PixelRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool empty() const { return x1 <= x0 || y1 <= y0; }
  long long area() const { return empty() ? 0 : static_cast<long long>(x1 - x0) * (y1 - y0); }
  PixelRect intersect(const PixelRect& o) const;
};

// The smallest rectangle holding every pixel of `rgba` (4 floats a pixel, rows of size.x) that
// is not all zero: what a rank sends (empty for a rank whose samples are all transparent).
PixelRect nonEmptyRect(const std::vector<float>& rgba, glm::ivec2 size);
// The same within rows [y0, y1).
PixelRect nonEmptyRectInRows(const std::vector<float>& rgba, glm::ivec2 size, int y0, int y1);

// Binary swap over the k-d tree (ranks a power of two): in round i each rank keeps half of its
// rows and sends the other half to rank ^ 2^i. The rows [first, second) rank `rank` holds at the
// end, composited.
std::pair<int, int> rowsAfterSwap(int rank, int ranks, int height);

// The axes along which a pixel's ray runs towards negative coordinates (bit 1 << axis), from its
// entry and exit points (texture space, as the ray casters read them); 0 for a ray that misses.
unsigned negativeAxes(const glm::vec4& entry, const glm::vec4& exit);

// One rank's contribution to a set of rows: the pixels of `rect` (rows of rect's width).
struct PartialRect {
  PixelRect rect;
  std::vector<float> rgba;
};

// Composites rows [y0, y1) of the picture (size.x wide): per pixel, the partials (one per rank,
// indexed by rank) front to back in `partition`'s order for the pixel's ray, then `background`
// (premultiplied) behind. `entry`/`exit`: the ray casters' entry and exit images (4 floats a
// pixel, the whole picture). A pixel whose opacity reaches `ertThreshold` takes no further
// partial, as its ray would have stopped in one process. Returns the rows, 4 floats a pixel.
std::vector<float> compositeRows(const std::vector<PartialRect>& partials,
                                 const KdPartition& partition, const std::vector<float>& entry,
                                 const std::vector<float>& exit, glm::ivec2 size, int y0, int y1,
                                 glm::vec4 background, float ertThreshold);

// The rows of the picture rank `rank` of `ranks` composites: [first, second).
std::pair<int, int> stripOf(int rank, int ranks, int height);

}  // namespace voxflow::distributed
