#include "coopnav/core/io.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "coopnav/core/error.hpp"

namespace coopnav {

std::string ReadFile(const std::string& path, std::size_t max_bytes) {
  // A directory opens as a stream on Linux and reports a size of 2^63 - 1.
  std::error_code ec;
  COOPNAV_THROW_UNLESS(!std::filesystem::is_directory(path, ec), path << ": is a directory, not a file");
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  COOPNAV_THROW_UNLESS(in, path << ": cannot open file (" << std::strerror(errno) << ")");
  const std::streamoff size = in.tellg();
  COOPNAV_THROW_UNLESS(size >= 0, path << ": cannot determine the file size");
  COOPNAV_THROW_UNLESS(static_cast<std::size_t>(size) <= max_bytes,
                       path << ": file is " << size << " bytes, larger than the limit of " << max_bytes);
  std::string data(static_cast<std::size_t>(size), '\0');
  in.seekg(0);
  in.read(data.data(), size);
  COOPNAV_THROW_UNLESS(in.gcount() == size, path << ": short read");
  return data;
}

void WriteFileAtomic(const std::string& path, const std::string& contents) {
  // The temporary name carries the pid, so two processes never share one.
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  COOPNAV_THROW_UNLESS(fd >= 0, tmp << ": cannot create file (" << std::strerror(errno) << ")");
  std::size_t written = 0;
  while (written < contents.size()) {
    const ssize_t n = ::write(fd, contents.data() + written, contents.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = errno;
      ::close(fd);
      ::unlink(tmp.c_str());
      COOPNAV_THROW(tmp << ": write failed (" << std::strerror(err) << ")");
    }
    written += static_cast<std::size_t>(n);
  }
  const bool synced = ::fsync(fd) == 0;
  const bool closed = ::close(fd) == 0;
  if (!synced || !closed) {
    ::unlink(tmp.c_str());
    COOPNAV_THROW(tmp << ": cannot flush file to disk");
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    COOPNAV_THROW(path << ": cannot replace file (" << std::strerror(err) << ")");
  }
}

}  // namespace coopnav
