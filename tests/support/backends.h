// Every backend a closed-form test holds to mathematics: the double oracle, the float
// oracle and each OpenCL device under test (tests/support/devices.h).
#pragma once

#include <string>
#include <vector>

#include "support/devices.h"
#include "volcast/renderer.h"

namespace volcast::test {

struct Backend {
  std::string name;
  Precision precision = Precision::float64;  // the scalar renderer's arithmetic
  int device = -1;                           // an OpenCL device index, or -1 for the scalar renderer
  bool is_float() const { return device >= 0 || precision == Precision::float32; }
  RenderResult render(Scene s) const {
    if (device < 0) {
      s.render.precision = precision;
      return make_scalar_renderer()->render(s);
    }
    OpenClOptions o;
    o.device = std::to_string(device);
    return make_opencl_renderer(o)->render(s);
  }
};

inline std::vector<Backend> backends() {
  std::vector<Backend> out{{"scalar-double", Precision::float64, -1}, {"scalar-float", Precision::float32, -1}};
  for (const DeviceInfo& d : devices_under_test()) out.push_back({"opencl " + d.label(), Precision::float32, d.index});
  return out;
}

}  // namespace volcast::test
