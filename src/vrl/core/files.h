#pragma once
// Writing files so that a crash or a full disk never leaves one half-written.

#include <filesystem>
#include <string>

namespace vrl::core {

/// Writes `text` to `path` whole or not at all (to path.tmp, then renamed over it). Throws
/// core::InputError naming the file when a write, the close or the rename fails; the old file
/// is then intact and no temporary is left.
void write_file_atomically(const std::filesystem::path& path, const std::string& text);

/// Every byte of `data` to the file descriptor `fd`, retrying short and interrupted writes.
/// False, with errno set, when a write fails.
bool write_all(int fd, const char* data, std::size_t n);

/// A file written a row at a time (trials.csv, replay.csv): created empty, and each append()
/// written whole or not at all. A row that cannot be written whole (a full disk) is cut off
/// again, so that the file only ever holds complete rows; append() then throws
/// core::InputError "writing 'PATH' failed: REASON; it keeps the complete rows before".
class RowFile {
 public:
  /// Creates (or empties) `path`; throws core::InputError naming it when it cannot.
  explicit RowFile(std::filesystem::path path);
  RowFile(const RowFile&) = delete;
  RowFile& operator=(const RowFile&) = delete;
  ~RowFile();
  void append(const std::string& rows);
  /// Closes the file; throws core::InputError naming it when the close fails.
  void close();
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  int fd_ = -1;
  long long size_ = 0;
};

/// The whole of the regular file `path`, a `what` ("config file"): opened without blocking (a
/// FIFO never holds the command in open()), and refused, naming the path and what it is, when
/// it does not exist, is a folder, a device, pipe or socket, or is larger than `max_bytes`.
/// Throws core::InputError.
std::string read_input_file(const std::string& path, const std::string& what, std::size_t max_bytes = 64u << 20);

/// Why `path` cannot be a `what` read as a whole file ("is a folder, not a config file", "is
/// not a regular file (a FIFO) ..."), or "" for a regular file; "does not exist" for no file.
std::string input_file_problem(const std::string& path, const std::string& what);

/// The file in a folder that says which process writes there (kFolderLockFile: ".vrl-lock").
inline constexpr const char* kFolderLockFile = ".vrl-lock";

/// A folder held by this process for as long as the object lives: an exclusive flock on
/// DIR/.vrl-lock, which holds the holder's pid. Released (the file removed, then unlocked) when
/// destroyed; a lock file a crashed process left behind is not held by anyone and is reused.
class FolderLock {
 public:
  FolderLock() = default;
  FolderLock(FolderLock&& o) noexcept : fd_(o.fd_), path_(std::move(o.path_)) { o.fd_ = -1; }
  FolderLock& operator=(FolderLock&& o) noexcept;
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;
  ~FolderLock() { release(); }
  bool held() const { return fd_ >= 0; }
  void release() noexcept;

 private:
  friend FolderLock lock_folder(const std::filesystem::path& dir);
  int fd_ = -1;
  std::filesystem::path path_;
};

/// Takes the folder `dir` (which must exist) for this process, at once or not at all: throws
/// core::InputError naming the folder and the pid of the process that holds it when another
/// does (in this process or another), or naming the system's reason when the lock file cannot
/// be made.
[[nodiscard]] FolderLock lock_folder(const std::filesystem::path& dir);

}  // namespace vrl::core
