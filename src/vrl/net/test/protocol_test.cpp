#include "vrl/net/protocol.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include "vrl/core/rng.h"

namespace vrl::net {
namespace {

std::string wire(const pb::Envelope& e) { return e.SerializeAsString(); }

pb::Envelope set_point_message() {
  pb::Envelope e;
  e.set_protocol(kProtocolVersion);
  e.set_seq(7);
  e.set_stamp_s(12.5);
  auto* sp = e.mutable_set_point();
  sp->set_period(3);
  sp->set_t_s(0.04);
  sp->set_x_m(0.01);
  sp->set_xdot_m_s(0.2);
  return e;
}

TEST(Protocol, ArmStatesMapTheLifecycle) {
  EXPECT_EQ(arm_state(core::Lifecycle::kUnconfigured), pb::ARM_INACTIVE);
  EXPECT_EQ(arm_state(core::Lifecycle::kInactive), pb::ARM_INACTIVE);
  EXPECT_EQ(arm_state(core::Lifecycle::kActive), pb::ARM_ACTIVE);
  EXPECT_EQ(arm_state(core::Lifecycle::kError), pb::ARM_STOPPED);
  EXPECT_EQ(arm_state(core::Lifecycle::kEstopped), pb::ARM_ESTOPPED);
  EXPECT_EQ(arm_state_name(pb::ARM_STOPPED), "stopped");
}

TEST(Protocol, DecodesWhatItEncodes) {
  const auto e = set_point_message();
  std::vector<unsigned char> buf(1024);
  const auto n = encode(e, buf.data(), buf.size());
  ASSERT_GT(n, 0u);
  Decoder d;
  const pb::Envelope* out = nullptr;
  ASSERT_EQ(d.decode(buf.data(), n, out), DecodeStatus::kOk);
  EXPECT_EQ(out->set_point().period(), 3);
  EXPECT_EQ(out->set_point().x_m(), 0.01);
  EXPECT_EQ(d.rejects().total(), 0u);
}

TEST(Protocol, EncodeRefusesATooSmallBuffer) {
  std::vector<unsigned char> buf(4);
  EXPECT_EQ(encode(set_point_message(), buf.data(), buf.size()), 0u);
}

TEST(Protocol, RejectsAndCountsBadFrames) {
  Decoder d(256);
  const pb::Envelope* out = nullptr;
  const std::string ok = wire(set_point_message());
  // truncated in the middle of a field
  EXPECT_EQ(d.decode(ok.data(), ok.size() - 3, out), DecodeStatus::kMalformed);
  EXPECT_EQ(out, nullptr);
  // oversized
  const std::string big(257, '\0');
  EXPECT_EQ(d.decode(big.data(), big.size(), out), DecodeStatus::kOversized);
  // another version
  auto v2 = set_point_message();
  v2.set_protocol(3);
  const std::string w2 = wire(v2);
  EXPECT_EQ(d.decode(w2.data(), w2.size(), out), DecodeStatus::kVersion);
  EXPECT_EQ(d.last_protocol(), 3u);
  // no body
  pb::Envelope empty;
  empty.set_protocol(kProtocolVersion);
  const std::string we = wire(empty);
  EXPECT_EQ(d.decode(we.data(), we.size(), out), DecodeStatus::kNoBody);
  // a NaN set point
  auto nan = set_point_message();
  nan.mutable_set_point()->set_x_m(std::numeric_limits<double>::quiet_NaN());
  const std::string wn = wire(nan);
  EXPECT_EQ(d.decode(wn.data(), wn.size(), out), DecodeStatus::kBadValue);
  // truth arrays of different lengths
  pb::Envelope rs;
  rs.set_protocol(kProtocolVersion);
  rs.mutable_robot_state()->add_truth_t_s(0.001);
  const std::string wr = wire(rs);
  EXPECT_EQ(d.decode(wr.data(), wr.size(), out), DecodeStatus::kBadValue);
  EXPECT_EQ(d.rejects().malformed, 1u);
  EXPECT_EQ(d.rejects().oversized, 1u);
  EXPECT_EQ(d.rejects().version, 1u);
  EXPECT_EQ(d.rejects().no_body, 1u);
  EXPECT_EQ(d.rejects().bad_value, 2u);
  EXPECT_EQ(d.rejects().total(), 6u);
}

TEST(Protocol, TrackerMessagesAreChecked) {
  Decoder d;
  const pb::Envelope* out = nullptr;
  const auto decode = [&](const pb::Envelope& e) {
    const std::string w = wire(e);
    return d.decode(w.data(), w.size(), out);
  };
  // marker truth: three coordinates per truth time
  pb::Envelope ti;
  ti.set_protocol(kProtocolVersion);
  auto* in = ti.mutable_tracker_input();
  in->add_truth_t_s(0.001);
  for (double v : {0.0, 0.0, 0.3}) in->add_truth_hand_m(v);
  for (double v : {0.0, 0.0, 0.8}) in->add_truth_tip_m(v);
  EXPECT_EQ(decode(ti), DecodeStatus::kOk);
  in->add_truth_tip_m(1.0);
  EXPECT_EQ(decode(ti), DecodeStatus::kBadValue);
  pb::Envelope rs;
  rs.set_protocol(kProtocolVersion);
  rs.mutable_robot_state()->add_truth_t_s(0.001);
  rs.mutable_robot_state()->add_truth_x_m(0.0);
  rs.mutable_robot_state()->add_truth_z_m(0.3);
  EXPECT_EQ(decode(rs), DecodeStatus::kOk);  // no markers: the virtual stage
  rs.mutable_robot_state()->add_truth_hand_marker_m(0.0);
  EXPECT_EQ(decode(rs), DecodeStatus::kBadValue);
  // a frame is judged on its own, against the last one accepted and the period's end
  pb::TrackerFrame f;
  f.set_frame_seq(5);
  f.set_t_capture_s(0.02);
  f.mutable_hand()->set_visible(true);
  f.mutable_tip()->set_x_m(std::nan(""));  // not visible: NaN allowed
  EXPECT_EQ(check_frame(f, 4, 0.015, 0.02), "");
  EXPECT_EQ(check_frame(f, 5, 0.015, 0.02), "tracker frame 5 is not newer than frame 5");
  EXPECT_THAT(check_frame(f, 4, 0.02, 0.02), ::testing::HasSubstr("not after the previous frame"));
  EXPECT_THAT(check_frame(f, 4, 0.015, 0.01), ::testing::HasSubstr("after the period's end"));
  f.mutable_tip()->set_visible(true);
  EXPECT_EQ(check_frame(f, 4, 0.015, 0.02), "tracker frame 5: a visible marker has a non-finite coordinate");
}

TEST(Protocol, InvalidReadingsMayCarryNaN) {
  pb::Envelope e;
  e.set_protocol(kProtocolVersion);
  auto* r = e.mutable_device_reading();
  r->set_valid(false);
  r->set_x_m(std::nan(""));
  const std::string w = wire(e);
  Decoder d;
  const pb::Envelope* out = nullptr;
  EXPECT_EQ(d.decode(w.data(), w.size(), out), DecodeStatus::kOk);
  r->set_valid(true);
  const std::string w2 = wire(e);
  EXPECT_EQ(d.decode(w2.data(), w2.size(), out), DecodeStatus::kBadValue);
}

// issue 21 (10): docs/protocol.md section 5, "Which numbers may be NaN": exactly the numbers
// that carry nothing may be NaN; a NaN anywhere else rejects the message whole
TEST(Protocol, OnlyTheNumbersThatCarryNothingMayBeNaN) {
  const double nan = std::nan("");
  const auto status = [](const pb::Envelope& e) {
    const std::string w = wire(e);
    Decoder d;
    const pb::Envelope* out = nullptr;
    return d.decode(w.data(), w.size(), out);
  };
  pb::Envelope e;
  e.set_protocol(kProtocolVersion);
  auto* r = e.mutable_device_reading();
  r->set_source_stamp_s(1.0);
  // an invalid reading: its position and capture time
  r->set_valid(false);
  r->set_x_m(nan);
  r->set_y_m(nan);
  r->set_z_m(nan);
  r->set_t_capture_s(nan);
  // a stream entry without a reading: its position and capture time
  r->add_stream_t_capture_s(nan);
  r->add_stream_seq(0);
  r->add_stream_x_m(nan);
  r->add_stream_valid(false);
  EXPECT_EQ(status(e), DecodeStatus::kOk);
  // the same numbers where they carry a reading
  auto valid = e;
  valid.mutable_device_reading()->set_valid(true);
  EXPECT_EQ(status(valid), DecodeStatus::kBadValue);
  auto entry = e;
  entry.mutable_device_reading()->set_stream_valid(0, true);
  EXPECT_EQ(status(entry), DecodeStatus::kBadValue);
  // the stamp always carries something
  auto stamp = e;
  stamp.mutable_device_reading()->set_source_stamp_s(nan);
  EXPECT_EQ(status(stamp), DecodeStatus::kBadValue);
  auto envelope_stamp = e;
  envelope_stamp.set_stamp_s(nan);
  EXPECT_EQ(status(envelope_stamp), DecodeStatus::kBadValue);
  // the virtual space's state, valid or not, and the request's times and truth
  pb::Envelope vs;
  vs.set_protocol(kProtocolVersion);
  vs.mutable_virtual_state()->set_valid(false);
  vs.mutable_virtual_state()->set_theta_rad(nan);
  EXPECT_EQ(status(vs), DecodeStatus::kBadValue);
  pb::Envelope in;
  in.set_protocol(kProtocolVersion);
  in.mutable_device_input()->set_t_s(0.02);
  in.mutable_device_input()->add_truth_t_s(0.02);
  in.mutable_device_input()->add_truth_x_m(nan);
  in.mutable_device_input()->add_truth_z_m(0.0);
  EXPECT_EQ(status(in), DecodeStatus::kBadValue);
  // a marker out of sight may be NaN; the frame is checked on its own (check_frame), the
  // message's own times may not be
  pb::Envelope tf;
  tf.set_protocol(kProtocolVersion);
  auto* f = tf.mutable_tracker_frames()->add_frames();
  f->mutable_tip()->set_visible(false);
  f->mutable_tip()->set_x_m(nan);
  EXPECT_EQ(status(tf), DecodeStatus::kOk);
  tf.mutable_tracker_frames()->set_source_stamp_s(nan);
  EXPECT_EQ(status(tf), DecodeStatus::kBadValue);
}

TEST(Protocol, RandomBytesNeverCrash) {
  core::Rng rng(5);
  Decoder d;
  std::vector<unsigned char> buf(512);
  const std::string seed = wire(set_point_message());
  for (int i = 0; i < 20000; ++i) {
    const std::size_t n = rng.next_u64() % buf.size();
    for (std::size_t k = 0; k < n; ++k) {
      // half the cases mutate a valid message, half are noise
      buf[k] = (i % 2 == 0 && k < seed.size()) ? static_cast<unsigned char>(seed[k]) : static_cast<unsigned char>(rng.next_u64());
    }
    if (i % 2 == 0 && n > 0) buf[rng.next_u64() % n] ^= static_cast<unsigned char>(1u << (rng.next_u64() % 8));
    const pb::Envelope* out = nullptr;
    const auto s = d.decode(buf.data(), n, out);
    EXPECT_EQ(s == DecodeStatus::kOk, out != nullptr);
  }
}

TEST(Protocol, FuzzCorpusDecodesWithoutCrashing) {
  // the libFuzzer corpus, run through the decoder with the normal compiler
  const std::filesystem::path dir = VRL_SOURCE_DIR "/fuzz/corpus";
  ASSERT_TRUE(std::filesystem::exists(dir));
  Decoder d;
  int files = 0, ok = 0;
  for (const auto& f : std::filesystem::directory_iterator(dir)) {
    std::ifstream in(f.path(), std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const pb::Envelope* out = nullptr;
    if (d.decode(bytes.data(), bytes.size(), out) == DecodeStatus::kOk) ++ok;
    ++files;
  }
  EXPECT_GE(files, 5);
  EXPECT_GE(ok, 1);
}

TEST(Protocol, VersionsAreNegotiated) {
  EXPECT_EQ(kProtocolVersion, 2u);
  EXPECT_EQ(negotiate(1, 1), 1u);
  EXPECT_EQ(negotiate(1, 5), kProtocolVersion);
  EXPECT_EQ(negotiate(2, 3), 2u);
  EXPECT_EQ(negotiate(3, 4), 0u);
  EXPECT_EQ(version_mismatch(3, 4), "protocol version mismatch: the peer speaks versions 3..4, this node speaks 1..2");
  // a tracker session needs version 2: a version-1 peer is refused by name
  EXPECT_EQ(negotiate(1, 1, kTrackerProtocolVersion), 0u);
  EXPECT_EQ(negotiate(1, 2, kTrackerProtocolVersion), 2u);
  EXPECT_EQ(version_mismatch(1, 1, kTrackerProtocolVersion),
            "protocol version mismatch: the peer speaks versions 1..1, this node speaks 2..2");
  EXPECT_EQ(role_from_name("tracker"), pb::TRACKER);
  EXPECT_EQ(role_from_name("device"), pb::DEVICE);
  EXPECT_EQ(role_name(pb::VIRTUAL), "virtual");
  EXPECT_EQ(role_from_name("moon"), pb::ROLE_UNSPECIFIED);
}

}  // namespace
}  // namespace vrl::net
