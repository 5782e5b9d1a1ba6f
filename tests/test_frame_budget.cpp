// A frame's budget (engine/src/frame_budget.h): the scalar renderer's estimate of a frame's
// samples, refused beyond its cap before rendering, and the OpenCL frame's memory estimate
// against the buffers the frame allocates. (Suite "extremes", beside the numerical limits.)
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "frame_budget.h"
#include "support/backends.h"
#include "support/devices.h"
#include "support/scenes.h"
#include "volcast/devices.h"
#include "volcast/error.h"

#ifdef VOLCAST_WITH_OPENCL
#include "opencl/opencl_renderer.h"
#endif

using namespace volcast;

TEST_SUITE("extremes") {

TEST_CASE("a scalar frame estimated beyond 2^31 samples is refused before rendering, naming render.step and the number") {
  // A step just inside 2^24 segments a ray took the scalar renderer 71 s for 32x32. An
  // orthographic view of the 8^3 box from above, 32x32 pixels over exactly its face: every
  // ray's chord is 8, so the frame takes 1024 x 8 / step samples -> 3e9 at step 2.730667e-6
  // (5.1e6 segments a ray, within 2^24)
  Scene s = test::homogeneous_scene(Grid{{9, 9, 9}, {1, 1, 1}, {0, 0, 0}}, {1, 1, 1, 0.01});
  s.camera = test::looking_down({4, 4, 4}, 20, 8, 32, 32);
  s.render.step = 1024.0 * 8.0 / 3e9;
  CHECK(estimate_frame_samples(s) == doctest::Approx(3e9).epsilon(1e-9));
  std::string message;
  try {
    test::render_scalar(s);
  } catch (const InputError& e) {
    message = e.what();
  }
  INFO(message);
  CHECK(message.rfind("render.step: 2.730666", 0) == 0);
  CHECK(message.find("would take about 3000000000 samples for this 32x32 frame") != std::string::npos);
  CHECK(message.find("beyond the scalar renderer's limit of 2147483648") != std::string::npos);
  s.render.precision = Precision::float32;
  CHECK_THROWS_WITH_AS(test::render_scalar(s), doctest::Contains("2147483648"), InputError);
  // The same scene at step 0.5 (65536 samples) renders: T = (1 - 0.01)^(8 / 1) through the slab
  s.render.precision = Precision::float64;
  s.render.step = 0.5;
  const RenderResult ok = test::render_scalar(s);
  CHECK(ok.image.pixel(16, 16)[3] == doctest::Approx(1 - std::pow(0.99, 8.0)).epsilon(1e-6));
  // VOLCAST_MAX_FRAME_SAMPLES moves the cap, both ways
  s.render.step = 1024.0 * 8.0 / 3e9;
  ::setenv("VOLCAST_MAX_FRAME_SAMPLES", "4e9", 1);
  CHECK_NOTHROW(check_frame_cost(s));
  s.render.step = 0.5;
  ::setenv("VOLCAST_MAX_FRAME_SAMPLES", "1000", 1);
  CHECK_THROWS_WITH_AS(check_frame_cost(s), doctest::Contains("limit of 1000 (VOLCAST_MAX_FRAME_SAMPLES)"), InputError);
  ::unsetenv("VOLCAST_MAX_FRAME_SAMPLES");
  // A perspective view: the estimate from 128 x 128 rays is the sum over every pixel's ray
  Scene p = test::homogeneous_scene(Grid{{17, 9, 13}, {1, 1, 1}, {0, 0, 0}}, {1, 1, 1, 0.01});
  p.camera = default_camera(*p.volume);
  p.camera.width = 300, p.camera.height = 200;
  p.render.step = 0.25;
  double all = 0;
  for (int py = 0; py < 200; ++py)
    for (int px = 0; px < 300; ++px) {
      const Camera::Ray r = p.camera.ray(px, py);
      double t0 = 0, t1 = 1e300;
      for (int a = 0; a < 3; ++a) {
        const double ta = (p.volume->box_lo()[a] - r.origin[a]) / r.direction[a];
        const double tb = (p.volume->box_hi()[a] - r.origin[a]) / r.direction[a];
        t0 = std::max(t0, std::min(ta, tb)), t1 = std::min(t1, std::max(ta, tb));
      }
      if (t1 > t0) all += (t1 - t0) * length(r.direction) / 0.25;
    }
  CHECK(all > 0);
  CHECK(estimate_frame_samples(p) == doctest::Approx(all).epsilon(0.02));
}

TEST_CASE("the OpenCL frame's memory estimate counts at least every buffer the frame allocates") {
  // 16384^2 was estimated at 10.74 GB (40 bytes a pixel) and peaked at 12.67 GB: the
  // device's image, depth and sample counts (24) and the host's image and counts (24)
  Scene big = test::homogeneous_scene(Grid{{9, 9, 9}, {1, 1, 1}, {0, 0, 0}}, {1, 1, 1, 0.1});
  big.camera.width = big.camera.height = 16384;
  CHECK(frame_bytes(big, true) >= std::uint64_t(12.67e9));
  CHECK(frame_bytes(big, true) >= 48 * std::uint64_t(16384) * 16384);
  CHECK(frame_bytes(big, false) == 20 * std::uint64_t(16384) * 16384 + 0);  // the scalar frame: its image
#ifdef VOLCAST_WITH_OPENCL
  // Small frames on every device, as allocated (OpenClRenderer::last_frame_bytes), in the
  // configurations that allocate more: gradients, B-spline coefficients, half storage, the
  // image sampler (also of half-rounded values), a host layer, a second size on the same renderer
  auto variant = [](const std::string& json) {
    Scene s = make_scene(test::field_volume({21, 17, 13}, [](double x, double y, double z) { return x + y * z * 0.1; }), json);
    return s;
  };
  std::vector<std::pair<std::string, Scene>> scenes = {
      {"plain", variant(R"({"camera": {"width": 40, "height": 30}})")},
      {"shaded", variant(R"({"camera": {"width": 40, "height": 30}, "lights": [{"type": "directional", "direction": [0, 0, -1]}],
                             "render": {"gradients": "precomputed"}})")},
      {"bspline", variant(R"({"camera": {"width": 40, "height": 30}, "render": {"interpolation": "bspline"}})")},
      {"half", variant(R"({"camera": {"width": 40, "height": 30}, "render": {"storage": "half"}})")},
      {"image sampler", variant(R"({"camera": {"width": 40, "height": 30}, "render": {"sampler": "image"}})")},
      {"image sampler, half storage",
       variant(R"({"camera": {"width": 40, "height": 30}, "render": {"sampler": "image", "storage": "half"}})")},
      {"larger", variant(R"({"camera": {"width": 97, "height": 61}})")},
  };
  Scene host = variant(R"({"camera": {"width": 40, "height": 30}})");
  auto layer = std::make_shared<HostLayer>();
  layer->depth.assign(40 * 30, 1e6f);
  layer->rgba.assign(40 * 30 * 4, 0.0f);
  host.host = layer;
  scenes.push_back({"host layer", host});
  for (const DeviceInfo& d : test::devices_under_test()) {
    ocl::OpenClRenderer renderer(OpenClOptions{}, d.index);
    for (const auto& named : scenes) {
      const Scene& s = named.second;  // (no structured binding: clang refuses one captured by INFO)
      INFO(d.label() << ", " << named.first);
      renderer.render(s, ProgressFn());
      CHECK(renderer.last_frame_bytes() > 24 * std::uint64_t(s.camera.width) * std::uint64_t(s.camera.height));
      CHECK(frame_bytes(s, true) >= renderer.last_frame_bytes());
    }
  }
#endif
}

}  // TEST_SUITE
