// The device-portability suite (volcast check) on every OpenCL device under test, and its
// comparison: per-case limits set from PoCL's errors, outliers, depth.
#include <doctest/doctest.h>

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "check/tolerances.h"
#include "support/devices.h"
#include "volcast/check.h"
#include "volcast/devices.h"
#include "volcast/image.h"
#include "volcast/scene.h"

using namespace volcast;

TEST_SUITE("check") {

namespace {

std::vector<int> devices_under_test() {
  std::vector<int> out;
  for (const DeviceInfo& d : test::devices_under_test()) out.push_back(d.index);
  return out;
}

}  // namespace

TEST_CASE("every OpenCL device renders the portability suite within its cases' limits, each within 100x of PoCL's error") {
  const std::vector<int> devices = devices_under_test();
  if (devices.empty()) return;
  const std::string failures = VOLCAST_TEST_OUTPUT_DIR "/device-failures";
  mkdir(VOLCAST_TEST_OUTPUT_DIR, 0755);
  mkdir(failures.c_str(), 0755);
  const std::vector<DeviceReport> reports = check_devices(devices, failures);
  REQUIRE(reports.size() == devices.size());
  for (const DeviceReport& r : reports) {
    INFO("device ", r.device.label());
    // Every case, and on a CPU device every case again with one ray per work-item
    CHECK(r.cases.size() == portability_case_names().size() * (r.device.type == "cpu" ? 2 : 1));
    const bool pocl = is_pocl(r.device);
    for (const CaseResult& c : r.cases) {
      INFO("case ", c.name, ": ", describe(c), c.error.empty() ? "" : ", error: ", c.error, "; images in ", failures);
      CHECK(c.pass);
      if (!pocl || !c.error.empty()) continue;
      // The limits are set from PoCL's errors (engine/src/check/cases.cpp): each within 100x
      // of what it measures here, so a systematic error of 1e-4 fails every case it touches
      CHECK(c.max_abs_limit <= check::kMaxRatio * std::max(c.max_abs, check::kMeasurableMaxAbs));
      CHECK(c.rmse_limit <= check::kMaxRatio * std::max(c.rmse, check::kMeasurableRmse));
      CHECK(c.max_abs_limit <= 2e-4);  // the largest measured is 1.1e-5 (kHeadroom 16)
    }
    MESSAGE(r.verdict());
  }
}

TEST_CASE("the portability limits: measured times the headroom, outliers counted for discrete and surface cases only") {
  const check::Measured m{2e-6, 1e-7};
  const check::Tolerance smooth = check::limits(check::Kind::smooth, m, 1000, false);
  CHECK(smooth.max_abs == doctest::Approx(check::kHeadroom * 2e-6));
  CHECK(smooth.rmse == doctest::Approx(check::kHeadroom * 1e-7));
  CHECK(smooth.outliers == 0);
  CHECK(check::limits(check::Kind::smooth, {0, 0}, 1000, false).max_abs == check::kMaxAbsFloor);
  const check::Tolerance labels = check::limits(check::Kind::discrete, m, 513 * 257, false);
  CHECK(labels.outliers == 1 + 513 * 257 / 16384);
  CHECK(labels.outlier_max_abs == 0.35);
  CHECK(check::limits(check::Kind::surface, m, 48 * 48, false).outliers == 1);
  // The sampler image: PoCL filters in float and is held to its measurement; hardware
  // filtering is allowed its documented 8-bit weights
  CHECK(check::limits(check::Kind::image, m, 1000, false).max_abs == smooth.max_abs);
  CHECK(check::limits(check::Kind::image, m, 1000, true).max_abs == 2e-2);
}

TEST_CASE("the portability comparison: a systematic 1e-4 fails a case, one flipped label pixel is an outlier") {
  Image expected(64, 48);
  for (std::size_t i = 0; i < expected.rgba().size(); ++i) expected.rgba()[i] = float(i % 97) / 97.0f;
  const check::Tolerance labels = check::limits(check::Kind::discrete, {3e-7, 2e-8}, 64 * 48, false);
  Image flipped = expected;
  flipped.rgba()[4 * 700 + 3] += 0.3f;  // one segment's opacity at one pixel
  CaseResult one;
  check::compare_colour(expected, flipped, labels, one);
  CHECK(one.outliers == 1);
  CHECK(one.max_abs == 0);
  CHECK(one.rmse == 0);
  CHECK(one.outlier_max_abs == doctest::Approx(0.3).epsilon(1e-5));
  flipped.rgba()[4 * 900 + 1] += 0.3f;  // a second one: over the count of 1
  CaseResult two;
  check::compare_colour(expected, flipped, labels, two);
  CHECK(two.outliers > two.outlier_limit);
  Image shifted = expected;
  for (float& v : shifted.rgba()) v += 1e-4f;
  CaseResult systematic;
  check::compare_colour(expected, shifted, labels, systematic);
  CHECK(systematic.max_abs > systematic.max_abs_limit);
  CHECK(systematic.rmse > systematic.rmse_limit);
}

TEST_CASE("the portability depth check fails a depth off by half a step and passes one pixel off by a step") {
  Scene s = make_scene(std::make_shared<const Volume>(Volume(DataType::uint8, Grid{{9, 9, 9}, {1, 1, 1}, {0, 0, 0}})),
                       R"({"camera": {"width": 20, "height": 20}, "render": {"step": 0.5}})");
  Image expected(20, 20);
  for (float& z : expected.depth()) z = 7.25f;
  Image actual = expected;
  CaseResult ok;
  check::compare_depth(expected, actual, s, ok);
  CHECK(ok.depth_max_abs == 0);
  CHECK(ok.depth_limit == doctest::Approx(check::kDepthRelative * std::sqrt(3.0) * 8));
  // One pixel a whole step later (a crossing moved by one segment): one of the worst 0.5%
  // (2 of 400), within the one-step cap
  actual.depth(3, 4) += 0.5f;
  CaseResult one;
  check::compare_depth(expected, actual, s, one);
  CHECK(one.depth_max_abs == 0);
  CHECK(one.depth_worst == doctest::Approx(0.5));
  CHECK(one.depth_worst <= one.depth_cap);
  // 1e-4 at every pixel, then half a step (a wrong depth formula): over the limit
  for (float& z : actual.depth()) z = 7.25f + 1e-4f;
  CaseResult small;
  check::compare_depth(expected, actual, s, small);
  CHECK(small.depth_max_abs > small.depth_limit);
  for (float& z : actual.depth()) z = 7.5f;
  CaseResult half;
  check::compare_depth(expected, actual, s, half);
  CHECK(half.depth_max_abs > half.depth_limit);
  CHECK(half.depth_worst <= half.depth_cap);
}

}  // TEST_SUITE
