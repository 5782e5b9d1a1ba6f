// The parts of the memory budget (memory_budget.cpp) that tests reach directly.
#pragma once

#include <cstdint>
#include <string>

namespace volcast {

// The room left under this process's memory cgroup, read below `root` ("" for the real
// /proc and /sys): cgroup v2's memory.max - memory.current, else v1's
// memory.limit_in_bytes - memory.usage_in_bytes, in the process's own cgroup directory
// (from /proc/self/cgroup) or at the mount's root (where a container sees its own); 0 when
// there is no limit ("max", or beyond 2^60), 1 when none is left.
std::uint64_t cgroup_room(const std::string& root);

// The memory budget check_fits_in_memory holds every allocation of a declared size to: the
// least of the machine's available memory, the cgroup's room, the address-space and data
// limits and VOLCAST_MAX_MEMORY_BYTES; 0 when unknown. `why` (when given) names the smallest
// as the error's words do ("are allowed by VOLCAST_MAX_MEMORY_BYTES").
std::uint64_t memory_budget(std::string* why = nullptr);

}  // namespace volcast
