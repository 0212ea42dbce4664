#include "voxflow/distributed/mpi_render.hpp"

#include <mpi.h>

#include <chrono>
#include <climits>
#include <cstring>
#include <iostream>

#include "voxflow/core/error.hpp"
#include "voxflow/distributed/compositing.hpp"

namespace voxflow::distributed {

struct MpiRender::Comm {
  MPI_Comm comm = MPI_COMM_NULL;
};

namespace {

int checkedCount(std::size_t bytes, const char* what) {
  if (bytes > static_cast<std::size_t>(INT_MAX)) {
    throw Error(std::string(what) + " of " + std::to_string(bytes) +
                    " bytes is more than one MPI message holds (2 GiB): use more ranks or a "
                    "smaller image",
                {}, ErrorKind::Resource);
  }
  return static_cast<int>(bytes);
}

// A composite that failed after every rank agreed to it cannot be reported by agreement (the
// others already wait in the exchange): end every rank rather than leave them waiting.
[[noreturn]] void abortAll(MPI_Comm comm, int rank, const std::string& what) {
  std::cerr << "voxflow: error: rank " << rank << ": " << what << "\n" << std::flush;
  MPI_Abort(comm, 1);
  std::abort();  // MPI_Abort does not return
}

}  // namespace

MpiRender::MpiRender() : comm_(std::make_unique<Comm>()) {
  MPI_Comm_dup(MPI_COMM_WORLD, &comm_->comm);
  MPI_Comm_rank(comm_->comm, &rank_);
  MPI_Comm_size(comm_->comm, &ranks_);
  stats_.rank = rank_;
}

MpiRender::~MpiRender() {
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (!finalized && comm_->comm != MPI_COMM_NULL) MPI_Comm_free(&comm_->comm);
}

std::optional<MpiRender::Failure> MpiRender::agree(bool ok, int exitCode,
                                                   const std::string& message) {
  if (failure_) return failure_;
  // The lowest failed rank, or ranks_ when none failed.
  int mine = ok ? ranks_ : rank_, first = ranks_;
  MPI_Allreduce(&mine, &first, 1, MPI_INT, MPI_MIN, comm_->comm);
  if (first == ranks_) return std::nullopt;
  Failure f;
  f.rank = first;
  int header[2] = {exitCode, static_cast<int>(std::min<std::size_t>(message.size(), 4096))};
  MPI_Bcast(header, 2, MPI_INT, first, comm_->comm);
  std::string text(static_cast<std::size_t>(header[1]), '\0');
  if (rank_ == first) text = message.substr(0, text.size());
  MPI_Bcast(text.data(), header[1], MPI_CHAR, first, comm_->comm);
  f.exitCode = header[0] == 0 ? 1 : header[0];
  f.message = text;
  failure_ = f;
  return f;
}

std::shared_ptr<Image> MpiRender::composite(const PartialImage& partial) {
  if (auto f = agree(true, 0, {})) {
    failure_->raised = true;
    throw Error("rank " + std::to_string(f->rank) + " of " + std::to_string(ranks_) +
                " failed: " + f->message);
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::shared_ptr<Image> picture;
  try {
    const glm::ivec2 size = partial.size;
    const PixelRect mine = nonEmptyRect(partial.rgba, size);
    // One block per strip owner: its rectangle (4 ints), then its pixels row by row.
    std::vector<int> sendCounts(static_cast<std::size_t>(ranks_)), sendOffsets(sendCounts.size());
    std::vector<char> send;
    long long toOthers = 0;
    for (int d = 0; d < ranks_; ++d) {
      const auto [y0, y1] = stripOf(d, ranks_, size.y);
      const PixelRect r = mine.intersect(PixelRect{0, y0, size.x, y1});
      const std::size_t start = send.size();
      const int header[4] = {r.x0, r.y0, r.x1, r.y1};
      send.resize(start + sizeof header + static_cast<std::size_t>(r.area()) * 4 * sizeof(float));
      std::memcpy(send.data() + start, header, sizeof header);
      char* at = send.data() + start + sizeof header;
      for (int y = r.y0; y < r.y1; ++y) {
        const std::size_t n = static_cast<std::size_t>(r.x1 - r.x0) * 4 * sizeof(float);
        std::memcpy(at, partial.rgba.data() + (static_cast<std::size_t>(y) * size.x + r.x0) * 4, n);
        at += n;
      }
      sendOffsets[static_cast<std::size_t>(d)] = checkedCount(start, "a partial image");
      sendCounts[static_cast<std::size_t>(d)] = checkedCount(send.size() - start, "a strip");
      if (d != rank_) toOthers += static_cast<long long>(send.size() - start);
    }
    std::vector<int> recvCounts(sendCounts.size()), recvOffsets(sendCounts.size());
    MPI_Alltoall(sendCounts.data(), 1, MPI_INT, recvCounts.data(), 1, MPI_INT, comm_->comm);
    std::size_t total = 0;
    for (int s = 0; s < ranks_; ++s) {
      recvOffsets[static_cast<std::size_t>(s)] = checkedCount(total, "the strips received");
      total += static_cast<std::size_t>(recvCounts[static_cast<std::size_t>(s)]);
    }
    std::vector<char> recv(total);
    MPI_Alltoallv(send.data(), sendCounts.data(), sendOffsets.data(), MPI_BYTE, recv.data(),
                  recvCounts.data(), recvOffsets.data(), MPI_BYTE, comm_->comm);
    std::vector<PartialRect> parts(static_cast<std::size_t>(ranks_));
    for (int s = 0; s < ranks_; ++s) {
      const char* at = recv.data() + recvOffsets[static_cast<std::size_t>(s)];
      int header[4];
      std::memcpy(header, at, sizeof header);
      PartialRect& p = parts[static_cast<std::size_t>(s)];
      p.rect = PixelRect{header[0], header[1], header[2], header[3]};
      p.rgba.resize(static_cast<std::size_t>(p.rect.area()) * 4);
      std::memcpy(p.rgba.data(), at + sizeof header, p.rgba.size() * sizeof(float));
    }
    const auto [y0, y1] = stripOf(rank_, ranks_, size.y);
    const std::vector<float> strip =
        compositeRows(parts, *partial.partition, partial.entry->color(), partial.exit->color(),
                      size, y0, y1, partial.background, partial.ertThreshold);
    // The strips to the root, in rank order (the strips are in row order).
    std::vector<int> stripCounts(static_cast<std::size_t>(ranks_)),
        stripOffsets(stripCounts.size());
    for (int s = 0; s < ranks_; ++s) {
      const auto [a, b] = stripOf(s, ranks_, size.y);
      stripCounts[static_cast<std::size_t>(s)] =
          checkedCount(static_cast<std::size_t>(b - a) * size.x * 4, "a strip");
      stripOffsets[static_cast<std::size_t>(s)] =
          checkedCount(static_cast<std::size_t>(a) * size.x * 4, "the picture");
    }
    std::vector<float> whole;
    if (rank_ == 0) whole.resize(static_cast<std::size_t>(size.x) * size.y * 4);
    MPI_Gatherv(strip.data(), static_cast<int>(strip.size()), MPI_FLOAT, whole.data(),
                stripCounts.data(), stripOffsets.data(), MPI_FLOAT, 0, comm_->comm);
    if (rank_ != 0) toOthers += static_cast<long long>(strip.size() * sizeof(float));
    if (rank_ == 0) {
      picture = std::make_shared<Image>(size, partial.format);
      picture->setColor(std::move(whole));
    }
    stats_.bytesSent += toOthers;
  } catch (const std::exception& e) {
    abortAll(comm_->comm, rank_, std::string("compositing failed: ") + e.what());
  }
  stats_.compositeMs +=
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return picture;
}

std::optional<MpiRender::Failure> MpiRender::finish(bool ok, int exitCode,
                                                    const std::string& message) {
  return agree(ok, exitCode, message);
}

std::vector<RankStatistics> MpiRender::gatherStatistics() {
  std::vector<RankStatistics> all(rank_ == 0 ? static_cast<std::size_t>(ranks_) : 0);
  stats_.rank = rank_;
  MPI_Gather(&stats_, sizeof(RankStatistics), MPI_BYTE, all.data(), sizeof(RankStatistics),
             MPI_BYTE, 0, comm_->comm);
  return all;
}

}  // namespace voxflow::distributed
