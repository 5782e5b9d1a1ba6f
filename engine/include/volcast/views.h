// Camera views (docs/model.md section 2, "Views"): the six anatomical views in a volume
// file's patient frame, turns about the centre, zoom and framing a box. The CLI's --view,
// --azimuth, --elevation, --zoom and --fit; for the Python binding and the viewer as well.
#pragma once

#include <string>
#include <utility>

#include "volcast/camera.h"
#include "volcast/transfer_function.h"
#include "volcast/vec.h"
#include "volcast/volume.h"

namespace volcast {

// The anatomical direction each world axis increases toward, as three letters ("RAS": x to
// the patient's right, y anterior, z superior; "LPS": DICOM's), or "" where the file gives none
struct PatientFrame {
  std::string axes;
  bool known() const { return !axes.empty(); }
};

// The patient frame of a volume file's world (the readers keep the file's frame, its axes
// reordered onto the grid's): NIfTI-1 with an sform or qform RAS; a DICOM series (a directory,
// a .dcm or a file with the DICM preamble) LPS; NRRD its `space` when that is anatomical
// (RAS, LAS or LPS, spelt out or not); MetaImage LPS (ITK's physical space) when it gives an
// AnatomicalOrientation; none for anything else (raw files, generators, a missing file).
PatientFrame volume_file_frame(const std::string& path);

// The unit vector toward an anatomical direction, 'R', 'L', 'A', 'P', 'S' or 'I', in the
// frame; without one the world axes are taken as RAS (x right, y anterior, z superior).
Vec3d anatomical_direction(const PatientFrame& frame, char direction);

// The camera moved to view `name` (anterior, posterior, left, right, superior, inferior):
// the eye at the same distance from the centre on that side of it, up superior (anterior for
// superior and inferior: the face at the top, the patient's left on the image's right from
// below). Throws InputError naming the views for another name.
Camera anatomical_view(const Camera& camera, const PatientFrame& frame, const std::string& name);
// The eye turned about the centre: by `azimuth` degrees about camera.up (right-handed: the eye
// toward the image's right), then by `elevation` degrees toward the image's top (up turned
// with it), as VTK's Azimuth and Elevation. Throws InputError for non-finite angles.
Camera orbit_camera(const Camera& camera, double azimuth, double elevation);
// The image magnified `factor` times (> 0) about its centre: tan(fov_y / 2) or view_height
// divided by it, the eye left where it is.
Camera zoom_camera(const Camera& camera, double factor);
// The camera looking at the centre of the box [lo, hi] from its direction, as close as lets
// every corner of the box into the frame with `margin` (>= 1) to spare: perspective, the eye
// moved along the view; orthographic, view_height fitted (the eye kept outside the box).
Camera fit_camera(const Camera& camera, const Vec3d& lo, const Vec3d& hi, double margin = 1.05);
// The box of the voxels `transfer` shows (opacity > 0 at their value), one voxel wider on each
// side and clipped to the volume's box; the volume's box when it shows none.
std::pair<Vec3d, Vec3d> visible_box(const Volume& volume, const TransferFunction& transfer);

}  // namespace volcast
