// Atomic file replacement through a temporary file and rename(2).
#include "io/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <vector>

#include "volcast/error.h"

namespace volcast::io {

void write_atomically(const std::string& path, const std::function<void(const std::string&)>& write) {
  // A temporary next to the target, so rename() stays within one filesystem
  const std::size_t slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "" : path.substr(0, slash + 1);
  const std::string base = slash == std::string::npos ? path : path.substr(slash + 1);
  std::string temp = dir + "." + base + ".tmp.XXXXXX";
  std::vector<char> buffer(temp.begin(), temp.end());
  buffer.push_back('\0');
  const int fd = mkstemp(buffer.data());
  if (fd < 0)
    throw RuntimeError("cannot write '" + path + "': cannot create a temporary file in '" +
                       (dir.empty() ? std::string(".") : dir) + "': " + std::strerror(errno));
  temp = buffer.data();
  // mkstemp makes the file 0600; give it the permissions a normal create would
  const mode_t mask = umask(0);
  umask(mask);
  fchmod(fd, 0666 & ~mask);
  close(fd);
  try {
    write(temp);
    // Flush to disk before the rename, so a crash cannot leave an empty file in place
    const int sync_fd = open(temp.c_str(), O_RDONLY);
    if (sync_fd >= 0) {
      fsync(sync_fd);
      close(sync_fd);
    }
    if (std::rename(temp.c_str(), path.c_str()) != 0)
      throw RuntimeError("cannot write '" + path + "': " + std::strerror(errno));
  } catch (...) {
    std::remove(temp.c_str());
    throw;
  }
}

}  // namespace volcast::io
