// Temporary output files, registered before they exist and removed by a SIGINT/SIGTERM
// handler that touches no allocator and takes no lock (temporaries.h).
#include "io/temporaries.h"

#include <dirent.h>
#include <fcntl.h>
#include <limits.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <mutex>

#include "volcast/error.h"

namespace volcast::io {

namespace {

// --- The registry the handler reads ------------------------------------------------------
// A linked list of nodes that are never freed: a node is appended (under g_mutex) only when
// every existing one is in use, and reused once free, so the list grows to the most
// temporaries alive at once (a batch of N frames with PNGs holds 2N) and no slot limit
// applies (there were 32 fixed slots; the rest were left behind on a signal). The handler
// walks the list with atomic loads only, which are async-signal-safe where lock-free, as
// std::atomic of pointers, ints and chars are on every platform volcast builds on. A free
// node's path is rewritten under a sequence count (odd while rewriting) before it is marked
// live again; the handler copies a live node's path and removes the copy only if the count
// did not move meanwhile, so a name torn by another thread's reuse is never removed.
// (A fixed array with a directory sweep for the overflow was the alternative: the sweep
// would need opendir in the handler, which allocates, and could remove another process's
// temporaries of the same pattern.)
struct Node {
  std::atomic<Node*> next{nullptr};
  std::atomic<unsigned> seq{0};
  std::atomic<bool> live{false};
  std::atomic<bool> tree{false};       // a directory, removed with everything in it
  std::size_t capacity = 0;            // chars in path, the NUL included
  std::atomic<char>* path = nullptr;   // read by the handler
  std::string name;                    // the same path, for lookups under g_mutex
};
static_assert(std::atomic<Node*>::is_always_lock_free && std::atomic<unsigned>::is_always_lock_free &&
                  std::atomic<bool>::is_always_lock_free && std::atomic<char>::is_always_lock_free,
              "the signal handler reads the registry through lock-free atomics only");

std::atomic<Node*> g_head{nullptr};
std::mutex g_mutex;
std::size_t g_live = 0;

// --- The handlers --------------------------------------------------------------------------
constexpr int kSignals[2] = {SIGINT, SIGTERM};
struct SignalState {
  bool ours = false;             // volcast's handler is installed
  struct sigaction previous {};  // what it replaced: the default action or the runtime's handler
  bool has_runtime = false;
  struct sigaction runtime {};   // the handler an OpenCL runtime installed (RuntimeSignalScope)
};
SignalState g_state[2];
volatile sig_atomic_t g_fired[2] = {0, 0};

void* handler_of(const struct sigaction& a) {
  return (a.sa_flags & SA_SIGINFO) ? reinterpret_cast<void*>(a.sa_sigaction) : reinterpret_cast<void*>(a.sa_handler);
}
bool same_handler(const struct sigaction& a, const struct sigaction& b) {
  return handler_of(a) == handler_of(b) && (a.sa_flags & SA_SIGINFO) == (b.sa_flags & SA_SIGINFO);
}
bool is_default(const struct sigaction& a) { return !(a.sa_flags & SA_SIGINFO) && a.sa_handler == SIG_DFL; }
bool is_ignored(const struct sigaction& a) { return !(a.sa_flags & SA_SIGINFO) && a.sa_handler == SIG_IGN; }

// Everything in the directory `fd` removed, to a depth of 8 directories; async-signal-safe
// (getdents64, openat, unlinkat and close through stack buffers; the listing is read again
// from the start after each removal pass, as removals move the directory's entries)
void remove_tree_at(int fd, int depth) {
  char buf[2048];
  for (int pass = 0; pass < 1 << 20; ++pass) {
    ::lseek(fd, 0, SEEK_SET);
    const long n = ::syscall(SYS_getdents64, fd, buf, sizeof buf);
    if (n <= 0) return;
    bool removed = false;
    for (long at = 0; at < n;) {
      const auto* d = reinterpret_cast<const struct dirent64*>(buf + at);
      at += d->d_reclen;
      const char* name = d->d_name;
      if (name[0] == '.' && (name[1] == '\0' || (name[1] == '.' && name[2] == '\0'))) continue;
      if (::unlinkat(fd, name, 0) == 0) {
        removed = true;
        continue;
      }
      if (depth >= 8) continue;
      const int sub = ::openat(fd, name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
      if (sub < 0) continue;
      remove_tree_at(sub, depth + 1);
      ::close(sub);
      if (::unlinkat(fd, name, AT_REMOVEDIR) == 0) removed = true;
    }
    if (!removed) return;
  }
}

void remove_tree(const char* path) {
  const int fd = ::open(path, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) return;
  remove_tree_at(fd, 0);
  ::close(fd);
  ::rmdir(path);
}

// Every registered temporary unlinked; async-signal-safe (atomics, a stack buffer, unlink,
// remove_tree)
void unlink_registered() {
  for (Node* n = g_head.load(std::memory_order_acquire); n; n = n->next.load(std::memory_order_acquire)) {
    const unsigned before = n->seq.load(std::memory_order_acquire);
    if ((before & 1) || !n->live.load(std::memory_order_acquire)) continue;
    char copy[PATH_MAX];
    std::size_t i = 0;
    for (; i + 1 < sizeof copy && i < n->capacity; ++i)
      if ((copy[i] = n->path[i].load(std::memory_order_relaxed)) == '\0') break;
    copy[i] = '\0';
    std::atomic_thread_fence(std::memory_order_acquire);
    if (n->seq.load(std::memory_order_relaxed) != before) continue;
    if (n->tree.load(std::memory_order_relaxed)) remove_tree(copy);
    else ::unlink(copy);
  }
}

extern "C" void remove_temporaries_and_reraise(int sig) {
  const int saved_errno = errno;
  unlink_registered();
  // Then the runtime's handler (once: it may put this one back and raise again), else the
  // default action. The signal is blocked while this handler runs, so the raise is
  // delivered to that action when it returns
  const int s = sig == SIGINT ? 0 : 1;
  struct sigaction next {};
  if (!g_fired[s] && !is_default(g_state[s].previous)) {
    next = g_state[s].previous;
  } else {
    next.sa_handler = SIG_DFL;
    sigemptyset(&next.sa_mask);
  }
  g_fired[s] = 1;
  ::sigaction(sig, &next, nullptr);
  ::raise(sig);
  errno = saved_errno;
}

bool is_ours(const struct sigaction& a) {
  return !(a.sa_flags & SA_SIGINFO) && a.sa_handler == remove_temporaries_and_reraise;
}

// (under g_mutex, while temporaries exist) volcast's handler over the default action or the
// runtime's handler; any other (a host's) stays
void install(int s) {
  struct sigaction current {};
  ::sigaction(kSignals[s], nullptr, &current);
  if (is_ours(current)) return;
  const bool runtime = g_state[s].has_runtime && same_handler(current, g_state[s].runtime);
  if (!is_default(current) && !runtime) return;
  g_state[s].previous = current;
  struct sigaction act {};
  act.sa_handler = remove_temporaries_and_reraise;
  sigemptyset(&act.sa_mask);
  ::sigaction(kSignals[s], &act, nullptr);
  g_state[s].ours = true;
}

// (under g_mutex, when the last temporary goes) what volcast's handler replaced, if it is
// still the one installed
void uninstall(int s) {
  if (!g_state[s].ours) return;
  struct sigaction current {};
  ::sigaction(kSignals[s], nullptr, &current);
  if (is_ours(current)) ::sigaction(kSignals[s], &g_state[s].previous, nullptr);
  g_state[s].ours = false;
}

void register_path(const std::string& path, bool tree = false) {
  std::lock_guard<std::mutex> lock(g_mutex);
  Node* node = nullptr;
  for (Node* n = g_head.load(std::memory_order_acquire); n && !node; n = n->next.load(std::memory_order_acquire))
    if (!n->live.load(std::memory_order_relaxed) && n->capacity > path.size()) node = n;
  const bool fresh = !node;
  if (fresh) {
    node = new Node;  // never freed: the handler may be reading any node
    node->capacity = std::max<std::size_t>(path.size() + 1, 256);
    node->path = new std::atomic<char>[node->capacity];
  }
  // The path written while the node is not live, the sequence count odd
  node->seq.fetch_add(1, std::memory_order_acq_rel);
  for (std::size_t i = 0; i <= path.size(); ++i) node->path[i].store(path.c_str()[i], std::memory_order_relaxed);
  node->name = path;
  node->tree.store(tree, std::memory_order_relaxed);
  node->seq.fetch_add(1, std::memory_order_release);
  node->live.store(true, std::memory_order_release);
  if (fresh) {  // (published complete: the handler sees it whole or not at all)
    node->next.store(g_head.load(std::memory_order_relaxed), std::memory_order_relaxed);
    g_head.store(node, std::memory_order_release);
  }
  if (g_live++ == 0)
    for (int s = 0; s < 2; ++s) install(s);
}

// Drops the registration of `path`, unlinking it first when `unlink_it`
void release(const std::string& path, bool unlink_it) {
  if (path.empty()) return;
  std::lock_guard<std::mutex> lock(g_mutex);
  for (Node* n = g_head.load(std::memory_order_acquire); n; n = n->next.load(std::memory_order_acquire))
    if (n->live.load(std::memory_order_relaxed) && n->name == path) {
      if (unlink_it && n->tree.load(std::memory_order_relaxed)) {
        std::error_code ec;
        std::filesystem::remove_all(path, ec);
      } else if (unlink_it) {
        ::unlink(path.c_str());
      }
      n->live.store(false, std::memory_order_release);
      if (--g_live == 0)
        for (int s = 0; s < 2; ++s) uninstall(s);
      return;
    }
}

// Six characters of [A-Za-z0-9] from the process, a counter and the clock, as mkstemp's XXXXXX
std::string random_suffix() {
  static std::atomic<std::uint64_t> counter{0};
  struct timespec ts {};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  std::uint64_t x = (std::uint64_t(::getpid()) << 40) ^ (counter.fetch_add(1) << 20) ^ std::uint64_t(ts.tv_nsec) ^
                    (std::uint64_t(ts.tv_sec) << 30);
  // splitmix64's finaliser spreads every input bit over the output
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  x ^= x >> 31;
  static const char kChars[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789";
  std::string s(6, 'X');
  for (char& c : s) {
    c = kChars[x % 62];
    x /= 62;
  }
  return s;
}

}  // namespace

std::string create_temporary(const std::string& dir, const std::string& base, const std::string& target) {
  int error = EEXIST;
  for (int attempt = 0; attempt < 100 && error == EEXIST; ++attempt) {
    const std::string path = dir + "/." + base + ".tmp." + random_suffix();
    if (path.size() >= PATH_MAX) {
      error = ENAMETOOLONG;
      break;
    }
    // Registered first, so that a signal arriving once the file exists always removes it
    register_path(path);
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
    if (fd >= 0) {
      ::close(fd);
      return path;
    }
    error = errno;
    release(path, false);  // (the name is another file's, or none was made)
  }
  throw RuntimeError("cannot write '" + target + "': cannot create a temporary file in '" + dir +
                     "': " + std::strerror(error));
}

std::string create_temporary_directory(const std::string& dir, const std::string& base, const std::string& target) {
  int error = EEXIST;
  for (int attempt = 0; attempt < 100 && error == EEXIST; ++attempt) {
    const std::string path = dir + "/." + base + ".tmp." + random_suffix();
    if (path.size() >= PATH_MAX) {
      error = ENAMETOOLONG;
      break;
    }
    register_path(path, true);
    if (::mkdir(path.c_str(), 0777) == 0) return path;
    error = errno;
    release(path, false);
  }
  throw RuntimeError("cannot write '" + target + "': cannot create a temporary directory in '" + dir +
                     "': " + std::strerror(error));
}

void remove_temporary(const std::string& path) { release(path, true); }

void forget_temporary(const std::string& path) { release(path, false); }

std::size_t registered_temporaries() {
  std::lock_guard<std::mutex> lock(g_mutex);
  return g_live;
}

RuntimeSignalScope::RuntimeSignalScope() {
  for (int s = 0; s < 2; ++s) ::sigaction(kSignals[s], nullptr, &before_[s]);
}

RuntimeSignalScope::~RuntimeSignalScope() {
  std::lock_guard<std::mutex> lock(g_mutex);
  for (int s = 0; s < 2; ++s) {
    struct sigaction now {};
    ::sigaction(kSignals[s], nullptr, &now);
    // A handler that appeared over the default action or volcast's: the runtime's
    if (same_handler(now, before_[s]) || is_ours(now) || is_default(now) || is_ignored(now)) continue;
    if (!is_default(before_[s]) && !is_ours(before_[s])) continue;  // (over a host's handler: the host's rules)
    g_state[s].has_runtime = true;
    g_state[s].runtime = now;
    if (g_live > 0) install(s);
  }
}

}  // namespace volcast::io
