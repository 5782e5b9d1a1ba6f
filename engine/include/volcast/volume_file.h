// Volume files: read any supported format, write raw (with a JSON sidecar), NRRD,
// MetaImage, NIfTI-1 or OME-Zarr. The formats, their keys and their errors are in README.md ("Volume files")
// and docs/input-errors.md.
#pragma once

#include <string>
#include <vector>

#include "volcast/volume.h"

namespace volcast {

// The volume in `path`, by its extension: .nrrd/.nhdr (NRRD), .mha/.mhd (MetaImage),
// .nii/.nii.gz (NIfTI-1), an OME-Zarr store (a directory ending in .zarr or holding .zattrs,
// .zgroup or zarr.json: level 0, channel 0, time step 0), or a DICOM series: a directory of slices, or one slice (.dcm, or
// any file with the DICM preamble) whose series in its directory is read. Voxel types the renderers do not keep are converted, and what
// that changed (the value range, precision) is appended to `warnings`. Throws InputError
// naming the file (and the header field or byte offset) for anything malformed or
// unsupported, before allocating when the sizes exceed memory.
Volume read_volume(const std::string& path, std::vector<std::string>* warnings = nullptr);

// Writes `volume` as `path` by its extension: .raw (with the scene `path`.json that reads
// it back), .nrrd, .mha, .nii or .nii.gz (NIfTI-1, at most 32767 voxels per axis), .zarr or
// .ome.zarr (an OME-Zarr 0.4 store with its pyramid, 64^3 zlib chunks; an existing Zarr store
// replaced whole, anything else there refused), atomically (nothing partial; an existing file is replaced only
// once the new one is complete). Returns the paths written. Throws InputError for another
// extension, RuntimeError when writing fails.
std::vector<std::string> write_volume(const Volume& volume, const std::string& path);

}  // namespace volcast
