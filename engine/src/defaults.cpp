// The transfer function chosen from the volume (volcast/defaults.h; docs/model.md, "Defaults").
#include "volcast/defaults.h"

#include <sys/stat.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "format.h"
#include "volcast/colormaps.h"
#include "volcast/error.h"
#include "volcast/scene.h"

namespace volcast {

namespace {

constexpr std::int64_t kMaxLabels = 256;
constexpr double kLabelEquality = 0.6;  // label atlases ~0.9, MRIs 0.1 to 0.25 (docs/model.md)
constexpr std::uint64_t kMaxSorted = std::uint64_t(1) << 24;

// Integer volumes: a histogram over the type's values (offset so that int16's -32768 is bin 0)
struct Histogram {
  std::int64_t offset = 0;
  std::vector<std::uint64_t> counts;
  std::uint64_t total = 0;
  double at_rank(std::uint64_t rank) const {
    std::uint64_t seen = 0;
    for (std::size_t b = 0; b < counts.size(); ++b) {
      seen += counts[b];
      if (seen > rank) return double(std::int64_t(b) + offset);
    }
    return double(std::int64_t(counts.size()) - 1 + offset);
  }
};

template <class T>
Histogram histogram_of(const T* v, std::uint64_t n, std::int64_t offset, std::size_t bins) {
  Histogram h;
  h.offset = offset;
  h.counts.assign(bins, 0);
  for (std::uint64_t i = 0; i < n; ++i) ++h.counts[std::size_t(std::int64_t(v[i]) - offset)];
  h.total = n;
  return h;
}

Histogram integer_histogram(const Volume& volume) {
  const std::uint64_t n = volume.voxel_count();
  switch (volume.type()) {
    case DataType::uint8: return histogram_of(volume.data_as<std::uint8_t>(), n, 0, 256);
    case DataType::uint16: return histogram_of(volume.data_as<std::uint16_t>(), n, 0, 65536);
    case DataType::int16: return histogram_of(volume.data_as<std::int16_t>(), n, -32768, 65536);
    default: return Histogram{};  // (float32: none)
  }
}

std::uint64_t rank_of(double q, std::uint64_t n) {
  const double r = std::floor(std::clamp(q, 0.0, 1.0) * double(n - 1));
  return std::min<std::uint64_t>(std::uint64_t(r), n - 1);
}

// The fraction of equal neighbours (along x, y and z) among the pairs not both 0
template <class T>
double equal_fraction(const T* v, const Dims& d) {
  std::uint64_t pairs = 0, equal = 0;
  const std::uint64_t step[3] = {1, d[0], d[0] * d[1]};
  for (std::uint64_t k = 0; k < d[2]; ++k)
    for (std::uint64_t j = 0; j < d[1]; ++j)
      for (std::uint64_t i = 0; i < d[0]; ++i) {
        const std::uint64_t at = i + d[0] * (j + d[1] * k);
        const bool inside[3] = {i + 1 < d[0], j + 1 < d[1], k + 1 < d[2]};
        for (int a = 0; a < 3; ++a) {
          if (!inside[a]) continue;
          const T x = v[at], y = v[at + step[a]];
          if (x == 0 && y == 0) continue;
          ++pairs;
          equal += x == y;
        }
      }
  return pairs ? double(equal) / double(pairs) : 0.0;
}

double equal_neighbours(const Volume& volume) {
  switch (volume.type()) {
    case DataType::uint8: return equal_fraction(volume.data_as<std::uint8_t>(), volume.dims());
    case DataType::uint16: return equal_fraction(volume.data_as<std::uint16_t>(), volume.dims());
    case DataType::int16: return equal_fraction(volume.data_as<std::int16_t>(), volume.dims());
    default: return equal_fraction(volume.data_as<float>(), volume.dims());
  }
}

std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool ends_with(const std::string& s, const std::string& end) {
  return s.size() >= end.size() && s.compare(s.size() - end.size(), end.size(), end) == 0;
}

bool is_file(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

TransferFunction white_ramp(double lo, double hi, double unit) {
  if (!(hi > lo)) hi = lo + 1;
  return TransferFunction::from_points({{lo, {1, 1, 1, 0}}, {hi, {1, 1, 1, 0.1}}}, unit);
}

}  // namespace

const char* to_string(VolumeKind kind) {
  switch (kind) {
    case VolumeKind::labels: return "label map";
    case VolumeKind::ct: return "CT";
    case VolumeKind::mri: return "MRI";
    default: return "other";
  }
}

double volume_percentile(const Volume& volume, double q) {
  const std::uint64_t n = volume.voxel_count();
  if (n == 0) return 0;
  if (is_integer(volume.type())) return integer_histogram(volume).at_rank(rank_of(q, n));
  const float* v = volume.data_as<float>();
  const std::uint64_t stride = n > kMaxSorted ? (n + kMaxSorted - 1) / kMaxSorted : 1;
  std::vector<float> values;
  values.reserve(std::size_t(n / stride + 1));
  for (std::uint64_t i = 0; i < n; i += stride) values.push_back(v[i]);
  const std::uint64_t r = rank_of(q, values.size());
  std::nth_element(values.begin(), values.begin() + std::ptrdiff_t(r), values.end());
  return double(values[std::size_t(r)]);
}

VolumeSummary summarize_volume(const Volume& volume) {
  VolumeSummary s;
  std::tie(s.lo, s.hi) = volume.range();
  s.equal_neighbours = equal_neighbours(volume);
  if (is_integer(volume.type()) && volume.voxel_count() > 0) {
    const Histogram h = integer_histogram(volume);
    s.distinct = 0;
    for (std::size_t b = 0; b < h.counts.size(); ++b) {
      if (!h.counts[b]) continue;
      if (++s.distinct <= kMaxLabels) s.values.push_back(std::int64_t(b) + h.offset);
    }
    if (s.distinct > kMaxLabels) s.values.clear();
    s.p2 = h.at_rank(rank_of(0.02, h.total));
    s.p998 = h.at_rank(rank_of(0.998, h.total));
  } else {
    s.p2 = volume_percentile(volume, 0.02);
    s.p998 = volume_percentile(volume, 0.998);
  }
  return s;
}

bool file_says_labels(const std::string& path) {
  const std::string p = lower(path);
  if (!(ends_with(p, ".nii") || ends_with(p, ".nii.gz"))) return false;
  gzFile f = gzopen(path.c_str(), "rb");
  if (!f) return false;
  std::array<unsigned char, 348> h{};
  const int n = gzread(f, h.data(), unsigned(h.size()));
  gzclose(f);
  if (n != int(h.size())) return false;
  const bool swap = !(h[0] == 0x5c && h[1] == 1);  // sizeof_hdr 348 little-endian, else big
  const int intent = std::int16_t(swap ? (h[68] << 8) | h[69] : (h[69] << 8) | h[68]);
  return intent == 1002;  // NIFTI_INTENT_LABEL
}

std::string colour_table_beside(const std::string& path) {
  std::string base = path;
  const std::string p = lower(path);
  if (ends_with(p, ".gz")) base.resize(base.size() - 3);
  std::string stem = base;  // (NAME.nii: NAME)
  const std::size_t dot = stem.find_last_of('.'), slash = stem.find_last_of('/');
  if (dot != std::string::npos && (slash == std::string::npos || dot > slash)) stem.resize(dot);
  for (const std::string& c : {base + ".lut", stem + ".lut"})
    if (c != path && is_file(c)) return c;
  for (const std::string& c : {base + ".txt", stem + ".txt"}) {
    if (c == path || !is_file(c)) continue;
    try {
      (void)read_colour_table(c);  // (mricron's .nii.txt lists names, not colours)
      return c;
    } catch (const InputError&) {
    }
  }
  return "";
}

VolumeKind classify_volume(const Volume& volume, const VolumeSummary& s, const std::string& path) {
  const bool integer = is_integer(volume.type());
  if (integer && !path.empty() && (file_says_labels(path) || !colour_table_beside(path).empty()))
    return VolumeKind::labels;
  const bool signed_or_float = volume.type() == DataType::int16 || volume.type() == DataType::float32;
  if (looks_like_hounsfield(s.lo, s.hi, signed_or_float)) return VolumeKind::ct;
  if (integer && s.distinct >= 2 && s.distinct <= kMaxLabels && s.equal_neighbours >= kLabelEquality)
    return VolumeKind::labels;
  if (integer && s.lo >= 0 && s.distinct > 16) return VolumeKind::mri;
  return VolumeKind::other;
}

std::vector<std::int64_t> volume_labels(const Volume& volume) {
  if (!is_integer(volume.type()))
    throw InputError("the volume is " + std::string(to_string(volume.type())) +
                     ": labels are the integers of a uint8, uint16 or int16 volume");
  const Histogram h = integer_histogram(volume);
  std::vector<std::int64_t> labels;
  for (std::size_t b = 0; b < h.counts.size(); ++b)
    if (h.counts[b]) labels.push_back(std::int64_t(b) + h.offset);
  return labels;
}

TransferFunction default_transfer_for(const Volume& volume, const std::string& path, std::string* note,
                                      std::string* preset) {
  const VolumeSummary s = summarize_volume(volume);
  const VolumeKind kind = classify_volume(volume, s, path);
  const Vec3d sp = volume.spacing();
  const double fine = std::min({sp.x, sp.y, sp.z});
  std::string says;
  switch (kind) {
    case VolumeKind::labels: {
      const std::string table = path.empty() ? "" : colour_table_beside(path);
      const bool told = !path.empty() && file_says_labels(path);
      std::vector<std::int64_t> labels = s.values;
      if (labels.empty()) labels = volume_labels(volume);  // (the file says labels: every distinct value)
      const std::size_t shown = std::size_t(std::count_if(labels.begin(), labels.end(), [](std::int64_t l) { return l != 0; }));
      const std::string why = told ? std::string("the NIfTI intent_code is 1002, NIFTI_INTENT_LABEL")
                              : !table.empty() ? "a colour table lies beside it, " + table
                                               : std::to_string(s.distinct) + " distinct integers in uniform regions: " +
                                                     num(std::round(100 * s.equal_neighbours)) + "% of neighbours equal";
      if (note)
        *note = "transfer: the labels palette, " + std::to_string(shown) +
                " labels opaque and label 0 transparent (a label map: " + why + "); " +
                (table.empty() ? std::string("--colormap, --lut FILE") : "--lut " + table + " (its colours), --colormap") +
                " or \"transfer\" in a scene choose another";
      return label_palette(find_colormap("labels"), labels, 1.0, fine);
    }
    case VolumeKind::ct: {
      const TransferPreset& bone = find_preset("ct-bone");
      if (preset) *preset = bone.name;
      if (note)
        *note = "transfer: the ct-bone preset (the values, " + num(s.lo) + " to " + num(s.hi) +
                ", look like CT Hounsfield units); --preset or \"transfer\" in a scene choose another";
      return preset_transfer(bone, bone.level, bone.window);
    }
    case VolumeKind::mri: {
      const TransferPreset& mri = find_preset("mri-default");
      if (preset) *preset = mri.name;
      const double lo = s.p998 > s.p2 ? s.p2 : s.lo, hi = s.p998 > s.p2 ? s.p998 : std::max(s.hi, s.lo + 1);
      if (note)
        *note = "transfer: the mri-default preset over " + num(lo) + " to " + num(hi) +
                " (the 2nd to 99.8th percentile; an MRI: non-negative integers, " + std::to_string(s.distinct) +
                " distinct, " + num(std::round(100 * s.equal_neighbours)) +
                "% of neighbours equal); --preset, --window/--level or \"transfer\" in a scene choose another";
      return preset_transfer(mri, 0.5 * (lo + hi), hi - lo);
    }
    default: {
      if (note)
        *note = "transfer: a white opacity ramp over " + num(s.p2) + " to " + num(s.p998) +
                " (the 2nd to 99.8th percentile of the values, " + num(s.lo) + " to " + num(s.hi) +
                "); --preset, --colormap or \"transfer\" in a scene choose another";
      return white_ramp(s.p2, s.p998, fine);
    }
  }
}

Vec3d default_view_direction(const PatientFrame& frame) {
  if (!frame.known()) return normalize(Vec3d(1.0, 0.75, 0.6));
  return normalize(anatomical_direction(frame, 'A') + 0.5 * anatomical_direction(frame, 'L') +
                   0.3 * anatomical_direction(frame, 'S'));
}

Vec3d default_view_up(const PatientFrame& frame) {
  return frame.known() ? anatomical_direction(frame, 'S') : Vec3d(0, 0, 1);
}

Camera frame_visible(const Camera& camera, const Volume& volume, const TransferFunction& transfer, double margin) {
  const auto [lo, hi] = visible_box(volume, transfer);
  if (camera.projection != Projection::perspective) return fit_camera(camera, lo, hi, margin);
  const Vec3d w = camera.w(), u = camera.u(), v = camera.v();
  const Dims n = volume.dims();
  // Each visible voxel's centre in (u, v, w); first their extents, then the distance that lets
  // every one into the frame about the extents' middle
  double ext[3][2] = {{1e300, -1e300}, {1e300, -1e300}, {1e300, -1e300}};
  auto each_visible = [&](const auto& f) {
    for (std::uint64_t k = 0; k < n[2]; ++k)
      for (std::uint64_t j = 0; j < n[1]; ++j)
        for (std::uint64_t i = 0; i < n[0]; ++i)
          if (transfer.lookup(volume.value(i, j, k)).a > 0) f(volume.grid().position(i, j, k));
  };
  bool any = false;
  each_visible([&](const Vec3d& p) {
    any = true;
    const double q[3] = {dot(p, u), dot(p, v), dot(p, w)};
    for (int a = 0; a < 3; ++a) ext[a][0] = std::min(ext[a][0], q[a]), ext[a][1] = std::max(ext[a][1], q[a]);
  });
  if (!any) return fit_camera(camera, lo, hi, margin);
  Camera c = camera;
  c.center = 0.5 * (ext[0][0] + ext[0][1]) * u + 0.5 * (ext[1][0] + ext[1][1]) * v + 0.5 * (ext[2][0] + ext[2][1]) * w;
  const double ty = std::tan(c.fov_y * 3.14159265358979323846 / 360), tx = ty * double(c.width) / double(c.height);
  double distance = 0;
  each_visible([&](const Vec3d& p) {
    const Vec3d q = p - c.center;
    const double qw = dot(q, w);
    distance = std::max({distance, qw + margin * std::abs(dot(q, u)) / tx, qw + margin * std::abs(dot(q, v)) / ty});
  });
  // (a voxel's half beyond its centre: the eye stays outside the visible box)
  const Vec3d sp = volume.spacing();
  distance = std::max(distance, 0.5 * (ext[2][1] - ext[2][0]) + std::max({sp.x, sp.y, sp.z}));
  c.eye = c.center + distance * w;
  return c;
}

Camera default_view_camera(const Volume& volume, const TransferFunction* transfer, const PatientFrame& frame,
                           std::string* note) {
  // The framing of the box's bounding sphere (whatever its size), turned to the direction: the
  // framing below then moves the eye along it
  Camera c = default_camera(volume);
  const Vec3d d = c.eye - c.center;
  const double m = std::max({std::abs(d.x), std::abs(d.y), std::abs(d.z)});
  c.eye = c.center + (m * length((1 / m) * d)) * default_view_direction(frame);
  c.up = default_view_up(frame);
  const double view_height = c.view_height;
  c = transfer ? frame_visible(c, volume, *transfer) : fit_camera(c, volume.box_lo(), volume.box_hi());
  c.view_height = view_height;
  if (note)
    *note = std::string("camera: from ") +
            (frame.known() ? "the anterior-left-superior (the file's patient frame, " + frame.axes + ")"
                           : std::string("(1, 0.75, 0.6), up +z (the volume gives no patient frame)")) +
            ", framing the visible content; --view, --azimuth/--elevation, --zoom or \"camera\" in a scene choose "
            "another";
  return c;
}

Light headlight(const Camera& camera) {
  Light l;
  l.type = Light::Type::directional;
  l.direction = normalize(camera.center - camera.eye);
  l.intensity = {1, 1, 1};
  return l;
}

}  // namespace volcast
