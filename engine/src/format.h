// Numbers in error messages: shortest round-trippable form ("1e-09", "0.3"), never the
// fixed six decimals of std::to_string that print tiny values as "0.000000".
#pragma once

#include <cstdio>
#include <string>

namespace volcast {

inline std::string num(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.9g", v);
  return buffer;
}

// "(x, y, z)" and "nx x ny x nz" in messages
template <class V>
std::string vec_text(const V& v) {
  return "(" + num(v.x) + ", " + num(v.y) + ", " + num(v.z) + ")";
}
template <class D>
std::string dims_text(const D& d) {
  return std::to_string(d[0]) + " x " + std::to_string(d[1]) + " x " + std::to_string(d[2]);
}

}  // namespace volcast
