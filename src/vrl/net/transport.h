#pragma once
// ZeroMQ links between nodes: a server (ROUTER, binds) answers requests from clients (DEALER,
// connect), optionally encrypted and authenticated with CURVE. docs/protocol.md describes the
// framing: a client sends an empty delimiter frame and one Envelope frame, so that plain REQ
// and REP sockets in other languages interoperate.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <zmq.hpp>

#include "vrl/net/protocol.h"

namespace vrl::net {

/// A CURVE key pair as Z85 text (40 characters each); secret_key is empty for a public key.
struct KeyPair {
  std::string public_key;
  std::string secret_key;
};

/// A fresh key pair from libzmq (libsodium). Throws core::InputError if this libzmq lacks CURVE.
KeyPair generate_keypair();

/// Writes `dir/name.key` (public and secret, created with mode 0600 before the secret is in it)
/// and `dir/name.pub` (public only), both or neither. Throws core::InputError naming the file
/// when either exists already (a key is never overwritten, unless `replace`) or a write fails.
void write_keypair(const KeyPair& k, const std::string& dir, const std::string& name, bool replace = false);

/// Reads a key file written by write_keypair (either file). Throws core::InputError naming the
/// file and the problem; with `need_secret` a file without a secret key is an error.
KeyPair read_key_file(const std::string& path, bool need_secret);

/// Reads allowed client keys: every "public <key>" line or bare 40-character key line of the
/// files (comma-separated paths). Throws core::InputError when none is found.
std::vector<std::string> read_allowed_keys(const std::string& paths);

/// True for 127.0.0.0/8, ::1 and "localhost".
bool is_loopback(const std::string& host);

/// Where a server's security events go (one line each; called from the authenticator's thread).
using SecurityLog = std::function<void(const std::string&)>;

/// Security of a server. With key_file empty the server is plain (loopback only).
struct ServerSecurity {
  std::string key_file;    ///< this server's key pair (`vrl keygen`)
  std::string allow_file;  ///< allowed client public keys; required with key_file
  SecurityLog log;         ///< refused clients, throttled; empty: stderr
};

/// Security of a client. With key_file empty the client is plain.
struct ClientSecurity {
  std::string key_file;         ///< this client's key pair
  std::string server_key_file;  ///< the server's public key
};

/// Answers ZeroMQ's authentication requests (ZAP) for one context: a CURVE client is let in
/// only when its public key is in the allowed list. Runs its own thread until destroyed.
class Authenticator {
 public:
  /// Refused clients go to `log` (stderr when empty): the first kLoggedRefusals one by one,
  /// then one line per kRefusalLogInterval_s with the count of those not logged, and a last
  /// count when the authenticator ends, so that a flood of handshakes cannot flood the log.
  Authenticator(zmq::context_t& ctx, std::vector<std::string> allowed_z85, SecurityLog log = {});
  static constexpr std::uint64_t kLoggedRefusals = 10;
  static constexpr double kRefusalLogInterval_s = 10.0;
  ~Authenticator();
  Authenticator(const Authenticator&) = delete;
  Authenticator& operator=(const Authenticator&) = delete;
  /// Clients refused so far.
  std::uint64_t refused() const { return refused_.load(); }
  /// Ends the authenticator's thread and writes the last count; refused() is final afterwards.
  /// The destructor does it too.
  void stop();

 private:
  void run();
  void note_refused(const std::string& client, const std::string& address);
  void emit(const std::string& line) const;
  zmq::socket_t sock_;
  std::vector<std::string> allowed_;
  SecurityLog log_;
  std::uint64_t unlogged_ = 0;  // refused since the last line (the authenticator's thread only)
  double last_line_s_ = 0.0;
  std::atomic<bool> quit_{false};
  std::atomic<std::uint64_t> refused_{0};
  std::thread thread_;
};

/// The receiving end of a link. Binds `tcp://host:port` (port 0: an ephemeral port), refuses
/// a non-loopback host without CURVE (throws core::InputError).
class Server {
 public:
  Server(zmq::context_t& ctx, const std::string& host, int port, const ServerSecurity& sec,
         std::size_t max_bytes);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  /// The endpoint actually bound, e.g. "tcp://127.0.0.1:41235".
  const std::string& endpoint() const { return endpoint_; }
  bool curve() const { return auth_ != nullptr; }
  /// The decoder limit the server was built with.
  std::size_t max_bytes() const { return out_.size(); }

  enum class Received {
    kNothing,     ///< no request within the timeout
    kRequest,     ///< one Envelope frame, in data()/size()
    kBadFraming,  ///< a request that is not one Envelope frame (frames() of them); answer it
  };
  /// Waits up to timeout_s for one request. A request is one frame, after an empty delimiter
  /// frame (REQ, or DEALER as vrl's client sends) or alone (a DEALER sending one frame); the reply
  /// takes the same shape. Anything else (several frames after the delimiter, a non-empty frame
  /// before the envelope) is kBadFraming, counted in bad_frames(), and must be answered too (a
  /// Refused), so that no request goes unanswered.
  Received receive(double timeout_s);
  const void* data() const { return payload_.data(); }
  std::size_t size() const { return payload_.size(); }
  /// The frames of the last request after the sender's identity (the delimiter included).
  int frames() const { return frames_; }

  /// Answers the request last received.
  void reply(const pb::Envelope& e);

  /// Requests refused for their framing (kBadFraming).
  std::uint64_t bad_frames() const { return bad_frames_; }
  /// Clients refused by CURVE authentication; final once close() returned.
  std::uint64_t refused_clients() const { return auth_ ? auth_->refused() : refused_final_; }
  /// Closes the socket, then ends the authenticator (in that order: no handshake is ever left
  /// without its check). Only the counters may be read afterwards.
  void close();

 private:
  std::unique_ptr<Authenticator> auth_;
  zmq::socket_t sock_;
  std::string endpoint_;
  zmq::message_t id_;
  zmq::message_t mid_;
  zmq::message_t payload_;
  zmq::message_t drop_;
  bool delimiter_ = false;
  int frames_ = 0;
  std::vector<unsigned char> out_;
  std::uint64_t bad_frames_ = 0;
  std::uint64_t refused_final_ = 0;
};

/// The sending end of a link: one request at a time, each answered within a timeout.
class Client {
 public:
  Client(zmq::context_t& ctx, std::string endpoint, const ClientSecurity& sec, std::size_t max_bytes);
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  /// Sends `e` with the next sequence number and waits up to timeout_s for the reply that
  /// names it in reply_to. Replies to older requests are skipped; rejected frames are counted.
  /// A reply whose own seq is not larger than the last reply's is dropped as a replay (except a
  /// Welcome, which starts the count, and a Refused). Returns null on timeout, or at once when
  /// `e` does not fit a frame (oversized_request()). The reply stays valid until the next request.
  const pb::Envelope* request(pb::Envelope& e, double timeout_s);

  /// Drops the connection and anything queued on it, and connects again.
  void reconnect();

  /// The version to put in every Envelope but Hello's (which carries its protocol_min): the one
  /// the session agreed in Welcome.
  void set_protocol(std::uint32_t version) { protocol_ = version; }
  const std::string& endpoint() const { return endpoint_; }
  const RejectCounts& rejects() const { return decoder_.rejects(); }
  /// Skipped replies to older requests.
  std::uint64_t stale_replies() const { return stale_; }
  /// Replies to the current request whose seq did not grow (replays), dropped.
  std::uint64_t replayed_replies() const { return replayed_; }
  /// Replies the last request() received and dropped: failed decoding, or replayed.
  std::uint64_t rejected_in_request() const { return rejected_in_request_; }
  /// When the last request() was not sent because it did not fit a frame: its size; else 0.
  std::size_t oversized_request() const { return oversized_request_; }

 private:
  void open();

  zmq::context_t& ctx_;
  std::string endpoint_;
  KeyPair own_;
  std::string server_key_;
  std::size_t max_bytes_;
  zmq::socket_t sock_;
  Decoder decoder_;
  std::vector<unsigned char> out_;
  zmq::message_t drop_;  // frames of a badly framed reply
  std::uint64_t seq_ = 0;
  std::uint64_t stale_ = 0;
  std::uint64_t last_reply_seq_ = 0;
  std::uint64_t replayed_ = 0;
  std::uint64_t rejected_in_request_ = 0;
  std::size_t oversized_request_ = 0;
  std::uint32_t protocol_ = kProtocolVersion;
};

/// Monotonic clock in seconds (CLOCK_MONOTONIC), the clock of every stamp_s.
double monotonic_s();

}  // namespace vrl::net
