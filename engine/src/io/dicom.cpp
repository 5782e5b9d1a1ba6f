// DICOM series through DCMTK: the single-frame slices of one series in a directory (not its
// subdirectories), stacked by their position along the slice normal, with RescaleSlope and
// RescaleIntercept applied (Hounsfield units for CT).
//
// The world frame is DICOM's patient frame (LPS, millimetres) as the files give it, as the
// other readers take their file's frame. Axial, coronal and sagittal slices, flipped or not,
// are reordered into that frame (io::orient); oblique slices and tilted-gantry stacks are
// refused until volumes carry a transform. Every error names the file (or the directory) and
// the tag. One slice's reading, the checks across slices and the decoding are
// io/dicom_slices.cpp; this file finds the series and assembles the volume.
#include <dcmtk/config/osconfig.h>  // first, as DCMTK requires
#include <dcmtk/dcmdata/dccodec.h>
#include <dcmtk/dcmdata/dcdeftag.h>
#include <dcmtk/dcmdata/dcdict.h>
#include <dcmtk/dcmdata/dcfilefo.h>
#include <dcmtk/dcmdata/dcmetinf.h>
#include <dcmtk/dcmdata/dcpixel.h>
#include <dcmtk/dcmdata/dcrledrg.h>
#include <dcmtk/dcmdata/dcxfer.h>
#include <dcmtk/dcmjpeg/djdecode.h>
#include <dcmtk/dcmjpls/djdecode.h>
#include <dcmtk/oflog/oflog.h>

#include <sys/stat.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <type_traits>

#include "format.h"
#include "io/dicom_slices.h"
#include "io/volume_io.h"
#include "volcast/error.h"

namespace volcast::io {

using namespace dicom_slices;

bool is_dicom_file(const std::string& path) {
  // (only a regular file is opened: a FIFO would block the sniffer forever)
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) return false;
  std::ifstream in(path, std::ios::binary);
  char head[132] = {};
  return in.read(head, sizeof head) && std::memcmp(head + 128, "DICM", 4) == 0;
}

namespace {

// The slices of the series in `dir` (all of them, or those of `wanted`'s SeriesInstanceUID),
// by file name; errors for a directory without images, a mixed series or a lost slice
std::vector<Slice> series_slices(const std::string& dir, const std::optional<std::string>& wanted,
                                 const std::string& what, std::vector<std::string>* warnings) {
  namespace fs = std::filesystem;
  std::error_code ec;
  // The images in the directory (not its subdirectories) by series, in name order
  std::vector<fs::path> files;
  std::vector<std::string> subdirs;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    std::error_code kind_ec;
    if (it->is_directory(kind_ec)) {
      subdirs.push_back(it->path().filename().string());
    } else if (it->is_regular_file(kind_ec)) {
      files.push_back(it->path());
    } else {
      // A broken link, FIFO, socket or device among the slices may be a lost slice: say so
      // rather than read a series without it
      const bool broken = it->is_symlink(kind_ec) && !fs::exists(it->path(), kind_ec);
      throw InputError(what + ": '" + it->path().filename().string() + "' is " +
                       (broken ? "a symbolic link to a missing file" : "not a regular file (a FIFO, socket or device)") +
                       "; a series directory holds regular files: remove it or restore the file it stood for");
    }
  }
  if (ec) throw InputError("cannot list " + what + ": " + ec.message());
  std::sort(files.begin(), files.end());
  std::sort(subdirs.begin(), subdirs.end());
  std::map<std::string, std::vector<Slice>> series;
  for (const fs::path& f : files) {
    // Beside a file that stands for its series, a file that cannot be read is skipped unless
    // what can be read of it names that series (a damaged slice is an error, never dropped)
    std::optional<Slice> s;
    try {
      s = read_slice(f.string());
    } catch (const InputError& e) {
      if (!wanted) throw;
      const std::optional<std::string> uid = series_uid_of_damaged(f.string());
      if (uid && *uid == *wanted) throw;
      if (warnings)
        warnings->push_back(what + ": skipped '" + f.filename().string() + "', which cannot be read (" + e.what() +
                            ") and " + (uid ? "is of series " + *uid : "names no series") + ", not the file's " +
                            (wanted->empty() ? "(none)" : *wanted));
      continue;
    }
    if (s) series[s->series].push_back(std::move(*s));
  }
  if (series.empty()) {
    std::string listed;
    for (std::size_t i = 0; i < subdirs.size() && i < 8; ++i) listed += (i ? ", " : "") + subdirs[i];
    throw InputError("no DICOM images in '" + dir + "' (" +
                     (files.empty() ? "it holds no files" : "none of its " + std::to_string(files.size()) + " files is one") +
                     (subdirs.empty() ? "" : "; subdirectories are not searched, and it has " + listed) +
                     (subdirs.size() > 8 ? ", ..." : "") + ")");
  }
  if (!wanted && series.size() > 1) {
    std::string listed;
    for (const auto& [uid, in] : series)
      listed += std::string(listed.empty() ? "" : "; ") + (uid.empty() ? "none" : uid) + ": " + std::to_string(in.size()) +
                " slices, e.g. '" + in.front().file + "'";
    throw InputError(what + ": mixed series, " + std::to_string(series.size()) + " different " +
                     tag_name(DCM_SeriesInstanceUID) + " (" + listed +
                     "); give a directory of one series, or one of its files to read that series");
  }
  return std::move(series[wanted.value_or(series.begin()->first)]);

}

// The grid of sorted, checked slices in index order (columns, rows, slices) and the world
// step along each index axis
struct SeriesLayout {
  Grid grid;
  std::array<Vec3d, 3> axes;
};

SeriesLayout series_layout(std::vector<Slice>& slices, const std::string& what) {
  for (Slice& s : slices) read_geometry(s);
  check_layout(slices, what);
  const double slice_spacing = stack(slices, what);
  const std::vector<std::vector<double>>& v = slices.front().shared;
  SeriesLayout out;
  Grid& grid = out.grid;
  grid.dims = {std::uint64_t(v[kColumns][0]), std::uint64_t(v[kRows][0]), slices.size()};
  // PixelSpacing is (between rows, between columns): y first
  grid.spacing = Vec3d(v[kPixelSpacing][1], v[kPixelSpacing][0], slice_spacing);
  grid.origin = slices.front().position;
  // The world step along each index axis: the row and column cosines (checked to be within
  // kCosineTolerance of 0 or +-1, so rounded exactly) and the normal the slices are sorted along
  const std::vector<double>& o = v[kOrientation];
  const Vec3d row(std::round(o[0]), std::round(o[1]), std::round(o[2]));
  const Vec3d column(std::round(o[3]), std::round(o[4]), std::round(o[5]));
  out.axes = {grid.spacing[0] * row, grid.spacing[1] * column, grid.spacing[2] * cross(row, column)};
  return out;
}

// The smallest type that holds every value in [lo, hi] exactly (integral: every value an integer)
DataType smallest_exact_type(double lo, double hi, bool integral) {
  return !integral                     ? DataType::float32
         : lo >= 0 && hi <= 255        ? DataType::uint8
         : lo >= -32768 && hi <= 32767 ? DataType::int16
         : lo >= 0 && hi <= 65535      ? DataType::uint16
                                       : DataType::float32;
}

// `f` (float32 values that `type` holds exactly) as `type`
Volume narrowed(const Volume& f, DataType type) {
  if (type == DataType::float32) return f;
  Volume out(type, f.grid());
  auto narrow = [&](auto* dst) {
    using T = std::remove_pointer_t<decltype(dst)>;
    std::transform(f.data_as<float>(), f.data_as<float>() + f.voxel_count(), dst, [](float x) { return T(x); });
  };
  if (type == DataType::uint8) narrow(out.data_as<std::uint8_t>());
  if (type == DataType::int16) narrow(out.data_as<std::int16_t>());
  if (type == DataType::uint16) narrow(out.data_as<std::uint16_t>());
  return out;
}

// The volume of sorted, checked slices: the grid in index order, the rescaled values kept
// in the smallest type that holds them exactly, oriented into the patient frame
Volume series_volume(std::vector<Slice>& slices, const std::string& what, std::vector<std::string>* warnings) {
  const SeriesLayout layout = series_layout(slices, what);
  const Grid& grid = layout.grid;
  const std::array<Vec3d, 3>& axes = layout.axes;

  // The rescaled values as float32 (room for a narrower copy checked first), slice by slice
  check_fits_in_memory(checked_volume_bytes(grid.dims, DataType::float32, what) +
                           checked_volume_bytes(grid.dims, DataType::int16, what),
                       what);
  Volume f(DataType::float32, grid);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  bool integral = true, rounded = false;
  const std::uint64_t plane = grid.dims[0] * grid.dims[1];
  for (std::size_t k = 0; k < slices.size(); ++k) {
    read_pixels(slices[k], f.data_as<float>() + k * plane, lo, hi, integral, rounded, warnings);
    slices[k].dcm.reset();
  }
  if (rounded && warnings)
    warnings->push_back(what + ": rescaled values " + num(lo) + " to " + num(hi) +
                        " are kept as float32 (integers beyond 2^24 round to float's precision)");

  // Kept as the smallest type that holds every value exactly
  return orient(narrowed(f, smallest_exact_type(lo, hi, integral)), axes, grid.origin, what, warnings);
}

}  // namespace

namespace {

// The slices of the series `path` names (a directory, or a file standing for its series in
// its directory), and the name errors give the series
std::vector<Slice> path_slices(const std::string& path, std::string& what, std::vector<std::string>* warnings) {
  namespace fs = std::filesystem;
  init_dcmtk();
  if (!dcmDataDict.isDictionaryLoaded())
    throw InputError("DICOM series '" + path +
                     "': DCMTK's data dictionary is not loaded (set DCMDICTPATH, or reinstall libdcmtk17)");
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st))
    throw InputError("cannot open DICOM series '" + path + "': " + (ec ? ec.message() : "No such file or directory"));

  // A file stands for its series in its directory
  std::optional<std::string> wanted;
  if (!fs::is_directory(st)) {
    if (!fs::is_regular_file(st)) throw InputError("DICOM file '" + path + "' is not a regular file");
    const std::optional<Slice> s = read_slice(path);
    if (!s)
      throw InputError("DICOM file '" + path + "': " +
                       (is_dicom_file(path) ? "not an image (it has no " + tag_name(DCM_PixelData) + ")"
                                            : "not a DICOM file (no 'DICM' at byte 128)"));
    wanted = s->series;
  }
  const fs::path parent = fs::path(path).parent_path();
  const std::string dir = !wanted ? path : parent.empty() ? "." : parent.string();
  what = "DICOM series '" + dir + "'";
  return series_slices(dir, wanted, what, warnings);
}

}  // namespace

Volume read_dicom_series(const std::string& path, std::vector<std::string>* warnings) {
  std::string what;
  std::vector<Slice> slices = path_slices(path, what, warnings);
  return series_volume(slices, what, warnings);
}

std::optional<BoxSource> dicom_box_source(const std::string& path, std::string* why_not) {
  (void)why_not;  // every series this reader reads can be read by box
  auto what = std::make_shared<std::string>();
  std::vector<std::string> skipped;  // (the whole read, which reports them, skips the same files)
  auto slices = std::make_shared<std::vector<Slice>>(path_slices(path, *what, &skipped));
  const SeriesLayout layout = series_layout(*slices, *what);
  // The type: what every slice's stored bits, rescaled, can hold (the whole read looks at the
  // values themselves, which no box sees all of)
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  bool integral = true;
  for (const Slice& s : *slices) {
    const std::vector<std::vector<double>>& v = s.shared;
    const int bits = int(v[kBitsStored][0]);
    const bool is_signed = v[kSigned][0] == 1;
    const double smin = is_signed ? -std::ldexp(1.0, bits - 1) : 0.0;
    const double smax = is_signed ? std::ldexp(1.0, bits - 1) - 1 : std::ldexp(1.0, bits) - 1;
    const double a = s.slope * smin + s.intercept, b = s.slope * smax + s.intercept;
    lo = std::min({lo, a, b});
    hi = std::max({hi, a, b});
    integral = integral && s.slope == std::floor(s.slope) && s.intercept == std::floor(s.intercept) &&
               std::max(std::abs(lo), std::abs(hi)) <= 16777216.0;
  }
  BoxSource out;
  const Orientation o = orientation(layout.grid.dims, layout.axes, layout.grid.origin, *what);
  out.grid = o.grid;
  out.kept = smallest_exact_type(lo, hi, integral);
  for (const Slice& s : *slices) out.files.push_back(s.file);
  out.read = [slices, what, layout, o, kept = out.kept](const Dims& first, const Dims& dims,
                                                       std::vector<std::string>* warnings) {
    for (std::size_t a = 0; a < 3; ++a)
      if (dims[a] == 0 || first[a] + dims[a] > o.grid.dims[a])
        throw InputError(*what + ": the box of a brick lies outside the volume");
    const FileBox box = file_box(o, layout.grid.dims, first, dims);
    const Dims& n = layout.grid.dims;
    Grid grid;
    grid.dims = box.dims;
    grid.spacing = layout.grid.spacing;
    Volume f(DataType::float32, grid);
    std::vector<float> plane(std::size_t(n[0] * n[1]));
    float* to = f.data_as<float>();
    // Only the slices the box crosses are decoded, one at a time; the box's rows kept
    for (std::uint64_t k = box.first[2]; k < box.first[2] + box.dims[2]; ++k) {
      Slice& s = (*slices)[std::size_t(k)];
      double slo = 0, shi = 0;
      bool sint = true, rounded = false;
      read_pixels(s, plane.data(), slo, shi, sint, rounded, warnings);
      for (std::uint64_t y = 0; y < box.dims[1]; ++y, to += box.dims[0])
        std::memcpy(to, plane.data() + (box.first[1] + y) * n[0] + box.first[0], std::size_t(box.dims[0]) * sizeof(float));
    }
    return orient_box(narrowed(f, kept), layout.axes, layout.grid.origin, box, o.grid, first, *what);
  };
  return out;
}

}  // namespace volcast::io
