#pragma once
// Framing and checking of vrl's network messages (proto/vrl_net.proto, docs/protocol.md).
// Every received frame goes through Decoder::decode before any node looks at it: oversized,
// truncated or malformed frames, unknown versions and non-finite numbers are rejected and
// counted, never trusted.

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "vrl/core/lifecycle.h"
#include "vrl_net.pb.h"

namespace vrl::net {

/// The protocol version this build speaks. A peer speaking no version in common is refused.
/// 2 added the tracker (TrackerInput, TrackerFrames, RobotState's marker truth).
inline constexpr std::uint32_t kProtocolVersion = 2;
/// The oldest version this build still speaks (version 1 runs the virtual stage).
inline constexpr std::uint32_t kProtocolMinVersion = 1;
/// The oldest version with the tracker's messages: a tracker session needs it.
inline constexpr std::uint32_t kTrackerProtocolVersion = 2;
/// Default largest accepted message, in bytes (net.max_message_bytes).
inline constexpr std::size_t kDefaultMaxMessageBytes = 65536;

/// Why a frame was rejected (kOk when it was accepted).
enum class DecodeStatus {
  kOk,
  kOversized,    ///< larger than the limit
  kMalformed,    ///< not a valid Envelope (truncated, bad wire format)
  kVersion,      ///< Envelope.protocol is not a version this build speaks
  kNoBody,       ///< no message in the Envelope's body
  kBadValue,     ///< a number is not finite, or a repeated field is inconsistent
  kFraming,      ///< not one Envelope frame (after an optional empty delimiter); found by the
                 ///< transport, not by decode()
};

/// Lower-case name of a status, for logs and counters.
std::string_view to_string(DecodeStatus s);

/// Counters of rejected frames, by cause.
struct RejectCounts {
  std::uint64_t oversized = 0;
  std::uint64_t malformed = 0;
  std::uint64_t version = 0;
  std::uint64_t no_body = 0;
  std::uint64_t bad_value = 0;
  std::uint64_t framing = 0;
  /// All rejected frames.
  std::uint64_t total() const { return oversized + malformed + version + no_body + bad_value + framing; }
  void count(DecodeStatus s);
};

/// Parses frames into an Envelope that lives on an arena with a preallocated first block, so
/// that decoding a normal message does not touch the heap. The returned Envelope stays valid
/// until the next decode() on the same Decoder.
class Decoder {
 public:
  explicit Decoder(std::size_t max_bytes = kDefaultMaxMessageBytes);
  ~Decoder();
  Decoder(const Decoder&) = delete;
  Decoder& operator=(const Decoder&) = delete;

  /// Decodes one frame. On kOk, `out` points at the message; otherwise it is null and the
  /// rejection has been counted.
  DecodeStatus decode(const void* data, std::size_t size, const pb::Envelope*& out);

  const RejectCounts& rejects() const { return rejects_; }
  /// Counts a frame rejected after decoding or before it (a request of another version than
  /// its session's, a request of several frames), so that every rejected frame is in rejects().
  void reject(DecodeStatus s) { rejects_.count(s); }
  std::size_t max_bytes() const { return max_bytes_; }
  /// The Envelope.protocol of the last frame rejected for its version (for the message).
  std::uint32_t last_protocol() const { return last_protocol_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::size_t max_bytes_;
  RejectCounts rejects_;
  std::uint32_t last_protocol_ = 0;
};

/// Checks the semantic rules the wire format cannot express: every number finite, repeated
/// truth arrays of equal length, roles in range. Returns kOk or kBadValue.
DecodeStatus check_values(const pb::Envelope& e);

/// Serialises `e` into `buf` (capacity `cap`); returns the size, or 0 when it does not fit.
std::size_t encode(const pb::Envelope& e, void* buf, std::size_t cap);

/// Lower-case name of a role ("robot", "device", ...).
std::string_view role_name(pb::Role r);

/// The arm's lifecycle as RobotState.state carries it, the one mapping of the two: kActive is
/// ARM_ACTIVE, kError ARM_STOPPED (a safety stop, lifted by the next TrialStart), kEstopped
/// ARM_ESTOPPED (a Stop, lifted by the next Hello), kUnconfigured and kInactive ARM_INACTIVE.
pb::ArmState arm_state(core::Lifecycle s);
/// Lower-case name of a wire state ("inactive", "active", "stopped", "estopped").
std::string_view arm_state_name(pb::ArmState s);
/// The role of a name; ROLE_UNSPECIFIED for an unknown name.
pb::Role role_from_name(std::string_view name);

/// The message naming a version mismatch, the same text on both sides. `own_min` is the oldest
/// version this side accepts for the session (a tracker needs kTrackerProtocolVersion).
std::string version_mismatch(std::uint32_t peer_min, std::uint32_t peer_max,
                             std::uint32_t own_min = kProtocolMinVersion);
/// The message naming an envelope whose version is not the one its session agreed, the same text
/// on both sides.
std::string session_version_mismatch(std::uint32_t got, std::uint32_t agreed);
/// Whether a message of an open session must carry the session's version: every message but
/// Hello (read whatever its version, so that it can be answered), Stop and Heartbeat (obeyed
/// and answered outside any session), and Refused (it may answer a frame that could not be read).
bool bound_to_session_version(const pb::Envelope& e);

/// Picks the version to speak with a peer speaking [peer_min, peer_max]: the highest in common
/// with [own_min, kProtocolVersion]; 0 when none.
std::uint32_t negotiate(std::uint32_t peer_min, std::uint32_t peer_max, std::uint32_t own_min = kProtocolMinVersion);

/// Why a tracker frame must not reach the estimator, or an empty string: a frame must be newer
/// (frame_seq and capture time) than the last one accepted, captured no later than `t_s` (the
/// period's end), and a visible marker must have finite coordinates.
std::string check_frame(const pb::TrackerFrame& f, std::uint64_t last_seq, double last_t_capture_s, double t_s);

/// Why one device reading (the newest one of a DeviceReading, or an entry of its stream_*) must
/// not reach the virtual space, or an empty string. An invalid reading carries nothing and passes.
/// A valid one must either repeat the last one accepted exactly (the same `seq` and capture time:
/// "no new reading"), or be newer in both; and it must be captured no later than `t_s`.
std::string check_reading(bool valid, std::uint64_t seq, double t_capture_s, std::uint64_t last_seq,
                          double last_t_capture_s, double t_s);

}  // namespace vrl::net
