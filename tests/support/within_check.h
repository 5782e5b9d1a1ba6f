// An image held to the limits `volcast check` gives a case (colour, outliers and depth), for
// the tests that compare a kernel driver with the oracle beside the portability suite.
#pragma once

#include <doctest/doctest.h>

#include "check/cases.h"
#include "check/tolerances.h"
#include "volcast/check.h"
#include "volcast/image.h"
#include "volcast/scene.h"

namespace volcast::test {

// `actual` against `expected` within t: every limit of check's case result
inline void check_within(const Image& expected, const Image& actual, const Scene& s, const check::Tolerance& t) {
  CaseResult r;
  r.max_abs_limit = t.max_abs, r.rmse_limit = t.rmse, r.outlier_limit = t.outliers, r.outlier_cap = t.outlier_max_abs;
  check::compare_colour(expected, actual, t, r);
  check::compare_depth(expected, actual, s, r);
  INFO(describe(r));
  CHECK(r.max_abs <= r.max_abs_limit);
  CHECK(r.rmse <= r.rmse_limit);
  CHECK(r.outliers <= r.outlier_limit);
  CHECK(r.outlier_max_abs <= r.outlier_cap);
  CHECK(r.depth_max_abs <= r.depth_limit);
  CHECK(r.depth_worst <= r.depth_cap);
  CHECK(r.depth_mismatch <= check::kDepthOutliers);
}

}  // namespace volcast::test
