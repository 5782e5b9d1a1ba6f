// Named transfer functions and window/level (docs/model.md section 5, "Presets").
#include <cmath>
#include <string>
#include <vector>

#include "format.h"
#include "volcast/error.h"
#include "volcast/transfer_function.h"

namespace volcast {

namespace {

// The sources give colours as displayed (sRGB, as VTK and 3D Slicer use them unconverted);
// volcast's images are linear and its PNGs sRGB-encoded, so they are decoded once here
double srgb_to_linear(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }

struct Row {
  double value, r, g, b, a;
};

TransferPreset make(const char* name, const char* description, bool hounsfield, double lo, double hi,
                    std::vector<Row> rows) {
  TransferPreset p;
  p.name = name;
  p.description = description;
  p.hounsfield = hounsfield;
  p.level = 0.5 * (lo + hi);
  p.window = hi - lo;
  for (const Row& r : rows)
    p.points.push_back({r.value, {srgb_to_linear(r.r), srgb_to_linear(r.g), srgb_to_linear(r.b), r.a}});
  return p;
}

// A colour map over [0, 1] sampled at 9 even steps (matplotlib's viridis and inferno, Kenneth
// Moreland's cool-warm), with an opacity per step
TransferPreset colour_map(const char* name, const char* description, const double (&rgb)[9][3], const double (&alpha)[9]) {
  std::vector<Row> rows;
  for (int i = 0; i < 9; ++i) rows.push_back({i / 8.0, rgb[i][0], rgb[i][1], rgb[i][2], alpha[i]});
  return make(name, description, false, 0, 1, rows);
}

std::vector<TransferPreset> build() {
  std::vector<TransferPreset> out;
  // CT, in Hounsfield units. ct-bone, ct-muscle, ct-lung and ct-angio are 3D Slicer's CT-Bone,
  // CT-Muscle, CT-Lung and CT-AAA (Modules/Loadable/VolumeRendering/Resources/presets.xml), their
  // colour and opacity functions merged onto one set of points; Slicer's gradient opacity has
  // no counterpart here
  out.push_back(make("ct-bone", "CT: bone, after 3D Slicer's CT-Bone", true, -16.4458, 641.385,
                     {{-3024, 0, 0, 0, 0},
                      {-16.4458, 0.729412, 0.254902, 0.301961, 0},
                      {641.385, 0.905882, 0.815686, 0.552941, 0.715686},
                      {3071, 1, 1, 1, 0.705882}}));
  out.push_back(make("ct-skin", "CT: a translucent skin over bone (volcast's, the VTK comparison's)", true, -700, 500,
                     {{-1024, 0, 0, 0, 0},
                      {-700, 0.95, 0.7, 0.55, 0},
                      {-450, 0.95, 0.7, 0.55, 0.15},
                      {-200, 0.95, 0.7, 0.55, 0.15},
                      {-50, 0.95, 0.7, 0.55, 0},
                      {200, 1, 1, 0.9, 0},
                      {500, 1, 0.97, 0.9, 0.45},
                      {3071, 1, 1, 0.95, 0.7}}));
  out.push_back(make("ct-muscle", "CT: muscle and bone, after 3D Slicer's CT-Muscle", true, -155.407, 419.736,
                     {{-3024, 0, 0, 0, 0},
                      {-155.407, 0.54902, 0.25098, 0.14902, 0},
                      {217.641, 0.882353, 0.603922, 0.290196, 0.676471},
                      {419.736, 1, 0.937033, 0.954531, 0.833333},
                      {3071, 0.827451, 0.658824, 1, 0.803922}}));
  out.push_back(make("ct-lung", "CT: lung parenchyma (-600 to -400 HU), after 3D Slicer's CT-Lung", true, -600, -399,
                     {{-1000, 0.3, 0.3, 1, 0},
                      {-600, 0, 0, 1, 0},
                      {-599, 0.001924, 0.011168, 0.98675, 0.15},
                      {-530, 0.134704, 0.781726, 0.0724558, 0.15},
                      {-460, 0.929244, 1, 0.109473, 0.15},
                      {-400, 0.888889, 0.254949, 0.0240258, 0.15},
                      {-399, 0.888922, 0.254962, 0.024108, 0},
                      {2952, 1, 0.3, 0.3, 0}}));
  out.push_back(make("ct-angio", "CT angiography: contrast-filled vessels, after 3D Slicer's CT-AAA", true, 143.556,
                     419.736,
                     {{-3024, 0, 0, 0, 0},
                      {143.556, 0.615686, 0.356863, 0.184314, 0},
                      {166.222, 0.882353, 0.603922, 0.290196, 0.686275},
                      {214.389, 1, 1, 1, 0.696078},
                      {419.736, 1, 0.937033, 0.954531, 0.833333},
                      {3071, 0.827451, 0.658824, 1, 0.803922}}));
  // MRI, over the value range: 3D Slicer's MR-Default with its values (0 to 1024) as
  // fractions, and volcast's T1 brain of the VTK comparison (ch2bet's 0 to 255)
  out.push_back(make("mri-default", "MRI: soft tissue, after 3D Slicer's MR-Default (values as fractions of the range)",
                     false, 0, 1,
                     {{0, 0, 0, 0, 0},
                      {20 / 1024.0, 0.168627, 0, 0, 0},
                      {40 / 1024.0, 0.403922, 0.145098, 0.0784314, 0.15},
                      {120 / 1024.0, 0.780392, 0.607843, 0.380392, 0.3},
                      {220 / 1024.0, 0.847059, 0.835294, 0.788235, 0.375},
                      {1, 1, 1, 1, 0.5}}));
  out.push_back(make("mri-brain", "MRI T1: grey matter translucent, white matter denser (volcast's)", false, 0, 1,
                     {{0, 0, 0, 0, 0},
                      {60 / 255.0, 0.6, 0.3, 0.3, 0},
                      {80 / 255.0, 0.9, 0.45, 0.4, 0.06},
                      {95 / 255.0, 0.9, 0.6, 0.5, 0.02},
                      {110 / 255.0, 1, 1, 0.9, 0.2},
                      {1, 1, 1, 0.9, 0.2}}));
  // Perceptual colour maps for simulation data: opacity rising with the value, or, for the
  // diverging map, with the distance from the middle
  const double ramp[9] = {0, 0.01, 0.02, 0.04, 0.06, 0.09, 0.12, 0.16, 0.2};
  const double vee[9] = {0.2, 0.12, 0.06, 0.02, 0, 0.02, 0.06, 0.12, 0.2};
  const double viridis[9][3] = {{0.267, 0.0049, 0.3294}, {0.2788, 0.1755, 0.4834}, {0.2297, 0.3224, 0.5457},
                                {0.1727, 0.4488, 0.5579}, {0.1276, 0.5669, 0.5506}, {0.1579, 0.6838, 0.5017},
                                {0.3692, 0.7889, 0.3829}, {0.6785, 0.8637, 0.1895}, {0.9932, 0.9062, 0.1439}};
  const double inferno[9][3] = {{0.0015, 0.0005, 0.0139}, {0.1293, 0.0473, 0.2908}, {0.3415, 0.0623, 0.4294},
                                {0.5409, 0.1347, 0.4151}, {0.7357, 0.2159, 0.3302}, {0.8943, 0.3534, 0.1936},
                                {0.9784, 0.5579, 0.0349}, {0.9746, 0.7977, 0.2063}, {0.9884, 0.9984, 0.6449}};
  const double coolwarm[9][3] = {{0.2298, 0.2987, 0.7537}, {0.3837, 0.5102, 0.9178}, {0.5543, 0.6901, 0.9955},
                                 {0.724, 0.8149, 0.9757}, {0.8674, 0.8644, 0.8626}, {0.9595, 0.767, 0.6741},
                                 {0.9567, 0.598, 0.4773}, {0.8654, 0.3711, 0.2958}, {0.7057, 0.0156, 0.1502}};
  out.push_back(colour_map("viridis", "viridis (matplotlib), opacity rising with the value", viridis, ramp));
  out.push_back(colour_map("inferno", "inferno (matplotlib), opacity rising with the value", inferno, ramp));
  out.push_back(colour_map("cool-warm", "Moreland's diverging cool-warm, opaque at both ends, clear in the middle",
                           coolwarm, vee));
  return out;
}

}  // namespace

const std::vector<TransferPreset>& transfer_presets() {
  static const std::vector<TransferPreset> presets = build();
  return presets;
}

const TransferPreset& find_preset(const std::string& name) {
  std::string names;
  for (const TransferPreset& p : transfer_presets()) {
    if (p.name == name) return p;
    names += (names.empty() ? "" : ", ") + p.name;
  }
  throw InputError("unknown preset '" + name + "', expected one of: " + names + " (volcast presets lists them)");
}

std::pair<double, double> preset_level_window(const TransferPreset& preset, double lo, double hi) {
  // HU presets keep their own window and level; the others span the value range
  if (preset.hounsfield) return {preset.level, preset.window};
  return {0.5 * (lo + hi), hi > lo ? hi - lo : 1.0};
}

TransferFunction preset_transfer(const TransferPreset& preset, double level, double window, double unit) {
  const std::string given = "window " + num(window) + " and level " + num(level);
  if (!(std::isfinite(level) && std::isfinite(window) && window > 0))
    throw InputError(given + ": expected a finite window > 0 and a finite level (a range's hi - lo overflows double "
                     "beyond 1.8e308)");
  std::vector<ControlPoint> points = preset.points;
  for (std::size_t i = 0; i < points.size(); ++i) {
    ControlPoint& p = points[i];
    const double x = p.value;
    p.value = level + (x - preset.level) * (window / preset.window);
    if (!std::isfinite(p.value))
      throw InputError(given + " move the " + preset.name + " preset's point " + std::to_string(i) + " (" + num(x) +
                       ") to " + num(p.value) + ": expected a window and level whose points stay finite");
  }
  return TransferFunction::from_points(std::move(points), unit);
}

bool looks_like_hounsfield(double lo, double hi, bool float_or_signed) {
  // Air at -1000 (-1024 to -3024 outside the field of view) and bone above 300; metal may
  // reach the int16 limit, nothing a CT writes goes beyond it
  return float_or_signed && lo >= -3100 && lo <= -500 && hi >= 300 && hi <= 32767;
}

TransferFunction default_transfer(double lo, double hi, bool float_or_signed, std::string* note) {
  if (looks_like_hounsfield(lo, hi, float_or_signed)) {
    const TransferPreset& bone = find_preset("ct-bone");
    if (note)
      *note = "transfer: the ct-bone preset (the values, " + num(lo) + " to " + num(hi) +
              ", look like CT Hounsfield units; set \"transfer\" in a scene to choose another)";
    return preset_transfer(bone, bone.level, bone.window);
  }
  if (note)
    *note = "transfer: a white opacity ramp over " + num(lo) + " to " + num(hi) +
            " (set \"transfer\" in a scene, e.g. {\"preset\": \"mri-default\"}, to choose another)";
  return TransferFunction::from_points({{lo, {1, 1, 1, 0}}, {hi, {1, 1, 1, 0.1}}}, 1.0);
}

}  // namespace volcast
