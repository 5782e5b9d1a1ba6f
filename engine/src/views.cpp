// Camera views (volcast/views.h): a volume file's patient frame read from its header, the six
// anatomical views, turns, zoom and framing a box.
#include "volcast/views.h"

#include <sys/stat.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>

#include "format.h"
#include "io/volume_io.h"
#include "volcast/error.h"

namespace volcast {

namespace {

constexpr double kPi = 3.14159265358979323846;

std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool ends_with(const std::string& s, const std::string& end) {
  return s.size() >= end.size() && s.compare(s.size() - end.size(), end.size(), end) == 0;
}

// A NIfTI-1 header (plain or gzipped): RAS when its sform or qform is set
PatientFrame nifti_frame(const std::string& path) {
  gzFile f = gzopen(path.c_str(), "rb");
  if (!f) return {};
  std::array<unsigned char, 348> h{};
  const int n = gzread(f, h.data(), unsigned(h.size()));
  gzclose(f);
  if (n != int(h.size())) return {};
  const bool swap = !(h[0] == 0x5c && h[1] == 1);  // sizeof_hdr 348 little-endian, else big
  auto i16 = [&](std::size_t at) {
    return std::int16_t(swap ? (h[at] << 8) | h[at + 1] : (h[at + 1] << 8) | h[at]);
  };
  return i16(252) > 0 || i16(254) > 0 ? PatientFrame{"RAS"} : PatientFrame{};
}

// A text header's value of `key` ("space: ...", "AnatomicalOrientation = ..."), read up to
// the first blank line or `stop` (lower case keys)
std::string header_value(const std::string& path, const std::string& key, const std::string& stop) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  for (int lines = 0; lines < 4096 && std::getline(in, line); ++lines) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) break;
    const std::size_t sep = line.find_first_of(":=");
    if (sep == std::string::npos) continue;
    std::string k = lower(line.substr(0, sep));
    k.erase(std::remove_if(k.begin(), k.end(), [](char c) { return std::isspace(static_cast<unsigned char>(c)); }),
            k.end());
    if (k == stop) break;
    if (k != key) continue;
    std::string v = line.substr(sep + 1);
    if (!v.empty() && v.front() == '=') v.erase(0, 1);  // NRRD's key:=value
    const std::size_t a = v.find_first_not_of(" \t"), b = v.find_last_not_of(" \t");
    return a == std::string::npos ? "" : lower(v.substr(a, b - a + 1));
  }
  return "";
}

PatientFrame nrrd_frame(const std::string& path) {
  const std::string space = header_value(path, "space", "");
  static const std::array<std::pair<const char*, const char*>, 3> kSpaces{
      {{"RAS", "right-anterior-superior"}, {"LAS", "left-anterior-superior"}, {"LPS", "left-posterior-superior"}}};
  for (const auto& [abbr, spelt] : kSpaces)
    if (space == lower(abbr) || space == spelt) return {abbr};
  return {};
}

bool has_dicm_preamble(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char magic[4] = {};
  in.seekg(128);
  return in.read(magic, 4) && std::memcmp(magic, "DICM", 4) == 0;
}

// Rodrigues: `v` turned by `degrees` about the unit axis `k`, right-handed
Vec3d rotate(const Vec3d& v, const Vec3d& k, double degrees) {
  const double a = degrees * kPi / 180, c = std::cos(a), s = std::sin(a);
  return c * v + s * cross(k, v) + (1 - c) * dot(k, v) * k;
}

}  // namespace

PatientFrame volume_file_frame(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return {};
  // (a directory: a DICOM series in LPS, or an OME-Zarr store, which names no patient frame)
  if (S_ISDIR(st.st_mode)) return io::format_of(path) == "zarr" ? PatientFrame{} : PatientFrame{"LPS"};
  const std::string p = lower(path);
  if (ends_with(p, ".nii") || ends_with(p, ".nii.gz")) return nifti_frame(path);
  if (ends_with(p, ".nrrd") || ends_with(p, ".nhdr")) return nrrd_frame(path);
  if (ends_with(p, ".mha") || ends_with(p, ".mhd"))
    return header_value(path, "anatomicalorientation", "elementdatafile").empty() ? PatientFrame{} : PatientFrame{"LPS"};
  if (ends_with(p, ".dcm") || has_dicm_preamble(path)) return {"LPS"};
  return {};
}

Vec3d anatomical_direction(const PatientFrame& frame, char direction) {
  static const char* kOpposite = "RLAPSI";
  const std::string axes = frame.known() ? frame.axes : "RAS";
  const char* at = std::strchr(kOpposite, direction);
  if (!at || direction == '\0') throw InputError(std::string("unknown anatomical direction '") + direction + "'");
  const char opposite = kOpposite[((at - kOpposite) ^ 1)];
  for (int i = 0; i < 3; ++i) {
    Vec3d e{0, 0, 0};
    e[i] = 1;
    if (axes[std::size_t(i)] == direction) return e;
    if (axes[std::size_t(i)] == opposite) return -1.0 * e;
  }
  throw InputError("the patient frame '" + axes + "' has no axis toward '" + direction + "'");
}

Camera anatomical_view(const Camera& camera, const PatientFrame& frame, const std::string& name) {
  static const std::array<std::pair<const char*, std::pair<char, char>>, 6> kViews{{{"anterior", {'A', 'S'}},
                                                                                    {"posterior", {'P', 'S'}},
                                                                                    {"left", {'L', 'S'}},
                                                                                    {"right", {'R', 'S'}},
                                                                                    {"superior", {'S', 'A'}},
                                                                                    {"inferior", {'I', 'A'}}}};
  for (const auto& [view, dirs] : kViews) {
    if (name != view) continue;
    Camera c = camera;
    c.eye = c.center + length(camera.eye - camera.center) * anatomical_direction(frame, dirs.first);
    c.up = anatomical_direction(frame, dirs.second);
    return c;
  }
  throw InputError("unknown view '" + name + "', expected one of: anterior, posterior, left, right, superior, inferior");
}

Camera orbit_camera(const Camera& camera, double azimuth, double elevation) {
  if (!std::isfinite(azimuth) || !std::isfinite(elevation))
    throw InputError("azimuth " + num(azimuth) + " and elevation " + num(elevation) + ": expected finite degrees");
  Camera c = camera;
  const Vec3d up = normalize(camera.up);
  Vec3d offset = rotate(camera.eye - camera.center, up, azimuth);
  Camera turned = c;
  turned.eye = c.center + offset;
  const Vec3d u = turned.u();
  // (about u by -elevation: the eye toward v, the image's top)
  offset = rotate(offset, u, -elevation);
  c.eye = c.center + offset;
  c.up = rotate(c.up, u, -elevation);
  return c;
}

Camera zoom_camera(const Camera& camera, double factor) {
  if (!(std::isfinite(factor) && factor > 0)) throw InputError("zoom " + num(factor) + ": expected a number > 0");
  Camera c = camera;
  if (c.projection == Projection::perspective)
    c.fov_y = 2 * std::atan(std::tan(c.fov_y * kPi / 360) / factor) * 180 / kPi;
  else
    c.view_height /= factor;
  return c;
}

Camera fit_camera(const Camera& camera, const Vec3d& lo, const Vec3d& hi, double margin) {
  Camera c = camera;
  const Vec3d w = camera.w(), u = camera.u(), v = camera.v();
  c.center = 0.5 * (lo + hi);
  const double aspect = double(c.width) / double(c.height);
  double distance = 0, half_height = 0, depth = 0;
  const double ty = std::tan(c.fov_y * kPi / 360), tx = ty * aspect;
  for (int corner = 0; corner < 8; ++corner) {
    const Vec3d p = Vec3d(corner & 1 ? hi.x : lo.x, corner & 2 ? hi.y : lo.y, corner & 4 ? hi.z : lo.z) - c.center;
    const double pw = dot(p, w), pu = std::abs(dot(p, u)), pv = std::abs(dot(p, v));
    distance = std::max({distance, pw + margin * pu / tx, pw + margin * pv / ty});
    half_height = std::max({half_height, margin * pv, margin * pu / aspect});
    depth = std::max(depth, pw);
  }
  const double radius = 0.5 * length(hi - lo);
  if (c.projection == Projection::perspective) {
    c.eye = c.center + std::max(distance, std::numeric_limits<double>::min()) * w;
  } else {
    c.view_height = std::max(2 * half_height, std::numeric_limits<double>::min());
    c.eye = c.center + std::max(length(camera.eye - camera.center), depth + radius) * w;
  }
  return c;
}

std::pair<Vec3d, Vec3d> visible_box(const Volume& volume, const TransferFunction& transfer) {
  const Dims n = volume.dims();
  std::uint64_t first[3] = {n[0], n[1], n[2]}, last[3] = {0, 0, 0};
  bool any = false;
  for (std::uint64_t k = 0; k < n[2]; ++k)
    for (std::uint64_t j = 0; j < n[1]; ++j)
      for (std::uint64_t i = 0; i < n[0]; ++i) {
        if (!(transfer.lookup(volume.value(i, j, k)).a > 0)) continue;
        any = true;
        const std::uint64_t at[3] = {i, j, k};
        for (int a = 0; a < 3; ++a) first[a] = std::min(first[a], at[a]), last[a] = std::max(last[a], at[a]);
      }
  if (!any) return {volume.box_lo(), volume.box_hi()};
  Vec3d lo = volume.box_lo(), hi = volume.box_hi();
  const Vec3d sp = volume.spacing(), origin = volume.origin();
  for (int a = 0; a < 3; ++a) {
    lo[a] = std::max(lo[a], origin[a] + (double(first[a]) - 1) * sp[a]);
    hi[a] = std::min(hi[a], origin[a] + (double(last[a]) + 1) * sp[a]);
  }
  return {lo, hi};
}

}  // namespace volcast
