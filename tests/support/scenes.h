// Small scenes built in code for the renderer tests.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "volcast/error.h"
#include "volcast/generators.h"
#include "volcast/renderer.h"
#include "volcast/scene.h"

namespace volcast::test {

// The InputError message of parsing the scene `json` (named "s.json"), or "no error"
inline std::string scene_error(const std::string& json, const std::string& base_dir = "") {
  try {
    parse_scene(json, "s.json", base_dir);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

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

// A float32 volume of spacing 1 from the origin holding f(x, y, z) at each voxel
template <class F>
std::shared_ptr<const Volume> field_volume(Dims dims, F f) {
  auto v = std::make_shared<Volume>(DataType::float32, Grid{dims, {1, 1, 1}, {0, 0, 0}});
  for (std::uint64_t k = 0; k < dims[2]; ++k)
    for (std::uint64_t j = 0; j < dims[1]; ++j)
      for (std::uint64_t i = 0; i < dims[0]; ++i) v->set_value(i, j, k, f(double(i), double(j), double(k)));
  return v;
}

}  // namespace volcast::test
