#pragma once
// The HTTP side shared by the live view and the replay: one httplib server on its own
// threads, serving the page from web/ and the routes its owner adds. Internal to the module.
// Include it after the headers that bring in Eigen: <httplib.h> pulls in <resolv.h>, whose
// _res macro breaks Eigen's headers.

#include <httplib.h>

#include <memory>
#include <string>
#include <thread>

namespace vrl::viewer {
struct Scene;
}  // namespace vrl::viewer

namespace vrl::viewer::detail {

/// The page's folder: $VRL_WEB_DIR when set, else the source tree's web/. Throws
/// core::InputError when it holds no public/index.html.
std::string locate_web_dir();

class HttpServer {
 public:
  /// Sets up the static routes: / from web/public, /lib/uplot/ from web/node_modules.
  /// `workers` bounds the requests served at once (each event stream holds one).
  HttpServer(const std::string& web_dir, int workers);
  ~HttpServer();

  httplib::Server& routes() { return server_; }

  /// Binds host:port (0 picks a free port) and starts serving. Throws core::InputError when
  /// the address cannot be bound, naming it.
  void start(const std::string& host, int port);
  /// Stops accepting and ends every connection; safe to call twice.
  void stop();

  int port() const { return port_; }
  /// http://HOST:PORT/ with an IPv6 host bracketed.
  std::string url() const;

 private:
  // httplib listens with a backlog of 5; its socket is reachable from a subclass only
  struct Server : httplib::Server {
    socket_t socket() const { return svr_sock_; }
  };
  Server server_;
  std::thread thread_;
  std::string host_;
  int port_ = 0;
};

/// The scene as a JSON object.
std::string scene_json(const Scene& s);

/// Escapes a string for a JSON string literal (without the quotes).
std::string json_escape(const std::string& s);

}  // namespace vrl::viewer::detail
