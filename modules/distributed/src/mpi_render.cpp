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

namespace {

// Rect header (4 ints) and its pixels, rows of the rect's width: what one rank sends another.
void appendRect(std::vector<char>& out, const std::vector<float>& rgba, int width,
                const PixelRect& r) {
  const std::size_t start = out.size();
  const int header[4] = {r.x0, r.y0, r.x1, r.y1};
  out.resize(start + sizeof header + static_cast<std::size_t>(r.area()) * 4 * sizeof(float));
  std::memcpy(out.data() + start, header, sizeof header);
  char* at = out.data() + start + sizeof header;
  for (int y = r.y0; y < r.y1; ++y) {
    const std::size_t n = static_cast<std::size_t>(r.x1 - r.x0) * 4 * sizeof(float);
    std::memcpy(at, rgba.data() + (static_cast<std::size_t>(y) * width + r.x0) * 4, n);
    at += n;
  }
}

PartialRect readRect(const char* at) {
  int header[4];
  std::memcpy(header, at, sizeof header);
  PartialRect p;
  p.rect = PixelRect{header[0], header[1], header[2], header[3]};
  p.rgba.resize(static_cast<std::size_t>(p.rect.area()) * 4);
  std::memcpy(p.rgba.data(), at + sizeof header, p.rgba.size() * sizeof(float));
  return p;
}

// Whether the low side of a split on `axis` is in front along pixel `at`'s ray (the low side
// holds the lower ranks; -1: no split separates the two, one of them is empty).
bool lowSideFirst(const std::vector<float>& entry, const std::vector<float>& exit, std::size_t at,
                  int axis) {
  if (axis < 0) return true;
  const glm::vec4 en(entry[at], entry[at + 1], entry[at + 2], entry[at + 3]);
  const glm::vec4 ex(exit[at], exit[at + 1], exit[at + 2], exit[at + 3]);
  return ((negativeAxes(en, ex) >> axis) & 1u) == 0u;
}

// Rows [y0, y1) of `img` with `background` behind them: a swap's composited strip.
std::vector<float> stripWithBackground(const std::vector<float>& img, int width, int y0, int y1,
                                       const glm::vec4& background) {
  std::vector<float> rows(img.begin() + static_cast<std::ptrdiff_t>(y0) * width * 4,
                          img.begin() + static_cast<std::ptrdiff_t>(y1) * width * 4);
  for (std::size_t i = 0; i < rows.size(); i += 4) {
    const float alpha = rows[i + 3];
    for (int k = 0; k < 4; ++k)
      rows[i + static_cast<std::size_t>(k)] += (1.0f - alpha) * background[k];
  }
  return rows;
}

bool powerOfTwo(int n) {
  return n > 1 && (n & (n - 1)) == 0;
}

}  // namespace

MpiRender::Compositing MpiRender::method() const {
  if (compositing_ != Compositing::Auto) return compositing_;
  return powerOfTwo(ranks_) ? Compositing::BinarySwap : Compositing::TreeSwap;
}

bool MpiRender::swapping() const {
  return method() == Compositing::BinarySwap;
}

const char* MpiRender::compositingName() const {
  switch (method()) {
    case Compositing::BinarySwap:
      return "binary swap";
    case Compositing::TreeSwap:
      return "tree swap";
    default:
      return "direct send";
  }
}

void MpiRender::setCompositing(Compositing c) {
  if (c == Compositing::BinarySwap && ranks_ > 1 && !powerOfTwo(ranks_)) {
    throw Error("binary swap needs a power of two of ranks, not " + std::to_string(ranks_) +
                    ": use direct send (or auto)",
                {}, ErrorKind::Usage);
  }
  compositing_ = c;
}

// Direct send: rank d composites the strip of rows stripOf(d); every rank sends each strip owner
// the part of its non-empty rectangle in that strip, in one all-to-all.
std::vector<float> MpiRender::directSend(const PartialImage& partial, long long& sent) {
  const glm::ivec2 size = partial.size;
  const PixelRect mine = nonEmptyRect(partial.rgba, size);
  std::vector<int> sendCounts(static_cast<std::size_t>(ranks_)), sendOffsets(sendCounts.size());
  std::vector<char> send;
  for (int d = 0; d < ranks_; ++d) {
    const auto [y0, y1] = stripOf(d, ranks_, size.y);
    const std::size_t start = send.size();
    appendRect(send, partial.rgba, size.x, mine.intersect(PixelRect{0, y0, size.x, y1}));
    sendOffsets[static_cast<std::size_t>(d)] = checkedCount(start, "a partial image");
    sendCounts[static_cast<std::size_t>(d)] = checkedCount(send.size() - start, "a strip");
    if (d != rank_) sent += static_cast<long long>(send.size() - start);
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
  std::vector<PartialRect> parts;
  for (int s = 0; s < ranks_; ++s) {
    parts.push_back(readRect(recv.data() + recvOffsets[static_cast<std::size_t>(s)]));
  }
  const auto [y0, y1] = stripOf(rank_, ranks_, size.y);
  return compositeRows(parts, *partial.partition, partial.entry->color(), partial.exit->color(),
                       size, y0, y1, partial.background, partial.ertThreshold);
}

// Binary swap along the k-d tree: in round i, rank r and r ^ 2^i hold the two halves of one
// subtree; each keeps half of its rows, sends the other half's non-empty rectangle to its
// partner, and composites what it receives in the order of the split between them, per pixel.
std::vector<float> MpiRender::binarySwap(const PartialImage& partial, long long& sent) {
  const glm::ivec2 size = partial.size;
  const std::vector<float>& entry = partial.entry->color();
  const std::vector<float>& exit = partial.exit->color();
  std::vector<float> img = partial.rgba;
  int y0 = 0, y1 = size.y;
  for (int bit = 1; bit < ranks_; bit <<= 1) {
    const int partner = rank_ ^ bit;
    const bool low = (rank_ & bit) == 0;
    const int mid = y0 + (y1 - y0) / 2;
    const int keep0 = low ? y0 : mid, keep1 = low ? mid : y1;
    const int give0 = low ? mid : y0, give1 = low ? y1 : mid;
    std::vector<char> out;
    appendRect(out, img, size.x, nonEmptyRectInRows(img, size, give0, give1));
    int outBytes = checkedCount(out.size(), "a half image"), inBytes = 0;
    MPI_Sendrecv(&outBytes, 1, MPI_INT, partner, 0, &inBytes, 1, MPI_INT, partner, 0, comm_->comm,
                 MPI_STATUS_IGNORE);
    std::vector<char> in(static_cast<std::size_t>(inBytes));
    MPI_Sendrecv(out.data(), outBytes, MPI_BYTE, partner, 1, in.data(), inBytes, MPI_BYTE, partner,
                 1, comm_->comm, MPI_STATUS_IGNORE);
    sent += outBytes;
    const PartialRect theirs = readRect(in.data());
    // The low side of the split holds the lower ranks: it is in front along rays that run up
    // its axis. Where no split separates the two, one of them is empty.
    const int axis = partial.partition->splitAxis(rank_, partner);
    const PixelRect r = theirs.rect.intersect(PixelRect{0, keep0, size.x, keep1});
    for (int y = r.y0; y < r.y1; ++y) {
      for (int x = r.x0; x < r.x1; ++x) {
        const std::size_t at = (static_cast<std::size_t>(y) * size.x + x) * 4;
        const std::size_t from =
            (static_cast<std::size_t>(y - theirs.rect.y0) * (theirs.rect.x1 - theirs.rect.x0) +
             (x - theirs.rect.x0)) *
            4;
        const bool lowFirst = lowSideFirst(entry, exit, at, axis);
        const bool theirsFirst = lowFirst != low;
        const glm::vec4 m(img[at], img[at + 1], img[at + 2], img[at + 3]);
        const glm::vec4 t(theirs.rgba[from], theirs.rgba[from + 1], theirs.rgba[from + 2],
                          theirs.rgba[from + 3]);
        const glm::vec4 front = theirsFirst ? t : m, back = theirsFirst ? m : t;
        // A pixel whose front reached the threshold takes nothing from behind (as in one process).
        const glm::vec4 c =
            front.a >= partial.ertThreshold ? front : front + (1.0f - front.a) * back;
        for (int k = 0; k < 4; ++k) img[at + static_cast<std::size_t>(k)] = c[k];
      }
    }
    y0 = keep0;
    y1 = keep1;
  }
  return stripWithBackground(img, size.x, y0, y1, partial.background);
}

// Binary swap generalised to any rank count, along the k-d tree's rank ranges: the tree splits
// ranks [a, b) into [a, m) and [m, b) with m = a + (b - a) / 2. Once each half has composited
// its own pieces, rank a + i of the range holds rows stripOf(i, b - a) of the range's picture.
// To get there, each rank sends every rank of the range whose new strip meets its current rows
// the non-empty rectangle of those rows, and composites the low half's rows with the high
// half's in the order of the split between them, per pixel. log2 N rounds (rounded up), each
// rank sending to and receiving from a few ranks a round; after the last, rank r holds
// stripOf(r, N), as direct send leaves it.
std::vector<float> MpiRender::treeSwap(const PartialImage& partial, long long& sent) {
  const glm::ivec2 size = partial.size;
  const std::vector<float>& entry = partial.entry->color();
  const std::vector<float>& exit = partial.exit->color();
  std::vector<float> img = partial.rgba;
  // The ranges from the root down to this rank's leaf; merged from the leaf up.
  std::vector<std::pair<int, int>> path;
  for (int a = 0, b = ranks_; b - a > 1;) {
    path.emplace_back(a, b);
    const int m = a + (b - a) / 2;
    (rank_ < m ? b : a) = m;
  }
  // The rows rank r holds after merging range [a, b): its strip of the range's ranks.
  const auto rowsOf = [&](int r, int a, int b) { return stripOf(r - a, b - a, size.y); };
  const auto meet = [](std::pair<int, int> p, std::pair<int, int> q) {
    return std::pair<int, int>{std::max(p.first, q.first), std::min(p.second, q.second)};
  };
  // Before any merge, every rank holds all rows of its own partial.
  const auto heldBefore = [&](int r, int a, int m, int b) {
    const bool low = r < m;
    const int ca = low ? a : m, cb = low ? m : b;
    return cb - ca == 1 ? std::pair<int, int>{0, size.y} : rowsOf(r, ca, cb);
  };
  for (auto node = path.rbegin(); node != path.rend(); ++node) {
    const auto [a, b] = *node;
    const int m = a + (b - a) / 2;
    const auto target = rowsOf(rank_, a, b);
    const auto held = heldBefore(rank_, a, m, b);
    // Sizes first (a rectangle is as large as its non-empty part), then the rectangles.
    std::vector<std::vector<char>> out;
    std::vector<int> outTo, outBytes;
    std::vector<int> inFrom;
    for (int t = a; t < b; ++t) {
      if (t == rank_) continue;
      const auto rows = meet(held, rowsOf(t, a, b));
      if (rows.first < rows.second) {
        out.emplace_back();
        appendRect(out.back(), img, size.x, nonEmptyRectInRows(img, size, rows.first, rows.second));
        outTo.push_back(t);
        outBytes.push_back(checkedCount(out.back().size(), "a strip"));
        sent += static_cast<long long>(out.back().size());
      }
      const auto theirs = meet(heldBefore(t, a, m, b), target);
      if (theirs.first < theirs.second) inFrom.push_back(t);
    }
    std::vector<int> inBytes(inFrom.size(), 0);
    std::vector<MPI_Request> requests;
    requests.reserve(2 * (out.size() + inFrom.size()));
    for (std::size_t i = 0; i < inFrom.size(); ++i) {
      requests.emplace_back();
      MPI_Irecv(&inBytes[i], 1, MPI_INT, inFrom[i], 2, comm_->comm, &requests.back());
    }
    for (std::size_t i = 0; i < out.size(); ++i) {
      requests.emplace_back();
      MPI_Isend(&outBytes[i], 1, MPI_INT, outTo[i], 2, comm_->comm, &requests.back());
    }
    MPI_Waitall(static_cast<int>(requests.size()), requests.data(), MPI_STATUSES_IGNORE);
    requests.clear();
    std::vector<std::vector<char>> in(inFrom.size());
    for (std::size_t i = 0; i < inFrom.size(); ++i) {
      in[i].resize(static_cast<std::size_t>(inBytes[i]));
      requests.emplace_back();
      MPI_Irecv(in[i].data(), inBytes[i], MPI_BYTE, inFrom[i], 3, comm_->comm, &requests.back());
    }
    for (std::size_t i = 0; i < out.size(); ++i) {
      requests.emplace_back();
      MPI_Isend(out[i].data(), outBytes[i], MPI_BYTE, outTo[i], 3, comm_->comm, &requests.back());
    }
    MPI_Waitall(static_cast<int>(requests.size()), requests.data(), MPI_STATUSES_IGNORE);
    // The low half's and the high half's rows of the target, transparent where nothing came.
    const int t0 = target.first, t1 = target.second;
    const std::size_t rowFloats = static_cast<std::size_t>(size.x) * 4;
    std::vector<float> lowRows(static_cast<std::size_t>(t1 - t0) * rowFloats, 0.0f);
    std::vector<float> highRows(lowRows.size(), 0.0f);
    const auto mineRows = meet(held, target);
    for (int y = mineRows.first; y < mineRows.second; ++y) {
      std::copy_n(img.begin() + static_cast<std::ptrdiff_t>(y * rowFloats), rowFloats,
                  (rank_ < m ? lowRows : highRows).begin() +
                      static_cast<std::ptrdiff_t>((y - t0) * rowFloats));
    }
    for (std::size_t i = 0; i < in.size(); ++i) {
      const PartialRect part = readRect(in[i].data());
      std::vector<float>& into = inFrom[i] < m ? lowRows : highRows;
      const PixelRect r = part.rect.intersect(PixelRect{0, t0, size.x, t1});
      for (int y = r.y0; y < r.y1; ++y) {
        const std::size_t from = (static_cast<std::size_t>(y - part.rect.y0) *
                                      static_cast<std::size_t>(part.rect.x1 - part.rect.x0) +
                                  static_cast<std::size_t>(r.x0 - part.rect.x0)) *
                                 4;
        std::copy_n(part.rgba.begin() + static_cast<std::ptrdiff_t>(from),
                    static_cast<std::size_t>(r.x1 - r.x0) * 4,
                    into.begin() + static_cast<std::ptrdiff_t>((y - t0) * rowFloats +
                                                               static_cast<std::size_t>(r.x0) * 4));
      }
    }
    // The split between the halves orders them per pixel (none where one half is all empty).
    const int axis = partial.partition->splitAxis(a, m);
    for (int y = t0; y < t1; ++y) {
      for (int x = 0; x < size.x; ++x) {
        const std::size_t at = (static_cast<std::size_t>(y) * size.x + x) * 4;
        const std::size_t local = (static_cast<std::size_t>(y - t0) * size.x + x) * 4;
        const bool lowFirst = lowSideFirst(entry, exit, at, axis);
        const glm::vec4 lo(lowRows[local], lowRows[local + 1], lowRows[local + 2],
                           lowRows[local + 3]);
        const glm::vec4 hi(highRows[local], highRows[local + 1], highRows[local + 2],
                           highRows[local + 3]);
        const glm::vec4 front = lowFirst ? lo : hi, back = lowFirst ? hi : lo;
        const glm::vec4 c =
            front.a >= partial.ertThreshold ? front : front + (1.0f - front.a) * back;
        for (int k = 0; k < 4; ++k) img[at + static_cast<std::size_t>(k)] = c[k];
      }
    }
  }
  const auto [y0, y1] = ranks_ == 1 ? std::pair<int, int>{0, size.y} : rowsOf(rank_, 0, ranks_);
  return stripWithBackground(img, size.x, y0, y1, partial.background);
}

void MpiRender::agreeToGoOn() {
  if (auto f = agree(true, 0, {})) {
    failure_->raised = true;
    // The failure is the other rank's, in its own words: no local context is added.
    throw Error::fromElsewhere("rank " + std::to_string(f->rank) + " of " + std::to_string(ranks_) +
                               " failed: " + f->message);
  }
}

void MpiRender::combineRanges(std::vector<float>& blockMin, std::vector<float>& blockMax,
                              double& min, double& max, std::uint64_t& nonFinite) {
  agreeToGoOn();
  // Every rank holds the same block grid (the same file's header); the counts are checked all
  // the same, since a mismatch would hang or corrupt the reduction.
  long long sizes[2] = {static_cast<long long>(blockMin.size()),
                        -static_cast<long long>(blockMin.size())};
  long long agreed[2] = {0, 0};
  MPI_Allreduce(sizes, agreed, 2, MPI_LONG_LONG, MPI_MIN, comm_->comm);
  if (agreed[0] != -agreed[1] || blockMax.size() != blockMin.size() ||
      blockMin.size() > static_cast<std::size_t>(INT_MAX)) {
    throw Error("the ranks read volumes of different sizes (" + std::to_string(agreed[0]) + " to " +
                std::to_string(-agreed[1]) + " blocks): every rank must read the same file");
  }
  const int n = static_cast<int>(blockMin.size());
  MPI_Allreduce(MPI_IN_PLACE, blockMin.data(), n, MPI_FLOAT, MPI_MIN, comm_->comm);
  MPI_Allreduce(MPI_IN_PLACE, blockMax.data(), n, MPI_FLOAT, MPI_MAX, comm_->comm);
  double range[2] = {min, -max};
  MPI_Allreduce(MPI_IN_PLACE, range, 2, MPI_DOUBLE, MPI_MIN, comm_->comm);
  min = range[0];
  max = -range[1];
  unsigned long long count = nonFinite;
  MPI_Allreduce(MPI_IN_PLACE, &count, 1, MPI_UNSIGNED_LONG_LONG, MPI_SUM, comm_->comm);
  nonFinite = count;
}

double MpiRender::sumOverRanks(double value) {
  agreeToGoOn();
  double sum = 0.0;
  MPI_Allreduce(&value, &sum, 1, MPI_DOUBLE, MPI_SUM, comm_->comm);
  return sum;
}

std::shared_ptr<Image> MpiRender::gatherViews(const Image& rendered) {
  agreeToGoOn();
  const auto t0 = std::chrono::steady_clock::now();
  std::shared_ptr<Image> picture;
  try {
    ViewLayout single;
    single.tileSize = rendered.size();
    const ViewLayout& layout = rendered.viewLayout() ? *rendered.viewLayout() : single;
    const glm::ivec2 size = rendered.size();
    const std::vector<float>& rgba = rendered.color();
    // This rank's views, tile by tile, row by row.
    std::vector<float> mine;
    for (const PixelRect& r : ownedViewRects(layout, rank_, ranks_)) {
      for (int y = r.y0; y < r.y1; ++y) {
        const auto row = rgba.begin() + (static_cast<std::ptrdiff_t>(y) * size.x + r.x0) * 4;
        mine.insert(mine.end(), row, row + static_cast<std::ptrdiff_t>(r.x1 - r.x0) * 4);
      }
    }
    std::vector<int> counts(static_cast<std::size_t>(ranks_)), offsets(counts.size());
    std::size_t total = 0;
    for (int s = 0; s < ranks_; ++s) {
      std::size_t n = 0;
      for (const PixelRect& r : ownedViewRects(layout, s, ranks_)) n += 4 * r.area();
      counts[static_cast<std::size_t>(s)] =
          checkedCount(n * sizeof(float), "a rank's views") / static_cast<int>(sizeof(float));
      offsets[static_cast<std::size_t>(s)] =
          checkedCount(total * sizeof(float), "the picture") / static_cast<int>(sizeof(float));
      total += n;
    }
    std::vector<float> all(rank_ == 0 ? total : 0);
    MPI_Gatherv(mine.data(), static_cast<int>(mine.size()), MPI_FLOAT, all.data(), counts.data(),
                offsets.data(), MPI_FLOAT, 0, comm_->comm);
    if (rank_ != 0) stats_.bytesSent += static_cast<long long>(mine.size() * sizeof(float));
    if (rank_ == 0) {
      std::vector<float> whole = rgba;
      for (int s = 0; s < ranks_; ++s) {
        const float* from = all.data() + offsets[static_cast<std::size_t>(s)];
        for (const PixelRect& r : ownedViewRects(layout, s, ranks_)) {
          for (int y = r.y0; y < r.y1; ++y) {
            const std::size_t n = static_cast<std::size_t>(r.x1 - r.x0) * 4;
            std::copy(from, from + n,
                      whole.begin() + (static_cast<std::ptrdiff_t>(y) * size.x + r.x0) * 4);
            from += n;
          }
        }
      }
      picture = std::make_shared<Image>(size, rendered.format());
      picture->setColor(std::move(whole));
      picture->setViewLayout(rendered.viewLayout());
    }
  } catch (const std::exception& e) {
    abortAll(comm_->comm, rank_, std::string("gathering the views failed: ") + e.what());
  }
  stats_.compositeMs +=
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return picture;
}

std::shared_ptr<Image> MpiRender::composite(const PartialImage& partial) {
  agreeToGoOn();
  const auto t0 = std::chrono::steady_clock::now();
  std::shared_ptr<Image> picture;
  try {
    const glm::ivec2 size = partial.size;
    long long sent = 0;
    const bool swap = swapping();
    const std::vector<float> rows = swap                                ? binarySwap(partial, sent)
                                    : method() == Compositing::TreeSwap ? treeSwap(partial, sent)
                                                                        : directSend(partial, sent);
    // Every rank's composited rows to the root, placed by the same rule that gave them out.
    std::vector<int> counts(static_cast<std::size_t>(ranks_)), offsets(counts.size());
    for (int s = 0; s < ranks_; ++s) {
      const auto [a, b] = swap ? rowsAfterSwap(s, ranks_, size.y) : stripOf(s, ranks_, size.y);
      counts[static_cast<std::size_t>(s)] =
          checkedCount(static_cast<std::size_t>(b - a) * size.x * 4, "a strip");
      offsets[static_cast<std::size_t>(s)] =
          checkedCount(static_cast<std::size_t>(a) * size.x * 4, "the picture");
    }
    std::vector<float> whole;
    if (rank_ == 0) whole.resize(static_cast<std::size_t>(size.x) * size.y * 4);
    MPI_Gatherv(rows.data(), static_cast<int>(rows.size()), MPI_FLOAT, whole.data(), counts.data(),
                offsets.data(), MPI_FLOAT, 0, comm_->comm);
    if (rank_ != 0) sent += static_cast<long long>(rows.size() * sizeof(float));
    if (rank_ == 0) {
      picture = std::make_shared<Image>(size, partial.format);
      picture->setColor(std::move(whole));
    }
    stats_.bytesSent += sent;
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
