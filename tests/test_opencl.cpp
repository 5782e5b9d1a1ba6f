// OpenCL devices against the oracle: the portability suite on every device found (or the one
// VOLCAST_TEST_DEVICE names), the shared struct layout, build errors and cancellation.
// Where VOLCAST_REQUIRE_DEVICE=1 (CI), a missing device is a failure, not a skip.
#include <doctest/doctest.h>

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <utility>
#include <functional>
#include <string>
#include <vector>

#include "check/tolerances.h"
#include "support/devices.h"
#include "support/scenes.h"
#include "volcast/check.h"
#include "volcast/devices.h"
#include "volcast/error.h"
#include "volcast/renderer.h"
#include "volcast/scene.h"

#ifdef VOLCAST_WITH_OPENCL
#include "opencl/cl.h"
#include "opencl/device.h"
#include "opencl/layout_probe.h"
#include "opencl/program_cache.h"
#endif

using namespace volcast;

TEST_SUITE("opencl") {

namespace {

// The devices under test (tests/support/devices.h)
std::vector<int> devices_under_test() {
  std::vector<int> out;
  for (const DeviceInfo& d : test::devices_under_test()) out.push_back(d.index);
  return out;
}

// Marschner-Lobb 41^3 under a transfer function transparent below 0.5: transparent space
// (for skipping) beside translucent and denser shells (the JSON keys of volume and transfer)
const char* const kMarschnerLobbWithSpace = R"("volume": {"generator": "marschner-lobb", "dims": [41, 41, 41]},
      "transfer": {"points": [[0, 0, 0, 0, 0], [0.5, 0, 0, 0, 0], [0.6, 1, 0.6, 0.2, 0.4], [1, 1, 1, 1, 0.8]],
                   "opacity_unit_distance": 4})";

}  // namespace

TEST_CASE("the OpenCL image of a homogeneous medium matches the closed form") {
  const std::vector<int> devices = devices_under_test();
  for (int index : devices) {
    Scene s = test::homogeneous_scene(Grid{{9, 9, 9}, {1, 1, 1}, {0, 0, 0}}, {1, 0.5, 0.25, 0.2}, 1.0);
    s.camera.eye = {4, 4, 30};
    s.camera.center = {4, 4, 0};
    s.camera.up = {0, 1, 0};
    s.camera.projection = Projection::orthographic;
    s.camera.view_height = 4;
    s.camera.width = s.camera.height = 4;
    s.render.step = 0.3;  // 8 / 0.3: 26 full segments and a short one
    OpenClOptions o;
    o.device = std::to_string(index);
    const RenderResult r = make_opencl_renderer(o)->render(s);
    // -> every ray crosses z in [0, 8]: A = 1 - 0.8^8, C = (1, 0.5, 0.25) A
    const double A = 1 - std::pow(0.8, 8);
    for (int y = 0; y < 4; ++y)
      for (int x = 0; x < 4; ++x) {
        CHECK(r.image.pixel(x, y)[3] == doctest::Approx(A).epsilon(1e-5));
        CHECK(r.image.pixel(x, y)[1] == doctest::Approx(0.5 * A).epsilon(1e-5));
      }
    CHECK(r.stats.samples == 16 * 27);
    CHECK(r.stats.backend == "opencl");
    CHECK(r.image.metadata.strings.at("build_options").find("-DVC_DTYPE=3") != std::string::npos);
    CHECK(r.image.metadata.numbers.count("kernel_time_s") == 1);
  }
}

TEST_CASE("cancel() stops a render in progress with Cancelled, on every backend") {
  Scene s = test::homogeneous_scene(Grid{{9, 9, 9}, {1, 1, 1}, {0, 0, 0}}, {1, 1, 1, 0.01}, 1.0);
  s.camera.width = s.camera.height = 600;
  s.camera.eye = {20, 18, 15};
  s.camera.center = {4, 4, 4};
  s.camera.up = {0, 0, 1};
  std::vector<std::unique_ptr<Renderer>> renderers;
  renderers.push_back(make_scalar_renderer());
  for (int index : devices_under_test()) {
    OpenClOptions o;
    o.device = std::to_string(index);
    o.tile_size = 64;  // many tiles, so the cancel lands between two of them
    renderers.push_back(make_opencl_renderer(o));
  }
  for (auto& r : renderers) {
    INFO("renderer ", r->name());
    Renderer* raw = r.get();
    // Cancelled from the first progress report, so the render is certainly still running
    CHECK_THROWS_AS(r->render(s, [raw](double) { raw->cancel(); }), Cancelled);
    // The next render is not affected
    CHECK(r->render(s).image.width() == 600);
  }
}

TEST_CASE("adaptive bands (tile_size 0) render what square tiles render, report progress in steps up to 1, and honour cancel") {
  Scene s = test::homogeneous_scene(Grid{{9, 9, 9}, {1, 1, 1}, {0, 0, 0}}, {0.9, 0.4, 0.2, 0.3}, 1.0);
  s.camera.width = 600, s.camera.height = 500;
  s.camera.eye = {20, 18, 15};
  s.camera.center = {4, 4, 4};
  s.camera.up = {0, 0, 1};
  for (int index : devices_under_test()) {
    OpenClOptions tiles, bands;
    tiles.device = bands.device = std::to_string(index);
    tiles.tile_size = 64;
    bands.tile_size = 0;
    const RenderResult expected = make_opencl_renderer(tiles)->render(s);
    auto renderer = make_opencl_renderer(bands);
    // A fresh renderer's first band is 65536 pixels, and a band at most 4 times the one
    // before: 300000 pixels take at least 2 bands
    std::vector<double> reports;
    const RenderResult first = renderer->render(s, [&](double f) { reports.push_back(f); });
    REQUIRE(reports.size() >= 2);
    for (std::size_t i = 1; i < reports.size(); ++i) CHECK(reports[i] > reports[i - 1]);
    CHECK(reports.back() == 1.0);
    CHECK(first.image.rgba() == expected.image.rgba());
    CHECK(first.image.depth() == expected.image.depth());
    CHECK(first.stats.samples == expected.stats.samples);
    // Later frames are sized from the last one's time per pixel
    const RenderResult again = renderer->render(s);
    CHECK(again.image.rgba() == expected.image.rgba());
    CHECK(again.stats.samples == expected.stats.samples);
    // A fresh renderer cancelled from its first report stops between two bands
    auto cancelled = make_opencl_renderer(bands);
    Renderer* raw = cancelled.get();
    CHECK_THROWS_AS(cancelled->render(s, [raw](double) { raw->cancel(); }), Cancelled);
    CHECK(cancelled->render(s).image.rgba() == expected.image.rgba());
  }
}
TEST_CASE("device selection by index and name; a bad choice lists the devices found") {
  const std::vector<DeviceInfo> all = list_devices();
  if (all.empty()) {
    CHECK_THROWS_AS(select_device(""), RuntimeError);
    return;
  }
  CHECK(select_device("0").index == 0);
  CHECK(select_device(all[0].name.substr(0, 5)).index == 0);
  try {
    select_device("no-such-device-anywhere");
    FAIL("expected a RuntimeError");
  } catch (const RuntimeError& e) {
    CHECK(std::string(e.what()).find(all[0].name) != std::string::npos);
  }
  CHECK_THROWS_AS(select_device("999"), RuntimeError);
}

#ifdef VOLCAST_WITH_OPENCL
TEST_CASE("each device lays out the shared parameter struct as the host does") {
  const std::vector<std::uint32_t> host = ocl::host_params_layout();
  for (int index : devices_under_test()) {
    INFO("device ", index);
    // sizeof first, then each member's offset in VC_RENDER_PARAMS_MEMBERS order
    CHECK(ocl::device_params_layout(index) == host);
  }
}

TEST_CASE("a kernel build failure reports the device, the options and the build log") {
  for (int index : devices_under_test()) {
    const auto device = ocl::device_context(index);
    try {
      ocl::get_program(*device, "broken.cl", "__kernel void k(__global float* x) { x[0] = undefined_name; }",
                       "-cl-std=CL1.2 -DVC_TEST=1");
      FAIL("expected a RuntimeError");
    } catch (const RuntimeError& e) {
      const std::string m = e.what();
      CHECK(m.find("broken.cl") != std::string::npos);
      CHECK(m.find(device->info.name) != std::string::npos);
      CHECK(m.find("-DVC_TEST=1") != std::string::npos);
      CHECK(m.find("undefined_name") != std::string::npos);  // from the build log
    }
  }
}

TEST_CASE("OpenCL error codes translate to their symbolic names") {
  CHECK(ocl::error_name(CL_OUT_OF_RESOURCES) == "CL_OUT_OF_RESOURCES");
  CHECK(ocl::error_name(CL_INVALID_KERNEL_ARGS) == "CL_INVALID_KERNEL_ARGS");
  CHECK(ocl::error_name(-12345) == "CL_UNKNOWN_ERROR(-12345)");
  try {
    ocl::throw_error("clEnqueueNDRangeKernel", CL_OUT_OF_RESOURCES, "0: some device");
  } catch (const RuntimeError& e) {
    CHECK(std::string(e.what()) == "OpenCL clEnqueueNDRangeKernel failed with CL_OUT_OF_RESOURCES on 0: some device");
  }
}
#endif

TEST_CASE("empty-space skipping changes no bit of the image or the depth, and takes fewer samples (composite, shadow and isosurface rays)") {
  // Scenes with transparent regions under every filter and both transfer-function kinds:
  // each rendered with skipping off and with blocks of 2, 8 and 32 voxels
  const std::string ml = kMarschnerLobbWithSpace;
  const std::string blob = R"("volume": {"generator": "gaussian", "dims": [40, 36, 44], "dtype": "uint16", "spacing": [1, 1.2, 0.9]},
      "transfer": {"points": [[0, 0, 0, 0, 0], [0.3, 0, 0, 0, 0], [0.31, 0.2, 0.5, 1, 0.1], [1, 1, 0.2, 0.1, 0.6]]})";
  const std::vector<std::pair<std::string, std::string>> scenes = {
      {"paper labels", R"({"volume": {"generator": "paper", "dims": [64, 64, 64]}, "camera": {"width": 48, "height": 40}})"},
      {"paper labels, light, shadows",
       R"({"volume": {"generator": "paper", "dims": [48, 48, 48]}, "lights": [{"position": [90, -30, 110], "intensity": 9000}],
          "camera": {"width": 40, "height": 40}, "render": {"shadows": true, "background": [0.1, 0.1, 0.1]}})"},
      {"ml trilinear", "{" + ml + R"(, "camera": {"width": 40, "height": 36}, "render": {"step": 0.5}})"},
      {"ml catmull-rom jittered", "{" + ml + R"(, "camera": {"width": 36, "height": 36},
          "render": {"interpolation": "catmull-rom", "quadrature": "jittered", "seed": 3, "step": 0.7}})"},
      {"ml bspline shaded optical depth", "{" + ml + R"(, "lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}],
          "camera": {"width": 32, "height": 32}, "render": {"interpolation": "bspline", "accumulation": "optical-depth"}})"},
      {"ml nearest orthographic", "{" + ml + R"(, "camera": {"projection": "orthographic", "width": 33, "height": 31},
          "render": {"interpolation": "nearest", "step": 1.3, "early_termination": 1}})"},
      {"gaussian uint16 half left", "{" + blob + R"(, "camera": {"width": 40, "height": 30},
          "render": {"storage": "half", "quadrature": "left", "step": 0.4}})"},
      {"gaussian image sampler", "{" + blob + R"(, "camera": {"width": 30, "height": 30}, "render": {"sampler": "image"}})"},
      // Shadow rays through transparent blocks (tabulated points), and isosurface searches
      // (primary, shadow and Whitted rays) past blocks that hold no crossing
      {"ml trilinear shaded shadows", "{" + ml + R"(, "lights": [{"position": [60, -20, 50], "intensity": 3000}],
          "camera": {"width": 30, "height": 28}, "render": {"step": 0.6, "shadows": true, "shadow_step": 0.8}})"},
      {"ml isosurface whitted shadows", "{" + ml + R"(, "lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}],
          "material": {"ks": 0.4, "kt": 0.3}, "camera": {"width": 30, "height": 30},
          "render": {"mode": "isosurface", "iso_value": 0.55, "max_depth": 2, "shadows": true, "step": 0.4}})"},
      {"ml isosurface catmull-rom", "{" + ml + R"(, "lights": [{"type": "directional", "direction": [1, 0.2, -0.5]}],
          "camera": {"width": 28, "height": 26}, "render": {"mode": "isosurface", "iso_value": 0.7, "interpolation": "catmull-rom", "step": 0.5}})"},
      // Pre-classification (model 5(e)): the cells of the blocks' ranges, labels blended
      {"sphere labels pre-weighted shaded shadows", R"({"volume": {"generator": "sphere", "dims": [40, 40, 40], "dtype": "uint8", "value": 200},
          "transfer": {"labels": {"200": [1, 0.8, 0.5, 0.6]}}, "lights": [{"position": [60, -20, 50], "intensity": 3000}],
          "camera": {"width": 33, "height": 29}, "render": {"classification": "pre-weighted", "shadows": true, "step": 0.45}})"},
      {"ml pre", "{" + ml + R"(, "camera": {"width": 30, "height": 30}, "render": {"classification": "pre", "step": 0.6}})"},
      // Clipped (model 3): composite with a cut-away box, shadow rays, and a clipped isosurface
      {"ml cut-away shaded shadows", "{" + ml + R"(, "lights": [{"position": [60, -20, 50], "intensity": 3000}],
          "camera": {"width": 27, "height": 25}, "render": {"step": 0.6, "shadows": true,
          "crop": {"min": [20, -1, 20], "max": [41, 41, 41], "invert": true}}})"},
      {"ml isosurface clipped", "{" + ml + R"(, "lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}],
          "camera": {"width": 26, "height": 24}, "render": {"mode": "isosurface", "iso_value": 0.55, "step": 0.4,
          "clip_planes": [{"point": [20, 20, 20], "normal": [-1, 0.2, 0.1]}]}})"},
      // Ambient occlusion rays (model 7) through transparent blocks, composite and isosurface
      {"ml ambient occlusion", "{" + ml + R"(, "lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}],
          "camera": {"width": 26, "height": 24}, "render": {"step": 0.6, "ambient_occlusion": {"radius": 5, "directions": 6}}})"},
      {"ml isosurface ambient occlusion", "{" + ml + R"(, "lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}],
          "camera": {"width": 26, "height": 24}, "render": {"mode": "isosurface", "iso_value": 0.55, "step": 0.4,
          "ambient_occlusion": {"radius": 8, "directions": 6}}})"},
      // A hard edge: transparent space right against voxels of opacity 0.9
      {"sphere edge", R"({"volume": {"generator": "sphere", "dims": [50, 50, 50], "dtype": "uint8", "value": 200},
          "transfer": {"points": [[0, 0, 0, 0, 0], [200, 1, 0.8, 0.5, 0.9]]},
          "camera": {"width": 45, "height": 41}, "render": {"step": 0.35, "early_termination": 1}})"},
  };
  for (int index : devices_under_test()) {
    // The per-ray box alone, the blocks along the ray too, and the automatic choice
    std::vector<std::unique_ptr<Renderer>> renderers;
    for (int along : {0, 1, -1}) {
      OpenClOptions o;
      o.device = std::to_string(index);
      o.skip_along_rays = along;
      renderers.push_back(make_opencl_renderer(o));
    }
    for (const auto& entry : scenes) {
      const std::string& name = entry.first;  // (captured by INFO: no structured binding in C++17)
      Scene s = parse_scene(entry.second, name, "");
      s.render.empty_space_block = 0;
      const RenderResult off = renderers[0]->render(s);
      for (int block : {2, 8, 32})
        for (std::size_t mode = 0; mode < renderers.size(); ++mode) {
          INFO("device ", index, ", scene ", name, ", block ", block, ", skip_along_rays ", mode == 2 ? -1 : int(mode));
          s.render.empty_space_block = block;
          const RenderResult on = renderers[mode]->render(s);
          CHECK(std::memcmp(on.image.rgba().data(), off.image.rgba().data(), off.image.rgba().size() * sizeof(float)) == 0);
          CHECK(std::memcmp(on.image.depth().data(), off.image.depth().data(), off.image.depth().size() * sizeof(float)) == 0);
          // Every scene has transparent space that blocks of 2 voxels tested along the ray
          // isolate (larger blocks, or the box alone, may find none in these small volumes)
          if (block == 2 && mode == 1) CHECK(on.stats.samples < off.stats.samples);
          CHECK(on.stats.samples <= off.stats.samples);
        }
    }
  }
}

TEST_CASE("one renderer across frames renders what a fresh renderer renders: the reused table, skipping plan and output buffers follow every change") {
  // A camera move, a new transfer function, a new step (the table's full-step opacity), the
  // first function again, a new table size and shading: the frame equals a fresh renderer's
  const std::string ml = kMarschnerLobbWithSpace;
  Scene s = parse_scene("{" + ml + R"(, "camera": {"width": 36, "height": 32}, "render": {"step": 0.6}})", "frames", "");
  const TransferFunction first = s.transfer;
  const TransferFunction second = TransferFunction::from_points({{0.0, {0, 0, 0, 0}}, {0.5, {0, 0, 0, 0}},
                                                                 {0.52, {0.2, 0.9, 0.3, 0.4}}, {1.0, {1, 1, 1, 0.8}}});
  const std::vector<std::pair<const char*, std::function<void(Scene&)>>> frames = {
      {"first", [](Scene&) {}},
      {"the same", [](Scene&) {}},
      {"a camera move", [](Scene& x) { x.camera.eye.x += 3; }},
      {"another transfer function", [&](Scene& x) { x.transfer = second; }},
      {"another step", [](Scene& x) { x.render.step = 0.9; }},
      {"the first function again", [&](Scene& x) { x.transfer = first; }},
      {"another table size", [](Scene& x) { x.render.transfer_table = 512; }},
      {"shaded", [](Scene& x) { update_scene(x, R"({"lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}]})"); }},
      // The output buffers are kept for frames of the same size: every pixel is written anew
      {"a smaller image", [](Scene& x) { x.camera.width = 20, x.camera.height = 18; }},
      {"the first size again", [](Scene& x) { x.camera.width = 36, x.camera.height = 32; }},
      {"most rays missing", [](Scene& x) { x.camera.eye.x += 400; }},
  };
  for (int index : devices_under_test()) {
    OpenClOptions o;
    o.device = std::to_string(index);
    auto kept = make_opencl_renderer(o);
    Scene frame = s;
    for (const auto& f : frames) {
      INFO(std::string(f.first));
      f.second(frame);
      const RenderResult reused = kept->render(frame);
      const RenderResult fresh = make_opencl_renderer(o)->render(frame);
      CHECK(reused.image.rgba() == fresh.image.rgba());
      CHECK(reused.image.depth() == fresh.image.depth());
      CHECK(reused.stats.samples == fresh.stats.samples);
    }
  }
}

TEST_CASE("several devices render bands of rows that together are the single-device image") {
  const std::vector<int> devices = devices_under_test();
  for (int index : devices) {
    Scene s = parse_scene(R"({"volume": {"generator": "marschner-lobb", "dims": [33, 33, 33]},
        "lights": [{"type": "directional", "direction": [-1, -0.5, -0.7]}],
        "camera": {"width": 37, "height": 29}, "render": {"step": 0.6}})", "multi", "");
    OpenClOptions one, three;
    one.device = std::to_string(index);
    // The same device three times: each band is computed as the device computes it alone
    three.device = one.device + "," + one.device + "," + one.device;
    const RenderResult single = make_opencl_renderer(one)->render(s);
    auto multi = make_opencl_renderer(three);
    for (int frame = 0; frame < 3; ++frame) {  // later frames re-balance the bands by speed
      INFO("device ", index, ", frame ", frame);
      const RenderResult r = multi->render(s);
      CHECK(std::memcmp(r.image.rgba().data(), single.image.rgba().data(), single.image.rgba().size() * sizeof(float)) == 0);
      CHECK(std::memcmp(r.image.depth().data(), single.image.depth().data(), single.image.depth().size() * sizeof(float)) == 0);
      CHECK(r.stats.samples == single.stats.samples);
      CHECK(r.stats.device.find(" + ") != std::string::npos);
      CHECK(r.stats.device.find("[0 rows]") == std::string::npos);  // every device gets a band
      CHECK(r.image.metadata.strings.at("renderer") == "volcast opencl (3 devices)");
    }
  }
  if (devices.empty()) return;
  CHECK(select_devices("all").size() == list_devices().size());
  for (const char* bad : {"0,", ",0", "0,no-such-device"}) {
    INFO(bad);
    try {
      select_devices(bad);
      FAIL("expected an error");
    } catch (const RuntimeError& e) {
      CHECK(std::string(e.what()).find("device list") != std::string::npos);
    }
  }
}

TEST_CASE("skipping along a very long axis stays exact for tricubic filters") {
  // A 262144-voxel axis: q's rounding grows with the axis, not with the block's place on it;
  // only Catmull-Rom's negative lobes around two spikes are visible, right by the blocks
  // the march skips
  Volume v(DataType::uint8, Grid{{262144, 2, 2}, {1, 1, 1}, {0, 0, 0}});
  for (std::uint64_t k = 0; k < 2; ++k)
    for (std::uint64_t j = 0; j < 2; ++j) {
      v.set_value(98, j, k, 255);
      v.set_value(104, j, k, 255);
    }
  Scene s;
  s.volume = std::make_shared<const Volume>(std::move(v));
  s.transfer = TransferFunction::from_points({{-1000, {1, 1, 1, 1}}, {0, {1, 1, 1, 0}}, {255, {1, 1, 1, 0}}});
  s.camera.projection = Projection::orthographic;
  s.camera.eye = {262200, 0.5, 0.5};
  s.camera.center = {0, 0.5, 0.5};
  s.camera.up = {0, 0, 1};
  s.camera.view_height = 0.5;
  s.camera.width = s.camera.height = 1;
  s.render.interpolation = Interpolation::catmull_rom;
  s.render.early_termination = 1;
  // Exact classification: under the transfer table the zeros fall in a cell whose lower node
  // (a value just below 0, opacity -x / 1000) is not transparent, so no block could be skipped
  s.render.transfer_table = 0;
  for (int index : devices_under_test()) {
    OpenClOptions o;
    o.device = std::to_string(index);
    o.skip_along_rays = 1;
    auto renderer = make_opencl_renderer(o);
    for (double step : {0.3822, 0.3779, 0.3901, 0.4133}) {
      INFO("device ", index, ", step ", step);
      s.render.step = step;
      s.render.empty_space_block = 0;
      const RenderResult off = renderer->render(s);
      s.render.empty_space_block = 2;
      const RenderResult on = renderer->render(s);
      CHECK(off.image.pixel(0, 0)[3] > 0);  // the lobes are seen
      CHECK(std::memcmp(on.image.rgba().data(), off.image.rgba().data(), 4 * sizeof(float)) == 0);
      CHECK(on.stats.samples < off.stats.samples);
    }
  }
}

TEST_CASE("packets of 8 and of 16 rays render what one ray per work-item renders, sample for sample") {
  const std::string ml = kMarschnerLobbWithSpace;
  // Widths that are not multiples of 8 or 16 leave lanes of the last packet of a row without a pixel
  const std::vector<std::pair<std::string, std::string>> scenes = {
      {"paper labels", R"({"volume": {"generator": "paper", "dims": [64, 64, 64]}, "camera": {"width": 45, "height": 40}})"},
      {"paper labels, light, shadows",
       R"({"volume": {"generator": "paper", "dims": [48, 48, 48]}, "lights": [{"position": [90, -30, 110], "intensity": 9000}],
          "camera": {"width": 37, "height": 33}, "render": {"shadows": true, "background": [0.1, 0.1, 0.1]}})"},
      {"ml trilinear table", "{" + ml + R"(, "camera": {"width": 40, "height": 36}, "render": {"step": 0.5}})"},
      {"ml nearest orthographic, no early termination", "{" + ml + R"(, "camera": {"projection": "orthographic", "width": 33, "height": 31},
          "render": {"interpolation": "nearest", "step": 1.3, "early_termination": 1}})"},
      {"ml shaded cook-torrance, shadows, jittered", "{" + ml + R"(, "lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}],
          "camera": {"width": 30, "height": 29}, "render": {"quadrature": "jittered", "seed": 7, "shadows": true, "step": 0.7}})"},
      {"ml shaded blinn-phong, point light and directional, vector shading",
       "{" + ml + R"(, "lights": [{"position": [60, -20, 50], "intensity": 3000}, {"type": "directional", "direction": [1, 0.3, -0.5]}],
          "material": {"model": "blinn-phong", "ks": 0.5, "shininess": 20},
          "camera": {"width": 31, "height": 26}, "render": {"step": 0.6}})"},
      {"ml shaded blinn-phong, fractional shininess (powr), vector shading",
       "{" + ml + R"(, "lights": [{"type": "directional", "direction": [0.4, -1, -0.6]}],
          "material": {"model": "blinn-phong", "ks": 0.6, "shininess": 12.5},
          "camera": {"width": 26, "height": 21}, "render": {"step": 0.8}})"},
      {"paper labels shaded cook-torrance, vector shading",
       R"({"volume": {"generator": "paper", "dims": [48, 48, 48]}, "lights": [{"position": [90, -30, 110], "intensity": 9000}],
          "camera": {"width": 35, "height": 30}})"},
      {"ml trilinear, skipping off, left", "{" + ml + R"(, "camera": {"width": 27, "height": 20},
          "render": {"empty_space_block": 0, "quadrature": "left", "step": 0.45}})"},
      // Clipping (model 3): two planes, one oblique, and a kept crop box
      {"ml clip planes and crop, shaded", "{" + ml + R"(, "lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}],
          "camera": {"width": 29, "height": 27}, "render": {"step": 0.55,
          "clip_planes": [{"point": [20, 20, 20], "normal": [1, 0.3, 0.2]}, {"point": [0, 0, 30], "normal": [0, 0, -1]}],
          "crop": {"min": [2, 3, 4], "max": [37, 36, 38]}}})"},
      {"ml cut-away, shaded", "{" + ml + R"(, "lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}],
          "camera": {"width": 29, "height": 27}, "render": {"step": 0.55,
          "crop": {"min": [20, -1, 20], "max": [41, 41, 41], "invert": true}}})"},
      {"paper labels cut-away", R"({"volume": {"generator": "paper", "dims": [48, 48, 48]}, "camera": {"width": 37, "height": 30},
          "render": {"crop": {"min": [24, -1, 24], "max": [60, 60, 60], "invert": true}}})"},
      // Fewer pixels in a row than one packet of 16 has lanes
      {"ml trilinear table, narrow", "{" + ml + R"(, "camera": {"width": 11, "height": 23}, "render": {"step": 0.5}})"},
  };
  for (int index : devices_under_test())
    for (int along : {0, 1}) {
    OpenClOptions one, eight, sixteen;
    one.device = eight.device = sixteen.device = std::to_string(index);
    one.skip_along_rays = eight.skip_along_rays = sixteen.skip_along_rays = along;
    one.packets = 0;
    eight.packets = sixteen.packets = 1;
    eight.packet_lanes = 8;
    sixteen.packet_lanes = 16;
    auto scalar = make_opencl_renderer(one);
    const std::vector<std::pair<int, std::shared_ptr<Renderer>>> packet_drivers = {
        {8, make_opencl_renderer(eight)}, {16, make_opencl_renderer(sixteen)}};
    for (const auto& entry : scenes) {
      const Scene s = parse_scene(entry.second, entry.first, "");
      const RenderResult a = scalar->render(s);
      CHECK(a.stats.build_options.find("VC_PACKETS") == std::string::npos);
      std::vector<RenderResult> by_width;
      for (const auto& driver : packet_drivers) {
        const int lanes = driver.first;
        INFO("device ", index, ", skip_along_rays ", along, ", scene ", entry.first, ", lanes ", lanes);
        const RenderResult b = driver.second->render(s);
        CHECK(b.stats.build_options.find("-DVC_PACKETS=1 -DVC_LANES=" + std::to_string(lanes)) != std::string::npos);
        CHECK(a.stats.samples == b.stats.samples);
        double worst = 0, worst_depth = 0;
        for (std::size_t i = 0; i < a.image.rgba().size(); ++i)
          worst = std::max(worst, double(std::abs(a.image.rgba()[i] - b.image.rgba()[i])));
        for (std::size_t i = 0; i < a.image.depth().size(); ++i) {
          const float da = a.image.depth()[i], db = b.image.depth()[i];
          CHECK(std::isinf(da) == std::isinf(db));
          if (!std::isinf(da)) worst_depth = std::max(worst_depth, double(std::abs(da - db)));
        }
        // The same float arithmetic per lane; only contraction into fused multiply-adds may differ
        CHECK(worst <= 1e-5);
        CHECK(worst_depth <= 1e-4);
        double sum = 0;
        for (float x : b.image.rgba()) sum += x;
        CHECK(sum > 0);  // something was rendered
        by_width.push_back(b);
      }
      // The widths: each lane is one ray, so 16 lanes take 8 lanes' samples, to float rounding
      REQUIRE(by_width.size() == 2);
      INFO("device ", index, ", skip_along_rays ", along, ", scene ", entry.first, ": 16 lanes against 8");
      CHECK(by_width[0].stats.samples == by_width[1].stats.samples);
      double worst = 0;
      for (std::size_t i = 0; i < by_width[0].image.rgba().size(); ++i)
        worst = std::max(worst, double(std::abs(by_width[0].image.rgba()[i] - by_width[1].image.rgba()[i])));
      CHECK(worst <= 1e-6);
    }
  }
}

TEST_CASE("packets take the device's float vector width unless forced to 8 or 16; any other width is refused") {
  const std::string paper = R"({"volume": {"generator": "paper", "dims": [32, 32, 32]}, "camera": {"width": 21, "height": 19}})";
  const Scene s = parse_scene(paper, "paper", "");
  for (const DeviceInfo& d : test::devices_under_test()) {
    if (d.type != "cpu") continue;  // (packets by default on CPU devices only)
    INFO(d.label(), ": native float width ", d.native_float_width, ", preferred ", d.preferred_float_width);
    CHECK(d.native_float_width >= 1);
    // docs/model.md section 6: 16 where the native or preferred width is 16 or more, else 8
    const int wide = std::max(d.native_float_width, d.preferred_float_width) >= 16 ? 16 : 8;
    for (int lanes : {0, 8, 16}) {
      OpenClOptions o;
      o.device = std::to_string(d.index);
      o.packets = 1;
      o.packet_lanes = lanes;
      const RenderResult r = make_opencl_renderer(o)->render(s);
      CHECK(r.stats.build_options.find("-DVC_PACKETS=1 -DVC_LANES=" + std::to_string(lanes == 0 ? wide : lanes)) !=
            std::string::npos);
    }
    for (int lanes : {-1, 4, 12, 32}) {
      OpenClOptions o;
      o.device = std::to_string(d.index);
      o.packet_lanes = lanes;
      CHECK_THROWS_WITH_AS(make_opencl_renderer(o), doctest::Contains("packet_lanes"), RuntimeError);
    }
  }
}

}  // TEST_SUITE
