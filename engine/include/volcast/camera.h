// The look-at camera (docs/model.md section 2).
//
// Frame: w = normalize(eye - center), u = normalize(up x w), v = w x u. Pixel (px, py) is
// sampled at its centre; row 0 is the top row. Orthographic cameras take view_height
// (world units), perspective ones fov_y (full vertical angle, degrees).
#pragma once

#include <string>
#include <string_view>

#include "volcast/vec.h"

namespace volcast {

enum class Projection { orthographic, perspective };

std::string_view to_string(Projection projection);
Projection parse_projection(std::string_view name);

struct Camera {
  Vec3d eye{0, 0, 1};
  Vec3d center{0, 0, 0};
  Vec3d up{0, 1, 0};
  Projection projection = Projection::perspective;
  double view_height = 1.0;  // orthographic only
  double fov_y = 30.0;       // perspective only, degrees
  int width = 512;
  int height = 512;

  // Throws InputError naming the offending key (prefixed by `where`, e.g. "scene.json:
  // camera") for every case docs/model.md lists as an input error.
  void validate(const std::string& where = "camera") const;

  // The orthonormal frame, in double. Requires validate() to pass.
  Vec3d w() const;
  Vec3d u() const;
  Vec3d v() const;

  // The primary ray of pixel (px, py) (docs/model.md section 2) in double: `direction` of
  // unit length, `origin` the eye (perspective) or the pixel's point on the eye plane
  // (orthographic), so `origin + t direction` is at depth `t` in volcast's Z convention
  // (section 10). For a host that draws opaque geometry and hands volcast its depth.
  struct Ray {
    Vec3d origin, direction;
  };
  Ray ray(int px, int py) const;
};

}  // namespace volcast
