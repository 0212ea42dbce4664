#pragma once
// DistributedRender over MPI (docs/distributed.md), in the library voxflow::mpi, built where CMake
// finds MPI. Compositing is binary swap along the k-d tree where the rank count is a power of
// two, else tree swap (binary swap along the k-d tree's uneven splits); or direct send: the
// picture's rows are cut into one strip per rank, every rank sends each strip owner the part of
// its non-empty rectangle inside that strip, and the owners composite their strips in
// visibility order. The root gathers the composited rows.
//
// Failures end every rank, not one: each collective step begins with an agreement (one
// MPI_Allreduce) in which a rank that failed says so, with its exit code and message, instead of
// waiting for work it will never do. MPI matches collectives by their order on the communicator,
// so a failed rank's closing agreement (finish()) meets the others' next composite() or finish().
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "voxflow/distributed/distributed_render.hpp"

namespace voxflow::distributed {

class MpiRender final : public DistributedRender {
 public:
  // MPI_Init must have been called; works on a duplicate of MPI_COMM_WORLD.
  MpiRender();
  ~MpiRender() override;

  int rank() const override { return rank_; }
  int ranks() const override { return ranks_; }
  std::shared_ptr<Image> composite(const PartialImage& partial) override;
  std::shared_ptr<Image> gatherViews(const Image& rendered) override;
  double sumOverRanks(double value) override;
  bool combinesRanges() const override { return true; }
  void combineRanges(std::vector<float>& blockMin, std::vector<float>& blockMax, double& min,
                     double& max, std::uint64_t& nonFinite) override;

  struct Failure {
    int rank = 0;
    int exitCode = 1;
    std::string message;
    bool raised = false;  // already thrown on every rank (by composite())
  };
  // Collective, once at the end: whether this rank succeeded. Returns the lowest failed rank's
  // failure, or nothing when every rank succeeded.
  std::optional<Failure> finish(bool ok, int exitCode, const std::string& message);
  // Collective: every rank's statistics, on the root (empty elsewhere).
  std::vector<RankStatistics> gatherStatistics();

  // Direct send (any rank count), or binary swap along the k-d tree (a power of two of ranks:
  // log2 N rounds of one message instead of N - 1 messages). Auto: binary swap where it can.
  // Tree swap: binary swap generalised to any rank count along the k-d tree (auto's choice
  // for other rank counts than powers of two).
  enum class Compositing { Auto, DirectSend, BinarySwap, TreeSwap };
  void setCompositing(Compositing c);  // throws for binary swap on other rank counts
  const char* compositingName() const;

 private:
  Compositing method() const;  // auto resolved
  bool swapping() const;       // binary swap
  std::vector<float> treeSwap(const PartialImage& partial, long long& sent);
  // This rank's composited rows (background included) and the bytes it sent doing so.
  std::vector<float> directSend(const PartialImage& partial, long long& sent);
  std::vector<float> binarySwap(const PartialImage& partial, long long& sent);
  std::optional<Failure> agree(bool ok, int exitCode, const std::string& message);
  // Every collective step's start: throws the lowest failed rank's failure, if any.
  void agreeToGoOn();
  struct Comm;
  std::unique_ptr<Comm> comm_;
  int rank_ = 0, ranks_ = 1;
  std::optional<Failure> failure_;
  Compositing compositing_ = Compositing::Auto;
};

}  // namespace voxflow::distributed
