// DICOM series through DCMTK: the single-frame slices of one series in a directory (not its
// subdirectories), stacked by their position along the slice normal, with RescaleSlope and
// RescaleIntercept applied (Hounsfield units for CT).
//
// The world frame is DICOM's patient frame (LPS, millimetres) as the files give it, as the
// other readers take their file's frame. Axial, coronal and sagittal slices, flipped or not,
// are reordered into that frame (io::orient); oblique slices and tilted-gantry stacks are
// refused until volumes carry a transform. Every error names the file (or the directory) and
// the tag.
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
#include "io/volume_io.h"
#include "volcast/error.h"

namespace volcast::io {

namespace {

constexpr double kCosineTolerance = 1e-4;  // direction cosines this close to 0 or 1 are axis-aligned
// Slice gaps may differ from the series' spacing (and slices sit off the stack's axis) by 1%
// of the spacing or 0.01 mm, whichever is larger
double tolerance(double spacing) { return std::max(0.01 * spacing, 0.01); }

// DCMTK, once per process: its console log off (volcast reports every error itself), and
// the decoders it has for compressed transfer syntaxes (RLE, JPEG, JPEG-LS) registered
void init_dcmtk() {
  [[maybe_unused]] static const bool once = [] {
    OFLog::getLogger("dcmtk").setLogLevel(OFLogger::OFF_LOG_LEVEL);
    DcmRLEDecoderRegistration::registerCodecs();
    DJDecoderRegistration::registerCodecs();
    DJLSDecoderRegistration::registerCodecs();
    return true;
  }();
}

std::string tag_name(const DcmTagKey& key) { return std::string(DcmTag(key).getTagName()) + " " + key.toString().c_str(); }

// The `count` numbers of `key` (any numeric or decimal-string VR), or throws naming the tag
std::vector<double> numbers(DcmItem& ds, const DcmTagKey& key, unsigned long count, const std::string& what) {
  DcmElement* e = nullptr;
  if (ds.findAndGetElement(key, e).bad() || e->getLength() == 0)
    throw InputError(what + ": " + tag_name(key) + " is missing");
  if (e->getVM() != count)
    throw InputError(what + ": " + tag_name(key) + " has " + std::to_string(e->getVM()) + " values, expected " +
                     std::to_string(count));
  std::vector<double> v(count);
  for (unsigned long i = 0; i < count; ++i) {
    OFString s;
    e->getOFString(s, i);
    v[i] = parse_number(s.c_str(), what + ": " + tag_name(key));
  }
  return v;
}

// What every slice of a series must share, compared in this order (tolerance: absolute)
struct SharedTag {
  DcmTagKey key;
  unsigned long count;
  double tolerance;
};
const SharedTag kShared[] = {{DCM_Rows, 1, 0},          {DCM_Columns, 1, 0},
                             {DCM_SamplesPerPixel, 1, 0}, {DCM_BitsAllocated, 1, 0},
                             {DCM_BitsStored, 1, 0},    {DCM_HighBit, 1, 0},
                             {DCM_PixelRepresentation, 1, 0}, {DCM_PixelSpacing, 2, 1e-4},
                             {DCM_ImageOrientationPatient, 6, kCosineTolerance}};
enum { kRows, kColumns, kSamples, kBitsAllocated, kBitsStored, kHighBit, kSigned, kPixelSpacing, kOrientation };

// One image file: its dataset (the pixel data stay in the file until read) and its place
struct Slice {
  std::string file;
  std::unique_ptr<DcmFileFormat> dcm;
  std::string series;                       // SeriesInstanceUID ("" when absent)
  std::vector<std::vector<double>> shared;  // the kShared values
  Vec3d position;                           // ImagePositionPatient
  double along = 0;                         // the position along the slice normal
  double slope = 1, intercept = 0;
  DcmDataset& ds() const { return *dcm->getDataset(); }
  std::string what() const { return "DICOM file '" + file + "'"; }
};

// After a failed load: when the file ends inside its pixel data, an error with both sizes.
// DCMTK keeps the element it was reading but not where it started, so the element's header
// (its tag and declared length, in any of the three encodings) is looked up in the bytes.
[[noreturn]] void throw_load_error(const Slice& s, const OFCondition& c) {
  DcmElement* pixels = nullptr;
  if (s.ds().findAndGetElement(DCM_PixelData, pixels).good() && pixels->getLength() != 0xffffffff) {
    const std::uint32_t declared = pixels->getLength();
    const std::vector<std::uint8_t> b = read_file_bytes(s.file);
    auto u32 = [&](std::size_t at, bool big) {
      return big ? std::uint32_t(b[at]) << 24 | std::uint32_t(b[at + 1]) << 16 | std::uint32_t(b[at + 2]) << 8 | b[at + 3]
                 : std::uint32_t(b[at + 3]) << 24 | std::uint32_t(b[at + 2]) << 16 | std::uint32_t(b[at + 1]) << 8 | b[at];
    };
    for (std::size_t at = b.size() >= 12 ? b.size() - 12 : 0; at-- > 0;) {
      const bool le = b[at] == 0xe0 && b[at + 1] == 0x7f && b[at + 2] == 0x10 && b[at + 3] == 0x00;
      const bool be = b[at] == 0x7f && b[at + 1] == 0xe0 && b[at + 2] == 0x00 && b[at + 3] == 0x10;
      const std::size_t start = (le && u32(at + 4, false) == declared) ? at + 8
                                : ((le || be) && u32(at + 8, be) == declared) ? at + 12 : 0;
      if (start > 0)
        throw InputError(s.what() + ": the pixel data, " + tag_name(DCM_PixelData) + ", are truncated: the file ends after " +
                         std::to_string(b.size() - start) + " of the " + std::to_string(declared) + " bytes declared");
    }
  }
  throw InputError(s.what() + ": cannot parse it (DCMTK: " + c.text() + ")");
}

// The slice in `file`, or nothing when it is not a DICOM image (no DICOM preamble, or no
// pixel data: a DICOMDIR, a report, a structure set)
std::optional<Slice> read_slice(const std::string& file) {
  // (a regular file, recorded as an input: an output must not replace a slice)
  check_input_file(file, "DICOM file");
  // A file that cannot be opened is an error, never a slice skipped (the series would lose it)
  if (std::ifstream probe(file, std::ios::binary); !probe)
    throw InputError("DICOM file '" + file + "': cannot open it: " + std::strerror(errno));
  if (!is_dicom_file(file)) return std::nullopt;
  Slice s;
  s.file = file;
  s.dcm = std::make_unique<DcmFileFormat>();
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(file, ec);
  if (!ec) check_fits_in_memory(size, s.what());  // what DCMTK may hold of it
  // The deflated syntax is refused before DCMTK reads the dataset: an inflated element may
  // declare any length, and DCMTK allocates what it declares (found by fuzz_dicom)
  {
    DcmFileFormat meta;
    OFString syntax;
    if (meta.loadFile(file.c_str(), EXS_Unknown, EGL_noChange, 4096, ERM_metaOnly).good() &&
        meta.getMetaInfo()->findAndGetOFString(DCM_TransferSyntaxUID, syntax).good() &&
        DcmXfer(syntax.c_str()).getXfer() == EXS_DeflatedLittleEndianExplicit)
      throw InputError(s.what() + ": transfer syntax " + syntax.c_str() +
                       " (Deflated Explicit VR Little Endian) is not supported; volcast decodes uncompressed, RLE, "
                       "JPEG and JPEG-LS data");
  }
  // Elements longer than 4096 bytes (the pixel data) are read from the file when needed
  const OFCondition c = s.dcm->loadFile(file.c_str(), EXS_Unknown, EGL_noChange, 4096, ERM_fileOnly);
  if (c.bad()) throw_load_error(s, c);
  if (!s.ds().tagExists(DCM_PixelData)) return std::nullopt;
  OFString uid;
  if (s.ds().findAndGetOFString(DCM_SeriesInstanceUID, uid).good()) s.series = uid.c_str();
  return s;
}

// The geometry and pixel layout of a slice of the series being read
void read_geometry(Slice& s) {
  DcmDataset& ds = s.ds();
  Sint32 frames = 1;
  if (ds.findAndGetSint32(DCM_NumberOfFrames, frames).good() && frames != 1)
    throw InputError(s.what() + ": " + tag_name(DCM_NumberOfFrames) + " is " + std::to_string(frames) +
                     ": multi-frame images are not supported, only series of single-frame slices");
  for (const SharedTag& t : kShared) s.shared.push_back(numbers(ds, t.key, t.count, s.what()));
  const std::vector<double> p = numbers(ds, DCM_ImagePositionPatient, 3, s.what());
  s.position = Vec3d(p[0], p[1], p[2]);
  if (ds.tagExists(DCM_RescaleSlope)) s.slope = numbers(ds, DCM_RescaleSlope, 1, s.what())[0];
  if (ds.tagExists(DCM_RescaleIntercept)) s.intercept = numbers(ds, DCM_RescaleIntercept, 1, s.what())[0];
  if (s.slope == 0) throw InputError(s.what() + ": " + tag_name(DCM_RescaleSlope) + " is 0");
  if (ds.tagExists(DCM_ModalityLUTSequence))
    throw InputError(s.what() + ": " + tag_name(DCM_ModalityLUTSequence) +
                     " is not supported (only RescaleSlope and RescaleIntercept)");
}

std::string values(const std::vector<double>& v) {
  std::string out;
  for (double d : v) out += (out.empty() ? "" : "\\") + num(d);
  return out;
}

// Checks what the slices share and that the first slice's layout is one volcast reads
void check_layout(const std::vector<Slice>& slices, const std::string& what) {
  const Slice& first = slices.front();
  for (const Slice& s : slices)
    for (std::size_t t = 0; t < std::size(kShared); ++t)
      for (std::size_t i = 0; i < kShared[t].count; ++i)
        if (!(std::abs(s.shared[t][i] - first.shared[t][i]) <= kShared[t].tolerance))
          throw InputError(what + ": the slices differ in " + tag_name(kShared[t].key) + ": '" + first.file + "' has " +
                           values(first.shared[t]) + ", '" + s.file + "' has " + values(s.shared[t]));
  const std::vector<std::vector<double>>& v = first.shared;
  auto fail = [&](int t, const std::string& why) {
    throw InputError(first.what() + ": " + tag_name(kShared[t].key) + " is " + values(v[std::size_t(t)]) + ": " + why);
  };
  if (v[kRows][0] < 1) fail(kRows, "expected at least 1");
  if (v[kColumns][0] < 1) fail(kColumns, "expected at least 1");
  if (v[kSamples][0] != 1) fail(kSamples, "only single-sample (grey-scale) images are supported, not colour");
  const double bits = v[kBitsAllocated][0], stored = v[kBitsStored][0], high = v[kHighBit][0];
  if (bits != 8 && bits != 16 && bits != 32) fail(kBitsAllocated, "expected 8, 16 or 32");
  if (stored < 1 || stored > bits) fail(kBitsStored, "expected 1 to BitsAllocated (" + num(bits) + ")");
  if (high < stored - 1 || high >= bits)
    fail(kHighBit, "expected BitsStored - 1 (" + num(stored - 1) + ") to BitsAllocated - 1");
  if (v[kSigned][0] != 0 && v[kSigned][0] != 1) fail(kSigned, "expected 0 (unsigned) or 1 (signed)");
  for (double d : v[kPixelSpacing])
    if (!(d > 0)) fail(kPixelSpacing, "spacings must be > 0");
  // Rows and columns each along a world axis, forwards or backwards (axial, coronal, sagittal,
  // flipped: read_dicom_series reorders them); oblique slices need a transform the grid lacks
  const std::vector<double>& o = v[kOrientation];
  auto is = [](double a, double b) { return std::abs(a - b) <= kCosineTolerance; };
  if (!std::all_of(o.begin(), o.end(), [&](double c) { return is(c, 0) || is(std::abs(c), 1); }))
    fail(kOrientation, "the slices are oblique (rotated); only axis-aligned slices (axial, coronal or sagittal, "
                       "flipped or not) are supported until volumes carry a transform");
  const Vec3d row(std::round(o[0]), std::round(o[1]), std::round(o[2]));
  const Vec3d column(std::round(o[3]), std::round(o[4]), std::round(o[5]));
  if (length(row) != 1 || length(column) != 1 || dot(row, column) != 0)
    fail(kOrientation, "the row and column directions are not two different axes");
}

// Sorts the slices along the normal and returns the spacing between them, checking that
// they are evenly spaced (no slice missing), distinct, and stacked along the normal
double stack(std::vector<Slice>& slices, const std::string& what) {
  const std::vector<double>& o = slices.front().shared[kOrientation];
  const Vec3d row(o[0], o[1], o[2]), column(o[3], o[4], o[5]);
  const Vec3d normal = cross(row, column);
  for (Slice& s : slices) s.along = dot(s.position, normal);
  std::sort(slices.begin(), slices.end(), [](const Slice& a, const Slice& b) { return a.along < b.along; });
  const std::size_t n = slices.size();
  if (n == 1) {
    // One slice: the slice spacing, or the thickness, or 1
    for (const DcmTagKey& key : {DCM_SpacingBetweenSlices, DCM_SliceThickness})
      if (slices[0].ds().tagExists(key)) {
        const double d = numbers(slices[0].ds(), key, 1, slices[0].what())[0];
        if (d > 0) return d;
      }
    return 1;
  }
  auto where = [](const Slice& s) { return "'" + s.file + "' (at " + num(s.along) + " mm)"; };
  std::vector<double> gaps(n - 1);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    gaps[i] = slices[i + 1].along - slices[i].along;
    if (gaps[i] < 1e-4)
      throw InputError(what + ": slices " + where(slices[i]) + " and " + where(slices[i + 1]) +
                       " are at the same position; several images per position (time points, echoes) are not supported");
  }
  // The expected gap is the median one: missing slices make a few gaps larger
  std::vector<double> sorted = gaps;
  std::nth_element(sorted.begin(), sorted.begin() + std::ptrdiff_t(sorted.size() / 2), sorted.end());
  const double expected = sorted[sorted.size() / 2];
  for (std::size_t i = 0; i + 1 < n; ++i)
    if (std::abs(gaps[i] - expected) > tolerance(expected))
      throw InputError(what + ": the slices are not evenly spaced (missing slices?): the gap between " + where(slices[i]) +
                       " and " + where(slices[i + 1]) + " is " + num(gaps[i]) + " mm, the series' spacing is " +
                       num(expected) + " mm (" + std::to_string(n) + " slices from " + num(slices.front().along) +
                       " to " + num(slices.back().along) + " mm)");
  // Each slice's in-plane offset from the first must be zero (no gantry tilt or shear)
  const std::vector<double>& ps = slices.front().shared[kPixelSpacing];
  for (const Slice& s : slices) {
    const Vec3d d = s.position - slices.front().position;
    if (std::abs(dot(d, row)) > tolerance(ps[1]) || std::abs(dot(d, column)) > tolerance(ps[0]))
      throw InputError(what + ": slice '" + s.file + "' is shifted in-plane by (" + num(dot(d, row)) + ", " +
                       num(dot(d, column)) + ") mm from '" + slices.front().file +
                       "' (a tilted gantry or a sheared stack); not supported until volumes carry a transform");
  }
  return (slices.back().along - slices.front().along) / double(n - 1);
}

// Decodes a slice's frame into `dst` (columns x rows floats) as slope x stored + intercept
void read_pixels(const Slice& s, float* dst, double& lo, double& hi, bool& integral, bool& rounded,
                 std::vector<std::string>* warnings) {
  DcmDataset& ds = s.ds();
  const DcmXfer xfer(ds.getOriginalXfer());
  if (xfer.isEncapsulated() && !DcmCodecList::canChangeCoding(xfer.getXfer(), EXS_LittleEndianExplicit))
    throw InputError(s.what() + ": transfer syntax " + xfer.getXferID() + " (" + xfer.getXferName() +
                     ") is not supported; volcast decodes uncompressed, RLE, JPEG and JPEG-LS data");
  const std::vector<std::vector<double>>& v = s.shared;
  const std::size_t count = std::size_t(v[kRows][0]) * std::size_t(v[kColumns][0]);
  const std::size_t bytes = std::size_t(v[kBitsAllocated][0]) / 8;
  DcmElement* pixels = nullptr;
  ds.findAndGetElement(DCM_PixelData, pixels);
  // Uncompressed: the declared length against the frame's (padded to even length)
  const std::uint64_t need = count * bytes, held = pixels->getLength();
  if (!xfer.isEncapsulated() && held < need)
    throw InputError(s.what() + ": the pixel data, " + tag_name(DCM_PixelData) + ", hold " + std::to_string(held) +
                     " bytes, fewer than Rows x Columns x BitsAllocated / 8 = " + std::to_string(need));
  if (!xfer.isEncapsulated() && held > need + need % 2 && warnings)
    warnings->push_back(s.what() + ": the pixel data, " + tag_name(DCM_PixelData) + ", hold " + std::to_string(held) +
                        " bytes, more than Rows x Columns x BitsAllocated / 8 = " + std::to_string(need) +
                        "; the rest is ignored");
  std::vector<std::uint8_t> frame(count * bytes + 1);  // (+1: DCMTK may pad to even length)
  Uint32 fragment = 0;
  OFString colour;
  const OFCondition c = pixels->getUncompressedFrame(&ds, 0, fragment, frame.data(), Uint32(frame.size()), colour);
  if (c.bad())
    throw InputError(s.what() + ": cannot decode the pixel data (" + xfer.getXferName() + "; DCMTK: " + c.text() + ")");
  // The stored value: BitsStored bits ending at HighBit, two's complement when signed
  const unsigned stored_bits = unsigned(v[kBitsStored][0]), shift = unsigned(v[kHighBit][0]) + 1 - stored_bits;
  const std::uint64_t mask = (std::uint64_t(1) << stored_bits) - 1;
  const bool is_signed = v[kSigned][0] == 1;
  // DCMTK gives the frame in host byte order, swapping 16-bit words (the VR is OW): 32-bit
  // values from big-endian data then have their halves swapped
  const bool swap_halves = bytes == 4 && xfer.isBigEndian();
  for (std::size_t i = 0; i < count; ++i) {
    std::uint32_t raw = 0;
    if (bytes == 1) raw = frame[i];
    else if (bytes == 2) { std::uint16_t w; std::memcpy(&w, &frame[2 * i], 2); raw = w; }
    else std::memcpy(&raw, &frame[4 * i], 4);
    if (swap_halves) raw = raw >> 16 | raw << 16;
    const std::uint64_t u = (raw >> shift) & mask;
    const double stored = is_signed && (u >> (stored_bits - 1)) ? double(u) - std::ldexp(1.0, int(stored_bits)) : double(u);
    const double value = s.slope * stored + s.intercept;
    lo = std::min(lo, value);
    hi = std::max(hi, value);
    const bool whole = value == std::floor(value);
    integral = integral && whole;
    dst[i] = float(value);
    rounded = rounded || (whole && double(dst[i]) != value);
  }
}

}  // namespace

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
                                 const std::string& what) {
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
  for (const fs::path& f : files)
    if (std::optional<Slice> s = read_slice(f.string())) series[s->series].push_back(std::move(*s));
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
std::vector<Slice> path_slices(const std::string& path, std::string& what) {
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
  return series_slices(dir, wanted, what);
}

}  // namespace

Volume read_dicom_series(const std::string& path, std::vector<std::string>* warnings) {
  std::string what;
  std::vector<Slice> slices = path_slices(path, what);
  return series_volume(slices, what, warnings);
}

std::optional<BoxSource> dicom_box_source(const std::string& path, std::string* why_not) {
  (void)why_not;  // every series this reader reads can be read by box
  auto what = std::make_shared<std::string>();
  auto slices = std::make_shared<std::vector<Slice>>(path_slices(path, *what));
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
    float* out = f.data_as<float>();
    // Only the slices the box crosses are decoded, one at a time; the box's rows kept
    for (std::uint64_t k = box.first[2]; k < box.first[2] + box.dims[2]; ++k) {
      Slice& s = (*slices)[std::size_t(k)];
      double slo = 0, shi = 0;
      bool sint = true, rounded = false;
      read_pixels(s, plane.data(), slo, shi, sint, rounded, warnings);
      for (std::uint64_t y = 0; y < box.dims[1]; ++y, out += box.dims[0])
        std::memcpy(out, plane.data() + (box.first[1] + y) * n[0] + box.first[0], std::size_t(box.dims[0]) * sizeof(float));
    }
    return orient_box(narrowed(f, kept), layout.axes, layout.grid.origin, box, o.grid, first, *what);
  };
  return out;
}

}  // namespace volcast::io
