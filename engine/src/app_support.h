// The app-support library: the engine internals volcast's own applications (apps/: the CLI and
// its MPI data-parallel frames) use beyond the public API (engine/include/volcast/), in one
// place. A host application needs none of them; these are what a command line adds: the
// output rules and the image and volume writers behind -o, --png and `volcast convert` (OME-Zarr
// stores too), the settings table behind every render flag, and, for a data-parallel frame, the
// brick grid, the ranks' compositing and the voxels as sampled. The test apps_use_the_public_api_and_app_support
// holds apps/ to including only these and volcast/*.h.
#pragma once

#include "bricks.h"             // the brick grid of a data-parallel frame (docs/model.md section 15)
#include "data_parallel.h"      // the ranks' march states and their compositing
#include "format.h"             // numbers in messages as the engine prints them
#include "io/image_files.h"     // EXR and PNG files written by the output rules
#include "io/output_files.h"    // the output rules: checked before any work, one transaction
#include "io/volume_io.h"       // volume files written (volcast convert)
#include "io/zarr.h"            // OME-Zarr stores written (volcast convert) and their levels (volcast info)
#include "sampled_volume.h"     // the voxels a renderer samples (half, B-spline coefficients)
#include "settings_table.h"     // every render key: its flag, its JSON value, its README entry
