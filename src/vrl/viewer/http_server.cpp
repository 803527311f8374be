// before http_server.h: see there
#include "vrl/viewer/live_view.h"
#include "vrl/viewer/http_server.h"

#include <fmt/format.h>
#include <sys/socket.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>

#include "vrl/core/check.h"

namespace vrl::viewer::detail {
namespace fs = std::filesystem;

std::string locate_web_dir() {
  const char* env = std::getenv("VRL_WEB_DIR");
  const std::string dir = (env != nullptr && *env != '\0') ? std::string(env) : std::string(VRL_WEB_DIR_DEFAULT);
  if (!fs::is_regular_file(fs::path(dir) / "public" / "index.html")) {
    throw core::InputError(fmt::format(
        "the view's web folder '{}' has no public/index.html (set VRL_WEB_DIR to vrl's web/ folder)", dir));
  }
  return dir;
}

HttpServer::HttpServer(const std::string& web_dir, int workers) {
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
  const auto n = static_cast<std::size_t>(workers);
  server_.new_task_queue = [n] { return new httplib::ThreadPool(n); };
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
