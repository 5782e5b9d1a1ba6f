// Scene files' sources beside the one volume (docs/model.md sections 5(g) and 14): several
// volumes ("volumes", the first of which may be a time series or have functions by label) and
// the label volume ("label_volume" with transfer.by_label).
#include <algorithm>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "json_read.h"
#include "scene_parse.h"
#include "scene_volume.h"
#include "scene_stream.h"
#include "volcast/defaults.h"
#include "volcast/error.h"
#include "volcast/scene.h"

namespace volcast {

using nlohmann::json;
using namespace json_read;

// Several volumes (model 14): each entry a volume and its transfer function; the first becomes
// `volume` and `transfer`, and may be a time series or have functions by label (its own
// label_volume). Returns a stand-in spanning every box (for the camera's defaults), sets
// `finest` to the finest spacing (the default step) and `steps` to the series' step files
Volume parse_volumes(const json& root, const Where& top, const std::string& base_dir, Scene& scene, double& finest,
                     std::vector<std::string>& steps) {
  const Where vat = top / "volumes";
  for (const char* key : {"volume", "transfer", "label_volume"})
    if (root.contains(key))
      (top / key).fail("is not allowed with 'volumes': each entry of volumes has its own volume and transfer (the first "
                       "its own label_volume)");
  const json& list = root["volumes"];
  if (!list.is_array() || list.size() < 2 || list.size() > kMaxVolumes)
    vat.fail("expected a list of 2 to " + std::to_string(kMaxVolumes) +
             " entries {\"volume\": {...}, \"transfer\": {...}}, got " + type_name(list));
  Vec3d lo(1e300, 1e300, 1e300), hi(-1e300, -1e300, -1e300);
  finest = 1e300;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const Where eat = vat[i];
    require_object(list[i], eat);
    const bool by_label = list[i].contains("label_volume") ||
                          (list[i].contains("transfer") && list[i]["transfer"].is_object() && list[i]["transfer"].contains("by_label"));
    if (i > 0 && by_label)
      (eat / (list[i].contains("label_volume") ? "label_volume" : "transfer.by_label"))
          .fail("only the first volume (volumes[0]) may have functions by label; each other volume has its own transfer "
                "function (docs/model.md section 14)");
    check_keys(list[i], eat, {"volume", "transfer", "label_volume"});
    if (!list[i].contains("volume")) eat.fail("needs 'volume': a volume section");
    // (a volume file beyond the memory budget streams only as a scene's one volume, model 15.1)
    if (const std::string why = refuse_streaming(list[i]["volume"], eat / "volume", base_dir, "several volumes");
        !why.empty())
      (eat / "volume").fail(why);
    ParsedVolume pv = parse_volume(list[i]["volume"], eat / "volume", base_dir, &scene.warnings);
    if (pv.series && i > 0)
      (eat / "volume")
          .fail("is a time series: only the first volume (volumes[0]) may be one, the others are one volume each "
                "(docs/model.md section 14)");
    SceneVolume sv;
    sv.volume = pv.volume;
    sv.source = pv.source;
    if (by_label) {
      // (the first volume's functions by label, model 5(g): its transfer the label 0 one)
      scene.volume = sv.volume;
      parse_label_volume(list[i], eat, base_dir, scene);
      sv.transfer = scene.transfer;
    } else if (list[i].contains("transfer")) {
      sv.transfer = parse_transfer(list[i]["transfer"], eat / "transfer", *pv.volume);
    } else {
      sv.transfer = default_transfer_for(*pv.volume, file_of(pv), &scene.notes.emplace_back());
      scene.notes.back() = "volumes[" + std::to_string(i) + "]: " + scene.notes.back();
    }
    lo = Vec3d(std::min(lo.x, pv.volume->box_lo().x), std::min(lo.y, pv.volume->box_lo().y), std::min(lo.z, pv.volume->box_lo().z));
    hi = Vec3d(std::max(hi.x, pv.volume->box_hi().x), std::max(hi.y, pv.volume->box_hi().y), std::max(hi.z, pv.volume->box_hi().z));
    const Vec3d sp = pv.volume->spacing();
    finest = std::min({finest, sp.x, sp.y, sp.z});
    if (i == 0) {
      scene.volume = sv.volume;
      scene.volume_source = sv.source;
      scene.transfer = sv.transfer;
      scene.series = pv.series;
      scene.time = pv.time;
      steps = pv.step_files;
    } else {
      scene.more_volumes.push_back(std::move(sv));
    }
  }
  Grid g;
  g.dims = {2, 2, 2};
  g.origin = lo;
  g.spacing = Vec3d(std::max(hi.x - lo.x, 1e-12), std::max(hi.y - lo.y, 1e-12), std::max(hi.z - lo.z, 1e-12));
  const std::uint8_t zeros[8] = {};
  return Volume::copy(DataType::uint8, g, zeros);
}

// A segmentation over the volume (model 5(g)): integer labels on the volume's grid, and
// transfer.by_label the function of each label
void parse_label_volume(const json& root, const Where& top, const std::string& base_dir, Scene& scene) {
  const bool by_label = root.contains("transfer") && root["transfer"].is_object() && root["transfer"].contains("by_label");
  if (!root.contains("label_volume")) {
    if (by_label) (top / "transfer" / "by_label").fail("needs a label_volume: the labels that pick each sample's function");
    return;
  }
  const Where lat = top / "label_volume";
  if (!by_label) lat.fail("needs transfer.by_label: the transfer function of each label");
  ParsedVolume lv = parse_volume(root["label_volume"], lat, base_dir, &scene.warnings);
  if (lv.series) lat.fail("is one volume; a time series of labels is not supported");
  if (!is_integer(lv.volume->type()))
    lat.fail("expected integer labels (uint8, uint16, int16), got " + std::string(to_string(lv.volume->type())) + " voxels");
  std::map<std::int64_t, TransferFunction> functions;
  parse_by_label(root["transfer"], top / "transfer", *scene.volume, *lv.volume, functions);
  try {
    set_label_transfer(scene, lv.volume, std::move(functions), lv.source);
  } catch (const InputError& e) {
    throw InputError(top.file + ": " + (top.path.empty() ? "" : top.path + ".") + e.what());
  }
}

}  // namespace volcast
