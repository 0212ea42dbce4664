#include "voxflow/core/evaluator.hpp"

#include <chrono>
#include <set>

namespace voxflow {

const ProcessorRecord* EvaluationRecord::find(const std::string& id) const {
  for (const auto& r : processors) {
    if (r.identifier == id) return &r;
  }
  return nullptr;
}

bool EvaluationRecord::ran(const std::string& id) const {
  const ProcessorRecord* r = find(id);
  return r && r->ran;
}

std::vector<std::string> EvaluationRecord::ranIdentifiers() const {
  std::vector<std::string> out;
  for (const auto& r : processors) {
    if (r.ran) out.push_back(r.identifier);
  }
  return out;
}

std::vector<Processor*> Evaluator::schedule() const {
  std::vector<const Processor*> sinks;
  for (const auto& p : network_.processors()) {
    if (p->info().isSink) sinks.push_back(p.get());
  }
  return scheduleFor(sinks);
}

std::vector<Processor*> Evaluator::scheduleFor(const std::vector<const Processor*>& targets) const {
  // Mark everything upstream of the targets.
  std::set<const Processor*> needed;
  std::vector<const Processor*> stack = targets;
  while (!stack.empty()) {
    const Processor* p = stack.back();
    stack.pop_back();
    if (!needed.insert(p).second) continue;
    for (Processor* q : network_.predecessors(*p)) stack.push_back(q);
  }
  // Kahn's algorithm over the needed set, picking the earliest in network order each time so the
  // schedule is deterministic.
  std::vector<Processor*> order;
  std::set<const Processor*> placed;
  while (order.size() < needed.size()) {
    bool progress = false;
    for (const auto& p : network_.processors()) {
      if (!needed.count(p.get()) || placed.count(p.get())) continue;
      bool ready = true;
      for (Processor* q : network_.predecessors(*p)) ready = ready && placed.count(q);
      if (ready) {
        order.push_back(p.get());
        placed.insert(p.get());
        progress = true;
        break;
      }
    }
    if (!progress) throw Error("the network has a cycle");  // connect() prevents this
  }
  return order;
}

EvaluationRecord Evaluator::evaluate(EvaluationContext& ctx) {
  return run(ctx, schedule());
}

EvaluationRecord Evaluator::evaluate(EvaluationContext& ctx,
                                     const std::vector<const Processor*>& targets) {
  return run(ctx, scheduleFor(targets));
}

EvaluationRecord Evaluator::run(EvaluationContext& ctx, const std::vector<Processor*>& order) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  EvaluationRecord record;
  std::vector<std::pair<std::size_t, std::unique_ptr<GpuTimer>>> timers;

  for (Processor* p : order) {
    ProcessorRecord r;
    r.identifier = p->identifier();
    r.classIdentifier = p->info().classIdentifier;
    ErrorContext where;
    where.processor = p->identifier();

    bool inputChanged = false;
    for (Inport* in : p->inports()) {
      if (!in->isOptional() && !in->isConnected()) {
        throw Error(
            "inport '" + in->identifier() + "' (" + in->dataTypeName() + ") is not connected",
            where);
      }
      inputChanged = inputChanged || in->hasChanged();
    }
    if (p->invalidationLevel() != InvalidationLevel::Valid || inputChanged) {
      std::unique_ptr<GpuTimer> timer;
      if (ctx.progress) ctx.progress(p->identifier() + " (" + r.classIdentifier + ")");
      const auto t0 = Clock::now();
      withErrorContext(where, [&] {
        // Inside the processor's context: making the timer may create the GL context.
        if (gpuTimerFactory_) timer = gpuTimerFactory_(*p);
        if (timer) timer->begin();
        p->process(ctx);
        if (timer) timer->end();
      });
      r.wallMs = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      r.ran = true;
      for (Inport* in : p->inports()) in->markSeen();
      p->setValid();
      if (timer) timers.emplace_back(record.processors.size(), std::move(timer));
    }
    record.processors.push_back(r);
  }
  // Read the timer queries only now, so measuring does not stall the pipeline between processors.
  for (auto& [index, timer] : timers) record.processors[index].gpuMs = timer->resultMs();
  record.wallMs = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  return record;
}

}  // namespace voxflow
