// The slices of a DICOM series through DCMTK (io/dicom_slices.h): reading one file's
// dataset, the tags every slice must share, sorting them along the normal, and decoding a
// slice's pixels (RLE, JPEG, JPEG-LS) rescaled.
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

namespace volcast::io::dicom_slices {

namespace {

// Slice gaps may differ from the series' spacing (and slices sit off the stack's axis) by 1%
// of the spacing or 0.01 mm, whichever is larger
double tolerance(double spacing) { return std::max(0.01 * spacing, 0.01); }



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

}  // namespace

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

std::optional<std::string> series_uid_of_damaged(const std::string& file) {
  DcmFileFormat meta;
  OFString syntax;
  if (meta.loadFile(file.c_str(), EXS_Unknown, EGL_noChange, 4096, ERM_metaOnly).good() &&
      meta.getMetaInfo()->findAndGetOFString(DCM_TransferSyntaxUID, syntax).good() &&
      DcmXfer(syntax.c_str()).getXfer() == EXS_DeflatedLittleEndianExplicit)
    return std::nullopt;
  // A failed load keeps the elements read before the damage; the UID comes early (0020,000e)
  DcmFileFormat dcm;
  (void)dcm.loadFile(file.c_str(), EXS_Unknown, EGL_noChange, 4096, ERM_fileOnly);
  OFString uid;
  if (dcm.getDataset()->findAndGetOFString(DCM_SeriesInstanceUID, uid).good()) return std::string(uid.c_str());
  return std::nullopt;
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

}  // namespace volcast::io::dicom_slices
