#include "vrl/core/files.h"

#include <fmt/format.h>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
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

RowFile::RowFile(std::filesystem::path path) : path_(std::move(path)) {
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw InputError(fmt::format("cannot write '{}': {}", path_.string(), std::strerror(errno)));
}

RowFile::~RowFile() {
  if (fd_ >= 0) ::close(fd_);
}

void RowFile::append(const std::string& rows) {
  if (write_all(fd_, rows.data(), rows.size())) {
    size_ += static_cast<long long>(rows.size());
    return;
  }
  const std::string why = std::strerror(errno);
  const bool cut = ::ftruncate(fd_, static_cast<off_t>(size_)) == 0;
  throw InputError(fmt::format("writing '{}' failed: {}{}", path_.string(), why,
                               cut ? "; it keeps the complete rows before" : ""));
}

void RowFile::close() {
  const int fd = fd_;
  fd_ = -1;
  if (fd >= 0 && ::close(fd) != 0) {
    throw InputError(fmt::format("writing '{}' failed: {}", path_.string(), std::strerror(errno)));
  }
}

namespace {
std::string kind_of(mode_t m) {
  if (S_ISDIR(m)) return "a folder";
  if (S_ISFIFO(m)) return "a FIFO";
  if (S_ISSOCK(m)) return "a socket";
  if (S_ISCHR(m)) return "a character device";
  if (S_ISBLK(m)) return "a block device";
  return "not a regular file";
}

std::string problem_of(const struct stat& st, const std::string& what) {
  if (S_ISREG(st.st_mode)) return "";
  if (S_ISDIR(st.st_mode)) return "is a folder, not a " + what;
  return fmt::format("is {}, not a regular file: a {} is read from a regular file", kind_of(st.st_mode), what);
}
}  // namespace

std::string input_file_problem(const std::string& path, const std::string& what) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    return errno == ENOENT || errno == ENOTDIR ? "does not exist" : std::string("cannot open: ") + std::strerror(errno);
  }
  return problem_of(st, what);
}

std::string read_input_file(const std::string& path, const std::string& what, std::size_t max_bytes) {
  const auto fail = [&](const std::string& why) { return InputError(fmt::format("{} '{}' {}", what, path, why)); };
  if (path.empty()) throw InputError(fmt::format("{}: the path is empty", what));
  // O_NONBLOCK: opening a FIFO with no writer would wait for one; what it is is asked after
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
  if (fd < 0) {
    if (errno == ENOENT || errno == ENOTDIR) throw fail("does not exist");
    throw fail(std::string("cannot open it: ") + std::strerror(errno));
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const std::string why = std::strerror(errno);
    ::close(fd);
    throw fail("cannot open it: " + why);
  }
  if (const auto p = problem_of(st, what); !p.empty()) {
    ::close(fd);
    throw fail(p);
  }
  if (static_cast<std::uintmax_t>(st.st_size) > max_bytes) {
    ::close(fd);
    throw fail(fmt::format("is implausibly large ({} bytes; at most {})", st.st_size, max_bytes));
  }
  std::string text(static_cast<std::size_t>(st.st_size), '\0');
  std::size_t at = 0;
  while (true) {
    if (at == text.size()) {
      if (text.size() >= max_bytes) break;
      text.resize(std::min(max_bytes, text.size() + 4096));  // a file that grew meanwhile
    }
    const ssize_t r = ::read(fd, text.data() + at, text.size() - at);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) {
      const std::string why = std::strerror(errno);
      ::close(fd);
      throw fail("cannot be read: " + why);
    }
    if (r == 0) break;
    at += static_cast<std::size_t>(r);
  }
  ::close(fd);
  text.resize(at);
  return text;
}

FolderLock& FolderLock::operator=(FolderLock&& o) noexcept {
  if (this != &o) {
    release();
    fd_ = o.fd_;
    path_ = std::move(o.path_);
    o.fd_ = -1;
  }
  return *this;
}

void FolderLock::release() noexcept {
  if (fd_ < 0) return;
  // removed while still held, so that no one can take the lock on a file that is going away
  ::unlink(path_.c_str());
  ::close(fd_);
  fd_ = -1;
}

FolderLock lock_folder(const std::filesystem::path& dir) {
  const auto path = dir / kFolderLockFile;
  // a holder that releases removes the file: a lock taken on the removed file is taken again
  for (int attempt = 0; attempt < 100; ++attempt) {
    const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
    if (fd < 0) {
      throw InputError(fmt::format("output folder '{}': cannot create '{}': {}", dir.string(), path.string(),
                                   std::strerror(errno)));
    }
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      char buf[32] = {};
      const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
      ::close(fd);
      if (err != EWOULDBLOCK) {
        throw InputError(fmt::format("output folder '{}': cannot lock '{}': {}", dir.string(), path.string(),
                                     std::strerror(err)));
      }
      std::string pid = n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : "";
      while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' ')) pid.pop_back();
      throw InputError(fmt::format(
          "output folder '{}' is in use by another vrl process ({}): two runs would mix their files; "
          "wait for it to end or choose another folder",
          dir.string(), pid.empty() ? std::string("its pid not written") : "pid " + pid));
    }
    struct stat held {}, now {};
    if (::fstat(fd, &held) != 0 || ::stat(path.c_str(), &now) != 0 || held.st_ino != now.st_ino ||
        held.st_dev != now.st_dev) {
      ::close(fd);
      continue;
    }
    // the pid only names the holder in a refusal: the flock is the lock, so a write that fails
    // (a full disk) leaves the folder held all the same
    const std::string pid = std::to_string(::getpid()) + "\n";
    if (::ftruncate(fd, 0) == 0) (void)::pwrite(fd, pid.data(), pid.size(), 0);
    FolderLock lock;
    lock.fd_ = fd;
    lock.path_ = path;
    return lock;
  }
  throw InputError(fmt::format("output folder '{}': cannot lock '{}': it keeps being replaced", dir.string(),
                               path.string()));
}

}  // namespace vrl::core
