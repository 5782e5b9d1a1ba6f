// Precomputed shading gradients against the on-the-fly central differences (docs/model.md 7).
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "gradient_volume.h"
#include "render_common.h"
#include "sampled_volume.h"
#include "support/devices.h"
#ifdef VOLCAST_WITH_OPENCL
#include "opencl/device.h"
#include "opencl/device_gradients.h"
#include "opencl/kernel_params.h"
#endif
#include "volcast/devices.h"
#include "volcast/error.h"
#include "volcast/renderer.h"
#include "volcast/scene.h"

using namespace volcast;

namespace {

double max_abs_difference(const Image& a, const Image& b) {
  double worst = 0;
  for (std::size_t i = 0; i < a.rgba().size(); ++i) worst = std::max(worst, double(std::abs(a.rgba()[i] - b.rgba()[i])));
  return worst;
}

}  // namespace

TEST_SUITE("gradients") {

TEST_CASE("the precomputed differences are the voxels' central differences, clamped at the faces, scaled by 2^k") {
  // v = 3 i + 5 j - 7 k on a 6 x 5 x 4 grid: D = (6, 10, -14) inside, half that on a face
  Volume v(DataType::int16, Grid{{6, 5, 4}, {1, 1, 1}, {0, 0, 0}});
  for (std::uint64_t k = 0; k < 4; ++k)
    for (std::uint64_t j = 0; j < 5; ++j)
      for (std::uint64_t i = 0; i < 6; ++i) v.set_value(i, j, k, 3.0 * double(i) + 5.0 * double(j) - 7.0 * double(k) + 100);
  const GradientVolume g = build_gradient_volume(v);
  CHECK(g.bytes() == 8 * 6 * 5 * 4);
  // max |D| = 14: s = 2^floor(log2(32768 / 14)) = 2048
  CHECK(g.scale == 2048);
  auto d = [&](std::uint64_t i, std::uint64_t j, std::uint64_t k, int a) {
    return half_value(g.halves[4 * (i + 6 * (j + 5 * k)) + std::size_t(a)]) / g.scale;
  };
  CHECK(d(2, 2, 2, 0) == 6);
  CHECK(d(2, 2, 2, 1) == 10);
  CHECK(d(2, 2, 2, 2) == -14);
  CHECK(d(0, 2, 2, 0) == 3);
  CHECK(d(5, 2, 2, 0) == 3);
  CHECK(d(3, 4, 1, 1) == 5);
  CHECK(d(3, 2, 0, 2) == -7);
  CHECK(half_value(g.halves[3]) == 0);
  // A constant volume has no gradient and scale 1
  Volume flat(DataType::uint8, Grid{{3, 3, 3}, {1, 1, 1}, {0, 0, 0}});
  const GradientVolume z = build_gradient_volume(flat);
  CHECK(z.scale == 1);
  CHECK(std::all_of(z.halves.begin(), z.halves.end(), [](std::uint16_t h) { return h == 0; }));
}

#ifdef VOLCAST_WITH_OPENCL
TEST_CASE("gradients made on the device are the host's bits, for every voxel type and half storage, at the volume's scale and a brick's") {
  std::mt19937 rng(17);
  const Dims n{37, 23, 19};
  for (const DeviceInfo& d : test::devices_under_test()) {
    INFO("device ", d.label());
    const auto device = ocl::device_context(d.index);
    for (int kind = 0; kind < 5; ++kind) {  // uint8, uint16, int16, float32, half
      const DataType type = kind == 0 ? DataType::uint8 : kind == 1 ? DataType::uint16 : kind == 2 ? DataType::int16 : DataType::float32;
      CAPTURE(kind);
      Volume v(type, Grid{n, {1, 1, 1}, {0, 0, 0}});
      const double top = kind == 0 ? 255 : kind == 3 ? 3e4 : kind == 4 ? 6e4 : 32767, bottom = kind == 0 || kind == 1 ? 0 : -top;
      std::uniform_real_distribution<double> value(bottom, kind == 1 ? 65535 : top);
      for (std::uint64_t k = 0; k < n[2]; ++k)
        for (std::uint64_t j = 0; j < n[1]; ++j)
          for (std::uint64_t i = 0; i < n[0]; ++i) {
            const double x = (i + j) % 7 == 0 ? 12 : value(rng);  // (some runs of equal voxels)
            v.set_value(i, j, k, kind >= 3 ? x * (kind == 3 ? 1e-3 : 1) : std::round(x));
          }
      // Half storage: the device holds the halves, the host the half-rounded floats
      std::vector<std::uint16_t> halves;
      if (kind == 4) {
        float* f = v.data_as<float>();
        halves.resize(std::size_t(v.voxel_count()));
        for (std::size_t i = 0; i < halves.size(); ++i) {
          halves[i] = half_bits(f[i]);
          f[i] = half_value(halves[i]);
        }
      }
      const int dtype = kind == 4 ? VC_DTYPE_HALF : ocl::dtype_code(type);
      const std::size_t voxel_bytes = kind == 4 ? halves.size() * 2 : std::size_t(v.size_bytes());
      cl::Buffer voxels(device->context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, voxel_bytes,
                        kind == 4 ? static_cast<void*>(halves.data()) : static_cast<void*>(v.data_as<std::uint8_t>()));
      for (const double given : {0.0, 4.0}) {  // the volume's own scale, and a brick's given one
        CAPTURE(given);
        const GradientVolume host = build_gradient_volume(v, given);
        const std::optional<cl::Buffer> made = ocl::device_gradients(*device, voxels, dtype, n, host.scale, cl::Buffer());
        REQUIRE(made);
        std::vector<std::uint16_t> back(host.halves.size());
        device->queue.enqueueReadBuffer(*made, CL_TRUE, 0, back.size() * 2, back.data());
        std::size_t differ = 0;
        for (std::size_t i = 0; i < back.size(); ++i) differ += back[i] != host.halves[i];
        CHECK(differ == 0);
      }
    }
    // A scale beyond float's normal range is left to the host
    Volume tiny(DataType::uint8, Grid{{4, 4, 4}, {1, 1, 1}, {0, 0, 0}});
    cl::Buffer voxels(device->context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, std::size_t(64), static_cast<void*>(tiny.data_as<std::uint8_t>()));
    CHECK_FALSE(ocl::device_gradients(*device, voxels, VC_DTYPE_UINT8, tiny.dims(), 1e300, cl::Buffer()));
  }
}
#endif

TEST_CASE("auto precomputes for shaded composites with a trilinear gradient; precomputed with a cubic filter is an input error") {
  const std::string lit = R"({"volume": {"generator": "marschner-lobb", "dims": [21, 21, 21]},
      "lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}], "camera": {"width": 16, "height": 16}, "render": {)";
  CHECK(uses_precomputed_gradients(parse_scene(lit + "}}", "s", "")));
  CHECK(!uses_precomputed_gradients(parse_scene(lit + R"("shading": false}})", "s", "")));
  CHECK(!uses_precomputed_gradients(parse_scene(lit + R"("gradients": "on-the-fly"}})", "s", "")));
  CHECK(!uses_precomputed_gradients(parse_scene(lit + R"("interpolation": "catmull-rom"}})", "s", "")));
  CHECK(!uses_precomputed_gradients(parse_scene(lit + R"("mode": "isosurface", "iso_value": 0.5}})", "s", "")));
  CHECK(uses_precomputed_gradients(parse_scene(lit + R"("mode": "isosurface", "iso_value": 0.5, "gradients": "precomputed"}})", "s", "")));
  CHECK_THROWS_WITH_AS(check_renderable(parse_scene(lit + R"("interpolation": "bspline", "gradients": "precomputed"}})", "s", ""), false),
                       doctest::Contains("render.interpolation: bspline with precomputed gradients"), InputError);
  CHECK_THROWS_WITH_AS(parse_scene(lit + R"("gradients": "sobel"}})", "s", ""),
                       doctest::Contains("expected one of: auto, on-the-fly, precomputed"), InputError);
}

TEST_CASE("precomputed gradients shade as the on-the-fly central differences do, on both renderers") {
  // uint8: every difference is an integer of at most 9 bits, exact in half: the images agree to
  // float rounding. float32 (Marschner-Lobb): the differences round to half, relative 2^-12.
  const std::string paper = R"({"volume": {"generator": "paper", "dims": [40, 40, 40]},
      "lights": [{"position": [90, -30, 110], "intensity": 9000}], "camera": {"width": 32, "height": 28},
      "render": {"shadows": true, "gradients": ")";
  const std::string ml = R"({"volume": {"generator": "marschner-lobb", "dims": [31, 31, 31]},
      "transfer": {"points": [[0, 0, 0, 0, 0], [0.5, 0, 0, 0, 0], [0.6, 1, 0.6, 0.2, 0.4], [1, 1, 1, 1, 0.8]]},
      "lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}], "camera": {"width": 30, "height": 30},
      "material": {"model": "blinn-phong", "ks": 0.4, "shininess": 30}, "render": {"step": 0.5, "gradients": ")";
  std::vector<std::unique_ptr<Renderer>> renderers;
  renderers.push_back(make_scalar_renderer());
  if (!test::devices_under_test().empty()) renderers.push_back(make_opencl_renderer());
  for (auto& r : renderers) {
    for (const auto& entry : {std::make_pair(paper, 2e-5), std::make_pair(ml, 2e-3)}) {
      const std::string& base = entry.first;  // (captured by INFO: no structured binding in C++17)
      const double tolerance = entry.second;
      INFO(r->name(), " ", base.substr(0, 60));
      const RenderResult fly = r->render(parse_scene(base + R"(on-the-fly"}})", "s", ""));
      const RenderResult pre = r->render(parse_scene(base + R"(precomputed"}})", "s", ""));
      const double d = max_abs_difference(fly.image, pre.image);
      CHECK(d <= tolerance);
      // and shading is in use: the unshaded image differs by far more
      Scene unshaded = parse_scene(base + R"(precomputed"}})", "s", "");
      unshaded.render.shading = false;
      CHECK(max_abs_difference(r->render(unshaded).image, pre.image) > 100 * tolerance);
    }
  }
}

}  // TEST_SUITE
