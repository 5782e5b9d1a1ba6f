// The engine's side of data-parallel frames (docs/model.md section 15, docs/scaling.md): one
// process marches one brick of a grid and hands back every pixel's march state; the bricks'
// states composited front to back ("over", composite_states) are the whole frame's state, from
// which finish() writes the image as the pass after the last brick does. The messaging is the
// MPI driver's (apps/volcast_mpi.cpp). OpenCL only; no OpenCL type shows here.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "bricks.h"
#include "volcast/renderer.h"
#include "volcast/scene.h"

namespace volcast {

namespace ocl {
class OpenClRenderer;
}

class BrickMarcher {
 public:
  // On the one device options.device selects (an index or a name; "" the first)
  explicit BrickMarcher(const OpenClOptions& options);
  ~BrickMarcher();
  BrickMarcher(const BrickMarcher&) = delete;
  BrickMarcher& operator=(const BrickMarcher&) = delete;

  // Brick `index` of `grid` over the scene's whole volume: every pixel's state
  // (kBrickStateFloats a pixel, row 0 first), and the march's statistics
  std::vector<float> march(const Scene& scene, const BrickGrid& grid, int index, RenderStats& stats);
  // The image from the whole frame's state (after a march of the same scene)
  RenderResult finish(const Scene& scene, const std::vector<float>& state);
  std::string device() const;

 private:
  std::unique_ptr<ocl::OpenClRenderer> renderer_;
};

}  // namespace volcast
