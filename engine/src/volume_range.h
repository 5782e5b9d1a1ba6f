// The value range of the volume being rendered, remembered between frames (internal).
#pragma once

#include <utility>

#include "volcast/volume.h"

namespace volcast {

// volume.range(), remembered for the last volume asked about: frames ask for it every time
// (the default gradient threshold, the float bounds) and it is a pass over every voxel, 4 ms
// for a 7 M-voxel scan. Keyed by the voxels' address, count and generation: the contract the
// renderers' uploads rely on (Volume::touch after changing voxels in place) keeps it true.
std::pair<double, double> remembered_range(const Volume& volume);

}  // namespace volcast
