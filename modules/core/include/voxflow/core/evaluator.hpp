#pragma once
// The evaluator (docs/conventions.md §4): runs, in topological order, only the processors upstream
// of a sink and only those invalidated since the last evaluation (by a property change or new input
// data), recording wall and GPU time per processor.
#include <any>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <typeindex>
#include <vector>

#include "voxflow/core/network.hpp"

namespace voxflow {

// Measures GPU time of a stretch of work; implemented by the gl module with timer queries.
class GpuTimer {
 public:
  virtual ~GpuTimer() = default;
  virtual void begin() = 0;
  virtual void end() = 0;
  // Milliseconds of the last begin/end pair (waits for the GPU), negative if not available.
  virtual double resultMs() = 0;
};

// Services processors need (a GL context, a shader cache, ...), created on first use so that a
// network that needs no GL never creates a context.
class EvaluationContext {
 public:
  template <class S>
  void provide(std::function<std::shared_ptr<S>()> factory) {
    factories_[typeid(S)] = [f = std::move(factory)]() -> std::shared_ptr<void> { return f(); };
    instances_.erase(typeid(S));
  }
  template <class S>
  void provideInstance(std::shared_ptr<S> instance) {
    instances_[typeid(S)] = instance;
  }
  template <class S>
  bool has() const {
    return instances_.count(typeid(S)) || factories_.count(typeid(S));
  }
  template <class S>
  bool isCreated() const {
    return instances_.count(typeid(S)) > 0;
  }
  // The service, created on first call; throws voxflow::Error if none is provided.
  template <class S>
  S& get() {
    auto it = instances_.find(typeid(S));
    if (it == instances_.end()) {
      auto f = factories_.find(typeid(S));
      if (f == factories_.end()) {
        throw Error(std::string("no ") + typeid(S).name() + " service is available here");
      }
      it = instances_.emplace(typeid(S), f->second()).first;
    }
    return *std::static_pointer_cast<S>(it->second);
  }

  // Prints progress of long work (on stderr in the CLI); may be empty.
  std::function<void(const std::string&)> log;
  // Where long work stands, as one short status ("raycaster (VolumeRaycaster)", "bricks 400 of
  // 1200"): the CLI shows it as a line rewritten in place when stderr is a terminal; may be
  // empty. The evaluator reports each processor it runs.
  std::function<void(const std::string&)> progress;

 private:
  std::map<std::type_index, std::function<std::shared_ptr<void>()>> factories_;
  std::map<std::type_index, std::shared_ptr<void>> instances_;
};

struct ProcessorRecord {
  std::string identifier;
  std::string classIdentifier;
  bool ran = false;
  double wallMs = 0.0;
  double gpuMs = -1.0;  // negative: not measured
};

struct EvaluationRecord {
  std::vector<ProcessorRecord> processors;  // the processors upstream of a sink, in run order
  double wallMs = 0.0;

  const ProcessorRecord* find(const std::string& id) const;
  bool ran(const std::string& id) const;
  std::vector<std::string> ranIdentifiers() const;
};

class Evaluator {
 public:
  explicit Evaluator(Network& network) : network_(network) {}

  // Optional GPU timing; `factory` makes one timer per processor run (or returns null when that
  // processor does no GPU work).
  using GpuTimerFactory = std::function<std::unique_ptr<GpuTimer>(const Processor&)>;
  void setGpuTimerFactory(GpuTimerFactory factory) { gpuTimerFactory_ = std::move(factory); }

  // The processors that feed a sink, in topological order (network order among equals).
  std::vector<Processor*> schedule() const;

  // The processors that feed `targets` (and the targets), in the same order.
  std::vector<Processor*> scheduleFor(const std::vector<const Processor*>& targets) const;

  // Runs what is needed; throws voxflow::Error with the processor named on failure.
  EvaluationRecord evaluate(EvaluationContext& ctx);
  // Runs only what `targets` need (`voxflow info` and `validate` read the sources this way,
  // with the errors a run would give).
  EvaluationRecord evaluate(EvaluationContext& ctx, const std::vector<const Processor*>& targets);

 private:
  EvaluationRecord run(EvaluationContext& ctx, const std::vector<Processor*>& order);

  Network& network_;
  GpuTimerFactory gpuTimerFactory_;
};

}  // namespace voxflow
