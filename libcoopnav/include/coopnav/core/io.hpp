// File helpers shared by every module: bounded reads and atomic writes.
#pragma once

#include <cstddef>
#include <string>

namespace coopnav {

// Default upper bound for files the library reads (scenarios, configs): 16 MiB.
inline constexpr std::size_t kMaxTextFileBytes = std::size_t{16} << 20;

// Reads a whole file; throws coopnav::Error naming the path if it cannot be read or is larger
// than `max_bytes` (checked before allocating).
std::string ReadFile(const std::string& path, std::size_t max_bytes = kMaxTextFileBytes);

// Writes `contents` to `path` atomically: a temporary file in the same directory, fsync, then
// rename over the target. A reader sees the old file or the new one, never a torn one.
void WriteFileAtomic(const std::string& path, const std::string& contents);

}  // namespace coopnav
