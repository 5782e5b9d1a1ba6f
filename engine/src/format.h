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

}  // namespace volcast
