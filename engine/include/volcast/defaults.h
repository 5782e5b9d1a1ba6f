// The defaults that make a volume file's first image (docs/model.md, "Defaults"): the transfer
// function chosen from the volume (a label palette, a CT or MRI preset placed from the
// histogram, or a ramp over the robust range), the camera framing the visible content from an
// anatomical direction, and a headlight. A scene (or a flag) that sets any of them keeps its own.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "volcast/camera.h"
#include "volcast/lighting.h"
#include "volcast/transfer_function.h"
#include "volcast/views.h"
#include "volcast/volume.h"

namespace volcast {

// What the volume looks like, in the order the rules are tried
enum class VolumeKind {
  labels,  // a label map: the file says so, or at most 256 distinct integers in uniform regions
  ct,      // int16 or float32 values that look like CT Hounsfield units
  mri,     // an integer scan of non-negative values, not a label map
  other,   // anything else
};
const char* to_string(VolumeKind kind);

// The numbers the rules read, from one pass over the voxels
struct VolumeSummary {
  double lo = 0, hi = 0;           // the value range
  std::int64_t distinct = -1;      // integer volumes: how many distinct values (-1 for float32)
  std::vector<std::int64_t> values;  // integer volumes with at most 256 distinct values: them, ascending
  // Of the pairs of neighbours along x, y and z that are not both 0, the fraction of equal
  // ones: about 0.9 in a label atlas, 0.1 to 0.25 in an MRI (noise differs from voxel to voxel)
  double equal_neighbours = 0;
  double p2 = 0, p998 = 0;  // the 2nd and 99.8th percentiles (volume_percentile)
};
VolumeSummary summarize_volume(const Volume& volume);

// The value at fraction q (0 to 1) of the voxels sorted by value: the one at rank
// floor(q * (n - 1)), counting from 0. Exact for every volume; float32 volumes of more than
// 2^24 voxels are sampled at an even stride of voxels (the stride's every voxel in storage order).
double volume_percentile(const Volume& volume, double q);

// What a volume file says about itself: a NIfTI-1 intent_code of 1002 (NIFTI_INTENT_LABEL),
// and a colour table beside it (for DIR/NAME.nii.gz: DIR/NAME.nii.lut, DIR/NAME.lut, then
// DIR/NAME.nii.txt and DIR/NAME.txt where they read as colour tables), "" for none
bool file_says_labels(const std::string& path);
std::string colour_table_beside(const std::string& path);

// The kind of `volume`, read from `path` (its file, or "" for a volume in memory)
VolumeKind classify_volume(const Volume& volume, const VolumeSummary& summary, const std::string& path);

// The transfer function a scene gets when it gives none (docs/model.md, "Defaults"):
//   labels: the `labels` palette (label 0 transparent, every other label opaque: opacity 1 per
//           opacity unit distance of the finest spacing); a colour table beside the file makes
//           it a label map, and the note names it (--lut FILE renders its colours);
//   ct:     the ct-bone preset (its own window and level, in HU);
//   mri:    the mri-default preset spanning [p2, p99.8] of the values;
//   other:  a white opacity ramp from 0 at p2 to 0.1 at p99.8 (and 0.1 above it).
// `note` (when given) says which, and why, for the CLI's and volcast info's notes.
TransferFunction default_transfer_for(const Volume& volume, const std::string& path, std::string* note = nullptr,
                                      std::string* preset = nullptr);

// The distinct values of an integer volume (uint8, uint16, int16), ascending: its labels, as a
// label map's palette colours them. Throws InputError for a float32 volume.
std::vector<std::int64_t> volume_labels(const Volume& volume);

// The camera turned nowhere (its direction, up, field of view and size kept) and moved to frame
// what `transfer` shows of `volume`: perspective, the centre at the middle of the visible voxels'
// extents across and along the view, the eye as close as lets every visible voxel's centre
// into the frame with `margin` to spare (tighter than the corners of their box, which an
// oblique view of a round head leaves a third empty); orthographic, fit_camera of visible_box.
// Nothing visible: fit_camera of the volume's box.
Camera frame_visible(const Camera& camera, const Volume& volume, const TransferFunction& transfer, double margin = 1.05);

// The camera a scene gets when it gives none: perspective, 30 degrees, 512 x 512, looking from
// the anterior-left-superior direction normalize(A + 0.5 L + 0.3 S), up S, where `frame` is
// known, else from normalize(1, 0.75, 0.6), up +z (the direction before the patient frames),
// framing what `transfer` shows (frame_visible), or the volume's box where `transfer` is null
// (functions by label). `note` says which.
Camera default_view_camera(const Volume& volume, const TransferFunction* transfer, const PatientFrame& frame,
                           std::string* note = nullptr);
// The eye's direction of the default view (unit, from the centre toward the eye) and its up
Vec3d default_view_direction(const PatientFrame& frame);
Vec3d default_view_up(const PatientFrame& frame);

// A headlight: one directional light of intensity 1 travelling along the camera's view
// (from the eye to the centre)
Light headlight(const Camera& camera);

}  // namespace volcast
