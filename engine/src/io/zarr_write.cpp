// The OME-Zarr writer (zarr.h): a v0.4 image group on Zarr v2 arrays, one a pyramid level,
// written into a temporary directory beside the target and renamed onto it.
#include <fcntl.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "io/temporaries.h"
#include "io/zarr.h"
#include "volcast/error.h"

namespace volcast::io {

namespace {

template <class T>
void halve(const Volume& v, Volume& out) {
  const Dims n = v.dims(), m = out.dims();
  const T* in = v.data_as<T>();
  T* o = out.data_as<T>();
  for (std::uint64_t z = 0; z < m[2]; ++z)
    for (std::uint64_t y = 0; y < m[1]; ++y)
      for (std::uint64_t x = 0; x < m[0]; ++x) {
        double sum = 0;
        for (std::uint64_t k = 0; k < 2; ++k)
          for (std::uint64_t j = 0; j < 2; ++j)
            for (std::uint64_t i = 0; i < 2; ++i) sum += double(in[((2 * z + k) * n[1] + 2 * y + j) * n[0] + 2 * x + i]);
        const double mean = sum / 8.0;
        *o++ = std::is_integral<T>::value ? T(std::lround(mean)) : T(mean);
      }
}

const char* v2_dtype(DataType t) {
  switch (t) {
    case DataType::uint8: return "|u1";
    case DataType::uint16: return "<u2";
    case DataType::int16: return "<i2";
    case DataType::float32: return "<f4";
  }
  return "?";
}

std::string dir_of(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? "." : slash == 0 ? "/" : path.substr(0, slash);
}

std::string base_of(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

std::string real(const std::string& path) {
  char buf[PATH_MAX];
  return ::realpath(path.c_str(), buf) ? std::string(buf) : "";
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) throw RuntimeError("cannot write '" + path + "': " + std::strerror(errno));
}

void write_bytes(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  if (!out) throw RuntimeError("cannot write " + std::to_string(bytes.size()) + " bytes to '" + path + "': " +
                               std::strerror(errno));
}

void make_dir(const std::string& path) {
  if (::mkdir(path.c_str(), 0777) != 0 && errno != EEXIST)
    throw RuntimeError("cannot make the directory '" + path + "': " + std::strerror(errno));
}

// One level as a Zarr v2 array in `dir`: .zarray and its chunks (z/y/x keys, edge chunks
// padded with the fill value 0, as Zarr stores them)
void write_level(const Volume& v, const std::string& dir, const ZarrWriteOptions& o, const std::string& what) {
  make_dir(dir);
  const Dims n = v.dims();
  const std::uint64_t c = o.chunk, bpv = bytes_per_voxel(v.type());
  const std::uint64_t cz = std::min(c, n[2]), cy = std::min(c, n[1]), cx = std::min(c, n[0]);
  nlohmann::ordered_json zarray = {
      {"chunks", {cz, cy, cx}},
      {"compressor", o.raw ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json{{"id", "zlib"}, {"level", 1}}},
      {"dimension_separator", "/"},
      {"dtype", v2_dtype(v.type())},
      {"fill_value", 0},
      {"filters", nullptr},
      {"order", "C"},
      {"shape", {n[2], n[1], n[0]}},
      {"zarr_format", 2}};
  write_text(dir + "/.zarray", zarray.dump(2) + "\n");
  const std::uint8_t* data = reinterpret_cast<const std::uint8_t*>(v.data());
  std::vector<std::uint8_t> chunk(std::size_t(cz * cy * cx * bpv));
  for (std::uint64_t kz = 0; kz * cz < n[2]; ++kz) {
    make_dir(dir + "/" + std::to_string(kz));
    for (std::uint64_t ky = 0; ky * cy < n[1]; ++ky) {
      const std::string row_dir = dir + "/" + std::to_string(kz) + "/" + std::to_string(ky);
      make_dir(row_dir);
      for (std::uint64_t kx = 0; kx * cx < n[0]; ++kx) {
        std::fill(chunk.begin(), chunk.end(), std::uint8_t(0));
        const std::uint64_t run = std::min(cx, n[0] - kx * cx);
        for (std::uint64_t z = 0; z < cz && kz * cz + z < n[2]; ++z)
          for (std::uint64_t y = 0; y < cy && ky * cy + y < n[1]; ++y) {
            const std::uint64_t from = ((kz * cz + z) * n[1] + ky * cy + y) * n[0] + kx * cx;
            std::memcpy(chunk.data() + ((z * cy + y) * cx) * bpv, data + from * bpv, std::size_t(run * bpv));
          }
        const std::string key = row_dir + "/" + std::to_string(kx);
        write_bytes(key, o.raw ? chunk : zlib_compress(chunk, 1, what));
      }
    }
  }
}

// The group's .zattrs: one multiscale image, axes z, y, x, each level's scale and translation
std::string zattrs(const std::vector<Volume>& levels, const std::string& name) {
  nlohmann::ordered_json datasets = nlohmann::ordered_json::array();
  for (std::size_t l = 0; l < levels.size(); ++l) {
    const Vec3d s = levels[l].spacing(), o = levels[l].origin();
    datasets.push_back({{"path", std::to_string(l)},
                        {"coordinateTransformations",
                         {{{"type", "scale"}, {"scale", {s.z, s.y, s.x}}},
                          {{"type", "translation"}, {"translation", {o.z, o.y, o.x}}}}}});
  }
  nlohmann::ordered_json axes = nlohmann::ordered_json::array();
  for (const char* a : {"z", "y", "x"}) axes.push_back({{"name", a}, {"type", "space"}});
  const nlohmann::ordered_json root = {
      {"multiscales",
       {{{"version", "0.4"},
         {"name", name},
         {"axes", axes},
         {"datasets", datasets},
         {"type", "mean of 2 x 2 x 2 voxels (integer types rounded to nearest)"},
         {"metadata", {{"written_by", "volcast convert"}}}}}}};
  return root.dump(2) + "\n";
}

}  // namespace

Volume downsample_half(const Volume& v) {
  Grid g = v.grid();
  for (std::size_t a = 0; a < 3; ++a) g.dims[a] = v.dims()[a] / 2;
  g.origin = v.origin() + 0.5 * v.spacing();
  g.spacing = 2.0 * v.spacing();
  Volume out(v.type(), g);
  switch (v.type()) {
    case DataType::uint8: halve<std::uint8_t>(v, out); break;
    case DataType::uint16: halve<std::uint16_t>(v, out); break;
    case DataType::int16: halve<std::int16_t>(v, out); break;
    case DataType::float32: halve<float>(v, out); break;
  }
  return out;
}

void check_zarr_output(const std::string& given, const std::vector<std::string>& inputs) {
  std::string path = given;
  while (path.size() > 1 && path.back() == '/') path.pop_back();
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0) {
    if (S_ISLNK(st.st_mode))
      throw InputError("output '" + path + "' is a symlink; volcast replaces an OME-Zarr store only by its own name");
    if (!S_ISDIR(st.st_mode))
      throw InputError("output '" + path + "' exists and is not a directory; an OME-Zarr store is a directory, and volcast "
                       "replaces only a Zarr store there");
    if (!is_zarr_path(path) || (::stat((path + "/.zattrs").c_str(), &st) != 0 && ::stat((path + "/.zgroup").c_str(), &st) != 0 &&
                                ::stat((path + "/zarr.json").c_str(), &st) != 0))
      throw InputError("output '" + path + "' is a directory that is not a Zarr store (no .zattrs, .zgroup or zarr.json); "
                       "volcast replaces only a Zarr store");
  } else if (errno != ENOENT) {
    throw InputError("output: cannot write '" + path + "': " + std::strerror(errno));
  }
  const std::string dir = dir_of(path);
  if (::stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
    throw InputError("output: the directory '" + dir + "' of '" + path + "' does not exist");
  if (::access(dir.c_str(), W_OK | X_OK) != 0)
    throw InputError("output: cannot write in the directory '" + dir + "' of '" + path + "': " + std::strerror(errno));
  const std::string target = real(path);
  if (target.empty()) return;
  for (const std::string& in : inputs) {
    const std::string r = real(in);
    if (!r.empty() && (r == target || r.compare(0, target.size() + 1, target + "/") == 0))
      throw InputError("output: '" + path + "' is (or holds) the input '" + in + "'; write the output to another store");
  }
}

std::vector<std::string> write_zarr(const Volume& v, const std::string& given, const std::vector<std::string>& inputs,
                                    const ZarrWriteOptions& options) {
  std::string path = given;
  while (path.size() > 1 && path.back() == '/') path.pop_back();
  check_zarr_output(path, inputs);
  if (host_endian() != Endian::little)
    throw RuntimeError("volcast convert writes little-endian files and this machine is big endian");
  if (options.chunk < 1) throw InputError("output '" + path + "': the chunk size must be at least 1");
  std::vector<Volume> levels{v};
  for (;;) {
    const Dims n = levels.back().dims();
    if (std::max({n[0], n[1], n[2]}) <= 64 || std::min({n[0], n[1], n[2]}) < 2) break;
    levels.push_back(downsample_half(levels.back()));
  }
  const std::string what = "output '" + path + "'";
  const std::string temp = create_temporary_directory(dir_of(path), base_of(path), path);
  bool exchanged = false;
  try {
    write_text(temp + "/.zgroup", "{\n  \"zarr_format\": 2\n}\n");
    write_text(temp + "/.zattrs", zattrs(levels, base_of(path)));
    for (std::size_t l = 0; l < levels.size(); ++l) write_level(levels[l], temp + "/" + std::to_string(l), options, what);
    struct stat st {};
    exchanged = ::lstat(path.c_str(), &st) == 0;
    if (exchanged) {
      // The old store and the new exchanged in one step, then the old removed
      if (::renameat2(AT_FDCWD, temp.c_str(), AT_FDCWD, path.c_str(), RENAME_EXCHANGE) != 0)
        throw RuntimeError(what + ": cannot replace the store: " + std::strerror(errno));
    } else if (std::rename(temp.c_str(), path.c_str()) != 0) {
      throw RuntimeError(what + ": cannot rename the written store onto '" + path + "': " + std::strerror(errno));
    }
  } catch (...) {
    remove_temporary(temp);
    throw;
  }
  if (exchanged) remove_temporary(temp);  // (now the old store)
  else forget_temporary(temp);
  return {path};
}

}  // namespace volcast::io
