#include <gtest/gtest.h>

#include "core/mock_processors.hpp"
#include "test_util.hpp"
#include "voxflow/core/network.hpp"

using namespace voxflow;
using namespace voxflow::test;

TEST(Network, ConnectChecksTypesAndNamesBothPorts) {
  Network net;
  net.add("src", std::make_unique<MockSource>());
  net.add("img", std::make_unique<MockImageSink>());
  const std::string e = errorMessage([&] { net.connect("src.out", "img.in"); });
  EXPECT_NE(e.find("'src.out' (Volume)"), std::string::npos) << e;
  EXPECT_NE(e.find("'img.in' (Image)"), std::string::npos) << e;
}

TEST(Network, MissingPortsAndProcessorsAreNamed) {
  Network net;
  net.add("src", std::make_unique<MockSource>());
  net.add("f", std::make_unique<MockFilter>());
  EXPECT_NE(errorMessage([&] {
              net.connect("src.nope", "f.in");
            }).find("no outport 'nope' (outports: out)"),
            std::string::npos);
  EXPECT_NE(errorMessage([&] { net.connect("src.out", "g.in"); }).find("no processor named 'g'"),
            std::string::npos);
  EXPECT_NE(errorMessage([&] { net.connect("src.out", "f.nope"); }).find("no inport 'nope'"),
            std::string::npos);
  EXPECT_NE(errorMessage([&] { net.connect("srcout", "f.in"); }).find("not a port path"),
            std::string::npos);
  EXPECT_THROW(net.add("src", std::make_unique<MockSource>()), Error);
  EXPECT_THROW(net.add("9bad", std::make_unique<MockSource>()), Error);
}

TEST(Network, RejectsCyclesAndDoubleConnections) {
  Network net;
  net.add("a", std::make_unique<MockFilter>());
  net.add("b", std::make_unique<MockFilter>());
  net.add("src", std::make_unique<MockSource>());
  net.connect("a.out", "b.in");
  EXPECT_NE(errorMessage([&] { net.connect("b.out", "a.in"); }).find("cycle"), std::string::npos);
  EXPECT_NE(errorMessage([&] { net.connect("src.out", "b.in"); }).find("already has one"),
            std::string::npos);
  EXPECT_NE(errorMessage([&] { net.connect("a.out", "a.in"); }).find("cycle"), std::string::npos);
}

TEST(Network, MultiInportsTakeSeveralConnections) {
  Network net;
  net.add("a", std::make_unique<MockSource>());
  net.add("b", std::make_unique<MockSource>());
  auto& sink = static_cast<MockSink&>(net.add("sink", std::make_unique<MockSink>()));
  net.connect("a.out", "sink.in");
  net.connect("b.out", "sink.in");
  EXPECT_EQ(sink.in.connections().size(), 2u);
  EXPECT_THROW(net.connect("a.out", "sink.in"), Error);
}

TEST(Network, LinksKeepPropertiesEqualBothWays) {
  Network net;
  auto& f = static_cast<MockFilter&>(net.add("f", std::make_unique<MockFilter>()));
  auto& s = static_cast<MockSink&>(net.add("s", std::make_unique<MockSink>()));
  f.gain.set(2.0);
  net.link("f.gain", "s.gain");
  EXPECT_DOUBLE_EQ(s.gain.get(), 2.0);
  s.gain.set(3.5);
  EXPECT_DOUBLE_EQ(f.gain.get(), 3.5);
  f.gain.set(4.0);
  EXPECT_DOUBLE_EQ(s.gain.get(), 4.0);
  net.add("src", std::make_unique<MockSource>());
  EXPECT_NE(errorMessage([&] { net.link("f.gain", "src.value"); }).find("property types differ"),
            std::string::npos);
  EXPECT_NE(errorMessage([&] { net.link("f.gain", "f.nope"); }).find("unknown property"),
            std::string::npos);
}

TEST(Network, RemoveDropsConnectionsAndLinks) {
  Network net;
  net.add("src", std::make_unique<MockSource>());
  auto& f = static_cast<MockFilter&>(net.add("f", std::make_unique<MockFilter>()));
  net.add("s", std::make_unique<MockSink>());
  net.connect("src.out", "f.in");
  net.link("f.gain", "s.gain");
  net.remove("src");
  EXPECT_FALSE(f.in.isConnected());
  net.remove("s");
  EXPECT_TRUE(net.links().empty());
  f.gain.set(2.0);  // must not touch the removed processor
}
