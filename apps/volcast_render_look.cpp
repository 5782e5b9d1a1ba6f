// volcast render's flags for how the image looks (apps/volcast_render_look.h).
#include "volcast_render_look.h"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "volcast/colormaps.h"
#include "volcast/defaults.h"
#include "volcast/error.h"
#include "volcast/views.h"
#include "volcast_render_flags.h"

using namespace volcast;

void add_look_options(CLI::App& render, RenderArgs& r) {
  render.add_option("--lut", r.lut,
                    "a colour table as the transfer function, a label map: mricron's .lut (768 bytes), ITK-SNAP's "
                    "label descriptions or a 3D Slicer colour table (text)");
  render.add_option("--view", r.view,
                    "anterior | posterior | left | right | superior | inferior: the eye on that side of the camera's "
                    "centre at its distance, in the file's patient frame (NIfTI RAS, DICOM LPS, NRRD's space), else "
                    "the grid's axes taken as RAS");
  render.add_option("--azimuth", r.azimuth, "degrees the eye turns about camera.up (toward the image's right)");
  render.add_option("--elevation", r.elevation, "degrees the eye turns toward the image's top");
  render.add_option("--zoom", r.zoom, "magnify the image F times (0.01 to 100) about its centre");
  render.add_flag("--fit", r.fit,
                  "frame the box of the voxels the transfer function shows (after --view, --azimuth, --elevation)");
}

namespace {

// The integer labels of the volume (volcast/defaults.h), or why a float volume has none
std::vector<std::int64_t> labels_for_colormap(const Volume& v) {
  if (v.type() == DataType::float32)
    throw InputError("--colormap labels: colours a label map's integer labels; the volume is float32 (a label map "
                     "is uint8, uint16 or int16)");
  return volume_labels(v);
}

// The range a ramp spans: --window/--level where given (the other from `range`), else
// `range` (the values: the whole volume's, a brick's too; a label map's labels)
std::pair<double, double> colormap_range(const RenderArgs& a, std::pair<double, double> range) {
  auto [lo, hi] = range;
  if (!(hi > lo)) hi = lo + 1;
  if (!a.window && !a.level) return {lo, hi};
  const double window = a.window ? *a.window : hi - lo, level = a.level ? *a.level : 0.5 * (lo + hi);
  if (!(std::isfinite(window) && window > 0))
    throw InputError("--window: expected a number > 0 (the width of values the colour map spans), got " +
                     std::to_string(window));
  if (!std::isfinite(level)) throw InputError("--level: expected a finite number");
  return {level - 0.5 * window, level + 0.5 * window};
}

}  // namespace

void apply_lut_flag(const RenderArgs& a, Scene& scene) {
  if (a.lut.empty()) return;
  if (!a.colormap.empty() || !a.preset.empty() || a.window || a.level)
    throw InputError("--lut '" + a.lut + "': a colour table is the whole transfer function (a label map); give it "
                     "without --colormap, --preset, --window and --level");
  const TransferFunction f = parse_flag("--lut", [&](const std::string& path) {
    return read_colour_table(path, scene.transfer.opacity_unit_distance());
  }, a.lut);
  nlohmann::json labels = nlohmann::json::object();
  for (const auto& [label, c] : f.labels()) labels[std::to_string(label)] = {c.r, c.g, c.b, c.a};
  update_from_flags(scene, {{"transfer", {{"labels", labels}, {"opacity_unit_distance", f.opacity_unit_distance()}}}},
                    {{"transfer", "--lut"}, {"transfer.labels", "--lut"}});
  scene.inputs.push_back(a.lut);  // an input: never an output of this render
}

void apply_colormap_flag(const RenderArgs& a, Scene& scene) {
  if (a.colormap.empty()) return;
  const Colormap& map = parse_flag("--colormap", find_colormap, a.colormap);
  if (scene.by_label)
    throw InputError("--colormap " + map.name + ": the scene classifies by label (transfer.by_label); a colour map "
                     "replaces one transfer function");
  const double unit = scene.transfer.opacity_unit_distance();
  nlohmann::json t;
  const TransferFunction& given = scene.transfer;
  if (given.kind() == TransferFunction::Kind::labels) {
    // A label map stays one: each label's colour the map's (a ramp's at its value), its opacity kept
    if (map.categorical && (a.window || a.level))
      throw InputError("--colormap labels: colours labels; --window and --level span a range");
    std::vector<std::int64_t> listed;
    for (const auto& entry : given.labels()) listed.push_back(entry.first);
    const auto [lo, hi] = map.categorical ? std::pair<double, double>{0, 1}
                                          : colormap_range(a, {double(listed.front()), double(listed.back())});
    nlohmann::json labels = nlohmann::json::object();
    for (const auto& [label, c] : given.labels()) {
      const Vec3d rgb = map.categorical ? colormap_label_colour(map, label)
                                        : colormap_colour(map, (double(label) - lo) / (hi - lo));
      labels[std::to_string(label)] = {rgb.x, rgb.y, rgb.z, c.a};
    }
    t = {{"labels", labels}, {"opacity_unit_distance", unit}};
  } else if (map.categorical) {
    if (a.window || a.level) throw InputError("--colormap labels: colours labels; --window and --level span a range");
    const TransferFunction f = label_palette(map, labels_for_colormap(*scene.volume), 1.0, unit);
    nlohmann::json labels = nlohmann::json::object();
    for (const auto& [label, c] : f.labels()) labels[std::to_string(label)] = {c.r, c.g, c.b, c.a};
    if (labels.empty())
      throw InputError("--colormap labels: the volume holds no label but 0 (the background, left transparent)");
    t = {{"labels", labels}, {"opacity_unit_distance", unit}};
  } else {
    if (given.kind() != TransferFunction::Kind::points)
      throw InputError("--colormap " + map.name + ": takes its opacity from the transfer function's control points or "
                       "label map; the scene's is 2D boxes");
    const auto [lo, hi] = colormap_range(a, scene.brick_of ? scene.brick_of->value_range : scene.volume->range());
    const TransferFunction f = colormap_transfer(map, lo, hi, given);
    nlohmann::json points = nlohmann::json::array();
    for (const ControlPoint& p : f.points()) points.push_back({p.value, p.rgba.r, p.rgba.g, p.rgba.b, p.rgba.a});
    t = {{"points", points}, {"opacity_unit_distance", unit}};
  }
  update_from_flags(scene, {{"transfer", t}}, {{"transfer", "--colormap"}, {"transfer.points", "--colormap"},
                                               {"transfer.labels", "--colormap"}});
}

namespace {

bool defaulted(const Scene& scene, const char* key) {
  return std::find(scene.defaulted.begin(), scene.defaulted.end(), key) != scene.defaulted.end();
}

}  // namespace

void apply_camera_flags(const RenderArgs& a, Scene& scene, std::string* note) {
  // The default camera frames what the transfer function shows: again for the flags' function
  // (and for --size's aspect), and after --view, --azimuth and --elevation as --fit does
  const bool one = !scene.by_label && scene.more_volumes.empty() && !scene.brick_of;
  // (the default view of section 16, whose note the scene carries; not the paper scene's camera)
  const bool reframe = one && defaulted(scene, "camera") &&
                       std::any_of(scene.notes.begin(), scene.notes.end(),
                                   [](const std::string& n) { return n.rfind("camera: from ", 0) == 0; });
  if (reframe && (!a.preset.empty() || !a.colormap.empty() || !a.lut.empty() || !a.size.empty())) {
    Camera d = default_view_camera(*scene.volume, nullptr, volume_file_frame(scene.volume_source));
    d.width = scene.camera.width, d.height = scene.camera.height;
    scene.camera = frame_visible(d, *scene.volume, scene.transfer);
  }
  Camera c = scene.camera;
  if (!a.view.empty()) {
    const PatientFrame frame = volume_file_frame(scene.volume_source);
    c = parse_flag("--view", [&](const std::string& name) { return anatomical_view(c, frame, name); }, a.view);
    if (note)
      *note = "view: " + a.view +
              (frame.known() ? " in the file's patient frame (" + frame.axes + ")"
                             : " in the grid's axes taken as RAS (x right, y anterior, z superior): the volume gives "
                               "no patient frame");
  }
  if (a.azimuth || a.elevation)
    c = parse_flag("--azimuth/--elevation", [&](const std::string&) {
      return orbit_camera(c, a.azimuth.value_or(0), a.elevation.value_or(0));
    }, "");
  if (a.fit) {
    // (by label or several volumes: the volume's box; a brick: the whole volume's)
    const bool whole = scene.by_label || !scene.more_volumes.empty() || scene.brick_of;
    const Grid g = scene.geometry();
    const auto [lo, hi] = whole ? std::pair<Vec3d, Vec3d>{g.box_lo(), g.box_hi()} : visible_box(*scene.volume, scene.transfer);
    c = fit_camera(c, lo, hi);
  } else if (reframe && (!a.view.empty() || a.azimuth || a.elevation)) {
    c = frame_visible(c, *scene.volume, scene.transfer);  // (the default camera keeps framing the content)
  }
  if (a.zoom) {
    if (!(*a.zoom >= 0.01 && *a.zoom <= 100))
      throw InputError("--zoom: expected a factor from 0.01 to 100, got " + std::to_string(*a.zoom));
    c = zoom_camera(c, *a.zoom);
  }
  c.validate("--view/--azimuth/--elevation/--fit/--zoom: camera");
  scene.camera = c;
  // (the default headlight stays one: along the view the flags chose)
  if (defaulted(scene, "lights") && scene.lights.size() == 1) scene.lights = {headlight(scene.camera)};
}
