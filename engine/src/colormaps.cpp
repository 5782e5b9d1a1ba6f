// Named colour maps (volcast/colormaps.h): published values, sampled at 17 even steps of
// [0, 1], in sRGB as published and decoded to linear once here (as transfer_presets.cpp does).
#include "volcast/colormaps.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "format.h"
#include "volcast/error.h"

namespace volcast {

namespace {

using Srgb = double[3];

double srgb_to_linear(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }

template <std::size_t N>
Colormap make(const char* name, const char* description, const Srgb (&rgb)[N], bool categorical = false) {
  Colormap m{name, description, categorical, {}};
  for (const Srgb& c : rgb) m.colours.push_back({srgb_to_linear(c[0]), srgb_to_linear(c[1]), srgb_to_linear(c[2])});
  return m;
}

// matplotlib's maps at x = i / 16: gray, bone and hot from their segment data, viridis and
// inferno their 256-entry tables' entries round(255 i / 16), coolwarm (Kenneth Moreland's
// cool-warm, its 33-point table) every other point; the labels palette is matplotlib's
// tab20 (the Vega category20 colours)
const Srgb kGrey[17] = {{0, 0, 0}, {0.0625, 0.0625, 0.0625}, {0.125, 0.125, 0.125}, {0.1875, 0.1875, 0.1875},
                        {0.25, 0.25, 0.25}, {0.3125, 0.3125, 0.3125}, {0.375, 0.375, 0.375}, {0.4375, 0.4375, 0.4375},
                        {0.5, 0.5, 0.5}, {0.5625, 0.5625, 0.5625}, {0.625, 0.625, 0.625}, {0.6875, 0.6875, 0.6875},
                        {0.75, 0.75, 0.75}, {0.8125, 0.8125, 0.8125}, {0.875, 0.875, 0.875}, {0.9375, 0.9375, 0.9375},
                        {1, 1, 1}};
const Srgb kBone[17] = {{0, 0, 0}, {0.054687, 0.054687, 0.076087}, {0.109375, 0.109375, 0.152174},
                        {0.164062, 0.164062, 0.228261}, {0.21875, 0.21875, 0.304348}, {0.273437, 0.273437, 0.380435},
                        {0.328125, 0.33138, 0.453125}, {0.382812, 0.406576, 0.507812}, {0.4375, 0.481771, 0.5625},
                        {0.492187, 0.556966, 0.617187}, {0.546875, 0.632161, 0.671875}, {0.601562, 0.707357, 0.726562},
                        {0.658203, 0.78125, 0.78125}, {0.743652, 0.835938, 0.835937}, {0.829102, 0.890625, 0.890625},
                        {0.914551, 0.945312, 0.945312}, {1, 1, 1}};
const Srgb kHot[17] = {{0.0416, 0, 0}, {0.205674, 0, 0}, {0.369748, 0, 0}, {0.533822, 0, 0}, {0.697896, 0, 0},
                       {0.86197, 0, 0}, {1, 0.026043, 0}, {1, 0.190105, 0}, {1, 0.354167, 0}, {1, 0.518229, 0},
                       {1, 0.682292, 0}, {1, 0.846354, 0}, {1, 1, 0.015624}, {1, 1, 0.261718}, {1, 1, 0.507812},
                       {1, 1, 0.753906}, {1, 1, 1}};
const Srgb kViridis[17] = {{0.267004, 0.004874, 0.329415}, {0.282327, 0.094955, 0.417331}, {0.278826, 0.17549, 0.483397},
                           {0.258965, 0.251537, 0.524736}, {0.229739, 0.322361, 0.545706}, {0.19943, 0.387607, 0.554642},
                           {0.172719, 0.448791, 0.557885}, {0.149039, 0.508051, 0.55725}, {0.127568, 0.566949, 0.550556},
                           {0.120081, 0.622161, 0.534946}, {0.153894, 0.680203, 0.504172}, {0.239374, 0.735588, 0.455688},
                           {0.360741, 0.785964, 0.387814}, {0.506271, 0.828786, 0.300362}, {0.668054, 0.861999, 0.196293},
                           {0.83527, 0.886029, 0.102646}, {0.993248, 0.906157, 0.143936}};
const Srgb kInferno[17] = {{0.001462, 0.000466, 0.013866}, {0.042253, 0.028139, 0.141141}, {0.129285, 0.047293, 0.290788},
                           {0.238273, 0.036621, 0.396353}, {0.3415, 0.062325, 0.429425}, {0.441207, 0.099338, 0.431594},
                           {0.54092, 0.134729, 0.415123}, {0.640135, 0.171438, 0.381065}, {0.735683, 0.215906, 0.330245},
                           {0.817341, 0.270954, 0.27039}, {0.890341, 0.347957, 0.198286}, {0.944285, 0.442772, 0.120354},
                           {0.977092, 0.55085, 0.03905}, {0.987945, 0.667748, 0.058329}, {0.976108, 0.789974, 0.196018},
                           {0.948683, 0.910473, 0.395289}, {0.988362, 0.998364, 0.644924}};
const Srgb kCoolWarm[17] = {{0.229806, 0.298718, 0.753683}, {0.303869, 0.406535, 0.844959}, {0.383013, 0.509419, 0.917388},
                            {0.466667, 0.604563, 0.968155}, {0.552953, 0.688929, 0.995376}, {0.639176, 0.7596, 0.998151},
                            {0.722193, 0.813953, 0.976575}, {0.798692, 0.849786, 0.931689}, {0.865395, 0.86541, 0.865396},
                            {0.924128, 0.827385, 0.774508}, {0.958853, 0.769768, 0.678008}, {0.969954, 0.694267, 0.579375},
                            {0.958003, 0.602842, 0.481776}, {0.923945, 0.497309, 0.38797}, {0.869187, 0.378313, 0.300267},
                            {0.795632, 0.241284, 0.220526}, {0.705673, 0.015556, 0.150233}};
const Srgb kLabels[20] = {{0.121569, 0.466667, 0.705882}, {0.682353, 0.780392, 0.909804}, {1, 0.498039, 0.054902},
                          {1, 0.733333, 0.470588}, {0.172549, 0.627451, 0.172549}, {0.596078, 0.87451, 0.541176},
                          {0.839216, 0.152941, 0.156863}, {1, 0.596078, 0.588235}, {0.580392, 0.403922, 0.741176},
                          {0.772549, 0.690196, 0.835294}, {0.54902, 0.337255, 0.294118}, {0.768627, 0.611765, 0.580392},
                          {0.890196, 0.466667, 0.760784}, {0.968627, 0.713725, 0.823529}, {0.498039, 0.498039, 0.498039},
                          {0.780392, 0.780392, 0.780392}, {0.737255, 0.741176, 0.133333}, {0.858824, 0.858824, 0.552941},
                          {0.090196, 0.745098, 0.811765}, {0.619608, 0.854902, 0.898039}};

std::vector<Colormap> build() {
  return {make("grey", "black to white (matplotlib's gray)", kGrey),
          make("bone", "grey with a blue tint (matplotlib's bone)", kBone),
          make("hot", "black, red, yellow, white (matplotlib's hot)", kHot),
          make("viridis", "perceptually uniform, purple to yellow (matplotlib's viridis)", kViridis),
          make("inferno", "perceptually uniform, black to yellow (matplotlib's inferno)", kInferno),
          make("cool-warm", "diverging blue to red through grey (Moreland's cool-warm)", kCoolWarm),
          make("labels", "categorical: label L other than 0 the colour (L - 1) mod 20 (matplotlib's tab20)", kLabels,
               true)};
}

}  // namespace

const std::vector<Colormap>& colormaps() {
  static const std::vector<Colormap> maps = build();
  return maps;
}

const Colormap& find_colormap(const std::string& name) {
  std::string names;
  for (const Colormap& m : colormaps()) {
    if (m.name == name) return m;
    names += (names.empty() ? "" : ", ") + m.name;
  }
  throw InputError("unknown colour map '" + name + "', expected one of: " + names);
}

Vec3d colormap_colour(const Colormap& map, double t) {
  const std::size_t last = map.colours.size() - 1;
  const double x = std::clamp(t, 0.0, 1.0) * double(last);
  const std::size_t i = std::min(last - 1, std::size_t(x));
  const double f = x - double(i);
  return (1 - f) * map.colours[i] + f * map.colours[i + 1];
}

TransferFunction colormap_transfer(const Colormap& map, double lo, double hi, const TransferFunction& opacity) {
  if (map.categorical)
    throw InputError("the colour map " + map.name + " is categorical: it colours labels (a label map), not a range");
  if (opacity.kind() != TransferFunction::Kind::points)
    throw InputError("the colour map " + map.name + " takes its opacity from control points; the transfer function is " +
                     (opacity.kind() == TransferFunction::Kind::labels ? "a label map" : "2D boxes"));
  if (!(std::isfinite(lo) && std::isfinite(hi) && lo < hi))
    throw InputError("the colour map " + map.name + " spans [" + num(lo) + ", " + num(hi) +
                     "]: expected finite ends with lo < hi");
  // The map's steps and the opacity's points, each value once (a step of the opacity, two
  // points at one value, kept as two)
  std::vector<double> values;
  const std::size_t steps = map.colours.size() - 1;
  for (std::size_t i = 0; i <= steps; ++i) values.push_back(lo + (hi - lo) * double(i) / double(steps));
  values.back() = hi;
  for (const ControlPoint& p : opacity.points())
    if (std::find(values.begin(), values.end(), p.value) == values.end()) values.push_back(p.value);
  std::sort(values.begin(), values.end());
  std::vector<ControlPoint> points;
  const std::vector<ControlPoint>& given = opacity.points();
  for (double x : values) {
    const Vec3d c = colormap_colour(map, (x - lo) / (hi - lo));
    // A step of the opacity (two points at x): both opacities, in their order
    std::vector<double> alphas;
    for (const ControlPoint& p : given)
      if (p.value == x) alphas.push_back(p.rgba.a);
    if (alphas.empty()) alphas.push_back(opacity.lookup(x).a);
    for (double a : alphas) points.push_back({x, {c.x, c.y, c.z, a}});
  }
  return TransferFunction::from_points(std::move(points), opacity.opacity_unit_distance());
}

Vec3d colormap_label_colour(const Colormap& map, std::int64_t label) {
  const std::int64_t n = std::int64_t(map.colours.size());
  return map.colours[std::size_t((((label - 1) % n) + n) % n)];
}

TransferFunction label_palette(const Colormap& map, const std::vector<std::int64_t>& labels, double opacity,
                               double opacity_unit_distance) {
  if (!map.categorical)
    throw InputError("the colour map " + map.name + " is a ramp over a range; labels take a categorical one (labels)");
  std::map<std::int64_t, Rgba> out;
  for (std::int64_t label : labels) {
    if (label == 0) continue;
    const Vec3d c = colormap_label_colour(map, label);
    out[label] = {c.x, c.y, c.z, opacity};
  }
  return TransferFunction::from_labels(std::move(out), opacity_unit_distance);
}

}  // namespace volcast
