// Small scenes built in code for the renderer tests.
#pragma once

#include <memory>

#include "volcast/generators.h"
#include "volcast/renderer.h"
#include "volcast/scene.h"

namespace volcast::test {

// A homogeneous medium: constant value 1 everywhere, colour c and opacity a per `unit`.
inline Scene homogeneous_scene(const Grid& grid, Rgba rgba, double unit = 1.0) {
  GeneratorParams p;
  p.kind = GeneratorKind::constant;
  p.grid = grid;
  p.type = DataType::float32;
  p.value = 1.0;
  Scene s;
  s.volume = std::make_shared<const Volume>(generate(p));
  s.transfer = TransferFunction::from_points({{0, rgba}, {2, rgba}}, unit);
  s.render.early_termination = 1.0;  // the exact integral
  return s;
}

inline RenderResult render_scalar(const Scene& s) { return make_scalar_renderer()->render(s); }

}  // namespace volcast::test
