// What the scene files' parts share (scene.cpp, scene_transfer.cpp, scene_files.cpp,
// scene_sources.cpp): the "transfer" section (scene_transfer.cpp), several volumes and the label
// volume (scene_sources.cpp) and the text's parse (scene.cpp).
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "json_read.h"
#include "volcast/scene.h"
#include "volcast/transfer_function.h"
#include "volcast/volume.h"

namespace volcast {

// The transfer function of `t` (points, a preset, labels, boxes or by label) for `volume`;
// throws InputError naming the key path under `at`
TransferFunction parse_transfer(const nlohmann::json& t, const json_read::Where& at, const Volume& volume);

// transfer.by_label (docs/model.md section 5(g)): each label's control-point function of
// `volume`, into `functions`; throws InputError naming the key path under `at`
void parse_by_label(const nlohmann::json& t, const json_read::Where& at, const Volume& volume, const Volume& labels,
                    std::map<std::int64_t, TransferFunction>& functions);

// A scene from JSON text (scene.cpp); `given` (when set) is the volume, and the text must
// not have one. parse_scene and make_scene (volcast/scene.h) are this.
Scene parse_scene_with(const std::string& text, const std::string& name, const std::string& base_dir,
                       std::shared_ptr<const Volume> given);

// The render section over `base` (a scene's current settings), or over the defaults for
// `volume` (scene.cpp); lights and material (scene_view.cpp); errors name the key under `at`
RenderSettings parse_render(const nlohmann::json& r, const json_read::Where& at, const Volume& volume,
                            const RenderSettings* base = nullptr);
std::vector<Light> parse_lights(const nlohmann::json& l, const json_read::Where& at);
Material parse_material(const nlohmann::json& m, const json_read::Where& at);

// The sections after the volumes (scene_view.cpp): camera (its defaults framing `box`, or, with
// `defaults`, one volume's visible content from the default view of its patient frame),
// render (its defaults from `volume`), lights (with `defaults`, a headlight when the scene
// gives none), ambient, material; the notes of what was chosen into scene.notes
void parse_view(const nlohmann::json& root, const json_read::Where& top, const Volume& box, const Volume& volume,
                Scene& scene, bool defaults = false);

// Several volumes (scene_sources.cpp, docs/model.md section 14): each entry a volume and its
// transfer function; the first becomes `volume` and `transfer`, and may be a time series or have
// functions by label. Returns a stand-in spanning every box (for the camera's defaults), sets
// `finest` to the finest spacing (the default step) and `steps` to the series' step files
Volume parse_volumes(const nlohmann::json& root, const json_read::Where& top, const std::string& base_dir, Scene& scene,
                     double& finest, std::vector<std::string>& steps);

// A segmentation over the scene's volume (scene_sources.cpp, model 5(g)): `root`'s label_volume
// and transfer.by_label, errors named under `top`
void parse_label_volume(const nlohmann::json& root, const json_read::Where& top, const std::string& base_dir, Scene& scene);

// The file a parsed volume was read from, for the defaults' look beside it (scene.cpp)
struct ParsedVolume;
std::string file_of(const ParsedVolume& v);

// A scene's one volume section and its levels (scene_levels.cpp, docs/model.md 15.2): the
// section with the level to read first (a store's coarsest for render.level auto, so that the
// camera and transfer function a scene leaves to volcast are made cheaply), and the store's levels
struct LevelPlan {
  nlohmann::json section;
  std::shared_ptr<VolumeLevels> levels;
};
LevelPlan plan_levels(const nlohmann::json& root, const json_read::Where& top, const std::string& base_dir);
// The plan of a volume that has its one level, another refused for `why` ("": a volume of one
// level, any other is past its last)
LevelPlan one_level(const std::string& why);
// The section read: a file larger than the memory budget streams (scene.streamed, model 15.1)
ParsedVolume read_volume_section(const nlohmann::json& root, const nlohmann::json& v, const json_read::Where& top,
                                 const std::string& base_dir, Scene& scene);
// Scene::levels from the plan (a volume of one level: its grid), and the level render.level
// asks for read where the camera now wants another; InputError naming the scene
void finish_levels(LevelPlan& plan, Scene& scene);

}  // namespace volcast
