// Lights and the material of the local illumination model (docs/model.md sections 7-9).
//
// Conventions: positions and directions in world space; intensities are linear RGB.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "volcast/vec.h"

namespace volcast {

struct Light {
  enum class Type { point, directional };
  Type type = Type::point;
  Vec3d position{0, 0, 0};    // point lights
  Vec3d direction{0, 0, -1};  // directional lights: the direction the light travels
  Vec3d intensity{1, 1, 1};
};

enum class SpecularModel { cook_torrance, blinn_phong };
std::string_view to_string(SpecularModel model);
SpecularModel parse_specular_model(std::string_view name);

struct Material {
  SpecularModel model = SpecularModel::cook_torrance;
  double ka = 0.2, kd = 0.7, ks = 0.3, kt = 0.0;
  double roughness = 0.3;      // Beckmann m, > 0
  double f0 = 0.04;            // Schlick F0, used unless ior is given
  std::optional<double> ior;   // index of refraction of the region f > iso_value
  double shininess = 32;       // Blinn-Phong exponent
  // The paper's transmitted highlight kt Rt (N.H')^m of lights behind an isosurface
  // (docs/model.md section 9); off by default, so transmitting scenes keep their images
  bool transmitted_highlight = false;

  // F0 = ((ior - 1) / (ior + 1))^2 when ior is given, else f0.
  double fresnel_f0() const;
  // ior, or 1.5 when not given.
  double refraction_index() const;
  // Throws InputError naming the key (prefixed by `where`).
  void validate(const std::string& where = "material") const;
};

// Throws InputError naming lights[i].key (prefixed by `where`).
void validate_lights(const std::vector<Light>& lights, const std::string& where = "lights");

}  // namespace volcast
