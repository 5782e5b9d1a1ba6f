// The output rules of output_files.h: targets checked and their temporaries made before any
// work, one commit (the temporaries and their signal handling: temporaries.cpp).
#include "io/output_files.h"

#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "io/temporaries.h"
#include "volcast/error.h"

namespace volcast::io {

namespace {

// --- Paths -------------------------------------------------------------------------------
std::string dir_of(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? "." : slash == 0 ? "/" : path.substr(0, slash);
}

std::string base_of(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

std::string describe(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISSOCK(mode)) return "a socket";
  if (S_ISBLK(mode)) return "a block device";
  return "not a regular file";
}

// The identity of a file for "the same file": device and inode when it exists, else its
// canonical directory and name
struct Identity {
  bool exists = false;
  dev_t dev = 0;
  ino_t ino = 0;
  std::string name;
  bool operator==(const Identity& o) const {
    return exists == o.exists && (exists ? dev == o.dev && ino == o.ino : name == o.name);
  }
};

Identity identity_of(const std::string& path) {
  Identity id;
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) {
    id.exists = true;
    id.dev = st.st_dev;
    id.ino = st.st_ino;
    return id;
  }
  char buf[PATH_MAX];
  id.name = (::realpath(dir_of(path).c_str(), buf) ? std::string(buf) : dir_of(path)) + "/" + base_of(path);
  return id;
}

// The kernel's fs.protected_symlinks rule, applied whether the sysctl is set or not (volcast
// follows the link itself, by readlink, and renames onto its target, which the kernel's check
// never sees): a symlink in a sticky world-writable directory (/tmp) is followed only when its
// owner is the follower or the directory's owner. Otherwise a root-run `-o /tmp/x` would
// replace whatever file another user's link /tmp/x names
void check_protected_link(const std::string& link, const struct stat& link_st, const std::string& path,
                          const std::string& what) {
  const std::string dir = dir_of(link);
  struct stat ds {};
  if (::stat(dir.c_str(), &ds) != 0) return;  // (the link was just found in it; a vanished directory fails later)
  if ((ds.st_mode & (S_ISVTX | S_IWOTH)) != (S_ISVTX | S_IWOTH)) return;
  const uid_t me = ::geteuid();
  if (link_st.st_uid == me || link_st.st_uid == ds.st_uid) return;
  throw InputError(what + ": refusing to follow the symlink '" + link + "'" + (link == path ? "" : " (from '" + path + "')") +
                   ": it is owned by uid " + std::to_string(link_st.st_uid) + " in the sticky world-writable directory '" +
                   dir + "' (owned by uid " + std::to_string(ds.st_uid) + "), and such a link is followed only when it is " +
                   "the caller's (uid " + std::to_string(me) + ") or the directory's owner's, as the kernel's " +
                   "fs.protected_symlinks rule says; name the link's target instead");
}

// Follows symlinks to the file that will be written (which may not exist yet)
std::string resolve_links(const std::string& path, const std::string& what) {
  std::string p = path;
  for (int depth = 0; depth < 40; ++depth) {
    struct stat st {};
    if (::lstat(p.c_str(), &st) != 0) {
      if (errno == ENOENT) return p;
      throw InputError(what + ": cannot write '" + path + "': " + std::strerror(errno));
    }
    if (!S_ISLNK(st.st_mode)) return p;
    check_protected_link(p, st, path, what);
    char buf[PATH_MAX];
    const ssize_t n = ::readlink(p.c_str(), buf, sizeof buf - 1);
    if (n < 0) throw InputError(what + ": cannot write '" + path + "': " + std::strerror(errno));
    const std::string link(buf, std::size_t(n));
    p = link.front() == '/' ? link : dir_of(p) + "/" + link;
  }
  throw InputError(what + ": cannot write '" + path + "': " + std::strerror(ELOOP));
}

// Copies `from` into the character device `to`, written in place
void copy_into_device(const std::string& from, const std::string& to, const std::string& what) {
  const int in = ::open(from.c_str(), O_RDONLY | O_CLOEXEC);
  if (in < 0) throw RuntimeError(what + ": cannot reopen '" + from + "': " + std::strerror(errno));
  const int out = ::open(to.c_str(), O_WRONLY | O_NOCTTY | O_CLOEXEC);
  if (out < 0) {
    const int e = errno;
    ::close(in);
    throw RuntimeError(what + ": cannot write '" + to + "': " + std::strerror(e));
  }
  char buf[1 << 16];
  std::string error;
  for (;;) {
    const ssize_t n = ::read(in, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) { error = std::strerror(errno); break; }
    if (n == 0) break;
    for (ssize_t done = 0; done < n && error.empty();) {
      const ssize_t w = ::write(out, buf + done, std::size_t(n - done));
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) error = std::strerror(w < 0 ? errno : EIO);
      else done += w;
    }
    if (!error.empty()) break;
  }
  ::close(in);
  if (::close(out) != 0 && error.empty()) error = std::strerror(errno);
  if (!error.empty()) throw RuntimeError(what + ": cannot write '" + to + "': " + error);
}

}  // namespace

OutputFiles::OutputFiles(std::vector<OutputSpec> outputs, const std::vector<std::string>& inputs) {
  std::vector<Identity> input_ids;
  for (const std::string& in : inputs) input_ids.push_back(identity_of(in));
  std::vector<Identity> output_ids;
  for (OutputSpec& spec : outputs) {
    Target t;
    if (spec.path.empty()) throw InputError(spec.what + ": the output path is empty");
    t.resolved = resolve_links(spec.path, spec.what);
    const std::string shown = spec.path == t.resolved ? "'" + spec.path + "'"
                                                      : "'" + spec.path + "' (a link to '" + t.resolved + "')";
    struct stat st {};
    if (::stat(t.resolved.c_str(), &st) == 0) {
      t.exists = true;
      if (S_ISCHR(st.st_mode)) {
        t.device = true;
        if (::access(t.resolved.c_str(), W_OK) != 0)
          throw InputError(spec.what + ": cannot write " + shown + ": " + std::strerror(errno));
      } else if (!S_ISREG(st.st_mode)) {
        throw InputError(spec.what + ": " + shown + " is " + describe(st.st_mode) +
                         "; volcast writes regular files (replaced atomically) and character devices (written in place)");
      }
      t.mode = st.st_mode & 07777;
      t.uid = st.st_uid;
      t.gid = st.st_gid;
    } else if (errno != ENOENT) {
      throw InputError(spec.what + ": cannot write " + shown + ": " + std::strerror(errno));
    }
    if (!t.device) {
      const std::string dir = dir_of(t.resolved);
      struct stat ds {};
      if (::stat(dir.c_str(), &ds) != 0 || !S_ISDIR(ds.st_mode))
        throw InputError(spec.what + ": the directory '" + dir + "' of " + shown + " does not exist");
      if (::access(dir.c_str(), W_OK | X_OK) != 0)
        throw InputError(spec.what + ": cannot write in the directory '" + dir + "' of " + shown + ": " +
                         std::strerror(errno));
    }
    const Identity id = identity_of(t.resolved);
    for (std::size_t i = 0; i < inputs.size(); ++i)
      if (input_ids[i].exists && id == input_ids[i])
        throw InputError(spec.what + ": " + shown + " is the input '" + inputs[i] +
                         "'; write the output to another file");
    for (std::size_t i = 0; i < output_ids.size(); ++i)
      if (id == output_ids[i])
        throw InputError(spec.what + ": " + shown + " is also the output of " + targets_[i].spec.what + " ('" +
                         targets_[i].spec.path + "'); give each output its own file");
    output_ids.push_back(id);
    t.spec = std::move(spec);
    targets_.push_back(std::move(t));
  }
  // Each output's temporary made now, before any rendering or reading: a directory that
  // refuses a new file (TMPDIR's, for a device) fails in milliseconds, not after the work
  try {
    for (Target& t : targets_) t.temp = create_temporary(temporary_dir(t), base_of(t.resolved), t.resolved);
  } catch (const RuntimeError& e) {
    for (Target& t : targets_) remove_temporary(t.temp);
    throw InputError(std::string(e.what()) + (targets_.size() > 1 ? " (no output was written)" : ""));
  }
}

OutputFiles::~OutputFiles() {
  for (Target& t : targets_) remove_temporary(t.temp);
}

// Regular targets: a temporary beside the target, so rename() stays on one filesystem;
// devices: one in the temporary directory, copied into the device at commit
std::string OutputFiles::temporary_dir(const Target& t) {
  const char* tmpdir = std::getenv("TMPDIR");
  return t.device ? (tmpdir && *tmpdir ? tmpdir : "/tmp") : dir_of(t.resolved);
}

void OutputFiles::write(std::size_t index, const std::function<void(const std::string&)>& write) {
  Target& t = targets_.at(index);
  // The temporary made with the checks, or a fresh one when this output is written again
  if (t.written || t.temp.empty()) {
    remove_temporary(t.temp);
    t.temp.clear();
    t.temp = create_temporary(temporary_dir(t), base_of(t.resolved), t.resolved);
  }
  t.written = false;
  const std::string temp = t.temp;
  try {
    // The mode an existing file has, else what a normal create gives; the owner where permitted
    if (t.exists && !t.device) {
      if (::chmod(temp.c_str(), mode_t(t.mode)) != 0)
        throw RuntimeError("cannot write '" + t.resolved + "': cannot set the mode of '" + temp + "': " +
                           std::strerror(errno));
      if (::chown(temp.c_str(), uid_t(t.uid), gid_t(t.gid)) != 0 && errno != EPERM)
        throw RuntimeError("cannot write '" + t.resolved + "': cannot set the owner of '" + temp + "': " +
                           std::strerror(errno));
    } else {
      const mode_t mask = ::umask(0);
      ::umask(mask);
      ::chmod(temp.c_str(), 0666 & ~mask);
    }
    write(temp);
    // Flushed to disk before the rename, so a crash cannot leave an empty file in place
    const int fd = ::open(temp.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd >= 0) {
      ::fsync(fd);
      ::close(fd);
    }
    t.written = true;
  } catch (...) {
    remove_temporary(t.temp);
    t.temp.clear();
    throw;
  }
}

void OutputFiles::commit() {
  for (const Target& t : targets_)
    if (!t.written) throw RuntimeError("cannot write '" + t.spec.path + "': nothing was written for it");
  for (Target& t : targets_)
    if (t.device) {
      copy_into_device(t.temp, t.resolved, t.spec.what);
      remove_temporary(t.temp);
      t.temp.clear();
      t.written = false;
    }
  for (Target& t : targets_)
    if (!t.device) {
      if (std::rename(t.temp.c_str(), t.resolved.c_str()) != 0)
        throw RuntimeError(t.spec.what + ": cannot write '" + t.resolved + "': " + std::strerror(errno));
      forget_temporary(t.temp);
      t.temp.clear();
      t.written = false;
    }
}

void write_output(const std::string& path, const std::string& what,
                  const std::function<void(const std::string& temp_path)>& write,
                  const std::vector<std::string>& inputs) {
  OutputFiles files({{path, what}}, inputs);
  files.write(0, write);
  files.commit();
}

}  // namespace volcast::io
