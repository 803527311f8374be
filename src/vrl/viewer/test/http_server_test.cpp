// The view's HTTP server against clients that try to hold it: many byte ranges in one
// request, a request head sent a byte at a time, and hundreds of connections that send nothing.
#include <arpa/inet.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

#include "vrl/viewer/live_view.h"

// after the vrl headers: its <resolv.h> breaks Eigen
#include <httplib.h>

namespace vrl::viewer {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// a blocking TCP connection to 127.0.0.1:port; -1 when it cannot connect
int connect_to(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

// sockets this process has open: the test's own ends and the server's accepted ones
int open_sockets() {
  int n = 0;
  for (const auto& e : fs::directory_iterator("/proc/self/fd")) {
    std::error_code ec;
    if (fs::read_symlink(e.path(), ec).string().starts_with("socket:")) ++n;
  }
  return n;
}

TEST(ViewServer, RefusesARequestForManyRanges) {
  LiveView view(ViewOptions{});
  httplib::Client c("127.0.0.1", view.port());
  std::string ranges = "bytes=0-";
  for (int i = 1; i < 1000; ++i) ranges += ",0-";
  const auto many = c.Get("/app.js", {{"Range", ranges}});
  ASSERT_TRUE(many);
  // httplib used to answer 206 with the file once per range: 25 MB for a 25 kB file
  EXPECT_EQ(many->status, 416);
  EXPECT_LT(many->body.size(), 1000u);
  // one range is still served
  const auto one = c.Get("/app.js", {{"Range", "bytes=0-9"}});
  ASSERT_TRUE(one);
  EXPECT_EQ(one->status, 206);
  EXPECT_EQ(one->body.size(), 10u);
}

TEST(ViewServer, CutsOffARequestHeadSentAByteAtATime) {
  LiveView view(ViewOptions{});
  const int fd = connect_to(view.port());
  ASSERT_GE(fd, 0);
  const std::string start = "GET /api/info HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: ";
  ASSERT_EQ(::send(fd, start.data(), start.size(), MSG_NOSIGNAL), static_cast<ssize_t>(start.size()));
  // a byte every 250 ms, each well within a read's 5 s timeout, until the server hangs up
  const auto t0 = Clock::now();
  bool closed = false;
  while (!closed && Clock::now() - t0 < std::chrono::seconds(15)) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 250) > 0) {
      char buf[512];
      closed = ::recv(fd, buf, sizeof(buf), 0) <= 0;  // an answer (400) is read, then the end
      continue;
    }
    closed = ::send(fd, "x", 1, MSG_NOSIGNAL) != 1;
  }
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  ::close(fd);
  EXPECT_TRUE(closed) << "the connection was still open after " << s << " s";
  // the head's deadline is 5 s; the rest is room for a loaded machine
  EXPECT_LT(s, 9.0);
}

TEST(ViewServer, BoundsTheConnectionsItHoldsOpen) {
  ViewOptions o;
  o.max_clients = 4;  // 20 workers; 64 more connections may wait for one
  LiveView view(o);
  const int before = open_sockets();
  std::vector<int> fds;
  for (int i = 0; i < 300; ++i) {
    const int fd = connect_to(view.port());
    ASSERT_GE(fd, 0) << "connection " << i;
    fds.push_back(fd);
  }
  // an unbounded server accepts every one of them at once; watch for that for 2 s
  int most = 0;
  const auto until = Clock::now() + std::chrono::seconds(2);
  while (Clock::now() < until && most < 300) {
    most = std::max(most, open_sockets() - before - 300);
    pollfd none{-1, 0, 0};
    ::poll(&none, 1, 10);
  }
  for (const int fd : fds) ::close(fd);
  EXPECT_LE(most, 20 + 64 + 1) << "connections accepted at once";
  // and the server still answers
  httplib::Client c("127.0.0.1", view.port());
  c.set_read_timeout(10, 0);
  const auto info = c.Get("/api/info");
  ASSERT_TRUE(info);
  EXPECT_EQ(info->status, 200);
}

}  // namespace
}  // namespace vrl::viewer
