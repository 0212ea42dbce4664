#include <gtest/gtest.h>

#include "core/mock_processors.hpp"
#include "voxflow/core/evaluator.hpp"

using namespace voxflow;
using namespace voxflow::test;

namespace {
struct Chain {
  Network net;
  MockSource* src;
  MockFilter* filter;
  MockSink* sink;
  MockSource* orphan;
  Chain() {
    src = static_cast<MockSource*>(&net.add("src", std::make_unique<MockSource>()));
    filter = static_cast<MockFilter*>(&net.add("filter", std::make_unique<MockFilter>()));
    sink = static_cast<MockSink*>(&net.add("sink", std::make_unique<MockSink>()));
    orphan = static_cast<MockSource*>(&net.add("orphan", std::make_unique<MockSource>()));
    net.connect("src.out", "filter.in");
    net.connect("filter.out", "sink.in");
  }
};
}  // namespace

TEST(Evaluator, RunsOnlyWhatFeedsASink) {
  Chain c;
  EvaluationContext ctx;
  Evaluator ev(c.net);
  const auto rec = ev.evaluate(ctx);
  EXPECT_EQ(rec.ranIdentifiers(), (std::vector<std::string>{"src", "filter", "sink"}));
  EXPECT_EQ(c.orphan->runs, 0);
  EXPECT_EQ(rec.find("orphan"), nullptr);
  EXPECT_EQ(c.sink->received, 1u);
}

TEST(Evaluator, RerunsOnlyWhatWasInvalidated) {
  Chain c;
  EvaluationContext ctx;
  Evaluator ev(c.net);
  ev.evaluate(ctx);
  // Nothing changed: nothing runs.
  EXPECT_TRUE(ev.evaluate(ctx).ranIdentifiers().empty());
  // A change on the filter re-runs the filter and what it feeds, not the source.
  c.filter->gain.set(2.0);
  const auto rec = ev.evaluate(ctx);
  EXPECT_EQ(rec.ranIdentifiers(), (std::vector<std::string>{"filter", "sink"}));
  EXPECT_EQ(c.src->runs, 1);
  EXPECT_EQ(c.filter->runs, 2);
  // A change on the orphan runs nothing.
  c.orphan->value.set(9);
  EXPECT_TRUE(ev.evaluate(ctx).ranIdentifiers().empty());
}

TEST(Evaluator, RecordsTimesAndNamesTheFailingProcessor) {
  Chain c;
  c.net.disconnect(c.net.outport("src.out"), c.net.inport("filter.in"));
  EvaluationContext ctx;
  Evaluator ev(c.net);
  try {
    ev.evaluate(ctx);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.context().processor, "filter");
    EXPECT_NE(std::string(e.what()).find("inport 'in' (Volume) is not connected"),
              std::string::npos)
        << e.what();
  }
}

TEST(Evaluator, ScheduleIsTopological) {
  Network net;
  net.add("sink", std::make_unique<MockSink>());
  net.add("f", std::make_unique<MockFilter>());
  net.add("src", std::make_unique<MockSource>());
  net.connect("f.out", "sink.in");
  net.connect("src.out", "f.in");
  Evaluator ev(net);
  std::vector<std::string> order;
  for (Processor* p : ev.schedule()) order.push_back(p->identifier());
  EXPECT_EQ(order, (std::vector<std::string>{"src", "f", "sink"}));
}

TEST(Evaluator, ServicesAreCreatedOnFirstUse) {
  EvaluationContext ctx;
  int made = 0;
  ctx.provide<int>([&] {
    ++made;
    return std::make_shared<int>(42);
  });
  EXPECT_FALSE(ctx.isCreated<int>());
  EXPECT_EQ(ctx.get<int>(), 42);
  EXPECT_EQ(ctx.get<int>(), 42);
  EXPECT_EQ(made, 1);
  EXPECT_THROW(ctx.get<double>(), Error);
}

TEST(Errors, AnErrorFromElsewhereKeepsItsOwnWords) {
  // Another rank's failure passes through this rank's processors and properties, which must not
  // be named as its place; an ordinary error gets them.
  ErrorContext here;
  here.processor = "raycaster";
  here.property = "file";
  const Error remote = Error::fromElsewhere("rank 1 of 2 failed: missing.nrrd: not found");
  EXPECT_TRUE(remote.fromElsewhere());
  EXPECT_EQ(std::string(remote.withContext(here).what()), remote.what());
  EXPECT_EQ(std::string(remote.nestedIn(here).what()), remote.what());
  EXPECT_EQ(std::string(remote.nestedIn(here).withContext(here).what()),
            "rank 1 of 2 failed: missing.nrrd: not found");
  const Error local("not found");
  EXPECT_NE(std::string(local.withContext(here).what()).find("raycaster"), std::string::npos);
}
