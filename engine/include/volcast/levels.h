// Levels of detail (docs/model.md section 15.2): which level of a multiscale volume (an
// OME-Zarr store's pyramid, each level half the last along every axis) a scene holds, as
// render.level asks: a fixed level, or "auto", the coarsest whose voxel projects to at most a
// given number of pixels with the scene's camera and image size.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "volcast/camera.h"
#include "volcast/settings.h"
#include "volcast/volume.h"

namespace volcast {

struct Scene;

// The levels of a scene's volume (Scene::levels), made when the scene is loaded
struct VolumeLevels {
  std::string path;          // the store (or the volume's file: one level)
  std::vector<Grid> grids;   // each level's grid, level 0 (the full resolution) first
  int level = 0;             // the level the scene's volume is
  // Why another level cannot be read ("" where it can): the volume section gives its own
  // level, a label volume lies on this one's grid, ...
  std::string fixed;
  // Makes the scene hold `level` (its series' steps too; a file larger than the memory
  // budget streams, model 15.1), keeping its camera, transfer function and settings; the
  // default step follows the level's spacing where the scene leaves it to volcast
  std::function<void(Scene& scene, int level)> read;
};

// The largest size on screen, in pixels, of a voxel of `grid` (its largest spacing) anywhere in
// the grid's box seen by `camera`: orthographic, spacing * height / view_height; perspective,
// spacing * height / (2 d tan(fov_y / 2)) at the box's nearest depth d along the view (the
// nearest of its corners), infinity where the box reaches the plane of the eye.
double voxel_pixels(const Camera& camera, const Grid& grid);

// The level render.level asks for among `grids`: its level, or for auto the coarsest level
// whose voxel_pixels is at most the pixels given (level 0 where none is)
int wanted_level(const Camera& camera, const RenderSettings& render, const std::vector<Grid>& grids);

// Makes the scene hold the level render.level asks for with its camera now, reading the volume
// again where it holds another (a host that moves the camera calls it to follow auto). Throws
// InputError naming render.level for a level past the volume's last, or one that cannot be read
// (VolumeLevels::fixed); the scene is then unchanged.
void apply_level(Scene& scene);

// "level 2 of 4 (auto, 1 pixel: its voxel 0.83 pixels)", for the summary line and the EXR header
std::string describe_level(const Scene& scene);

}  // namespace volcast
