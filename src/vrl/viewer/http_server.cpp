// before http_server.h: see there
#include "vrl/viewer/live_view.h"
#include "vrl/viewer/http_server.h"

#include <fmt/format.h>
#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <filesystem>
#include <mutex>
#include <vector>

#include "vrl/core/check.h"
#include "vrl/core/data_dir.h"

namespace vrl::viewer::detail {
namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

// waits up to timeout_ms for the socket to be ready; false on a timeout or an error
bool wait_ready(int fd, short events, int timeout_ms) {
  pollfd p{fd, events, 0};
  for (;;) {
    const int r = ::poll(&p, 1, std::max(0, timeout_ms));
    if (r < 0 && errno == EINTR) continue;
    return r > 0;
  }
}

void address_of(int fd, bool peer, std::string& ip, int& port) {
  sockaddr_storage a{};
  socklen_t n = sizeof(a);
  const int r = peer ? ::getpeername(fd, reinterpret_cast<sockaddr*>(&a), &n)
                     : ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n);
  if (r != 0) return;
  std::array<char, NI_MAXHOST> host{};
  std::array<char, NI_MAXSERV> serv{};
  if (::getnameinfo(reinterpret_cast<sockaddr*>(&a), n, host.data(), host.size(), serv.data(), serv.size(),
                    NI_NUMERICHOST | NI_NUMERICSERV) == 0) {
    ip = host.data();
    port = std::atoi(serv.data());
  }
}

// One connection's socket as httplib reads and writes it. Every read waits at most the read
// timeout and never past the deadline of the request under way, so a request head that
// arrives a byte at a time ends at the deadline. Reads are buffered: httplib reads a head
// one byte at a time.
class DeadlineStream final : public httplib::Stream {
 public:
  DeadlineStream(int fd, int read_ms, int write_ms) : fd_(fd), read_ms_(read_ms), write_ms_(write_ms) {}

  void set_deadline(Clock::time_point t) {
    deadline_ = t;
    timed_out_ = false;
  }
  bool buffered() const { return pos_ < len_; }
  /// A read of the request under way timed out (its deadline, or the read timeout).
  bool timed_out() const { return timed_out_; }

  bool is_readable() const override { return buffered() || wait_ready(fd_, POLLIN, read_wait_ms()); }
  bool is_writable() const override { return wait_ready(fd_, POLLOUT, write_ms_); }

  ssize_t read(char* ptr, size_t size) override {
    if (!buffered()) {
      if (!wait_ready(fd_, POLLIN, read_wait_ms())) {
        timed_out_ = true;
        return -1;
      }
      ssize_t n = 0;
      do {
        n = ::recv(fd_, buf_.data(), buf_.size(), 0);
      } while (n < 0 && errno == EINTR);
      if (n <= 0) return n;
      pos_ = 0;
      len_ = static_cast<std::size_t>(n);
    }
    const std::size_t k = std::min(size, len_ - pos_);
    std::memcpy(ptr, buf_.data() + pos_, k);
    pos_ += k;
    return static_cast<ssize_t>(k);
  }

  ssize_t write(const char* ptr, size_t size) override {
    if (!is_writable()) return -1;
    ssize_t n = 0;
    do {
      // a closed tab makes this fail with EPIPE instead of raising SIGPIPE
      n = ::send(fd_, ptr, size, MSG_NOSIGNAL);
    } while (n < 0 && errno == EINTR);
    return n;
  }

  void get_remote_ip_and_port(std::string& ip, int& port) const override { address_of(fd_, true, ip, port); }
  void get_local_ip_and_port(std::string& ip, int& port) const override { address_of(fd_, false, ip, port); }
  socket_t socket() const override { return fd_; }

 private:
  int read_wait_ms() const {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline_ - Clock::now()).count();
    return static_cast<int>(std::clamp<long long>(left, 0, read_ms_));
  }

  int fd_;
  int read_ms_, write_ms_;
  Clock::time_point deadline_ = Clock::time_point::max();
  bool timed_out_ = false;
  std::array<char, 4096> buf_{};
  std::size_t pos_ = 0, len_ = 0;
};

}  // namespace

// httplib's pool with a bound on the connections waiting for a worker: when it is full,
// enqueue (called by the accepting thread) waits, so the server stops accepting
struct HttpServer::Gate {
  std::mutex mu;
  std::condition_variable room;
  bool open = false;  // stop(): let the acceptor through whatever the queue holds
};

class HttpServer::Pool final : public httplib::TaskQueue {
 public:
  Pool(std::size_t workers, std::size_t waiting, std::shared_ptr<Gate> gate) : waiting_(waiting), gate_(std::move(gate)) {
    for (std::size_t i = 0; i < workers; ++i) threads_.emplace_back([this] { work(); });
  }

  void enqueue(std::function<void()> fn) override {
    std::unique_lock lk(gate_->mu);
    gate_->room.wait(lk, [&] { return jobs_.size() < waiting_ || gate_->open || shutdown_; });
    jobs_.push_back(std::move(fn));
    ready_.notify_one();
  }

  void shutdown() override {
    {
      std::lock_guard lk(gate_->mu);
      shutdown_ = true;
    }
    ready_.notify_all();
    gate_->room.notify_all();
    for (auto& t : threads_) t.join();
  }

 private:
  void work() {
    for (;;) {
      std::function<void()> fn;
      {
        std::unique_lock lk(gate_->mu);
        ready_.wait(lk, [&] { return !jobs_.empty() || shutdown_; });
        if (jobs_.empty()) return;  // shut down, nothing left to serve
        fn = std::move(jobs_.front());
        jobs_.pop_front();
      }
      gate_->room.notify_one();
      fn();
    }
  }

  const std::size_t waiting_;
  std::shared_ptr<Gate> gate_;
  std::condition_variable ready_;
  std::deque<std::function<void()>> jobs_;
  bool shutdown_ = false;
  std::vector<std::thread> threads_;
};

bool HttpServer::Server::process_and_close_socket(socket_t sock) {
  const auto ms = [](time_t s, time_t us) { return static_cast<int>(s * 1000 + us / 1000); };
  DeadlineStream strm(sock, ms(read_timeout_sec_, read_timeout_usec_), ms(write_timeout_sec_, write_timeout_usec_));
  const auto head = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(head_timeout_s));
  bool ok = false;
  // httplib's keep-alive loop, with the deadline set as each request's first byte is in
  for (auto left = keep_alive_max_count_; svr_sock_ != INVALID_SOCKET && left > 0; --left) {
    if (!strm.buffered() && !wait_ready(sock, POLLIN, static_cast<int>(keep_alive_timeout_sec_ * 1000))) break;
    strm.set_deadline(Clock::now() + head);
    bool closed = false;
    ok = process_request(strm, left == 1, closed, nullptr);
    // httplib answers a request cut off by a timeout with 400 and would read on: hang up
    if (!ok || closed || strm.timed_out()) break;
  }
  ::shutdown(sock, SHUT_RDWR);
  ::close(sock);
  return ok;
}

std::string locate_web_dir() {
  const char* env = std::getenv("VRL_WEB_DIR");
  const std::string dir = (env != nullptr && *env != '\0') ? std::string(env) : core::data_path("web");
  if (!fs::is_regular_file(fs::path(dir) / "public" / "index.html")) {
    throw core::InputError(fmt::format(
        "the view's web folder '{}' has no public/index.html (set VRL_WEB_DIR to vrl's web/ folder)", dir));
  }
  return dir;
}

HttpServer::HttpServer(const std::string& web_dir, HttpLimits limits) : gate_(std::make_shared<Gate>()) {
  const fs::path web(web_dir);
  server_.set_mount_point("/", (web / "public").string());
  const fs::path uplot = web / "node_modules" / "uplot" / "dist";
  if (fs::is_directory(uplot)) {
    server_.set_mount_point("/lib/uplot", uplot.string());
  } else {
    std::fprintf(stderr, "vrl: warning: '%s' is missing (run scripts/setup.sh): the view's charts will not draw\n",
                 uplot.string().c_str());
  }
  // every event stream holds a worker, so the pool is sized for the clients allowed
  const auto n = static_cast<std::size_t>(std::max(1, limits.workers));
  const auto w = static_cast<std::size_t>(std::max(1, limits.waiting));
  server_.new_task_queue = [n, w, gate = gate_] { return new Pool(n, w, gate); };
  server_.head_timeout_s = limits.head_timeout_s;
  // one range at most: httplib answers each range of a multi-range request with its own
  // copy of the file (a page asks for one range at most, if any)
  server_.set_pre_routing_handler([](const httplib::Request& req, httplib::Response& res) {
    if (req.ranges.size() <= 1) return httplib::Server::HandlerResponse::Unhandled;
    res.status = 416;
    res.set_header("Connection", "close");
    return httplib::Server::HandlerResponse::Handled;
  });
  // the view takes no request bodies; httplib would read one of any size into memory
  server_.set_payload_max_length(64 * 1024);
  // a client that stops reading is dropped after 2 s instead of holding a worker
  server_.set_write_timeout(2, 0);
  server_.set_read_timeout(5, 0);
  server_.set_keep_alive_timeout(2);
  // SO_REUSEADDR only: a second server on the same port must fail to bind, not share it
  server_.set_socket_options([](socket_t sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
  });
}

HttpServer::~HttpServer() { stop(); }

void HttpServer::start(const std::string& host, int port) {
  host_ = host;
  if (port < 0 || port > 65535) {
    throw core::InputError(fmt::format("view port {} is out of range (0 to 65535; 0 picks a free one)", port));
  }
  if (port == 0) {
    port_ = server_.bind_to_any_port(host);
    if (port_ <= 0) throw core::InputError(fmt::format("view host '{}': cannot bind a port on it", host));
  } else {
    if (!server_.bind_to_port(host, port)) {
      throw core::InputError(fmt::format("view address {}:{}: cannot bind it (port in use, or no such host)", host, port));
    }
    port_ = port;
  }
  // a hundred tabs opening at once would overflow that backlog and wait seconds for a retry
  ::listen(server_.socket(), 512);
  thread_ = std::thread([this] { server_.listen_after_bind(); });
  // stop() before the listener is up would be lost, and the listener would never end
  for (int i = 0; i < 5000 && !server_.is_running(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
}

void HttpServer::stop() {
  if (thread_.joinable()) {
    {
      std::lock_guard lk(gate_->mu);
      gate_->open = true;
    }
    gate_->room.notify_all();
    server_.stop();
    thread_.join();
  }
}

std::string HttpServer::url() const {
  const bool v6 = host_.find(':') != std::string::npos;
  return fmt::format("http://{}{}{}:{}/", v6 ? "[" : "", host_, v6 ? "]" : "", port_);
}

std::string scene_json(const Scene& s) {
  return fmt::format("{{\"x_max_m\":{},\"theta_max_deg\":{},\"pole_length_m\":{}}}", s.x_max_m, s.theta_max_deg,
                     s.pole_length_m);
}

std::string json_escape(const std::string& s) {
  std::string out;
  out.reserve(s.size() + 8);
  for (const char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          out += fmt::format("\\u{:04x}", static_cast<int>(c));
        } else {
          out += c;
        }
    }
  }
  return out;
}

}  // namespace vrl::viewer::detail
