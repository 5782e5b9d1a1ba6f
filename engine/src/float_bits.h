// Non-finite floats found by their bits (the reads' and the volume's checks): a float32 whose
// exponent bits are all ones is NaN or an infinity. The count runs in vector lanes, so the
// common case (none) costs a pass at memory speed before any slower look at the values.
#pragma once

#include <cstdint>
#include <cstring>

namespace volcast {

// The non-finite values among `count` float32s in host byte order at `data` (any alignment)
inline std::uint64_t non_finite_floats(const void* data, std::uint64_t count) {
  const auto* bytes = static_cast<const unsigned char*>(data);
  std::uint64_t n = 0;
  for (std::uint64_t i = 0; i < count; ++i) {
    std::uint32_t bits;
    std::memcpy(&bits, bytes + 4 * i, 4);
    n += (bits & 0x7f800000u) == 0x7f800000u;
  }
  return n;
}

}  // namespace volcast
