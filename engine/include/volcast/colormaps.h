// Named colour maps (docs/model.md section 5, "Colour maps"): the colours of a transfer
// function, over a value range, without its opacity. The CLI's --colormap, for the Python
// binding and the viewer as well.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "volcast/transfer_function.h"
#include "volcast/vec.h"

namespace volcast {

struct Colormap {
  std::string name, description;
  // A categorical palette (labels): colours[(label - 1) mod size] for labels other than 0;
  // otherwise a ramp: colours at even steps over [0, 1] of the range
  bool categorical = false;
  std::vector<Vec3d> colours;  // linear RGB (the published sRGB values decoded)
};

// Every colour map, in the order `volcast render --help` names them: grey, bone, hot,
// viridis, inferno, cool-warm and labels.
const std::vector<Colormap>& colormaps();
// The map named `name`; throws InputError listing the names when there is none.
const Colormap& find_colormap(const std::string& name);
// A ramp's colour at fraction t of its range (clamped to [0, 1]), linear between its steps.
Vec3d colormap_colour(const Colormap& map, double t);
// A categorical map's colour of `label`: colours[(label - 1) mod size].
Vec3d colormap_label_colour(const Colormap& map, std::int64_t label);
// A ramp's colours over [lo, hi] (lo < hi) with the opacity of `opacity` (control points):
// points at both functions' values, so that the colour is the map's and the opacity
// `opacity`'s at every value. Throws InputError for a categorical map or other kinds.
TransferFunction colormap_transfer(const Colormap& map, double lo, double hi, const TransferFunction& opacity);
// A categorical map's label map: each of `labels` but 0 its palette colour, with `opacity`.
TransferFunction label_palette(const Colormap& map, const std::vector<std::int64_t>& labels, double opacity,
                               double opacity_unit_distance = 1);

// A colour table file as a label map (docs/model.md section 5, "Colour tables"): mricron's .lut
// (exactly 768 bytes: 256 red, then 256 green, then 256 blue; label i that colour, opaque, 0
// transparent) or a text table of ITK-SNAP (`index r g b [a [visible [mesh]]] ["name"]`, a in
// [0, 1], visible 0 hiding the label) or 3D Slicer (`index name r g b [a]`, a in 0 to 255),
// colours 0 to 255 in sRGB, decoded to linear; '#' starts a comment. Throws InputError naming the
// file and the line for anything else.
TransferFunction read_colour_table(const std::string& path, double opacity_unit_distance = 1);

}  // namespace volcast
