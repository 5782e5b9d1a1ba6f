// A scene's levels of detail (docs/model.md section 15.2, volcast/levels.h): the levels of its
// one volume section (an OME-Zarr store's pyramid), the level read first, and how another is
// read when render.level asks for it.
#include <algorithm>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "io/volume_io.h"
#include "io/zarr.h"
#include "memory_budget.h"
#include "scene_parse.h"
#include "scene_stream.h"
#include "scene_volume.h"
#include "settings_table.h"
#include "volcast/error.h"
#include "volcast/levels.h"

namespace volcast {

using nlohmann::json;
using namespace json_read;

ParsedVolume read_volume_section(const json& root, const json& v, const Where& top, const std::string& base_dir,
                                 Scene& scene) {
  // A volume file larger than the memory budget stays in its file (model 15.1)
  scene.streamed = stream_volume_file(v, top / "volume", base_dir);
  if (!scene.streamed) return parse_volume(v, top / "volume", base_dir, &scene.warnings);
  check_streamed_scene(root, top, *scene.streamed);
  ParsedVolume p;
  p.volume = streamed_stand_in(*scene.streamed);
  p.source = scene.streamed->path;
  return p;
}

namespace {

// The levels read, kept for the next time they are asked for (a viewer's drafts on a coarser
// level and its full frames on the view's): the most recently used first, their voxels at
// most a quarter of the memory budget (the scene's own volume not counted)
class LevelCache {
 public:
  struct Entry {
    int level = 0, time = 0;
    ParsedVolume volume;
    std::shared_ptr<const StreamedVolume> streamed;
    std::uint64_t bytes = 0;
  };
  std::optional<Entry> find(int level, int time) {
    const std::lock_guard<std::mutex> lock(mutex_);
    for (auto it = entries_.begin(); it != entries_.end(); ++it)
      if (it->level == level && it->time == time) {
        Entry e = *it;
        entries_.erase(it);
        entries_.insert(entries_.begin(), e);
        return e;
      }
    return std::nullopt;
  }
  void keep(Entry e) {
    const std::lock_guard<std::mutex> lock(mutex_);
    const std::uint64_t budget = memory_budget();
    const std::uint64_t room = budget ? budget / 4 : std::numeric_limits<std::uint64_t>::max();
    if (e.bytes > room) return;
    entries_.insert(entries_.begin(), std::move(e));
    std::uint64_t held = 0;
    std::size_t n = 0;
    while (n < entries_.size() && n < kMost && held + entries_[n].bytes <= room) held += entries_[n++].bytes;
    entries_.resize(n);
  }

 private:
  static constexpr std::size_t kMost = 8;
  std::mutex mutex_;
  std::vector<Entry> entries_;
};

// Level `level` of the scene's volume section read into `scene` (VolumeLevels::read), or
// taken from `cache` where it was read before
void read_level(const json& root, const Where& top, const std::string& base_dir, LevelCache& cache, Scene& scene,
                int level) {
  const int time = scene.series ? scene.time : 0;
  // (the level held until now, kept for its next turn once the new one is in)
  LevelCache::Entry was;
  was.level = scene.levels->level;
  was.time = time;
  was.volume.volume = scene.volume;
  was.volume.source = scene.volume_source;
  was.volume.series = scene.series;
  was.volume.time = scene.time;
  was.streamed = scene.streamed;
  was.bytes = scene.volume->size_bytes();
  std::optional<LevelCache::Entry> kept = cache.find(level, time);
  if (!kept) {
    json v = root["volume"];
    v["level"] = level;
    if (scene.series) v["time"] = scene.time;  // (the step it shows)
    LevelCache::Entry e;
    e.level = level;
    e.time = time;
    e.volume = read_volume_section(root, v, top, base_dir, scene);  // (scene.streamed: the level's)
    e.streamed = scene.streamed;
    e.bytes = e.volume.volume->size_bytes();
    kept = std::move(e);
  }
  cache.keep(std::move(was));
  const ParsedVolume& p = kept->volume;
  scene.streamed = kept->streamed;
  scene.volume = p.volume;
  scene.volume_source = p.source;
  scene.series = p.series;
  scene.time = p.time;
  auto levels = std::make_shared<VolumeLevels>(*scene.levels);
  levels->level = level;
  scene.levels = levels;
  const auto has = [](const std::vector<std::string>& keys, const char* key) {
    return std::find(keys.begin(), keys.end(), key) != keys.end();
  };
  if (has(scene.defaulted, "render.step") && !has(scene.given, "render.step")) {
    const Vec3d sp = scene.streamed ? scene.streamed->grid.spacing : scene.volume->spacing();
    scene.render.step = std::min({sp.x, sp.y, sp.z});
  }
  std::vector<std::string> files = p.step_files;
  if (scene.streamed) files.push_back(scene.streamed->path);
  for (const std::string& f : files)
    if (std::find(scene.inputs.begin(), scene.inputs.end(), f) == scene.inputs.end()) scene.inputs.push_back(f);
}

}  // namespace

LevelPlan plan_levels(const json& root, const Where& top, const std::string& base_dir) {
  LevelPlan plan;
  plan.section = root["volume"];
  auto levels = std::make_shared<VolumeLevels>();
  plan.levels = levels;
  // render.level as the file gives it (read again with the rest of the render section)
  RenderSettings asked;
  const bool given = root.contains("render") && root["render"].is_object() && root["render"].contains("level");
  if (given) table::level_key().read(asked, root["render"]["level"], top / "render" / "level");
  if (root.contains("label_volume"))
    levels->fixed = "the label volume lies on the volume's grid, level 0 (label_volume has one level)";
  const std::optional<VolumeFileSpec> file = volume_file_spec(plan.section, base_dir);
  if (!file || io::format_of(file->path) != "zarr") return plan;  // (one level: its grid after the read)
  levels->path = file->path;
  try {
    const io::ZarrImage first = io::open_zarr(file->path, 0, nullptr);
    for (std::size_t l = 0; l < first.level_paths.size(); ++l)
      levels->grids.push_back(l == 0 ? first.grid : io::open_zarr(file->path, int(l), nullptr).grid);
  } catch (const InputError&) {
    levels->grids.clear();  // (parse_volume reads the store and says what is wrong)
    return plan;
  }
  if (plan.section.contains("level")) {
    levels->level = file->pick.level;
    levels->fixed = "the volume section gives its level (volume.level " + std::to_string(file->pick.level) + ")";
    if (given)
      (top / "render" / "level")
          .fail("the volume section gives its level (volume.level " + std::to_string(file->pick.level) +
                "); give one of volume.level and render.level");
    return plan;
  }
  // auto: the coarsest level first (the camera and transfer function a scene leaves to volcast
  // are made from it, cheaply), the wanted one once the camera is known
  const int last = int(levels->grids.size()) - 1;
  levels->level = !levels->fixed.empty() ? 0 : asked.level_auto ? last : std::min(asked.level, last);
  if (levels->level != 0) plan.section["level"] = levels->level;
  // (Where refers to its file's name: the reader keeps its own)
  levels->read = [root, name = top.file, base_dir, cache = std::make_shared<LevelCache>()](Scene& scene, int level) {
    read_level(root, Where{name, ""}, base_dir, *cache, scene, level);
  };
  return plan;
}

LevelPlan one_level(const std::string& why) {
  LevelPlan plan;
  plan.levels = std::make_shared<VolumeLevels>();
  plan.levels->fixed = why;
  return plan;
}

void finish_levels(LevelPlan& plan, Scene& scene) {
  if (plan.levels->grids.empty()) plan.levels->grids = {scene.geometry()};
  scene.levels = plan.levels;
  try {
    apply_level(scene);
  } catch (const InputError& e) {
    throw InputError(scene.source + ": " + e.what());
  }
}

}  // namespace volcast
