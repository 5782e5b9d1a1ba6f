// The memory budget every allocation of a declared size is checked against
// (check_fits_in_memory): the least of the machine's available memory, the room under the
// process's memory cgroup and under its address-space and data limits, and
// VOLCAST_MAX_MEMORY_BYTES.
#include "memory_budget.h"

#include <sys/resource.h>
#include <unistd.h>

#include <cctype>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "volcast/error.h"
#include "volcast/volume.h"

namespace volcast {

namespace {

// A number in a one-line file such as a cgroup's memory.max; 0 for "max", a missing file or
// a limit so large it means none
std::uint64_t read_limit_file(const std::string& path) {
  std::ifstream in(path);
  std::string word;
  if (!(in >> word) || word.empty() || !std::isdigit(static_cast<unsigned char>(word[0]))) return 0;
  const unsigned long long v = std::strtoull(word.c_str(), nullptr, 10);
  return v >= (1ULL << 60) ? 0 : v;
}

}  // namespace

std::uint64_t cgroup_room(const std::string& root) {
  std::ifstream groups(root + "/proc/self/cgroup");
  std::string line, v2_path, v1_path;
  while (std::getline(groups, line)) {
    const std::size_t a = line.find(':'), b = line.find(':', a + 1);
    if (a == std::string::npos || b == std::string::npos) continue;
    const std::string controllers = line.substr(a + 1, b - a - 1), path = line.substr(b + 1);
    if (line.compare(0, a, "0") == 0 && controllers.empty()) v2_path = path;
    if (controllers.find("memory") != std::string::npos) v1_path = path;
  }
  auto room = [](const std::string& limit_file, const std::string& usage_file) -> std::uint64_t {
    const std::uint64_t limit = read_limit_file(limit_file);
    if (limit == 0) return 0;
    const std::uint64_t used = read_limit_file(usage_file);
    return limit > used ? limit - used : 1;  // (1: none left, not "unlimited")
  };
  // The cgroup's own directory, else the mount's root (a container sees its cgroup there)
  const std::string fs = root + "/sys/fs/cgroup";
  for (const std::string& dir : {fs + v2_path, fs})
    if (const std::uint64_t r = room(dir + "/memory.max", dir + "/memory.current")) return r;
  for (const std::string& dir : {fs + "/memory" + v1_path, fs + "/memory"})
    if (const std::uint64_t r = room(dir + "/memory.limit_in_bytes", dir + "/memory.usage_in_bytes")) return r;
  return 0;
}

namespace {

// A field of /proc/self/status in bytes ("VmSize:", "VmData:"); 0 when unknown
std::uint64_t status_bytes(const std::string& key) {
  std::ifstream status("/proc/self/status");
  std::string k;
  std::uint64_t kib = 0;
  std::string rest;
  while (status >> k) {
    if (k == key && status >> kib) return kib * 1024;
    std::getline(status, rest);
  }
  return 0;
}

// The room left under a resource limit (RLIMIT_AS against VmSize, RLIMIT_DATA against VmData)
std::uint64_t rlimit_room(int resource, const std::string& used_key) {
  struct rlimit rl {};
  if (getrlimit(resource, &rl) != 0 || rl.rlim_cur == RLIM_INFINITY) return 0;
  const std::uint64_t used = status_bytes(used_key);
  return rl.rlim_cur > used ? std::uint64_t(rl.rlim_cur) - used : 1;
}

// MemAvailable from /proc/meminfo (else physical pages), lowered by the cgroup's room and
// the address-space and data limits; 0 when unknown. `limit` names the smallest.
std::uint64_t available_memory_bytes(std::string* limit) {
  std::uint64_t available = 0;
  {
    std::ifstream meminfo("/proc/meminfo");
    std::string key, unit;
    std::uint64_t kib = 0;
    while (meminfo >> key >> kib >> unit)
      if (key == "MemAvailable:") {
        available = kib * 1024;
        break;
      }
  }
  if (available == 0) {
    const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
    available = (pages > 0 && page > 0) ? std::uint64_t(pages) * std::uint64_t(page) : 0;
  }
  *limit = "of memory are available";
  auto lower = [&](std::uint64_t room, const char* why) {
    if (room != 0 && (available == 0 || room < available)) {
      available = room;
      *limit = why;
    }
  };
  lower(cgroup_room(""), "are left under this process's memory cgroup limit");
  lower(rlimit_room(RLIMIT_AS, "VmSize:"), "of address space are left under the address-space limit (ulimit -v)");
  lower(rlimit_room(RLIMIT_DATA, "VmData:"), "are left under the data-segment limit (ulimit -d)");
  return available;
}

std::string human_bytes(std::uint64_t bytes) {
  std::ostringstream out;
  out.precision(3);
  const double gib = double(bytes) / (1024.0 * 1024.0 * 1024.0);
  if (gib >= 1.0) out << gib << " GiB";
  else out << double(bytes) / (1024.0 * 1024.0) << " MiB";
  return out.str();
}

}  // namespace

std::uint64_t memory_budget(std::string* why) {
  std::string limit;
  std::uint64_t available = available_memory_bytes(&limit);
  // A budget below the machine's (the fuzz targets set one): VOLCAST_MAX_MEMORY_BYTES
  if (const char* cap = std::getenv("VOLCAST_MAX_MEMORY_BYTES")) {
    char* end = nullptr;
    const unsigned long long v = std::strtoull(cap, &end, 10);
    if (end != cap && *end == '\0' && v > 0 && (available == 0 || v < available)) {
      available = v;
      limit = "are allowed by VOLCAST_MAX_MEMORY_BYTES";
    }
  }
  if (why) *why = limit;
  return available;
}

void check_fits_in_memory(std::uint64_t bytes, const std::string& what) {
  std::string limit;
  const std::uint64_t available = memory_budget(&limit);
  if (available != 0 && bytes > available)
    throw InputError(what + ": needs " + std::to_string(bytes) + " bytes (" + human_bytes(bytes) + ") but only " +
                     std::to_string(available) + " bytes (" + human_bytes(available) + ") " + limit);
}


}  // namespace volcast
