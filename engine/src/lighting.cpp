// Lights and material: names and validation.
#include "volcast/lighting.h"

#include <cmath>
#include <string>

#include "enum_names.h"
#include "format.h"
#include "volcast/error.h"

namespace volcast {

std::string_view to_string(SpecularModel v) { return names::name(v); }
SpecularModel parse_specular_model(std::string_view s) { return names::parse<SpecularModel>(s, "material model"); }

double Material::fresnel_f0() const {
  if (!ior) return f0;
  const double r = (*ior - 1) / (*ior + 1);
  return r * r;
}

double Material::refraction_index() const { return ior.value_or(1.5); }

void Material::validate(const std::string& where) const {
  auto check = [&](const char* key, double v, double lo, double hi, bool lo_open) {
    if (!std::isfinite(v) || v > hi || (lo_open ? v <= lo : v < lo))
      throw InputError(where + "." + key + ": must be in " + (lo_open ? "(" : "[") + num(lo) + ", " +
                       num(hi) + "], got " + num(v));
  };
  check("ka", ka, 0, 1e6, false);
  check("kd", kd, 0, 1e6, false);
  check("ks", ks, 0, 1e6, false);
  check("kt", kt, 0, 1e6, false);
  check("roughness", roughness, 0, 1e6, true);
  check("f0", f0, 0, 1, false);
  check("shininess", shininess, 0, 1e6, false);
  if (ior) check("ior", *ior, 0, 1e6, true);
}

void validate_lights(const std::vector<Light>& lights, const std::string& where) {
  for (std::size_t i = 0; i < lights.size(); ++i) {
    const std::string at = where + "[" + std::to_string(i) + "]";
    const Light& l = lights[i];
    if (!is_finite(l.position)) throw InputError(at + ".position: must be three finite numbers");
    if (!is_finite(l.direction) || length(l.direction) == 0)
      throw InputError(at + ".direction: must be three finite numbers, not all zero");
    if (!is_finite(l.intensity) || l.intensity.x < 0 || l.intensity.y < 0 || l.intensity.z < 0)
      throw InputError(at + ".intensity: must be finite and >= 0");
  }
}

}  // namespace volcast
