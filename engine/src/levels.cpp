// Levels of detail (volcast/levels.h, docs/model.md section 15.2).
#include "volcast/levels.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "format.h"
#include "volcast/error.h"
#include "volcast/scene.h"

namespace volcast {

double voxel_pixels(const Camera& camera, const Grid& grid) {
  const double voxel = std::max({grid.spacing.x, grid.spacing.y, grid.spacing.z});
  const double height = double(camera.height);
  if (camera.projection == Projection::orthographic) return voxel * height / camera.view_height;
  // (the view runs along -w: a corner's depth is its distance in front of the eye's plane)
  const Vec3d w = camera.w(), lo = grid.box_lo(), hi = grid.box_hi();
  double nearest = std::numeric_limits<double>::infinity();
  for (int c = 0; c < 8; ++c) {
    const Vec3d corner((c & 1) ? hi.x : lo.x, (c & 2) ? hi.y : lo.y, (c & 4) ? hi.z : lo.z);
    nearest = std::min(nearest, -dot(corner - camera.eye, w));
  }
  if (!(nearest > 0)) return std::numeric_limits<double>::infinity();
  const double half = std::tan(camera.fov_y * 3.14159265358979323846 / 360.0);
  return voxel * height / (2 * nearest * half);
}

int wanted_level(const Camera& camera, const RenderSettings& render, const std::vector<Grid>& grids) {
  if (!render.level_auto) return render.level;
  int level = 0;
  for (std::size_t l = 1; l < grids.size(); ++l)
    if (voxel_pixels(camera, grids[l]) <= *render.level_auto) level = int(l);
  return level;
}

void apply_level(Scene& scene) {
  const int levels = scene.levels ? int(scene.levels->grids.size()) : 1;
  const int held = scene.levels ? scene.levels->level : 0;
  // (a scene that asks for no level keeps the one it holds: volume.level's, or 0)
  if (std::find(scene.given.begin(), scene.given.end(), "render.level") == scene.given.end()) return;
  // (auto chooses among the levels that can be read: where only the one held can, that one)
  if (scene.render.level_auto && (!scene.levels || !scene.levels->fixed.empty() || !scene.levels->read)) return;
  const int want = scene.levels ? wanted_level(scene.camera, scene.render, scene.levels->grids)
                                : (scene.render.level_auto ? 0 : scene.render.level);
  if (want == held) return;
  const std::string what = scene.levels && !scene.levels->path.empty() ? "'" + scene.levels->path + "'" : "the volume";
  if (!scene.levels || !scene.levels->fixed.empty())
    throw InputError("render.level: level " + std::to_string(want) + " of " + what + " cannot be read here: " +
                     (scene.levels ? scene.levels->fixed : std::string("the volume is the host's, one level")));
  if (want >= levels)
    throw InputError("render.level: level " + std::to_string(want) + " is past the last of " + what + ", " +
                     std::to_string(levels - 1) +
                     (levels == 1 ? " (it has one level: levels come from an OME-Zarr store's pyramid, which `volcast "
                                    "convert IN OUT.ome.zarr` writes)"
                                  : " (it has " + std::to_string(levels) + " levels)"));
  Scene next = scene;
  scene.levels->read(next, want);
  scene = std::move(next);
}

namespace {
std::string three_digits(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3g", v);
  return buffer;
}
}  // namespace

std::string describe_level(const Scene& scene) {
  const int levels = scene.levels ? int(scene.levels->grids.size()) : 1;
  const int held = scene.levels ? scene.levels->level : 0;
  std::string text = "level " + std::to_string(held) + " of " + std::to_string(levels);
  if (scene.render.level_auto) {
    const Grid grid = scene.levels ? scene.levels->grids[std::size_t(held)] : scene.geometry();
    const double px = voxel_pixels(scene.camera, grid), limit = *scene.render.level_auto;
    text += " (auto, at most " + num(limit) + (limit == 1 ? " pixel" : " pixels") + ": its voxel " +
            (std::isfinite(px) ? three_digits(px) : std::string("unbounded, the box reaching the eye's plane")) +
            (std::isfinite(px) ? " pixels)" : ")");
  }
  return text;
}

}  // namespace volcast
