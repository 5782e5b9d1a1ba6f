// Hand-written OME-Zarr stores for tests/test_zarr.cpp: the metadata written as JSON text
// and every chunk encoded here (raw, zlib, gzip, zstd, Blosc through the libraries
// themselves), so the reader is held to stores it did not write.
#pragma once

#include <blosc.h>
#include <zlib.h>
#include <zstd.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "support/temp_dir.h"

namespace volcast::test {

// One array: its shape and chunks (array order), the value of each voxel (by its array
// index), how it is stored
struct StoreArray {
  std::vector<std::uint64_t> shape, chunks;
  std::string dtype = "<u2";  // v2 dtype; v3 maps it to data_type and the bytes codec's endian
  std::string codec = "raw";  // raw, zlib, gzip, zstd, blosc
  char separator = '.';
  int zarr_format = 2;
  double fill = 0;
  std::function<double(const std::vector<std::uint64_t>&)> value;
};

inline std::vector<std::uint8_t> encode(const std::vector<std::uint8_t>& raw, const std::string& codec, std::size_t typesize) {
  if (codec == "raw") return raw;
  std::vector<std::uint8_t> out(raw.size() * 2 + 1024);
  if (codec == "zlib" || codec == "gzip") {
    z_stream z{};
    deflateInit2(&z, 6, Z_DEFLATED, codec == "gzip" ? 15 + 16 : 15, 8, Z_DEFAULT_STRATEGY);
    z.next_in = const_cast<Bytef*>(raw.data());
    z.avail_in = uInt(raw.size());
    z.next_out = out.data();
    z.avail_out = uInt(out.size());
    deflate(&z, Z_FINISH);
    out.resize(z.total_out);
    deflateEnd(&z);
  } else if (codec == "zstd") {
    out.resize(ZSTD_compress(out.data(), out.size(), raw.data(), raw.size(), 3));
  } else if (codec == "blosc") {
    const int n = blosc_compress_ctx(5, BLOSC_SHUFFLE, typesize, raw.size(), raw.data(), out.data(), out.size(), "lz4", 0, 1);
    out.resize(std::size_t(n));
  }
  return out;
}

// One voxel of `value` as a v2 dtype's bytes ("<u2", ">i2", "|u1", "<f4", "<f8", ...)
inline void put_value(std::uint8_t* at, const std::string& dtype, double value) {
  const char kind = dtype[1];
  const int size = dtype[2] - '0';
  std::uint8_t b[8] = {};
  auto put = [&](auto v) { std::memcpy(b, &v, sizeof v); };
  if (kind == 'f') size == 4 ? put(float(value)) : put(value);
  else if (kind == 'u') size == 1 ? put(std::uint8_t(value)) : size == 2 ? put(std::uint16_t(value))
                        : size == 4 ? put(std::uint32_t(value)) : put(std::uint64_t(value));
  else size == 1 ? put(std::int8_t(value)) : size == 2 ? put(std::int16_t(value))
       : size == 4 ? put(std::int32_t(value)) : put(std::int64_t(value));
  if (dtype[0] == '>') std::reverse(b, b + size);
  std::memcpy(at, b, std::size_t(size));
}

inline std::string json_list(const std::vector<std::uint64_t>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + std::to_string(v[i]);
  return s + "]";
}

inline std::string v3_type(const std::string& dtype) {
  const char kind = dtype[1];
  const int bits = (dtype[2] - '0') * 8;
  return std::string(kind == 'f' ? "float" : kind == 'u' ? "uint" : "int") + std::to_string(bits);
}

// The array's metadata and chunks in `dir` (made)
inline void write_array(const std::string& dir, const StoreArray& a) {
  std::filesystem::create_directories(dir);
  const std::size_t nd = a.shape.size(), bpv = std::size_t(a.dtype[2] - '0');
  if (a.zarr_format == 2) {
    const std::string compressor = a.codec == "raw" ? "null" : "{\"id\": \"" + a.codec + "\"}";
    std::ofstream(dir + "/.zarray") << "{\"zarr_format\": 2, \"shape\": " << json_list(a.shape) << ", \"chunks\": "
                                    << json_list(a.chunks) << ", \"dtype\": \"" << a.dtype << "\", \"compressor\": "
                                    << compressor << ", \"fill_value\": " << a.fill
                                    << ", \"order\": \"C\", \"filters\": null, \"dimension_separator\": \""
                                    << a.separator << "\"}";
  } else {
    std::string codecs = "[{\"name\": \"bytes\", \"configuration\": {\"endian\": \"" +
                         std::string(a.dtype[0] == '>' ? "big" : "little") + "\"}}";
    if (a.codec != "raw") codecs += ", {\"name\": \"" + a.codec + "\", \"configuration\": {}}";
    std::ofstream(dir + "/zarr.json") << "{\"zarr_format\": 3, \"node_type\": \"array\", \"shape\": " << json_list(a.shape)
                                      << ", \"data_type\": \"" << v3_type(a.dtype)
                                      << "\", \"chunk_grid\": {\"name\": \"regular\", \"configuration\": {\"chunk_shape\": "
                                      << json_list(a.chunks) << "}}, \"chunk_key_encoding\": {\"name\": \"default\", "
                                      << "\"configuration\": {\"separator\": \"" << a.separator << "\"}}, \"fill_value\": "
                                      << a.fill << ", \"codecs\": " << codecs << "]}";
  }
  std::vector<std::uint64_t> grid(nd), ci(nd, 0);
  std::uint64_t chunk_voxels = 1;
  for (std::size_t d = 0; d < nd; ++d) {
    grid[d] = (a.shape[d] + a.chunks[d] - 1) / a.chunks[d];
    chunk_voxels *= a.chunks[d];
  }
  for (;;) {
    std::vector<std::uint8_t> raw(std::size_t(chunk_voxels) * bpv);
    std::vector<std::uint64_t> at(nd);
    for (std::uint64_t i = 0; i < chunk_voxels; ++i) {
      std::uint64_t rest = i;
      bool inside = true;
      for (std::size_t d = nd; d-- > 0;) {
        at[d] = ci[d] * a.chunks[d] + rest % a.chunks[d];
        rest /= a.chunks[d];
        inside = inside && at[d] < a.shape[d];
      }
      put_value(raw.data() + i * bpv, a.dtype, inside ? a.value(at) : a.fill);
    }
    std::string key = a.zarr_format == 3 ? "c" + std::string(1, a.separator) : "";
    for (std::size_t d = 0; d < nd; ++d) key += (d ? std::string(1, a.separator) : "") + std::to_string(ci[d]);
    const std::string path = dir + "/" + key;
    std::filesystem::create_directories(std::filesystem::path(path).parent_path());
    const std::vector<std::uint8_t> bytes = encode(raw, a.codec, bpv);
    std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    std::size_t d = nd;
    while (d-- > 0) {
      if (++ci[d] < grid[d]) break;
      ci[d] = 0;
    }
    if (d == std::size_t(-1)) break;
  }
}

// The group's metadata: `axes` (a JSON array) and one dataset a level, each with its scale
// and translation (JSON arrays as text); v3 puts it in zarr.json under attributes.ome
inline void write_group(const std::string& store, const std::string& axes, const std::vector<std::string>& scales,
                        const std::vector<std::string>& translations, int zarr_format = 2) {
  std::filesystem::create_directories(store);
  std::string datasets;
  for (std::size_t l = 0; l < scales.size(); ++l)
    datasets += std::string(l ? ", " : "") + "{\"path\": \"" + std::to_string(l) +
                "\", \"coordinateTransformations\": [{\"type\": \"scale\", \"scale\": " + scales[l] +
                "}, {\"type\": \"translation\", \"translation\": " + translations[l] + "}]}";
  const std::string ms = "{\"version\": \"0.4\", \"axes\": " + axes + ", \"datasets\": [" + datasets + "]}";
  if (zarr_format == 2)
    std::ofstream(store + "/.zattrs") << "{\"multiscales\": [" << ms << "]}";
  else
    std::ofstream(store + "/zarr.json") << "{\"zarr_format\": 3, \"node_type\": \"group\", \"attributes\": {\"ome\": "
                                        << "{\"version\": \"0.5\", \"multiscales\": [" << ms << "]}}}";
}

}  // namespace volcast::test
