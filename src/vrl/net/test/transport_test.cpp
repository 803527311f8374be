#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <thread>
#include <vector>

#include "vrl/net/node_thread.h"
#include "vrl/net/transport.h"

namespace vrl::net {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

pb::Envelope hello(std::uint32_t lo, std::uint32_t hi) {
  pb::Envelope e;
  auto* h = e.mutable_hello();
  h->set_protocol_min(lo);
  h->set_protocol_max(hi);
  h->set_role(pb::MONITOR);
  h->set_config_toml(experiment::to_toml(experiment::Config{}));
  return e;
}

struct Keys {
  fs::path dir = fs::temp_directory_path() / ("vrl_keys_" + std::to_string(::getpid()));
  Keys() {
    write_keypair(generate_keypair(), dir.string(), "server");
    write_keypair(generate_keypair(), dir.string(), "client");
    write_keypair(generate_keypair(), dir.string(), "stranger");
  }
  ~Keys() { fs::remove_all(dir); }
  std::string at(const std::string& f) const { return (dir / f).string(); }
};

TEST(Transport, CurveLetsInOnlyAllowedKeys) {
  Keys k;
  experiment::NetParams n;
  NodeThread robot(pb::ROBOT, n, ServerSecurity{k.at("server.key"), k.at("client.pub"), {}});
  zmq::context_t ctx;
  {
    Client ok(ctx, robot.endpoint(), ClientSecurity{k.at("client.key"), k.at("server.pub")}, 65536);
    auto h = hello(1, 1);
    const auto* r = ok.request(h, 2.0);
    ASSERT_NE(r, nullptr);
    EXPECT_TRUE(r->has_welcome());
  }
  // a stranger's key, and a plain client: nothing comes back, nothing moves
  Client stranger(ctx, robot.endpoint(), ClientSecurity{k.at("stranger.key"), k.at("server.pub")}, 65536);
  auto h = hello(1, 1);
  EXPECT_EQ(stranger.request(h, 0.5), nullptr);
  Client plain(ctx, robot.endpoint(), ClientSecurity{}, 65536);
  pb::Envelope stop;
  stop.mutable_stop()->set_reason("not allowed");
  EXPECT_EQ(plain.request(stop, 0.3), nullptr);
  robot.quit();
  EXPECT_GE(robot.refused_clients(), 1u);
  EXPECT_EQ(robot.stats().requests, 1u);
}

TEST(Transport, NonLoopbackRequiresCurve) {
  zmq::context_t ctx;
  try {
    Server s(ctx, "0.0.0.0", 0, ServerSecurity{}, 65536);
    FAIL() << "bound without CURVE";
  } catch (const core::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("binding to '0.0.0.0' requires CURVE"));
  }
  EXPECT_TRUE(is_loopback("127.0.0.1"));
  EXPECT_FALSE(is_loopback("10.0.0.1"));
}

TEST(Transport, KeyFilesAreChecked) {
  Keys k;
  EXPECT_THAT([&] { read_key_file(k.at("server.pub"), true); },
              ::testing::ThrowsMessage<core::InputError>(HasSubstr("no valid secret key")));
  EXPECT_THAT([&] { read_key_file(k.at("absent.key"), true); },
              ::testing::ThrowsMessage<core::InputError>(HasSubstr("cannot open it")));
  EXPECT_EQ(read_allowed_keys(k.at("client.pub") + "," + k.at("stranger.pub")).size(), 2u);
}

TEST(Transport, VersionMismatchIsRefusedWithAClearMessage) {
  experiment::NetParams n;
  NodeThread dev(pb::DEVICE, n);
  zmq::context_t ctx;
  Client c(ctx, dev.endpoint(), ClientSecurity{}, 65536);
  auto h = hello(3, 4);
  const auto* r = c.request(h, 2.0);
  ASSERT_NE(r, nullptr);
  ASSERT_TRUE(r->has_refused());
  EXPECT_EQ(r->refused().reason(), "protocol version mismatch: the peer speaks versions 3..4, this node speaks 1..2");
  // the wrong role is refused too
  auto wrong = hello(1, 1);
  wrong.mutable_hello()->set_expect(pb::ROBOT);
  r = c.request(wrong, 2.0);
  ASSERT_NE(r, nullptr);
  EXPECT_EQ(r->refused().reason(), "this node is the device, not the robot");
  // requests outside a session are refused, and duplicates within one
  pb::Envelope in;
  in.mutable_device_input()->set_t_s(0.02);
  r = c.request(in, 2.0);
  ASSERT_NE(r, nullptr);
  EXPECT_THAT(r->refused().reason(), HasSubstr("no open session"));
}

TEST(Transport, MalformedFramesAreAnsweredAndCounted) {
  experiment::NetParams n;
  NodeThread dev(pb::DEVICE, n);
  zmq::context_t ctx;
  zmq::socket_t s(ctx, zmq::socket_type::dealer);
  s.set(zmq::sockopt::linger, 0);
  s.connect(dev.endpoint());
  const std::string junk = "\xff\xff\xff not protobuf";
  s.send(zmq::const_buffer(nullptr, 0), zmq::send_flags::sndmore);
  s.send(zmq::buffer(junk), zmq::send_flags::none);
  const std::string big(70000, 'x');
  s.send(zmq::const_buffer(nullptr, 0), zmq::send_flags::sndmore);
  s.send(zmq::buffer(big), zmq::send_flags::none);
  for (int i = 0; i < 2; ++i) {
    zmq::message_t m;
    zmq::pollitem_t item{s.handle(), 0, ZMQ_POLLIN, 0};
    ASSERT_EQ(zmq::poll(&item, 1, std::chrono::milliseconds(2000)), 1);
    ASSERT_TRUE(s.recv(m));  // delimiter
    ASSERT_TRUE(s.recv(m));
    pb::Envelope e;
    ASSERT_TRUE(e.ParseFromArray(m.data(), static_cast<int>(m.size())));
    EXPECT_THAT(e.refused().reason(), HasSubstr(i == 0 ? "malformed" : "oversized"));
  }
  dev.quit();
  EXPECT_EQ(dev.stats().rejects.malformed, 1u);
  EXPECT_EQ(dev.stats().rejects.oversized, 1u);
}

// issue 21 (10): every message of a session speaks the session's version
TEST(Transport, AMessageOfAnotherVersionThanItsSessionIsRefusedAndCounted) {
  experiment::NetParams n;
  NodeThread dev(pb::DEVICE, n);
  zmq::context_t ctx;
  Client c(ctx, dev.endpoint(), ClientSecurity{}, 65536);
  auto h = hello(1, 2);
  const auto* r = c.request(h, 2.0);
  ASSERT_NE(r, nullptr);
  ASSERT_TRUE(r->has_welcome()) << r->DebugString();
  ASSERT_EQ(r->welcome().protocol(), 2u);
  const auto session = r->welcome().session();
  pb::Envelope ts;
  ts.mutable_trial_start()->set_trial(1);
  ts.set_session(session);
  // a version-1 envelope in the version-2 session
  c.set_protocol(1);
  r = c.request(ts, 2.0);
  ASSERT_NE(r, nullptr);
  ASSERT_TRUE(r->has_refused());
  EXPECT_EQ(r->refused().reason(),
            "rejected: version message: protocol version 1 in a session that agreed version 2");
  EXPECT_EQ(r->reply_to(), 0u);
  // a Stop is obeyed whatever version it speaks; the session's own version is served
  c.set_protocol(2);
  r = c.request(ts, 2.0);
  ASSERT_NE(r, nullptr);
  EXPECT_TRUE(r->has_ack()) << r->DebugString();
  pb::Envelope stop;
  stop.mutable_stop()->set_from(pb::LEARNER);
  stop.set_session(session);
  c.set_protocol(1);
  r = c.request(stop, 2.0);
  ASSERT_NE(r, nullptr);
  EXPECT_TRUE(r->has_ack()) << r->DebugString();
  dev.quit();
  EXPECT_EQ(dev.stats().rejects.version, 1u);
  EXPECT_EQ(dev.stats().rejects.total(), 1u);
}

TEST(Transport, AReplyOfAnotherVersionThanItsSessionIsRejectedByTheClient) {
  // a node that welcomes version 2 and then answers in version 1
  zmq::context_t ctx;
  zmq::socket_t node(ctx, zmq::socket_type::router);
  node.set(zmq::sockopt::linger, 0);
  node.bind("tcp://127.0.0.1:*");
  const std::string ep = node.get(zmq::sockopt::last_endpoint);
  std::thread serving([&] {
    for (int i = 0; i < 2; ++i) {
      zmq::message_t id, delim, body;
      if (!node.recv(id) || !node.recv(delim) || !node.recv(body)) return;
      pb::Envelope req, rep;
      req.ParseFromArray(body.data(), static_cast<int>(body.size()));
      rep.set_reply_to(req.seq());
      rep.set_seq(static_cast<std::uint64_t>(i) + 1);
      rep.set_protocol(i == 0 ? 2 : 1);
      if (i == 0) {
        rep.mutable_welcome()->set_protocol(2);
      } else {
        rep.mutable_ack()->set_state("active");
      }
      const std::string out = rep.SerializeAsString();
      node.send(id, zmq::send_flags::sndmore);
      node.send(zmq::const_buffer(nullptr, 0), zmq::send_flags::sndmore);
      node.send(zmq::buffer(out), zmq::send_flags::none);
    }
  });
  Client c(ctx, ep, ClientSecurity{}, 65536);
  auto h = hello(1, 2);
  ASSERT_NE(c.request(h, 2.0), nullptr);
  c.set_protocol(2);
  pb::Envelope ts;
  ts.mutable_trial_start()->set_trial(1);
  EXPECT_EQ(c.request(ts, 0.5), nullptr);
  EXPECT_EQ(c.rejects().version, 1u);
  EXPECT_EQ(c.rejected_in_request(), 1u);
  serving.join();
}

// issue 21 (10): a request is one Envelope frame, after an empty delimiter or alone; any other
// shape is answered with its reason and counted, never dropped in silence
TEST(Transport, ARequestOfSeveralFramesIsRefusedWithItsReasonAndCounted) {
  experiment::NetParams n;
  NodeThread dev(pb::DEVICE, n);
  zmq::context_t ctx;
  zmq::socket_t s(ctx, zmq::socket_type::dealer);
  s.set(zmq::sockopt::linger, 0);
  s.connect(dev.endpoint());
  pb::Envelope hb;
  hb.set_protocol(2);
  hb.set_seq(1);
  hb.mutable_heartbeat();
  const std::string env = hb.SerializeAsString();
  // the reply to one request: its frames
  const auto answer = [&] {
    std::vector<std::string> frames;
    zmq::pollitem_t item{s.handle(), 0, ZMQ_POLLIN, 0};
    if (zmq::poll(&item, 1, std::chrono::milliseconds(2000)) != 1) return frames;
    bool more = true;
    while (more) {
      zmq::message_t m;
      if (!s.recv(m)) break;
      more = m.more();
      frames.push_back(m.to_string());
    }
    return frames;
  };
  const auto refusal = [](const std::string& frame) {
    pb::Envelope e;
    e.ParseFromString(frame);
    return e.refused().reason();
  };
  // delimiter, envelope and one more frame: refused, with the delimiter
  s.send(zmq::const_buffer(nullptr, 0), zmq::send_flags::sndmore);
  s.send(zmq::buffer(env), zmq::send_flags::sndmore);
  s.send(zmq::buffer(env), zmq::send_flags::none);
  auto f = answer();
  ASSERT_EQ(f.size(), 2u);
  EXPECT_EQ(f[0], "");
  EXPECT_EQ(refusal(f[1]),
            "rejected: framing message (3 frames; a request is one Envelope frame, after an empty delimiter frame "
            "or alone)");
  // a non-empty frame before the envelope: refused, without a delimiter
  s.send(zmq::buffer(std::string("x")), zmq::send_flags::sndmore);
  s.send(zmq::buffer(env), zmq::send_flags::none);
  f = answer();
  ASSERT_EQ(f.size(), 1u);
  EXPECT_THAT(refusal(f[0]), HasSubstr("rejected: framing message (2 frames;"));
  // the envelope alone, and after a delimiter: answered, in the shape they came
  s.send(zmq::buffer(env), zmq::send_flags::none);
  f = answer();
  ASSERT_EQ(f.size(), 1u);
  pb::Envelope e;
  ASSERT_TRUE(e.ParseFromString(f[0]));
  EXPECT_TRUE(e.has_ack());
  hb.set_seq(2);
  const std::string env2 = hb.SerializeAsString();
  s.send(zmq::const_buffer(nullptr, 0), zmq::send_flags::sndmore);
  s.send(zmq::buffer(env2), zmq::send_flags::none);
  f = answer();
  ASSERT_EQ(f.size(), 2u);
  ASSERT_TRUE(e.ParseFromString(f[1]));
  EXPECT_TRUE(e.has_ack());
  dev.quit();
  EXPECT_EQ(dev.stats().rejects.framing, 2u);
  EXPECT_EQ(dev.stats().bad_frames, 2u);
  EXPECT_EQ(dev.stats().rejects.total(), 2u);
}

}  // namespace
}  // namespace vrl::net
