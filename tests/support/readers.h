// What the reader tests share: the InputError a reader gives a file, and gzip and zlib
// streams made with zlib itself.
#pragma once

#include <doctest/doctest.h>
#include <zlib.h>

#include <string>
#include <vector>

#include "volcast/error.h"

namespace volcast::test {

// The InputError message of reading `path` with `read` (an io::read_* function), or "no error"
template <class Read>
std::string error_of(Read read, const std::string& path) {
  try {
    std::vector<std::string> warnings;
    read(path, &warnings);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

// A real gzip stream (zlib's deflate with a gzip wrapper), at `level`
inline std::string gzip(const std::string& in, int level = 9) {
  z_stream z{};
  REQUIRE(deflateInit2(&z, level, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) == Z_OK);
  std::string out(deflateBound(&z, uLong(in.size())) + 64, '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data()));
  z.avail_in = uInt(in.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = uInt(out.size());
  REQUIRE(deflate(&z, Z_FINISH) == Z_STREAM_END);
  out.resize(z.total_out);
  deflateEnd(&z);
  return out;
}

// A zlib stream (compress2)
inline std::string zlib_compress(const std::string& raw) {
  uLongf size = compressBound(uLong(raw.size()));
  std::string out(size, '\0');
  REQUIRE(compress2(reinterpret_cast<Bytef*>(out.data()), &size, reinterpret_cast<const Bytef*>(raw.data()),
                    uLong(raw.size()), 9) == Z_OK);
  out.resize(size);
  return out;
}

}  // namespace volcast::test
