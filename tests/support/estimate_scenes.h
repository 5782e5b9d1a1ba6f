// Scenes whose error the estimate and tolerance tests know (tests/test_error_estimate.cpp,
// tests/test_tolerance.cpp): the Marschner-Lobb in perspective, and two labels stacked along z
// with their exact image. Each at volcast's render defaults; the tests set their knobs.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>

#include "reference/reference.h"
#include "volcast/image.h"
#include "volcast/scene.h"

namespace volcast::test {

// Marschner-Lobb under a perspective camera, unshaded (or with the default headlight): every
// pixel its own error
inline Scene lobb_scene(bool shaded = false) {
  Scene s = parse_scene(R"({"volume": {"generator": "marschner-lobb", "dims": [41, 41, 41], "dtype": "float32"},
    "transfer": {"points": [[0, 0.1, 0.2, 0.9, 0], [0.45, 0.2, 0.6, 0.9, 0.05], [0.55, 1, 0.7, 0.2, 0.6], [1, 1, 1, 1, 0.9]]},
    "camera": {"eye": [70, 55, 45], "center": [20, 20, 20], "up": [0, 0, 1], "fov_y": 35, "width": 48, "height": 40}})",
                        "lobb.json", "");
  if (!shaded) s.lights.clear();
  return s;
}

// Two labels stacked along z (label 1 below z = 11.5, label 2 above: nearest sampling's
// boundary), seen at an angle: every ray crosses the jump at its own place in its segment
inline Scene two_labels_scene() {
  auto v = std::make_shared<Volume>(DataType::uint8, Grid{{10, 10, 24}, {1, 1, 1}, {0, 0, 0}});
  for (std::uint64_t k = 0; k < 24; ++k)
    for (std::uint64_t j = 0; j < 10; ++j)
      for (std::uint64_t i = 0; i < 10; ++i) v->set_value(i, j, k, k < 12 ? 1 : 2);
  Scene s;
  s.volume = v;
  s.transfer = TransferFunction::from_labels({{1, {1, 0.3, 0.1, 0.08}}, {2, {0.2, 0.5, 1, 0.15}}});
  s.camera.eye = {30, 22, 40};
  s.camera.center = {4.5, 4.5, 11.5};
  s.camera.up = {0, 0, 1};
  s.camera.fov_y = 30;
  s.camera.width = s.camera.height = 40;
  s.render.step = 1;
  return s;
}

// Its exact image: each label's chord homogeneous, T = (1 - a)^L, the upper slab in front
inline Image two_labels_exact(const Scene& s) {
  const Vec3d centre = s.volume->box_centre();
  const reference::CameraRays<double> rays(s.camera, centre, centre);
  const Vec3d lo = s.volume->box_lo() - centre, hi = s.volume->box_hi() - centre;
  const double z_jump = 11.5 - centre.z;
  Image out(s.camera.width, s.camera.height);
  for (int y = 0; y < s.camera.height; ++y)
    for (int x = 0; x < s.camera.width; ++x) {
      float* px = out.pixel(x, y);
      px[0] = px[1] = px[2] = px[3] = 0;
      const reference::Ray<double> ray = rays.ray(x, y);
      const auto chord = reference::intersect_box(ray, lo, hi);
      if (!chord) continue;
      const double t_jump = std::clamp((z_jump - ray.origin.z) / ray.direction.z, chord->t_in, chord->t_out);
      const double upper = t_jump - chord->t_in, lower = chord->t_out - t_jump;  // (the eye is above)
      const double t2 = std::pow(1 - 0.15, upper), t1 = std::pow(1 - 0.08, lower);
      const double c[3] = {0.2 * (1 - t2) + t2 * 1 * (1 - t1), 0.5 * (1 - t2) + t2 * 0.3 * (1 - t1),
                           1 * (1 - t2) + t2 * 0.1 * (1 - t1)};
      for (int k = 0; k < 3; ++k) px[k] = float(c[k]);
      px[3] = float(1 - t1 * t2);
    }
  return out;
}

}  // namespace volcast::test
