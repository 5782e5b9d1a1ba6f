// What the scene files' parts share (scene.cpp, scene_transfer.cpp, scene_files.cpp): the
// "transfer" section (scene_transfer.cpp) and the text's parse (scene.cpp).
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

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

// The scene's transfer function when it names none: a CT preset for Hounsfield-like values,
// else a ramp over the value range; `note` says which
TransferFunction default_transfer(const Volume& volume, std::string* note);

}  // namespace volcast
