// Volume writers for `volcast convert`: raw with a JSON sidecar, NRRD, MetaImage, NIfTI-1.
#include <zlib.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

#include <nlohmann/json.hpp>

#include "format.h"
#include "io/output_files.h"
#include "io/volume_io.h"
#include "io/zarr.h"
#include "volcast/error.h"
#include "invariant.h"

namespace volcast::io {

namespace {

bool ends_with(const std::string& s, const char* suffix) {
  const std::string t(suffix);
  return s.size() >= t.size() && s.compare(s.size() - t.size(), t.size(), t) == 0;
}

// Shortest text that reads back as the same double
std::string exact(double x) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

void write_bytes(std::ofstream& out, const Volume& v, const std::string& temp) {
  out.write(reinterpret_cast<const char*>(v.data()), std::streamsize(v.size_bytes()));
  if (!out) throw RuntimeError("cannot write " + std::to_string(v.size_bytes()) + " bytes to '" + temp + "'");
}

const char* nrrd_type(DataType t) {
  switch (t) {
    case DataType::uint8: return "uint8";
    case DataType::uint16: return "uint16";
    case DataType::int16: return "int16";
    case DataType::float32: return "float";
  }
  VOLCAST_UNREACHABLE("an enumerator outside the enumeration");
}

const char* met_type(DataType t) {
  switch (t) {
    case DataType::uint8: return "MET_UCHAR";
    case DataType::uint16: return "MET_USHORT";
    case DataType::int16: return "MET_SHORT";
    case DataType::float32: return "MET_FLOAT";
  }
  VOLCAST_UNREACHABLE("an enumerator outside the enumeration");
}

// A NIfTI-1 single file: the 348-byte header, 4 bytes of no extension, the voxels. The grid
// goes in the sform (scanner coordinates: spacing on the diagonal, origin in the last column)
// and pixdim; units are millimetres.
std::vector<std::uint8_t> nifti_bytes(const Volume& v, const std::string& path) {
  const Dims n = v.dims();
  for (int a = 0; a < 3; ++a)
    if (n[std::size_t(a)] > 32767)
      throw InputError("output '" + path + "': NIfTI-1 holds at most 32767 voxels per axis, dims[" + std::to_string(a) +
                       "] is " + std::to_string(n[std::size_t(a)]) + " (write .nrrd or .mha instead)");
  std::vector<std::uint8_t> out(352 + std::size_t(v.size_bytes()), 0);
  auto put = [&](std::size_t at, auto value) { std::memcpy(out.data() + at, &value, sizeof value); };
  put(0, std::int32_t(348));
  const std::int16_t dim[8] = {3, std::int16_t(n[0]), std::int16_t(n[1]), std::int16_t(n[2]), 1, 1, 1, 1};
  for (int i = 0; i < 8; ++i) put(40 + 2 * std::size_t(i), dim[i]);
  const auto [code, bits] = [&]() -> std::pair<std::int16_t, std::int16_t> {
    switch (v.type()) {
      case DataType::uint8: return {2, 8};
      case DataType::int16: return {4, 16};
      case DataType::float32: return {16, 32};
      case DataType::uint16: return {512, 16};
    }
    return {0, 0};
  }();
  put(70, code);
  put(72, bits);
  const Vec3d s = v.spacing(), o = v.origin();
  const float pixdim[4] = {1.0f, float(s.x), float(s.y), float(s.z)};
  for (int i = 0; i < 4; ++i) put(76 + 4 * std::size_t(i), pixdim[i]);
  put(108, 352.0f);  // vox_offset
  put(112, 1.0f);    // scl_slope: values as stored
  out[123] = 2;      // xyzt_units: millimetres
  put(254, std::int16_t(1));  // sform_code: scanner coordinates
  const float srow[3][4] = {{float(s.x), 0, 0, float(o.x)}, {0, float(s.y), 0, float(o.y)}, {0, 0, float(s.z), float(o.z)}};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) put(280 + 16 * std::size_t(r) + 4 * std::size_t(c), srow[r][c]);
  std::memcpy(out.data() + 344, "n+1", 4);
  std::memcpy(out.data() + 352, v.data(), std::size_t(v.size_bytes()));
  return out;
}

// gzip (one member) of `data`
std::vector<std::uint8_t> gzip(const std::vector<std::uint8_t>& data, const std::string& path) {
  z_stream z{};
  if (deflateInit2(&z, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK)
    throw RuntimeError("output '" + path + "': cannot start zlib");
  std::vector<std::uint8_t> out;
  std::size_t done = 0;
  int rc = Z_OK;
  std::uint8_t chunk[1 << 16];
  z.next_in = const_cast<Bytef*>(data.data());
  do {
    const std::size_t take = std::min<std::size_t>(data.size() - done, std::numeric_limits<uInt>::max());
    z.avail_in = uInt(take);
    done += take;
    const int flush = done == data.size() ? Z_FINISH : Z_NO_FLUSH;
    do {
      z.next_out = chunk;
      z.avail_out = sizeof chunk;
      rc = deflate(&z, flush);
      out.insert(out.end(), chunk, chunk + (sizeof chunk - z.avail_out));
    } while (z.avail_out == 0);
  } while (rc != Z_STREAM_END && done < data.size());
  deflateEnd(&z);
  if (rc != Z_STREAM_END) throw RuntimeError("output '" + path + "': zlib could not compress the voxels");
  return out;
}

}  // namespace

std::vector<std::string> write_volume_file(const Volume& v, const std::string& path, const std::vector<std::string>& inputs) {
  const Dims n = v.dims();
  const Vec3d s = v.spacing(), o = v.origin();
  // Every format written here stores the machine's bytes: little endian on the hosts volcast builds on
  const bool host_little = host_endian() == Endian::little;
  if (!host_little) throw RuntimeError("volcast convert writes little-endian files and this machine is big endian");
  if (format_of(path) == "zarr") return write_zarr(v, path, inputs);
  if (ends_with(path, ".raw")) {
    const std::size_t slash = path.find_last_of('/');
    const std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
    nlohmann::ordered_json scene = {
        {"volume",
         {{"file", name},
          {"dims", {n[0], n[1], n[2]}},
          {"dtype", std::string(to_string(v.type()))},
          {"spacing", {s.x, s.y, s.z}},
          {"origin", {o.x, o.y, o.z}}}}};
    // The voxels and their sidecar are one transaction: neither replaced unless both were written
    OutputFiles files({{path, "output"}, {path + ".json", "output sidecar"}}, inputs);
    files.write(0, [&](const std::string& temp) {
      std::ofstream out(temp, std::ios::binary);
      write_bytes(out, v, temp);
    });
    files.write(1, [&](const std::string& temp) {
      std::ofstream out(temp);
      out << scene.dump(2) << "\n";
      if (!out) throw RuntimeError("cannot write '" + temp + "'");
    });
    files.commit();
    return {path, path + ".json"};
  }
  if (ends_with(path, ".nrrd")) {
    write_output(path, "output", [&](const std::string& temp) {
      std::ofstream out(temp, std::ios::binary);
      out << "NRRD0004\n# written by volcast convert\ntype: " << nrrd_type(v.type()) << "\ndimension: 3\nsizes: " << n[0]
          << " " << n[1] << " " << n[2] << "\nspace dimension: 3\nspace directions: (" << exact(s.x) << ",0,0) (0,"
          << exact(s.y) << ",0) (0,0," << exact(s.z) << ")\nspace origin: (" << exact(o.x) << "," << exact(o.y) << ","
          << exact(o.z) << ")\nendian: little\nencoding: raw\n\n";
      write_bytes(out, v, temp);
    }, inputs);
    return {path};
  }
  if (ends_with(path, ".mha")) {
    write_output(path, "output", [&](const std::string& temp) {
      std::ofstream out(temp, std::ios::binary);
      out << "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
          << "CompressedData = False\nTransformMatrix = 1 0 0 0 1 0 0 0 1\nOffset = " << exact(o.x) << " " << exact(o.y)
          << " " << exact(o.z) << "\nElementSpacing = " << exact(s.x) << " " << exact(s.y) << " " << exact(s.z)
          << "\nDimSize = " << n[0] << " " << n[1] << " " << n[2] << "\nElementType = " << met_type(v.type())
          << "\nElementDataFile = LOCAL\n";
      write_bytes(out, v, temp);
    }, inputs);
    return {path};
  }
  if (ends_with(path, ".nii") || ends_with(path, ".nii.gz")) {
    std::vector<std::uint8_t> bytes = nifti_bytes(v, path);
    if (ends_with(path, ".gz")) bytes = gzip(bytes, path);
    write_output(path, "output", [&](const std::string& temp) {
      std::ofstream out(temp, std::ios::binary);
      out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
      if (!out) throw RuntimeError("cannot write " + std::to_string(bytes.size()) + " bytes to '" + temp + "'");
    }, inputs);
    return {path};
  }
  throw InputError("output '" + path + "': unknown format, expected a name ending in .raw (with a JSON sidecar), "
                   ".nrrd, .mha, .nii, .nii.gz or .ome.zarr (volcast does not write DICOM)");
}

}  // namespace volcast::io
