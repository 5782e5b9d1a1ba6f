// Shadow rays and ambient occlusion over data-parallel ranks (docs/model.md section 15, "Shadow
// rays and ambient occlusion over ranks"): a rank's brick held whole, its march over its owned
// box and its shadow and occlusion rays through the whole volume; on every OpenCL device the
// bricks marched apart and composited in depth order (the data-parallel path without MPI)
// against the same frame rendered whole, composite (a directional and a point light, shadow
// rays, ambient occlusion, both together, gradients on the fly and automatic, a clip plane, a
// camera inside) and an isosurface with shadow rays; a rank holding only its brick's voxels and
// one device's bricks refuse them.
#include <doctest/doctest.h>

#include <optional>
#include <string>
#include <vector>

#include "bricks.h"
#include "data_parallel.h"
#include "support/bricks_apart.h"
#include "support/devices.h"
#include "volcast/error.h"
#include "volcast/renderer.h"
#include "volcast/scene.h"

using namespace volcast;

TEST_SUITE("brick shadows") {

#ifdef VOLCAST_WITH_OPENCL

namespace {

struct ShadowCase {
  const char* name;
  std::string json;
};

std::vector<ShadowCase> shadow_cases() {
  const std::string ml = R"("volume": {"generator": "marschner-lobb", "dims": [41, 41, 41]},
      "transfer": {"points": [[0, 0, 0, 0, 0], [0.45, 0, 0, 0, 0], [0.6, 1, 0.6, 0.2, 0.3], [1, 1, 1, 1, 0.7]]})";
  const std::string lights = R"("lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]},
      {"type": "point", "position": [60, 50, 70], "intensity": 2000}])";
  const std::string cam = R"("camera": {"width": 40, "height": 36})";
  const std::string inside = R"("camera": {"width": 40, "height": 36, "eye": [17, 22, 25], "center": [40, 0, 3], "fov_y": 80})";
  const std::string ao = R"("ambient_occlusion": {"radius": 4, "directions": 6})";
  return {
      {"shadow rays", "{" + ml + ", " + lights + ", " + cam + R"(, "render": {"step": 0.7, "shadows": true, "gradients": "on-the-fly"}})"},
      {"shadow rays, automatic gradients, clipped",
       "{" + ml + ", " + lights + ", " + cam +
           R"(, "render": {"step": 0.7, "shadows": true, "clip_planes": [{"point": [20, 20, 20], "normal": [0.3, 1, 0.2]}]}})"},
      {"ambient occlusion, inside", "{" + ml + ", " + lights + ", " + inside + R"(, "render": {"step": 0.6, )" + ao + "}}"},
      {"shadow rays and ambient occlusion",
       "{" + ml + ", " + lights + ", " + cam + R"(, "render": {"step": 0.8, "shadows": true, "gradients": "on-the-fly", )" + ao +
           "}}"},
      {"isosurface, shadow rays",
       "{" + ml + ", " + lights + ", " + cam +
           R"(, "render": {"step": 0.7, "mode": "isosurface", "iso_value": 0.5, "max_depth": 0, "shadows": true}})"},
  };
}

}  // namespace

TEST_CASE("bricks held whole mark their own samples and shade through the whole volume: the whole frame") {
  CHECK(brick_holds_whole(parse_scene(shadow_cases()[0].json, "brick shadows", "")));
  const Brick b = bricks_for_count({41, 41, 41}, 4).brick(3, {41, 41, 41});
  const Brick w = held_whole(b, {41, 41, 41});
  CHECK(w.first == Dims{0, 0, 0});
  CHECK(w.dims == Dims{41, 41, 41});
  CHECK(w.lo == b.lo);
  CHECK(w.hi == b.hi);
  for (const DeviceInfo& d : test::devices_under_test()) {
    OpenClOptions o;
    o.device = std::to_string(d.index);
    for (const ShadowCase& c : shadow_cases()) {
      Scene s = parse_scene(c.json, "brick shadows", "");
      // (each brick terminates on its own transmittance: early termination off)
      s.render.early_termination = 1;
      const RenderResult whole = make_opencl_renderer(o)->render(s);
      // The shadows and occlusion darken the frame: the case tests them
      Scene unshadowed = s;
      unshadowed.render.shadows = false;
      unshadowed.render.ambient_occlusion.reset();
      CHECK(diff_images(make_opencl_renderer(o)->render(unshadowed).image, whole.image).max_abs > 0.02);
      for (int count : {1, 2, 3, 4}) {
        INFO(d.label(), ": ", std::string(c.name), ", ", count, " bricks");
        const Image apart = test::marched_apart(o, s, count).image;
        if (s.render.mode == RenderMode::isosurface) {
          CHECK(apart.rgba() == whole.image.rgba());
          CHECK(apart.depth() == whole.image.depth());
        } else {
          CHECK(diff_images(apart, whole.image).max_abs <= 1e-5);
        }
      }
    }
  }
}

TEST_CASE("a rank holding only its brick's voxels and one device's bricks refuse shadow and occlusion rays") {
  for (const DeviceInfo& d : test::devices_under_test()) {
    OpenClOptions o;
    o.device = std::to_string(d.index);
    for (const ShadowCase& c : {shadow_cases()[0], shadow_cases()[2]}) {
      INFO(d.label(), ": ", std::string(c.name));
      Scene s = parse_scene(c.json, "brick shadows", "");
      const bool shadows = s.render.shadows;
      const std::string key = shadows ? "render.shadows: shadow rays" : "render.ambient_occlusion: ambient occlusion";
      // One device's bricks: the voxels a shadow ray crosses are not on the device
      s.render.max_device_bytes = 60000;
      const std::string device_why = key + " with device bricks is not supported yet";
      CHECK_THROWS_WITH_AS(make_opencl_renderer(o)->render(s), doctest::Contains(device_why.c_str()), Error);
      // A rank's brick alone (Scene::brick_of)
      s.render.max_device_bytes = 0;
      const BrickGrid grid = bricks_for_count(s.volume->dims(), 2);
      const Brick b = grid.brick(1, s.volume->dims());
      Scene brick = s;
      brick.render.gradients = Gradients::on_the_fly;  // (else the rank's precomputed gradients are refused first)
      brick.volume = crop_brick(*s.volume, b);
      auto of = std::make_shared<BrickOf>();
      of->whole = s.volume->grid();
      of->first = b.first;
      of->value_range = of->sample_range = s.volume->range();
      brick.brick_of = of;
      RenderStats stats;
      const std::string rank_why = key + " with a rank's brick cannot be";
      CHECK_THROWS_WITH_AS(BrickMarcher(o).march(brick, grid, 1, stats), doctest::Contains(rank_why.c_str()), InputError);
    }
  }
}

#endif

}  // TEST_SUITE
