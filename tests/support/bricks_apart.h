// The data-parallel path without MPI (docs/model.md section 15): every brick of a grid of
// `count` marched apart on its own from the start state (BrickMarcher, a rank's march),
// their states composited front to back in the frame's brick order, and the image the pass
// after the last brick writes from them.
#pragma once

#include <utility>
#include <vector>

#include "bricks.h"
#include "data_parallel.h"
#include "volcast/renderer.h"
#include "volcast/scene.h"

namespace volcast::test {

inline RenderResult marched_apart(const OpenClOptions& o, const Scene& s, int count) {
  const BrickGrid grid = bricks_for_count(s.volume->dims(), count);
  BrickMarcher marcher(o);
  std::vector<float> composited;
  for (int index : brick_order(grid, s.volume->grid(), s.camera)) {
    RenderStats stats;
    std::vector<float> part = marcher.march(s, grid, index, stats);
    if (composited.empty()) composited = std::move(part);
    else composite_states(composited.data(), part.data(), part.size() / kBrickStateFloats, s.render.mode);
  }
  return marcher.finish(s, composited);
}

}  // namespace volcast::test
