// Scene files from disk (volcast/scene.h): load_scene (a scene file, a volume file or standard
// input), load_scene_brick (an MPI rank's brick of a scene file's volume) and the built-in
// paper scene; parse_scene_with (scene.cpp) reads the text.
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <sys/stat.h>

#include "bricks.h"
#include "io/volume_io.h"
#include "json_read.h"
#include "scene_parse.h"
#include "scene_volume.h"
#include "volcast/error.h"
#include "volcast/scene.h"

namespace volcast {

using nlohmann::json;
using namespace json_read;

namespace {
// The text of a scene, at most kMaxSceneBytes (a stream such as standard input has no size
// to check first)
std::string read_scene_text(std::istream& in, const std::string& name) {
  std::string text;
  char buf[1 << 16];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) {
    text.append(buf, std::size_t(in.gcount()));
    if (text.size() > kMaxSceneBytes)
      throw InputError(name + ": a scene has at most " + std::to_string(kMaxSceneBytes) +
                       " bytes (volumes belong in volume files); this one has more");
  }
  return text;
}
}  // namespace

std::optional<Scene> load_scene_brick(const std::string& path,
                                      const std::function<std::pair<Dims, Dims>(const Grid& whole)>& choose,
                                      std::string* why_not) {
  auto no = [&](const std::string& why) {
    *why_not = why;
    return std::optional<Scene>();
  };
  if (path == "-" || !io::format_of(path).empty()) return no("the scene is not a scene file");
  const std::size_t slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "" : slash == 0 ? "/" : path.substr(0, slash);
  const std::uint64_t size = io::check_input_file(path, "scene file");
  if (size > kMaxSceneBytes) return no("the scene file is too large");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open scene file: " + std::strerror(errno));
  const std::string text = read_scene_text(in, path);
  json root = parse_text(text, path);
  const Where top{path, ""};
  require_object(root, top);
  if (!root.contains("volume")) return no("the scene has no volume section");
  for (const char* key : {"volumes", "label_volume"})
    if (root.contains(key)) return no(std::string("the scene has '") + key + "'");
  if (root.contains("render") && root["render"].is_object() && root["render"].contains("level"))
    return no("it gives render.level (a level of the store, which every rank reads whole: docs/model.md 15.2)");
  // One raw file (its dims and dtype given), or one NRRD, NIfTI, OME-Zarr or DICOM series (io::box_source)
  const std::optional<RawFileSpec> spec = raw_volume_spec(root["volume"], top / "volume", dir);
  std::optional<io::BoxSource> source;
  std::string volume_path = spec ? spec->path : "";
  if (!spec) {
    const std::optional<VolumeFileSpec> file = volume_file_spec(root["volume"], dir);
    if (!file) return no("its volume is not one raw, NRRD, NIfTI, OME-Zarr or DICOM file");
    volume_path = file->path;
    std::string why;
    source = io::box_source(file->path, file->time, &why, file->pick);
    if (!source) return no(why);
  }
  const json* t = root.contains("transfer") ? &root["transfer"] : nullptr;
  if (!t || !t->is_object() || !(t->contains("points") || t->contains("labels") || t->contains("boxes")))
    return no("its transfer function is not given as points, labels or boxes (a default or a preset reads every voxel)");
  if (!root.contains("camera"))
    return no("it gives no camera (the default frames the visible content, which reads every voxel)");
  // The scene around a stand-in of 2 x 2 x 2 voxels spanning the whole box (its camera's
  // defaults), the whole grid's step, then the brick's voxels
  const Grid whole = spec ? spec->grid : source->grid;
  const DataType type = spec ? spec->type : source->kept;
  Grid stand_in;
  stand_in.dims = {2, 2, 2};
  stand_in.origin = whole.origin;
  const double s[3] = {whole.spacing.x, whole.spacing.y, whole.spacing.z};
  double span[3];
  for (int a = 0; a < 3; ++a) span[a] = whole.dims[std::size_t(a)] > 1 ? double(whole.dims[std::size_t(a)] - 1) * s[a] : s[a];
  stand_in.spacing = {span[0], span[1], span[2]};
  const std::uint8_t zeros[32] = {};
  const bool step_given = root.contains("render") && root["render"].is_object() && root["render"].contains("step");
  json rest = root;
  rest.erase("volume");
  Scene scene = parse_scene_with(rest.dump(), path, dir,
                                 std::make_shared<const Volume>(Volume::copy(type, stand_in, zeros)));
  if (!step_given) scene.render.step = std::min({s[0], s[1], s[2]});
  // Shadow and occlusion rays leave the brick (model 15): every rank holds the whole volume
  if (brick_holds_whole(scene)) return no("its shadow rays or ambient occlusion cross every brick");
  const auto [first, dims] = choose(whole);
  scene.volume = std::make_shared<const Volume>(spec ? load_raw_box(*spec, first, dims, (top / "volume" / "file").prefix())
                                                     : source->read(first, dims, &scene.warnings));
  auto brick = std::make_shared<BrickOf>();
  brick->whole = whole;
  brick->first = first;
  brick->value_range = brick->sample_range = scene.volume->range();
  scene.brick_of = brick;
  scene.source = path;
  scene.volume_source = volume_path;
  scene.inputs.insert(scene.inputs.begin(), {path, volume_path});
  if (source)  // (a detached NRRD's data file, a series' slices)
    for (const std::string& f : source->files)
      if (f != volume_path) scene.inputs.push_back(f);
  return scene;
}

Scene load_scene(const std::string& given) {
  // "-": the scene on standard input (relative paths from the working directory)
  if (given == "-") return parse_scene(read_scene_text(std::cin, "standard input"), "standard input", "");
  // (a directory's trailing slashes dropped, so that it has a name)
  std::string path = given;
  while (path.size() > 1 && path.back() == '/') path.pop_back();
  const std::size_t slash = path.find_last_of('/');
  // (a file in "/" has the directory "/", not "")
  const std::string dir = slash == std::string::npos ? "" : slash == 0 ? "/" : path.substr(0, slash);
  // A volume file on its own: the scene of defaults around it (README, "volume files")
  if (!io::format_of(path).empty()) {
    // (no background: a scene file's rule, docs/model.md "Defaults")
    json scene = {{"volume", {{"file", slash == std::string::npos ? path : path == "/" ? "." : path.substr(slash + 1)}}}};
    return parse_scene(scene.dump(), path, dir);
  }
  const std::uint64_t size = io::check_input_file(path, "scene file");
  if (size > kMaxSceneBytes)
    throw InputError("scene file '" + path + "' has " + std::to_string(size) + " bytes, more than the " +
                     std::to_string(kMaxSceneBytes) + " a scene may have (volumes belong in volume files)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open scene file: " + std::strerror(errno));
  Scene scene = parse_scene(read_scene_text(in, path), path, dir);
  scene.inputs.insert(scene.inputs.begin(), path);
  return scene;
}

Scene default_scene() {
  Scene scene = parse_scene("{}", "built-in paper scene", "");
  // Closer than the generic default: the cube fills 0.8 of the box, so frame the cube
  scene.camera.eye = scene.camera.center + kPaperCubeHalf * (scene.camera.eye - scene.camera.center);
  // A dark background so the white cube shows in the preview
  scene.render.background = Vec3d(0.02, 0.02, 0.03);
  // Lit as in the paper: a point light above and to the left of the viewer, with shadows
  Light light;
  light.type = Light::Type::point;
  light.position = scene.camera.center + 255.0 / 256.0 * double(scene.volume->dims()[0]) * Vec3d(0.9, -0.6, 1.3);
  const double distance = length(light.position - scene.camera.center);
  light.intensity = Vec3d(4, 4, 4) * (distance * distance);  // 4 at the centre after 1/d^2
  scene.lights = {light};
  scene.render.shadows = true;
  scene.render.shadow_step = 2.0;
  scene.source = "built-in paper scene";
  return scene;
}

}  // namespace volcast
