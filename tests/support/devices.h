// The device policy of every test: the OpenCL devices a case runs on. VOLCAST_TEST_DEVICE
// (an index or name) picks one; with VOLCAST_REQUIRE_DEVICE=1 or CI=true (both set by
// .ci/run, which installs PoCL) a case that needs a device fails when there is none, so no device-dependent case
// can pass without running on a device; otherwise it says it skipped.
#pragma once

#include <doctest/doctest.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "volcast/devices.h"

namespace volcast::test {

inline bool device_required() {
  const char* require = std::getenv("VOLCAST_REQUIRE_DEVICE");
  const char* ci = std::getenv("CI");
  return (require && std::string(require) == "1") || (ci && std::string(ci) == "true");
}

// A case whose input (a Debian package's files) is not installed: a failure where the suite
// must run whole (VOLCAST_REQUIRE_DEVICE=1 or CI=true: .ci/setup installs every package the
// tests read), otherwise a message saying what was skipped
inline void missing(const std::string& what) {
  if (device_required()) FAIL_CHECK("not installed, and CI=true: " << what << " (.ci/setup installs it)");
  else MESSAGE("skipped: " << what);
}

// The devices under test; empty (with a message, or a failure when required) when none
inline std::vector<DeviceInfo> devices_under_test() {
  std::vector<DeviceInfo> out;
  const char* only = std::getenv("VOLCAST_TEST_DEVICE");
  if (only && *only) {
    out.push_back(select_device(only));
    return out;
  }
  out = list_devices();
  if (out.empty()) {
    if (device_required()) FAIL_CHECK("VOLCAST_REQUIRE_DEVICE=1 but no OpenCL device was found");
    else MESSAGE("no OpenCL device found: the device part of this case is skipped");
  }
  return out;
}

}  // namespace volcast::test
