// Every tolerance the tests use, beside the reason for it.
#pragma once

namespace volcast::test {

// Closed forms against the double oracle: rounding over a few hundred segments leaves
// errors near 1e-13; the contract (issue 2) asks for 1e-6.
constexpr double kDoubleClosedForm = 1e-6;
// The same in float: each segment's alpha and the product T *= 1 - alpha round at about
// 6e-8, a chord of up to ~60 segments and the float camera frame add up to a few 1e-6.
constexpr double kFloatClosedForm = 1e-5;
// Arithmetic that the model makes exact up to rounding (interpolation of linear fields,
// midpoint integration of linear extinction) in double.
constexpr double kDoubleExact = 1e-12;
constexpr double kFloatExact = 2e-5;

}  // namespace volcast::test
