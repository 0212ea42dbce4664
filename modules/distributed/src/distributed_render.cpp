#include "voxflow/distributed/distributed_render.hpp"

#include <algorithm>
#include <cstdio>

#include "voxflow/core/error.hpp"
#include "voxflow/distributed/compositing.hpp"

namespace voxflow::distributed {

void DistributedRender::recordRender(long long bricks, long long activeBricks,
                                     std::size_t volumeBytes, double ms) {
  stats_.rank = rank();
  stats_.volumeBytes = std::max(stats_.volumeBytes, static_cast<long long>(volumeBytes));
  stats_.bricks += bricks;
  stats_.activeBricks += activeBricks;
  stats_.renderMs += ms;
  ++stats_.renders;
}

void DistributedRender::recordViews(int views, double ms) {
  stats_.rank = rank();
  stats_.views += views;
  stats_.renderMs += ms;
  ++stats_.renders;
}

std::shared_ptr<Image> DistributedRender::gatherViews(const Image& rendered) {
  if (ranks() > 1) {
    throw Error("this run has no transport to gather the ranks' views", {}, ErrorKind::Backend);
  }
  auto copy = std::make_shared<Image>(rendered);
  return copy;
}

ViewShareOfRank viewShareOf(EvaluationContext& ctx) {
  if (!ctx.has<DistributedRender>()) return {};
  const auto& ranks = ctx.get<DistributedRender>();
  if (!ranks.splitsViews()) return {};
  return {ranks.rank(), ranks.ranks()};
}

std::vector<PixelRect> ownedViewRects(const ViewLayout& layout, int rank, int ranks) {
  std::vector<PixelRect> out;
  for (int v = 0; v < layout.viewCount(); ++v) {
    if (v % ranks != rank) continue;
    const glm::ivec2 o = layout.tileOrigin(v);
    out.push_back({o.x, o.y, o.x + layout.tileSize.x, o.y + layout.tileSize.y});
  }
  return out;
}

double DistributedRender::sumOverRanks(double value) {
  if (ranks() > 1) {
    throw Error("this run has no transport to sum over the ranks", {}, ErrorKind::Backend);
  }
  return value;
}

void DistributedRender::combineRanges(std::vector<float>&, std::vector<float>&, double&, double&,
                                      std::uint64_t&) {
  if (ranks() > 1) {
    throw Error("this run has no transport to combine the ranks' volume ranges", {},
                ErrorKind::Backend);
  }
}

std::shared_ptr<Image> compositeAll(const std::vector<std::vector<float>>& partials,
                                    const PartialImage& like) {
  if (!like.partition || !like.entry || !like.exit) {
    throw Error("compositing needs the partition and the entry and exit points");
  }
  const PixelRect whole{0, 0, like.size.x, like.size.y};
  std::vector<PartialRect> rects;
  for (const auto& p : partials) rects.push_back(PartialRect{whole, p});
  auto img = std::make_shared<Image>(like.size, like.format);
  img->setColor(compositeRows(rects, *like.partition, like.entry->color(), like.exit->color(),
                              like.size, 0, like.size.y, like.background, like.ertThreshold));
  return img;
}

std::string formatStatistics(const std::vector<RankStatistics>& ranks, bool views) {
  if (views) {
    std::string out = "rank  views  renders  render ms  gather ms  sent MiB\n";
    char line[160];
    for (const RankStatistics& s : ranks) {
      std::snprintf(line, sizeof line, "%4d  %5d  %7d  %9.1f  %9.1f  %8.2f\n", s.rank, s.views,
                    s.renders, s.renderMs, s.compositeMs,
                    static_cast<double>(s.bytesSent) / (1024.0 * 1024.0));
      out += line;
    }
    return out;
  }
  std::string out =
      "rank  bricks  active  read MiB  volume MiB  renders  render ms  composite ms  sent MiB\n";
  char line[200], read[32];
  const double mib = 1024.0 * 1024.0;
  for (const RankStatistics& s : ranks) {
    // "whole": the volume was not read on demand (a generated volume, or a format that cannot
    // be read in parts).
    if (s.fileBytes < 0) {
      std::snprintf(read, sizeof read, "%8s", "whole");
    } else {
      std::snprintf(read, sizeof read, "%8.2f", static_cast<double>(s.fileBytes) / mib);
    }
    std::snprintf(line, sizeof line, "%4d  %6lld  %6lld  %s  %10.2f  %7d  %9.1f  %12.1f  %8.2f\n",
                  s.rank, s.bricks, s.activeBricks, read, static_cast<double>(s.volumeBytes) / mib,
                  s.renders, s.renderMs, s.compositeMs, static_cast<double>(s.bytesSent) / mib);
    out += line;
  }
  return out;
}

}  // namespace voxflow::distributed
