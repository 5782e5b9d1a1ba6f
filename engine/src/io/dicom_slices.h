// The slices of a DICOM series (io/dicom_slices.cpp), for the series reader (io/dicom.cpp):
// one image file's dataset and place, the tags every slice must share, the stack along the
// slice normal, and a slice's pixels rescaled.
#pragma once

#include <dcmtk/config/osconfig.h>  // first, as DCMTK requires
#include <dcmtk/dcmdata/dcfilefo.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "volcast/vec.h"

namespace volcast::io::dicom_slices {

constexpr double kCosineTolerance = 1e-4;  // direction cosines this close to 0 or 1 are axis-aligned
// The order of Slice::shared (the tags every slice must share, dicom_slices.cpp's kShared)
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

// DCMTK, once per process: its console log off (volcast reports every error itself), and
// the decoders it has for compressed transfer syntaxes (RLE, JPEG, JPEG-LS) registered
void init_dcmtk();

// A tag's name and number for messages: "Rows (0028,0010)"
std::string tag_name(const DcmTagKey& key);

// The slice in `file`, or nothing when it is not a DICOM image (no DICOM preamble, or no
// pixel data: a DICOMDIR, a report, a structure set)
std::optional<Slice> read_slice(const std::string& file);

// The SeriesInstanceUID of a file read_slice refused (a truncated or damaged file), from what
// DCMTK could read of its dataset; none where the file gives none (or is deflated, which is
// never inflated to look)
std::optional<std::string> series_uid_of_damaged(const std::string& file);

// The geometry and pixel layout of a slice of the series being read
void read_geometry(Slice& s);

// Numbers for messages: "0\\1\\0", as DICOM writes them
std::string values(const std::vector<double>& v);

// Checks what the slices share and that the first slice's layout is one volcast reads
void check_layout(const std::vector<Slice>& slices, const std::string& what);

// Sorts the slices along the normal and returns the spacing between them, checking that
// they are evenly spaced (no slice missing), distinct, and stacked along the normal
double stack(std::vector<Slice>& slices, const std::string& what);

// Decodes a slice's frame into `dst` (columns x rows floats) as slope x stored + intercept
void read_pixels(const Slice& s, float* dst, double& lo, double& hi, bool& integral, bool& rounded,
                 std::vector<std::string>* warnings);

}  // namespace volcast::io::dicom_slices
