// Program binaries kept on disk between processes (program_store.h).
#include "opencl/program_store.h"

#include <dirent.h>
#include <fcntl.h>
#include <sys/stat.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <algorithm>
#include <iterator>
#include <utility>
#include <vector>

#include "io/temporaries.h"
#include "volcast/error.h"

namespace volcast::ocl {

namespace {

constexpr char kMagic[] = "volcast program binary 1\n";

// FNV-1a over the bytes, from a given basis (two bases give two independent 64-bit halves)
std::uint64_t fnv1a(const std::string& text, std::uint64_t h) {
  for (const unsigned char c : text) {
    h ^= c;
    h *= 0x100000001b3ull;
  }
  return h;
}

std::string bytes_of(std::uint64_t v) {
  std::string s(8, '\0');
  for (int i = 0; i < 8; ++i) s[std::size_t(i)] = char((v >> (8 * i)) & 0xff);
  return s;
}

// mkdir -p; true when the directory exists afterwards
bool make_directories(const std::string& dir) {
  for (std::size_t at = 1; at <= dir.size(); ++at)
    if (at == dir.size() || dir[at] == '/') {
      const std::string part = dir.substr(0, at);
      if (::mkdir(part.c_str(), 0700) != 0 && errno != EEXIST) return false;
    }
  struct stat st {};
  return ::stat(dir.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

// Removes the least recently used files (by modification time, which a load renews) while
// the directory holds more than kStoreFiles programs
void trim(const std::string& dir) {
  DIR* d = ::opendir(dir.c_str());
  if (!d) return;
  std::vector<std::pair<std::int64_t, std::string>> files;  // (mtime ns, path)
  while (const dirent* e = ::readdir(d)) {
    const std::string name = e->d_name;
    if (name.size() != 32 || name.find_first_not_of("0123456789abcdef") != std::string::npos) continue;
    struct stat st {};
    const std::string path = dir + "/" + name;
    if (::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode))
      files.emplace_back(std::int64_t(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec, path);
  }
  ::closedir(d);
  if (files.size() <= kStoreFiles) return;
  std::sort(files.begin(), files.end());
  for (std::size_t i = 0; i < files.size() - kStoreFiles; ++i) ::unlink(files[i].second.c_str());
}

}  // namespace

ProgramKey program_key(const std::string& identity, const std::string& options, const std::string& source) {
  // Each part with its length, so that no two keys' texts run together alike
  const std::string text = std::to_string(identity.size()) + ":" + identity + std::to_string(options.size()) + ":" +
                           options + std::to_string(source.size()) + ":" + source;
  const std::uint64_t a = fnv1a(text, 0xcbf29ce484222325ull), b = fnv1a(text, 0x84222325cbf29ce4ull);
  char name[33];
  std::snprintf(name, sizeof name, "%016llx%016llx", static_cast<unsigned long long>(a), static_cast<unsigned long long>(b));
  return {name, bytes_of(a) + bytes_of(b)};
}

std::string program_store_dir() {
  if (const char* dir = std::getenv("VOLCAST_CACHE_DIR")) {
    if (std::strcmp(dir, "off") == 0 || !*dir) return "";
    return std::string(dir) + "/programs";
  }
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg == '/') return std::string(xdg) + "/volcast/programs";
  if (const char* home = std::getenv("HOME"); home && *home == '/') return std::string(home) + "/.cache/volcast/programs";
  return "";
}

std::optional<std::vector<unsigned char>> load_program_binary(const std::string& dir, const ProgramKey& key) {
  if (dir.empty()) return std::nullopt;
  std::ifstream in(dir + "/" + key.name, std::ios::binary);
  if (!in) return std::nullopt;
  const std::vector<unsigned char> all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // magic, the key's 16 bytes, the binary's size (8 bytes, little-endian), the binary
  const std::size_t head = sizeof kMagic - 1 + 16 + 8;
  if (all.size() < head || std::memcmp(all.data(), kMagic, sizeof kMagic - 1) != 0 ||
      std::memcmp(all.data() + sizeof kMagic - 1, key.hash.data(), 16) != 0)
    return std::nullopt;
  std::uint64_t size = 0;
  for (int i = 0; i < 8; ++i) size |= std::uint64_t(all[sizeof kMagic - 1 + 16 + std::size_t(i)]) << (8 * i);
  if (size == 0 || size != all.size() - head) return std::nullopt;
  ::utimensat(AT_FDCWD, (dir + "/" + key.name).c_str(), nullptr, 0);  // (recently used: trim keeps it)
  return std::vector<unsigned char>(all.begin() + std::ptrdiff_t(head), all.end());
}

bool store_program_binary(const std::string& dir, const ProgramKey& key, const std::vector<unsigned char>& binary) {
  if (dir.empty() || binary.empty() || !make_directories(dir)) return false;
  const std::string target = dir + "/" + key.name;
  std::string temporary;
  try {
    temporary = io::create_temporary(dir, key.name, target);
  } catch (const RuntimeError&) {
    return false;
  }
  bool ok = false;
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    out.write(kMagic, sizeof kMagic - 1);
    out.write(key.hash.data(), 16);
    out.write(bytes_of(binary.size()).data(), 8);
    out.write(reinterpret_cast<const char*>(binary.data()), std::streamsize(binary.size()));
    out.flush();
    ok = bool(out);
  }
  if (ok && std::rename(temporary.c_str(), target.c_str()) == 0) {
    io::forget_temporary(temporary);
    trim(dir);
    return true;
  }
  io::remove_temporary(temporary);
  return false;
}

}  // namespace volcast::ocl
