#include "vrl/core/files.h"

#include <fmt/format.h>

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "vrl/core/check.h"

namespace vrl::core {

bool write_all(int fd, const char* data, std::size_t n) {
  while (n > 0) {
    const ssize_t w = ::write(fd, data, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      if (w == 0) errno = EIO;
      return false;
    }
    data += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

void write_file_atomically(const std::filesystem::path& path, const std::string& text) {
  namespace fs = std::filesystem;
  const fs::path tmp = path.string() + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw InputError(fmt::format("cannot write '{}': {}", path.string(), std::strerror(errno)));
  const bool written = write_all(fd, text.data(), text.size());
  std::string why = written ? "" : std::strerror(errno);
  if (::close(fd) != 0 && written) why = std::strerror(errno);
  std::error_code ec;
  if (why.empty()) {
    fs::rename(tmp, path, ec);
    if (!ec) return;
    why = "cannot rename it into place: " + ec.message();
  }
  fs::remove(tmp, ec);
  throw InputError(fmt::format("writing '{}' failed: {}", path.string(), why));
}

}  // namespace vrl::core
