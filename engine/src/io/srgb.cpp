// The 8-bit sRGB encoding (io/srgb.h): the byte of a linear value found among the byte's steps.
#include "io/srgb.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>

namespace volcast::io {

std::uint8_t srgb8_formula(double linear) {
  const double x = std::clamp(linear, 0.0, 1.0);
  const double s = x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1.0 / 2.4) - 0.055;
  return static_cast<std::uint8_t>(std::lround(s * 255.0));
}

namespace {

// A non-negative double's bits in order (for such doubles the bits order as the values)
std::uint64_t bits_of(double x) {
  std::uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

double double_of(std::uint64_t b) {
  double x;
  std::memcpy(&x, &b, sizeof x);
  return x;
}

// steps[k - 1]: the least double in [0, 1] whose byte is at least k (the formula is monotone
// in its argument), by bisection over the bits between 0 and 1
struct Steps {
  std::array<double, 255> at{};
  Steps() {
    for (int k = 1; k <= 255; ++k) {
      std::uint64_t lo = 0, hi = bits_of(1.0);  // byte(lo) < k <= byte(hi)
      while (hi - lo > 1) {
        const std::uint64_t mid = lo + (hi - lo) / 2;
        (srgb8_formula(double_of(mid)) >= k ? hi : lo) = mid;
      }
      at[std::size_t(k - 1)] = double_of(hi);
    }
  }
};

}  // namespace

std::uint8_t srgb8_of(double linear) {
  static const Steps steps;
  // (NaN: the formula's lround of NaN is not a byte; 0 here, as std::clamp leaves NaN below every step)
  if (!(linear > 0)) return 0;
  return static_cast<std::uint8_t>(std::upper_bound(steps.at.begin(), steps.at.end(), linear) - steps.at.begin());
}

}  // namespace volcast::io
