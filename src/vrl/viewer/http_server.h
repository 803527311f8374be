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

/// The page's folder: $VRL_WEB_DIR when set, else web/ in vrl's data folder (core::data_dir). Throws
/// core::InputError when it holds no public/index.html.
std::string locate_web_dir();

/// What one client, or many, can hold of the server.
struct HttpLimits {
  int workers = 16;  ///< connections served at once (each event stream holds one)
  /// accepted connections waiting for a worker; past that the server stops accepting, and
  /// new ones wait in the kernel's backlog instead of each holding a descriptor here
  int waiting = 64;
  /// a request's head (request line and headers) must be in within this many seconds of its
  /// first byte: a client that trickles one byte at a time is cut off instead of holding a
  /// worker for as long as it likes (every single read is still bounded by 5 s)
  double head_timeout_s = 5.0;
};

class HttpServer {
 public:
  /// Sets up the static routes: / from web/public, /lib/uplot/ from web/node_modules.
  /// Requests with more than one byte range are refused with 416 (a page needs at most one,
  /// and httplib would copy the file once per range: 1000 ranges of a 25 kB file made 25 MB).
  HttpServer(const std::string& web_dir, HttpLimits limits);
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
  // httplib listens with a backlog of 5; its socket is reachable from a subclass only. The
  // subclass also serves each connection itself, through a stream that bounds a request
  // head's reads by one deadline (httplib 0.11 bounds each read only)
  struct Server : httplib::Server {
    socket_t socket() const { return svr_sock_; }
    bool process_and_close_socket(socket_t sock) override;
    double head_timeout_s = 5.0;
  };
  class Pool;
  struct Gate;
  std::shared_ptr<Gate> gate_;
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
