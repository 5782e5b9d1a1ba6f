// VOLCAST_MAX_MEMORY_BYTES (memory_budget.h) set for a scope, then as it was: a volume file
// beyond it streams (docs/model.md section 15.1).
#pragma once

#include <cstdlib>
#include <optional>
#include <string>

namespace volcast::test {

class MemoryCap {
 public:
  explicit MemoryCap(const char* bytes) {
    if (const char* was = std::getenv("VOLCAST_MAX_MEMORY_BYTES")) before_ = was;
    ::setenv("VOLCAST_MAX_MEMORY_BYTES", bytes, 1);
  }
  ~MemoryCap() {
    if (before_) ::setenv("VOLCAST_MAX_MEMORY_BYTES", before_->c_str(), 1);
    else ::unsetenv("VOLCAST_MAX_MEMORY_BYTES");
  }
  MemoryCap(const MemoryCap&) = delete;
  MemoryCap& operator=(const MemoryCap&) = delete;

 private:
  std::optional<std::string> before_;
};

}  // namespace volcast::test
