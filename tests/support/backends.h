// Every backend a closed-form test holds to mathematics: the double oracle, the float
// oracle and each OpenCL device under test (tests/support/devices.h), a CPU device twice:
// its default driver (packets of 8 or 16 rays, its width, where they cover the scene) and one ray per
// work-item (the driver GPUs run), so every closed form reaches both kernel drivers.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "support/devices.h"
#include "volcast/renderer.h"

namespace volcast::test {

struct Backend {
  std::string name;
  Precision precision = Precision::float64;  // the scalar renderer's arithmetic
  int device = -1;                           // an OpenCL device index, or -1 for the scalar renderer
  int packets = -1;                          // OpenClOptions::packets: -1 the default driver, 0 one ray
  bool is_float() const { return device >= 0 || precision == Precision::float32; }
  RenderResult render(Scene s) const {
    if (device < 0) {
      s.render.precision = precision;
      return make_scalar_renderer()->render(s);
    }
    OpenClOptions o;
    o.device = std::to_string(device);
    o.packets = packets;
    return make_opencl_renderer(o)->render(s);
  }
};

// One render of a scene on one backend
struct Rendered {
  std::string backend;
  Image image;
  bool is_float;  // float arithmetic (float oracle or a device)
};

inline std::vector<Backend> backends();

// The scene on the double oracle, the float oracle and every OpenCL device under test
inline std::vector<Rendered> render_everywhere(const Scene& s);

inline std::vector<Backend> backends() {
  std::vector<Backend> out{{"scalar-double", Precision::float64, -1}, {"scalar-float", Precision::float32, -1}};
  for (const DeviceInfo& d : devices_under_test()) {
    out.push_back({"opencl " + d.label(), Precision::float32, d.index, -1});
    if (d.type == "cpu") out.push_back({"opencl " + d.label() + " [one ray]", Precision::float32, d.index, 0});
  }
  return out;
}

inline std::vector<Rendered> render_everywhere(const Scene& s) {
  std::vector<Rendered> out;
  for (const Backend& b : backends()) out.push_back({b.name, b.render(s).image, b.is_float()});
  return out;
}

// An orthographic camera looking straight down -z at `at` from height z, `view` tall
inline Camera looking_down(const Vec3d& at, double z, double view, int w, int h) {
  Camera c;
  c.eye = {at.x, at.y, z};
  c.center = at;
  c.up = {0, 1, 0};
  c.projection = Projection::orthographic;
  c.view_height = view;
  c.width = w;
  c.height = h;
  return c;
}

inline bool all_finite(const Image& img) {
  for (float v : img.rgba())
    if (!std::isfinite(v)) return false;
  return true;
}

}  // namespace volcast::test
