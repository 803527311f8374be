#include "vrl/net/transport.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "vrl/core/check.h"

namespace vrl::net {
namespace {

// libzmq's hard cap, above the decoder's limit so that oversized frames reach the decoder and
// are counted; anything beyond this closes the connection inside libzmq
std::int64_t hard_cap(std::size_t max_bytes) { return static_cast<std::int64_t>(4 * max_bytes + 1024); }

// Waits for input on `s`: 1 when there is some, 0 on timeout, -1 when a signal (Ctrl-C, SIGTERM)
// interrupted the wait. A signal must not end a node by an exception: the caller checks its stop
// flag and goes to its safe state.
int poll_in(zmq::socket_t& s, std::chrono::milliseconds ms) {
  zmq::pollitem_t item{s.handle(), 0, ZMQ_POLLIN, 0};
  try {
    return zmq::poll(&item, 1, ms) > 0 ? 1 : 0;
  } catch (const zmq::error_t& e) {
    if (e.num() == EINTR) return -1;
    throw;
  }
}

std::chrono::milliseconds to_ms(double s) {
  return std::chrono::milliseconds(s <= 0.0 ? 0 : static_cast<long>(s * 1000.0 + 0.999));
}

bool is_z85_key(const std::string& s) {
  if (s.size() != 40) return false;
  std::uint8_t bin[32];
  return zmq_z85_decode(bin, s.c_str()) != nullptr;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

}  // namespace

double monotonic_s() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

KeyPair generate_keypair() {
  if (!zmq_has("curve")) throw core::InputError("this libzmq was built without CURVE support");
  char pub[41], sec[41];
  VRL_CHECK(zmq_curve_keypair(pub, sec) == 0);
  return {pub, sec};
}

void write_keypair(const KeyPair& k, const std::string& dir, const std::string& name, bool replace) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw core::InputError("key folder '" + dir + "': cannot create it: " + ec.message());
  const auto base = std::filesystem::path(dir) / name;
  const std::string key = base.string() + ".key";
  const std::string pub = base.string() + ".pub";
  for (const auto& p : {key, pub}) {
    if (std::filesystem::exists(std::filesystem::symlink_status(p, ec))) {
      if (!replace) throw core::InputError("key file '" + p + "' exists already: a key is never overwritten; remove it or choose another name");
      std::filesystem::remove(p, ec);
    }
  }
  std::vector<std::string> made;
  // O_EXCL: a file that appeared meanwhile is not overwritten; the mode is set at creation, so
  // the secret is never readable by others, not even for a moment
  const auto write = [&](const std::string& path, mode_t mode, const std::string& text) {
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, mode);
    if (fd < 0) throw core::InputError("cannot write key file '" + path + "': " + std::strerror(errno));
    made.push_back(path);
    std::size_t at = 0;
    while (at < text.size()) {
      const ssize_t w = ::write(fd, text.data() + at, text.size() - at);
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) break;
      at += static_cast<std::size_t>(w);
    }
    const int err = at < text.size() ? (errno != 0 ? errno : EIO) : 0;
    if (::close(fd) != 0 || err != 0) {
      const std::string why = std::strerror(err != 0 ? err : errno);
      for (const auto& m : made) ::unlink(m.c_str());  // a pair or nothing
      throw core::InputError("writing key file '" + path + "' failed: " + why);
    }
  };
  write(key, 0600, "# vrl CURVE key pair '" + name + "': keep this file secret\npublic " + k.public_key +
                       "\nsecret " + k.secret_key + "\n");
  write(pub, 0644, "# vrl CURVE public key '" + name + "'\npublic " + k.public_key + "\n");
}

KeyPair read_key_file(const std::string& path, bool need_secret) {
  std::ifstream f(path);
  if (!f) throw core::InputError("key file '" + path + "': cannot open it");
  KeyPair k;
  std::string line;
  while (std::getline(f, line)) {
    line = trim(line);
    if (line.empty() || line[0] == '#') continue;
    std::istringstream in(line);
    std::string tag, value;
    in >> tag >> value;
    if (tag == "public") k.public_key = value;
    else if (tag == "secret") k.secret_key = value;
    else throw core::InputError("key file '" + path + "': unexpected line '" + line + "'");
  }
  if (!is_z85_key(k.public_key)) throw core::InputError("key file '" + path + "': no valid public key");
  if (need_secret && !is_z85_key(k.secret_key)) {
    throw core::InputError("key file '" + path + "': no valid secret key (pass the .key file, not the .pub)");
  }
  return k;
}

std::vector<std::string> read_allowed_keys(const std::string& paths) {
  std::vector<std::string> keys;
  std::stringstream list(paths);
  std::string path;
  while (std::getline(list, path, ',')) {
    std::ifstream f(path);
    if (!f) throw core::InputError("allowed-keys file '" + path + "': cannot open it");
    std::string line;
    while (std::getline(f, line)) {
      line = trim(line);
      if (line.empty() || line[0] == '#') continue;
      if (line.rfind("secret", 0) == 0) continue;
      if (line.rfind("public", 0) == 0) line = trim(line.substr(6));
      if (!is_z85_key(line)) {
        throw core::InputError("allowed-keys file '" + path + "': '" + line + "' is not a Z85 public key");
      }
      keys.push_back(line);
    }
  }
  if (keys.empty()) throw core::InputError("allowed-keys file(s) '" + paths + "': no key in them");
  return keys;
}

bool is_loopback(const std::string& host) {
  return host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

// ---------------------------------------------------------------------------------------

Authenticator::Authenticator(zmq::context_t& ctx, std::vector<std::string> allowed_z85, SecurityLog log)
    : sock_(ctx, zmq::socket_type::rep), allowed_(std::move(allowed_z85)), log_(std::move(log)) {
  sock_.set(zmq::sockopt::linger, 0);
  sock_.bind("inproc://zeromq.zap.01");
  thread_ = std::thread([this] { run(); });
}

Authenticator::~Authenticator() { stop(); }

void Authenticator::stop() {
  if (!thread_.joinable()) return;
  quit_.store(true);
  thread_.join();
  if (unlogged_ > 0) {
    emit(fmt::format("security: {} more client key(s) refused, not logged one by one ({} refused in all)", unlogged_,
                     refused_.load()));
  }
}

void Authenticator::emit(const std::string& line) const {
  if (log_) {
    log_(line);
  } else {
    std::fprintf(stderr, "vrl: %s\n", line.c_str());
  }
}

void Authenticator::note_refused(const std::string& client, const std::string& address) {
  const auto n = refused_.fetch_add(1) + 1;
  const double now = monotonic_s();
  if (n <= kLoggedRefusals) {
    emit(fmt::format("security: refused client key {} from {}: not in the allowed list", client, address));
    last_line_s_ = now;
    return;
  }
  ++unlogged_;
  if (now - last_line_s_ >= kRefusalLogInterval_s) {
    emit(fmt::format("security: refused client key {} from {}: not in the allowed list ({} refused since the last "
                     "line, not logged one by one; {} in all)",
                     client, address, unlogged_, n));
    unlogged_ = 0;
    last_line_s_ = now;
  }
}

void Authenticator::run() {
  while (!quit_.load()) {
    if (poll_in(sock_, std::chrono::milliseconds(50)) <= 0) continue;
    // a ZAP request: version, id, domain, address, identity, mechanism, credentials
    std::vector<zmq::message_t> parts;
    do {
      parts.emplace_back();
      if (!sock_.recv(parts.back(), zmq::recv_flags::none)) break;
    } while (parts.back().more());
    bool ok = false;
    std::string client = "?";
    if (parts.size() >= 7 && parts[5].to_string() == "CURVE" && parts[6].size() == 32) {
      char z85[41];
      zmq_z85_encode(z85, static_cast<const std::uint8_t*>(parts[6].data()), 32);
      client = z85;
      for (const auto& k : allowed_) ok = ok || k == client;
    }
    if (!ok) note_refused(client, parts.size() > 3 ? parts[3].to_string() : "?");
    const std::string id = parts.size() > 1 ? parts[1].to_string() : "";
    sock_.send(zmq::buffer(std::string("1.0")), zmq::send_flags::sndmore);
    sock_.send(zmq::buffer(id), zmq::send_flags::sndmore);
    sock_.send(zmq::buffer(std::string(ok ? "200" : "400")), zmq::send_flags::sndmore);
    sock_.send(zmq::buffer(std::string(ok ? "OK" : "key not allowed")), zmq::send_flags::sndmore);
    sock_.send(zmq::buffer(client), zmq::send_flags::sndmore);
    sock_.send(zmq::buffer(std::string()), zmq::send_flags::none);
  }
}

// ---------------------------------------------------------------------------------------

Server::Server(zmq::context_t& ctx, const std::string& host, int port, const ServerSecurity& sec,
               std::size_t max_bytes)
    : out_(max_bytes) {
  const bool curve = !sec.key_file.empty();
  if (!curve && !is_loopback(host)) {
    throw core::InputError("binding to '" + host +
                           "' requires CURVE: pass --key and --allow (make keys with `vrl keygen`), "
                           "or bind to 127.0.0.1");
  }
  if (curve && sec.allow_file.empty()) {
    throw core::InputError("--key needs --allow: the list of client public keys to let in");
  }
  KeyPair own;
  if (curve) {
    own = read_key_file(sec.key_file, true);
    auth_ = std::make_unique<Authenticator>(ctx, read_allowed_keys(sec.allow_file), sec.log);
  }
  sock_ = zmq::socket_t(ctx, zmq::socket_type::router);
  sock_.set(zmq::sockopt::linger, 0);
  sock_.set(zmq::sockopt::maxmsgsize, hard_cap(max_bytes));
  sock_.set(zmq::sockopt::router_mandatory, false);
  if (curve) {
    sock_.set(zmq::sockopt::zap_domain, "vrl");
    sock_.set(zmq::sockopt::curve_server, true);
    sock_.set(zmq::sockopt::curve_secretkey, own.secret_key);
  }
  const std::string ep = "tcp://" + (host == "localhost" ? std::string("127.0.0.1") : host) + ":" +
                         (port == 0 ? std::string("*") : std::to_string(port));
  try {
    sock_.bind(ep);
  } catch (const zmq::error_t& e) {
    throw core::InputError("cannot listen on " + ep + ": " + e.what());
  }
  endpoint_ = sock_.get(zmq::sockopt::last_endpoint);
}

Server::~Server() = default;

void Server::close() {
  sock_.close();
  if (auth_ != nullptr) {
    // the authenticator's thread may still be answering a handshake begun before the close:
    // the count is final only once it has ended
    auth_->stop();
    refused_final_ = auth_->refused();
    auth_.reset();
  }
}

Server::Received Server::receive(double timeout_s) {
  if (poll_in(sock_, to_ms(timeout_s)) <= 0) return Received::kNothing;
  // [identity][empty][payload] from REQ and vrl's DEALER clients; [identity][payload] from a
  // DEALER sending one frame; anything else is refused, in the shape it came in
  zmq::message_t* slots[3] = {&id_, &mid_, &payload_};
  int parts = 0;
  bool more = true;
  while (more) {
    zmq::message_t& target = parts < 3 ? *slots[parts] : drop_;
    if (!sock_.recv(target, zmq::recv_flags::none)) return Received::kNothing;
    more = target.more();
    ++parts;
  }
  frames_ = parts - 1;
  if (parts == 2) {
    payload_.swap(mid_);
    delimiter_ = false;
    return Received::kRequest;
  }
  delimiter_ = parts >= 2 && mid_.size() == 0;
  if (parts == 3 && delimiter_) return Received::kRequest;
  ++bad_frames_;
  return Received::kBadFraming;
}

void Server::reply(const pb::Envelope& e) {
  const std::size_t n = encode(e, out_.data(), out_.size());
  VRL_CHECK(n > 0 || e.ByteSizeLong() == 0);
  zmq::message_t id;
  id.copy(id_);
  sock_.send(id, zmq::send_flags::sndmore | zmq::send_flags::dontwait);
  if (delimiter_) sock_.send(zmq::const_buffer(nullptr, 0), zmq::send_flags::sndmore | zmq::send_flags::dontwait);
  sock_.send(zmq::const_buffer(out_.data(), n), zmq::send_flags::dontwait);
}

// ---------------------------------------------------------------------------------------

Client::Client(zmq::context_t& ctx, std::string endpoint, const ClientSecurity& sec, std::size_t max_bytes)
    : ctx_(ctx), endpoint_(std::move(endpoint)), max_bytes_(max_bytes), decoder_(max_bytes), out_(max_bytes) {
  if (!sec.key_file.empty() || !sec.server_key_file.empty()) {
    if (sec.key_file.empty() || sec.server_key_file.empty()) {
      throw core::InputError("CURVE needs both --key (this client's key pair) and --server-key");
    }
    own_ = read_key_file(sec.key_file, true);
    server_key_ = read_key_file(sec.server_key_file, false).public_key;
  }
  open();
}

void Client::open() {
  sock_ = zmq::socket_t(ctx_, zmq::socket_type::dealer);
  sock_.set(zmq::sockopt::linger, 0);
  sock_.set(zmq::sockopt::maxmsgsize, hard_cap(max_bytes_));
  sock_.set(zmq::sockopt::reconnect_ivl, 50);
  sock_.set(zmq::sockopt::reconnect_ivl_max, 500);
  if (!server_key_.empty()) {
    sock_.set(zmq::sockopt::curve_serverkey, server_key_);
    sock_.set(zmq::sockopt::curve_publickey, own_.public_key);
    sock_.set(zmq::sockopt::curve_secretkey, own_.secret_key);
  }
  sock_.connect(endpoint_);
}

void Client::reconnect() {
  sock_.close();
  open();
}

const pb::Envelope* Client::request(pb::Envelope& e, double timeout_s) {
  e.set_seq(++seq_);
  // a Hello speaks the oldest version offered, which any peer that can agree on one decodes
  e.set_protocol(e.has_hello() ? e.hello().protocol_min() : protocol_);
  e.set_stamp_s(monotonic_s());
  rejected_in_request_ = 0;
  oversized_request_ = 0;
  const std::size_t n = encode(e, out_.data(), out_.size());
  if (n == 0) {
    // a request built from a peer's data (a reading forwarded) may not fit: never sent
    oversized_request_ = e.ByteSizeLong();
    return nullptr;
  }
  // dontwait: with no connection the request is queued by libzmq and the poll times out
  sock_.send(zmq::const_buffer(nullptr, 0), zmq::send_flags::sndmore | zmq::send_flags::dontwait);
  sock_.send(zmq::const_buffer(out_.data(), n), zmq::send_flags::dontwait);
  const double deadline = monotonic_s() + timeout_s;
  zmq::message_t msg;
  for (;;) {
    const double left = deadline - monotonic_s();
    if (left <= 0.0) return nullptr;
    const int ready = poll_in(sock_, to_ms(left));
    if (ready < 0) continue;  // a signal: the reply may still come, until the deadline
    if (ready == 0) return nullptr;
    // a reply is one frame, after an empty delimiter or alone (the server's rule, section 2 of
    // docs/protocol.md); any other shape is rejected and counted like a frame that cannot be read
    int frames = 0;
    bool delimiter = false;
    bool more = true;
    bool received = false;
    while (more) {
      zmq::message_t& target = frames == 0 || (frames == 1 && delimiter) ? msg : drop_;
      if (!sock_.recv(target, zmq::recv_flags::none)) break;
      more = target.more();
      received = !more;
      if (frames == 0) delimiter = more && msg.size() == 0;
      ++frames;
    }
    if (!received) continue;
    if (frames != (delimiter ? 2 : 1)) {
      decoder_.reject(DecodeStatus::kFraming);
      ++rejected_in_request_;
      continue;
    }
    const pb::Envelope* r = nullptr;
    if (decoder_.decode(msg.data(), msg.size(), r) != DecodeStatus::kOk) {
      ++rejected_in_request_;
      continue;
    }
    if (bound_to_session_version(e) && !r->has_refused() && r->protocol() != protocol_) {
      // within a session every reply speaks the version agreed in Welcome
      decoder_.reject(DecodeStatus::kVersion);
      ++rejected_in_request_;
      continue;
    }
    // a Refused for a malformed request carries reply_to = 0 and is for us too
    if (r->reply_to() == seq_ || (r->reply_to() == 0 && r->has_refused())) {
      // a node's replies count up (docs/protocol.md, section 3): one whose seq does not is a
      // replay, dropped as the node drops a replayed request. A Welcome starts the count anew
      // (a restarted node counts from 1), and a refusal moves nothing, so neither is held to it.
      if (!e.has_hello() && !r->has_refused() && r->seq() <= last_reply_seq_) {
        ++replayed_;
        ++rejected_in_request_;
        continue;
      }
      last_reply_seq_ = e.has_hello() ? r->seq() : std::max(last_reply_seq_, r->seq());
      return r;
    }
    ++stale_;
  }
}

}  // namespace vrl::net
