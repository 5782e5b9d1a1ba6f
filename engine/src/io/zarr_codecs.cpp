// Zarr chunk codecs (zarr.h): zlib and gzip (zlib, through io::inflate), zstd (libzstd) and
// Blosc (libblosc, which reads every internal compressor it was built with: blosclz, lz4,
// zlib, zstd). Each decode checks the size the chunk must have.
#include <blosc.h>
#include <zlib.h>
#include <zstd.h>

#include <limits>

#include "io/zarr.h"
#include "volcast/error.h"

namespace volcast::io {

const char* codec_name(ZarrCodec c) {
  switch (c) {
    case ZarrCodec::zlib: return "zlib";
    case ZarrCodec::gzip: return "gzip";
    case ZarrCodec::zstd: return "zstd";
    case ZarrCodec::blosc: return "blosc";
  }
  return "?";
}

namespace {

std::vector<std::uint8_t> zstd_decode(const std::vector<std::uint8_t>& in, std::uint64_t expected, const std::string& what) {
  const unsigned long long declared = ZSTD_getFrameContentSize(in.data(), in.size());
  if (declared == ZSTD_CONTENTSIZE_ERROR) throw InputError(what + ": not zstd data (no zstd frame header)");
  if (declared != ZSTD_CONTENTSIZE_UNKNOWN && declared != expected)
    throw InputError(what + ": the zstd frame holds " + std::to_string(declared) + " bytes, the chunk needs " +
                     std::to_string(expected));
  std::vector<std::uint8_t> out(std::size_t(expected) + 1);  // (one more: a longer stream shows as longer)
  const std::size_t n = ZSTD_decompress(out.data(), out.size(), in.data(), in.size());
  if (ZSTD_isError(n)) {
    const std::string why = ZSTD_getErrorName(n);
    throw InputError(what + ": corrupt zstd data (zstd: " + why + ")");
  }
  if (n != expected)
    throw InputError(what + ": the zstd data decode to " + std::to_string(n) + " bytes, the chunk needs " +
                     std::to_string(expected));
  out.resize(n);
  return out;
}

std::vector<std::uint8_t> blosc_decode(const std::vector<std::uint8_t>& in, std::uint64_t expected, const std::string& what) {
  std::size_t nbytes = 0;
  if (in.size() < BLOSC_MIN_HEADER_LENGTH || blosc_cbuffer_validate(in.data(), in.size(), &nbytes) != 0)
    throw InputError(what + ": not Blosc data (a bad or truncated Blosc header)");
  if (nbytes != expected)
    throw InputError(what + ": the Blosc data hold " + std::to_string(nbytes) + " bytes, the chunk needs " +
                     std::to_string(expected));
  std::vector<std::uint8_t> out(nbytes);
  const int n = blosc_decompress_ctx(in.data(), out.data(), out.size(), 1);
  if (n < 0 || std::size_t(n) != nbytes)
    throw InputError(what + ": corrupt Blosc data (blosc error " + std::to_string(n) +
                     "; its internal compressor may be one this libblosc was built without)");
  return out;
}

}  // namespace

std::vector<std::uint8_t> decode_chunk(std::vector<std::uint8_t> bytes, const std::vector<ZarrCodec>& codecs,
                                       std::uint64_t expected, const std::string& what) {
  check_fits_in_memory(expected, what);
  for (std::size_t i = codecs.size(); i-- > 0;) {
    // Only the last decoded stage must be the chunk's size; an inner stage's size is unknown
    // (none of these codecs change the size of what they hold, so one stage is the usual)
    const bool last = i == 0;
    const std::string stage = what + " (" + codec_name(codecs[i]) + ")";
    switch (codecs[i]) {
      case ZarrCodec::zlib: case ZarrCodec::gzip:
        if (last) {
          bytes = inflate(bytes.data(), bytes.size(), expected, stage);
        } else {
          Inflater z(bytes.data(), bytes.size(), stage, codec_name(codecs[i]), false);
          std::vector<std::uint8_t> out;
          z.read_to(out, std::numeric_limits<std::uint32_t>::max());
          bytes = std::move(out);
        }
        break;
      case ZarrCodec::zstd: {
        const unsigned long long n = ZSTD_getFrameContentSize(bytes.data(), bytes.size());
        bytes = zstd_decode(bytes, last || n >= ZSTD_CONTENTSIZE_ERROR ? expected : n, stage);
        break;
      }
      case ZarrCodec::blosc: {
        std::size_t n = expected;
        if (!last && bytes.size() >= BLOSC_MIN_HEADER_LENGTH) blosc_cbuffer_validate(bytes.data(), bytes.size(), &n);
        bytes = blosc_decode(bytes, n, stage);
        break;
      }
    }
  }
  if (bytes.size() != expected)
    throw InputError(what + ": holds " + std::to_string(bytes.size()) + " bytes, a chunk of this array holds " +
                     std::to_string(expected) + " (its chunk shape times the dtype's size)");
  return bytes;
}

std::vector<std::uint8_t> zlib_compress(const std::vector<std::uint8_t>& data, int level, const std::string& what) {
  uLongf size = compressBound(uLong(data.size()));
  std::vector<std::uint8_t> out(size);
  if (compress2(out.data(), &size, data.data(), uLong(data.size()), level) != Z_OK)
    throw RuntimeError(what + ": zlib could not compress a chunk");
  out.resize(size);
  return out;
}

}  // namespace volcast::io
