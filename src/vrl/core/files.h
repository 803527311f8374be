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

}  // namespace vrl::core
