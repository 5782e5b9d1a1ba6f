// Bricks with the image sampler (docs/model.md section 15): on every OpenCL device a frame
// sampled through each brick's own 3D image (uint8, uint16 and float32 voxels: the whole
// volume's image formats) against the same frame sampled through the whole volume's image, at
// several brick counts, composite (unshaded and shaded; pre-classified; half storage), mip,
// minip, average and isosurface, on
// both kernel drivers; the bricked frame against the oracle within the whole frame's distance
// to it; bricks marched apart and composited (the data-parallel path without MPI); several
// volumes, which bricks do not serve yet, refused beyond the cap.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "bricks.h"
#include "data_parallel.h"
#include "support/bricks_apart.h"
#include "support/devices.h"
#include "support/scenes.h"
#include "volcast/error.h"
#include "volcast/renderer.h"
#include "volcast/scene.h"

using namespace volcast;

TEST_SUITE("brick sources") {

#ifdef VOLCAST_WITH_OPENCL

namespace {

struct ImageCase {
  const char* name;
  std::string json;
};

// Image-sampler scenes over each voxel type the image formats differ by: a Marschner-Lobb field
// (float32: a float image), a Gaussian blob as uint16 and as uint8 (normalised integer images,
// read back times 65535 or 255), unshaded and shaded, in each mode
std::vector<ImageCase> image_cases() {
  const std::string ml = R"("volume": {"generator": "marschner-lobb", "dims": [41, 41, 41]},
      "transfer": {"points": [[0, 0.2, 0.4, 1, 0.1], [0.45, 0, 0, 0, 0], [0.6, 1, 0.6, 0.2, 0.3], [1, 1, 1, 1, 0.7]]})";
  const auto blob = [](const char* dtype) {
    return std::string(R"("volume": {"generator": "gaussian", "dims": [41, 37, 43], "dtype": ")") + dtype +
           R"(", "spacing": [1, 1.2, 0.9]}, "transfer": {"points": [[0, 0, 0, 0, 0], [0.3, 0, 0, 0, 0],
           [0.31, 0.2, 0.5, 1, 0.1], [1, 1, 0.2, 0.1, 0.6]]})";
  };
  const std::string light = R"("lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]},
      {"type": "point", "position": [60, 50, 70], "intensity": 2000}])";
  const std::string cam = R"("camera": {"width": 40, "height": 36})";
  const std::string ortho = R"("camera": {"width": 32, "height": 30, "projection": "orthographic"})";
  const std::string inside = R"("camera": {"width": 40, "height": 36, "eye": [17, 22, 25], "center": [40, 0, 3], "fov_y": 80})";
  const std::string iso = R"("mode": "isosurface", "iso_value": 0.5, "max_depth": 0)";
  return {
      // (unlit: "lights": [] where no light is given, the default being a headlight whose shading
      // under gradients auto precomputes in the whole frame and goes on the fly in bricks)
      {"float32 composite", "{" + ml + ", " + cam + R"(, "lights": [], "render": {"sampler": "image", "step": 0.7, "early_termination": 1}})"},
      {"float32 composite shaded, clipped",
       "{" + ml + ", " + light + ", " + cam + R"(, "render": {"sampler": "image", "step": 0.7, "gradients": "on-the-fly",
           "background": [0.1, 0.2, 0.3], "clip_planes": [{"point": [20, 20, 20], "normal": [0.3, 1, 0.2]}]}})"},
      {"float32 composite shaded, precomputed gradients, inside",
       "{" + ml + ", " + light + ", " + inside + R"(, "render": {"sampler": "image", "step": 0.5, "gradients": "precomputed"}})"},
      {"float32 mip", "{" + ml + ", " + cam + R"(, "render": {"sampler": "image", "step": 0.7, "mode": "mip"}})"},
      {"float32 minip orthographic", "{" + ml + ", " + ortho + R"(, "render": {"sampler": "image", "step": 0.6, "mode": "minip"}})"},
      {"float32 average cut-away", "{" + ml + ", " + cam + R"(, "render": {"sampler": "image", "step": 0.7, "mode": "average",
           "crop": {"min": [5, 5, 5], "max": [22, 30, 19], "invert": true}}})"},
      {"float32 isosurface", "{" + ml + ", " + light + ", " + cam + R"(, "render": {"sampler": "image", "step": 0.7, )" + iso + "}}"},
      {"uint16 composite shaded", "{" + blob("uint16") + ", " + light + ", " + cam +
                                      R"(, "render": {"sampler": "image", "step": 0.6, "gradients": "on-the-fly"}})"},
      {"uint16 mip orthographic", "{" + blob("uint16") + ", " + ortho + R"(, "render": {"sampler": "image", "step": 0.6, "mode": "mip"}})"},
      {"uint8 composite inside", "{" + blob("uint8") + ", " + inside + R"(, "lights": [], "render": {"sampler": "image", "step": 0.5}})"},
      {"uint8 isosurface", "{" + blob("uint8") + ", " + light + ", " + cam +
                               R"(, "render": {"sampler": "image", "step": 0.8, "mode": "isosurface", "iso_value": 0.6, "max_depth": 0}})"},
      // Pre-classification (its cell's voxels read from the brick's image unfiltered) and half
      // storage (a float image of the half-rounded values, 4 bytes a voxel)
      {"uint16 pre composite shaded", "{" + blob("uint16") + ", " + light + ", " + cam +
                                          R"(, "render": {"sampler": "image", "step": 0.6, "classification": "pre", "gradients": "on-the-fly"}})"},
      {"uint8 pre-weighted composite half storage", "{" + blob("uint8") + ", " + cam +
           R"(, "lights": [], "render": {"sampler": "image", "step": 0.6, "classification": "pre-weighted", "storage": "half"}})"},
      {"float32 composite shaded half storage", "{" + ml + ", " + light + ", " + cam +
                                                    R"(, "render": {"sampler": "image", "step": 0.7, "storage": "half", "gradients": "on-the-fly"}})"},
  };
}

// The device bytes of a brick grid's largest brick (with its 3 ghosts a side, clamped) over
// dims n, for grids of these counts a side
std::uint64_t largest_brick_bytes(const Dims& n, std::array<int, 3> counts, std::uint64_t per_voxel) {
  BrickGrid g;
  g.counts = counts;
  std::uint64_t voxels = 1;
  for (int a = 0; a < 3; ++a) {
    g.cuts[std::size_t(a)] = brick_cuts(n[std::size_t(a)], counts[std::size_t(a)]);
    voxels *= largest_brick_span(g, a, n[std::size_t(a)]);
  }
  return voxels * per_voxel;
}

// The bricks of a grid's label ("2x2x1": 4)
int brick_count(const std::string& label) {
  int n = 1;
  for (std::size_t at = 0; at < label.size();) {
    const std::size_t x = label.find('x', at);
    n *= std::stoi(label.substr(at, x - at));
    at = x == std::string::npos ? label.size() : x + 1;
  }
  return n;
}

// The device's bytes a voxel: the image's texel (1, 2 or 4; 4 under storage half, a float
// image), with precomputed gradients 8 more
std::uint64_t image_voxel_bytes(const Scene& s) {
  const DataType t = s.volume->type();
  const std::uint64_t texel =
      s.render.storage == Storage::half ? 4 : t == DataType::uint8 ? 1 : t == DataType::uint16 ? 2 : 4;
  return texel + (s.render.gradients == Gradients::precomputed ? 8 : 0);
}

}  // namespace

TEST_CASE("an image-sampler frame rendered brick by brick is the whole frame's, bit for bit, at several brick counts") {
  // (the grids plan_bricks reaches halving the axis with the most voxels a brick)
  const std::vector<std::array<int, 3>> grids = {{2, 1, 1}, {2, 2, 1}, {2, 2, 2}, {4, 2, 2}};
  for (const DeviceInfo& d : test::devices_under_test()) {
    for (int packets : {-1, 0}) {
      OpenClOptions o;
      o.device = std::to_string(d.index);
      o.packets = packets;
      auto whole_renderer = make_opencl_renderer(o), bricked_renderer = make_opencl_renderer(o);
      for (const ImageCase& c : image_cases()) {
        Scene s = parse_scene(c.json, "brick sources", "");
        REQUIRE(s.render.sampler == Sampler::image);
        s.render.max_device_bytes = 0;
        const RenderResult whole = whole_renderer->render(s);
        REQUIRE(whole.stats.bricks.empty());
        CHECK(*std::max_element(whole.image.rgba().begin(), whole.image.rgba().end()) > 0.05f);
        for (const std::array<int, 3>& counts : grids) {
          s.render.max_device_bytes = largest_brick_bytes(s.volume->dims(), counts, image_voxel_bytes(s));
          const RenderResult bricked = bricked_renderer->render(s);
          INFO(d.label(), packets == 0 ? " [one ray]" : "", ": ", std::string(c.name), ", ", bricked.stats.bricks, ", max abs ",
               diff_images(bricked.image, whole.image).max_abs);
          // (the cube's grids are these; the blob's longer z is cut first)
          CHECK(bricked.stats.bricks == plan_bricks(s.volume->dims(), image_voxel_bytes(s), s.render.max_device_bytes,
                                                    brick_ghost(s)).label());
          CHECK(brick_count(bricked.stats.bricks) >= counts[0] * counts[1] * counts[2]);
          CHECK(bricked.image.rgba() == whole.image.rgba());
          CHECK(bricked.image.depth() == whole.image.depth());
          // (a projection takes the same samples; a composite ray's skipping is each brick's own)
          const RenderMode mode = s.render.mode;
          if (mode == RenderMode::mip || mode == RenderMode::minip || mode == RenderMode::average)
            CHECK(bricked.stats.samples == whole.stats.samples);
        }
      }
    }
  }
}

TEST_CASE("image-sampler bricks are as near the oracle as the whole image-sampler frame") {
  for (const DeviceInfo& d : test::devices_under_test()) {
    OpenClOptions o;
    o.device = std::to_string(d.index);
    for (const ImageCase& c : image_cases()) {
      Scene s = parse_scene(c.json, "brick sources", "");
      // The oracle samples host memory with its own trilinear filter (model 4)
      Scene scalar = s;
      scalar.render.sampler = Sampler::buffer;
      const RenderResult oracle = test::render_scalar(scalar);
      const RenderResult whole = make_opencl_renderer(o)->render(s);
      s.render.max_device_bytes = largest_brick_bytes(s.volume->dims(), {2, 2, 2}, image_voxel_bytes(s));
      const RenderResult bricked = make_opencl_renderer(o)->render(s);
      INFO(d.label(), ": ", std::string(c.name), ", ", bricked.stats.bricks);
      CHECK(brick_count(bricked.stats.bricks) >= 8);
      const double to_oracle = diff_images(bricked.image, oracle.image).max_abs;
      CHECK(to_oracle <= diff_images(whole.image, oracle.image).max_abs + 1e-6);
      // (the device's filter is within the image kind's limits of the oracle: check/compare.cpp)
      CHECK(to_oracle <= 2e-2);
    }
  }
}

TEST_CASE("image-sampler bricks marched apart and composited are the whole frame (the data-parallel path without MPI)") {
  for (const DeviceInfo& d : test::devices_under_test()) {
    OpenClOptions o;
    o.device = std::to_string(d.index);
    o.packets = 0;
    for (const ImageCase& c : image_cases()) {
      Scene s = parse_scene(c.json, "brick sources", "");
      // (each brick terminates on its own transmittance: early termination off)
      s.render.early_termination = 1;
      // (a rank's gradients' scale needs the whole volume: a rank's brick refuses precomputed ones)
      if (s.render.gradients == Gradients::precomputed) s.render.gradients = Gradients::on_the_fly;
      const RenderResult whole = make_opencl_renderer(o)->render(s);
      for (int count : {2, 3, 4}) {
        INFO(d.label(), ": ", std::string(c.name), ", ", count, " bricks");
        const Image apart = test::marched_apart(o, s, count).image;
        // Composite and average: "over" and the sums grouped otherwise, within float
        // rounding; mip, minip and the nearest hit exact in any order
        const RenderMode mode = s.render.mode;
        if (mode == RenderMode::composite || mode == RenderMode::average) {
          CHECK(diff_images(apart, whole.image).max_abs <= 1e-5);
        } else {
          CHECK(apart.rgba() == whole.image.rgba());
          CHECK(apart.depth() == whole.image.depth());
        }
      }
    }
  }
}

TEST_CASE("several volumes beyond render.max_device_bytes are refused with the table's reason, as are a rank's") {
  const std::string json = R"({"volumes": [
      {"volume": {"generator": "marschner-lobb", "dims": [41, 41, 41]}, "transfer": {"points": [[0, 1, 0, 0, 0.1], [1, 1, 1, 0, 0.5]]}},
      {"volume": {"generator": "gaussian", "dims": [21, 21, 21], "origin": [10, 10, 10]},
       "transfer": {"points": [[0, 0, 0, 1, 0], [1, 0, 0, 1, 0.8]]}}],
    "camera": {"width": 16, "height": 16}})";
  for (const DeviceInfo& d : test::devices_under_test()) {
    OpenClOptions o;
    o.device = std::to_string(d.index);
    o.packets = 0;
    Scene s = parse_scene(json, "brick sources", "");
    REQUIRE(s.more_volumes.size() == 1);
    // 41^3 + 21^3 float32 voxels take 312728 bytes: they fit that cap, not one byte less
    s.render.max_device_bytes = (41 * 41 * 41 + 21 * 21 * 21) * 4;
    auto r = make_opencl_renderer(o);
    CHECK_NOTHROW(r->render(s));
    s.render.max_device_bytes -= 1;
    try {
      r->render(s);
      FAIL("expected an error");
    } catch (const Error& e) {
      const std::string m = e.what();
      INFO(m);
      CHECK(m.find("render.max_device_bytes") != std::string::npos);
      CHECK(m.find("docs/model.md section 15") != std::string::npos);
      CHECK(m.find("volumes: several volumes with bricks is not supported yet") != std::string::npos);
    }
    RenderStats stats;
    s.render.max_device_bytes = 0;
    CHECK_THROWS_WITH(BrickMarcher(o).march(s, bricks_for_count(s.volume->dims(), 2), 0, stats),
                      doctest::Contains("data-parallel frames: volumes: several volumes with bricks is not supported yet"));
  }
}

#endif

}  // TEST_SUITE
