// Out-of-core rendering (docs/model.md section 15.1): a volume file larger than the memory
// budget (VOLCAST_MAX_MEMORY_BYTES here) stays in its file, its value ranges found in one pass;
// the OpenCL renderer reads its bricks from the file through a bounded cache, skips unread the
// bricks whose range is transparent, and draws the image of the same file read whole, on both
// kernel drivers, lit and unlit, from a raw file and an OME-Zarr store; the scalar renderer and
// what does not compose with streaming yet are refused naming the key.
#include <doctest/doctest.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "frame_budget.h"
#include "io/zarr.h"
#include "support/memory_cap.h"
#include "support/devices.h"
#include "support/scenes.h"
#include "support/temp_dir.h"
#include "volcast/error.h"
#include "volcast/image.h"
#include "volcast/renderer.h"
#include "volcast/scene.h"
#include "volcast/volume_file.h"

using namespace volcast;

TEST_SUITE("out of core") {

namespace {

// The volume's voxels take 128^3 x 4 = 8388608 bytes; the budget in these cases is 6000000 (a
// frame's own buffers take 4 MiB and more)
constexpr const char* kCap = "6000000";

// A Marschner-Lobb field of 128^3 float32 voxels, zero from z = 48 on (whole blocks of 16) (so the bricks beyond
// are transparent under kPoints), as `file.raw` and as `file.ome.zarr` (chunks of 16^3)
void write_volumes(const test::TempDir& dir) {
  const Scene g = parse_scene(R"({"volume": {"generator": "marschner-lobb", "dims": [128, 128, 128]}})", "gen", "");
  Volume v = Volume::copy(g.volume->type(), g.volume->grid(), g.volume->data());
  for (std::uint64_t z = 48; z < 128; ++z)
    for (std::uint64_t y = 0; y < 128; ++y)
      for (std::uint64_t x = 0; x < 128; ++x) v.set_value(x, y, z, 0);
  Grid grid = v.grid();
  grid.spacing = {1, 1.1, 0.9};
  grid.origin = {3, -2, 1};
  const Volume placed = Volume::wrap(v.type(), grid, v.data());
  write_volume(placed, dir.file("v.raw"));
  io::ZarrWriteOptions o;
  o.chunk = 16;
  io::write_zarr(placed, dir.file("v.ome.zarr"), {}, o);
}

const char* const kPoints = R"("transfer": {"points": [[0, 0, 0, 0, 0], [0.45, 0, 0, 0, 0], [0.6, 1, 0.6, 0.2, 0.3],
    [1, 1, 1, 1, 0.7]], "opacity_unit_distance": 3})";

// The scene over the raw file or the store (in the scene's directory), with `more` (members) after the transfer function
std::string scene_over(bool zarr, const std::string& more) {
  const std::string volume = zarr ? R"("volume": {"file": "v.ome.zarr"})"
                                  : R"("volume": {"file": "v.raw", "dims": [128, 128, 128], "dtype": "float32",
                                       "spacing": [1, 1.1, 0.9], "origin": [3, -2, 1]})";
  return "{" + volume + ", " + kPoints + R"(, "camera": {"width": 40, "height": 36, "eye": [280, 190, 160]})" + more + "}";
}

Scene load(const test::TempDir& dir, const std::string& json) { return parse_scene(json, "scene.json", dir.path()); }

// The bricks of a grid's label ("4x4x2": 32)
std::uint64_t brick_count(const std::string& label) {
  std::uint64_t n = 1;
  for (const char* c = label.c_str(); *c;) {
    n *= std::uint64_t(std::atoi(c));
    while (*c && *c != 'x') ++c;
    if (*c) ++c;
  }
  return n;
}

}  // namespace

TEST_CASE("a volume file beyond the budget stays in its file, its ranges from one pass; within it, it is read whole") {
  test::TempDir dir;
  write_volumes(dir);
  for (bool zarr : {false, true}) {
    INFO("zarr ", zarr);
    const std::string json = scene_over(zarr, R"(, "lights": [])");
    const Scene whole = load(dir, json);
    CHECK_FALSE(whole.streamed);
    test::MemoryCap cap(kCap);
    const Scene s = load(dir, json);
    REQUIRE(s.streamed);
    const StreamedVolume& sv = *s.streamed;
    CHECK(sv.grid.dims == whole.volume->dims());
    CHECK(sv.grid.spacing == whole.volume->spacing());
    CHECK(sv.grid.origin == whole.volume->origin());
    CHECK(sv.bytes == 128 * 128 * 128 * 4);
    CHECK(sv.budget == 6000000);
    CHECK(sv.value_range == whole.volume->range());
    // The stand-in spans the box with the range; the grid rays are placed by is the file's
    CHECK(s.volume->voxel_count() == 8);
    CHECK(s.volume->range() == whole.volume->range());
    CHECK(s.geometry().box_lo() == whole.volume->box_lo());
    CHECK(s.geometry().box_hi() == whole.volume->box_hi());
    CHECK(s.camera.eye == whole.camera.eye);
    CHECK(s.camera.center == whole.camera.center);
    CHECK(s.render.step == whole.render.step);
    CHECK(s.gradient_threshold() == whole.gradient_threshold());
    // Every block's range is its voxels' (a block of 16^3 wholly in the zero half: 0)
    for (const auto& box : std::vector<std::pair<Dims, Dims>>{{{0, 0, 0}, {16, 16, 16}},
                                                               {{20, 5, 33}, {9, 30, 5}},
                                                               {{0, 0, 96}, {128, 128, 32}}}) {
      const Dims first = box.first, dims = box.second;
      double lo = 1e300, hi = -1e300;
      for (std::uint64_t z = 0; z < dims[2]; ++z)
        for (std::uint64_t y = 0; y < dims[1]; ++y)
          for (std::uint64_t x = 0; x < dims[0]; ++x) {
            const double v = whole.volume->value(first[0] + x, first[1] + y, first[2] + z);
            lo = std::min(lo, v), hi = std::max(hi, v);
          }
      const auto range = sv.range_of(first, dims);
      // (the blocks the box overlaps: at least its voxels' range, exactly it for whole blocks)
      CHECK(range.first <= lo);
      CHECK(range.second >= hi);
      if (first[0] % 16 == 0 && dims[0] % 16 == 0) CHECK(range == std::make_pair(lo, hi));
    }
  }
}

TEST_CASE("the streamed frame is the whole read's, on both drivers, lit and unlit, raw and OME-Zarr") {
  test::TempDir dir;
  write_volumes(dir);
  const std::vector<std::pair<const char*, std::string>> looks = {
      {"unlit", R"(, "lights": [], "render": {"step": 0.8})"},
      {"lit, catmull-rom, early termination",
       R"(, "lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}],
          "render": {"step": 0.8, "interpolation": "catmull-rom", "early_termination": 0.95, "gradients": "on-the-fly"})"},
      {"lit, automatic gradients", R"(, "lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}], "render": {"step": 0.9})"},
  };
  for (const DeviceInfo& d : test::devices_under_test())
    for (int packets : {0, 1})
      for (bool zarr : {false, true})
        for (const auto& look : looks) {
          INFO(d.label(), ", packets ", packets, ", zarr ", zarr, ": ", std::string(look.first));
          OpenClOptions o;
          o.device = std::to_string(d.index);
          o.packets = packets;
          const std::string json = scene_over(zarr, look.second);
          // (automatic gradients of a streamed volume are taken on the fly, model 15.1: the whole
          // read's frame is rendered so; precomputed ones are half floats of the same gradient)
          Scene in_memory = load(dir, json);
          in_memory.render.gradients = Gradients::on_the_fly;
          const RenderResult whole = make_opencl_renderer(o)->render(in_memory);
          CHECK(whole.stats.bricks.empty());
          test::MemoryCap cap(kCap);
          const Scene s = load(dir, json);
          REQUIRE(s.streamed);
          const RenderResult streamed = make_opencl_renderer(o)->render(s);
          CHECK_FALSE(streamed.stats.bricks.empty());
          CHECK(streamed.stats.bricks_read > 0);
          CHECK(streamed.stats.bytes_read > 0);
          CHECK(*std::max_element(whole.image.rgba().begin(), whole.image.rgba().end()) > 0.05f);
          const ImageDiff diff = diff_images(streamed.image, whole.image);
          INFO("max abs ", diff.max_abs, ", bricks ", streamed.stats.bricks);
          // One ray a work-item on both: bit for bit (bricks march one ray a work-item, so
          // the packet kernel's whole frame is within 1e-5 of them)
          if (packets == 0) {
            CHECK(streamed.image.rgba() == whole.image.rgba());
            CHECK(streamed.image.depth() == whole.image.depth());
          }
          CHECK(diff.max_abs <= 1e-5);
        }
}

TEST_CASE("bricks whose range is transparent are never read; the cache holds at most its bound") {
  test::TempDir dir;
  write_volumes(dir);
  for (const DeviceInfo& d : test::devices_under_test()) {
    INFO(d.label());
    OpenClOptions o;
    o.device = std::to_string(d.index);
    o.packets = 0;
    const std::string json = scene_over(false, R"(, "lights": [], "render": {"step": 0.8})");
    const RenderResult whole = make_opencl_renderer(o)->render(load(dir, json));
    test::MemoryCap cap(kCap);
    Scene s = load(dir, json);
    auto r = make_opencl_renderer(o);
    const RenderResult first = r->render(s);
    const std::uint64_t bricks = brick_count(first.stats.bricks);
    INFO("bricks ", first.stats.bricks);
    // The bricks beyond z = 48 with their ghosts hold zeros only: transparent, not read
    CHECK(first.stats.bricks_skipped > 0);
    CHECK(first.stats.bricks_read + first.stats.bricks_skipped == bricks);
    CHECK(first.image.rgba() == whole.image.rgba());
    // The cache's bound: a quarter of the budget by default, or half of what it leaves beside
    // the frame's own buffers where that is less (here), never exceeded
    CHECK(first.stats.cache_bytes == std::min<std::uint64_t>(6000000 / 4, (6000000 - frame_bytes(s, true)) / 2));
    CHECK(first.stats.cache_peak_bytes > 0);
    CHECK(first.stats.cache_peak_bytes <= first.stats.cache_bytes);
    // A bound given: held to it
    s.render.cache_bytes = 400000;
    const RenderResult bounded = r->render(s);
    CHECK(bounded.stats.cache_bytes == 400000);
    CHECK(bounded.stats.cache_peak_bytes <= 400000);
    CHECK(bounded.image.rgba() == whole.image.rgba());
    // From the other side the cache's last bricks are the frame's first: fewer are read
    const RenderResult again = r->render(s);
    Scene behind = s;
    behind.camera.eye = 2.0 * behind.camera.center - behind.camera.eye;
    const RenderResult back = r->render(behind);
    CHECK(again.stats.bricks_read == bounded.stats.bricks_read);  // (front to back again: every brick evicted before its turn)
    CHECK(back.stats.bricks_read < again.stats.bricks_read);
    // Everything transparent: no brick read, an empty image
    Scene clear = s;
    clear.transfer = TransferFunction::from_points({{0, {0, 0, 0, 0}}, {1, {1, 1, 1, 0}}}, 3);
    const RenderResult none = r->render(clear);
    CHECK(none.stats.bricks_read == 0);
    CHECK(none.stats.bricks_skipped == brick_count(none.stats.bricks));
    for (float x : none.image.rgba()) REQUIRE(x == 0.0f);
  }
}

TEST_CASE("render.cache_bytes is a byte count within the budget, and holds a brick") {
  test::TempDir dir;
  write_volumes(dir);
  for (const char* bad : {"-1", "1.5", "\"1GB\"", "1e30", "true"})
    CHECK_THROWS_WITH_AS(load(dir, scene_over(false, std::string(R"(, "render": {"cache_bytes": )") + bad + "}")),
                         doctest::Contains("render.cache_bytes"), InputError);
  CHECK(load(dir, scene_over(false, R"(, "render": {"cache_bytes": 123456})")).render.cache_bytes == 123456);
  for (const DeviceInfo& d : test::devices_under_test()) {
    OpenClOptions o;
    o.device = std::to_string(d.index);
    test::MemoryCap cap(kCap);
    Scene s = load(dir, scene_over(false, R"(, "lights": [])"));
    // At most half of what the budget leaves beside the frame's own buffers
    const std::uint64_t most = (6000000 - frame_bytes(s, true)) / 2;
    s.render.cache_bytes = most + 1;
    CHECK_THROWS_WITH_AS(make_opencl_renderer(o)->render(s),
                         doctest::Contains(("render.cache_bytes: " + std::to_string(most + 1) + " bytes is more than half of "
                                            "what the memory budget (6000000 bytes are allowed by VOLCAST_MAX_MEMORY_BYTES)")
                                               .c_str()),
                         InputError);
    s.render.cache_bytes = most;
    CHECK(make_opencl_renderer(o)->render(s).stats.cache_peak_bytes <= most);
    s.render.cache_bytes = 2000;
    CHECK_THROWS_WITH_AS(make_opencl_renderer(o)->render(s), doctest::Contains("render.cache_bytes: the cache of 2000"),
                         InputError);
  }
}

TEST_CASE("the scalar renderer, and what does not compose with streaming yet, are refused naming the key") {
  test::TempDir dir;
  write_volumes(dir);
  test::MemoryCap cap(kCap);
  const Scene s = load(dir, scene_over(false, R"(, "lights": [])"));
  REQUIRE(s.streamed);
  const std::string file = dir.file("v.raw");
  CHECK_THROWS_WITH_AS(test::render_scalar(s),
                       doctest::Contains(("volume: the volume file '" + file + "' needs 8388608 bytes, more than the memory "
                                          "budget of 6000000 bytes").c_str()),
                       InputError);
  CHECK_THROWS_WITH_AS(test::render_scalar(s), doctest::Contains("the scalar renderer reads the volume whole: render with "
                                                                 "--backend opencl"),
                       InputError);
  // The sections whose defaults read every voxel, and a label volume
  const std::string volume = R"("volume": {"file": "v.raw", "dims": [128, 128, 128], "dtype": "float32"})";
  CHECK_THROWS_WITH_AS(load(dir, "{" + volume + R"(, "camera": {"width": 8, "height": 8}})"),
                       doctest::Contains("scene.json: transfer: the volume file"), InputError);
  CHECK_THROWS_WITH_AS(load(dir, "{" + volume + ", " + kPoints + "}"), doctest::Contains("scene.json: camera: the volume file"),
                       InputError);
  CHECK_THROWS_WITH_AS(load(dir, "{" + volume + ", " + kPoints + R"(, "camera": {"width": 8, "height": 8},
                           "label_volume": {"file": "v.raw", "dims": [128, 128, 128], "dtype": "uint8"}})"),
                       doctest::Contains("scene.json: label_volume: the volume file"), InputError);
  // Several volumes read whole: a file beyond the budget among them says so before any read
  CHECK_THROWS_WITH_AS(load(dir, R"({"volumes": [{)" + volume + ", " + kPoints + R"(},
                           {"volume": {"generator": "sphere", "dims": [8, 8, 8]}, )" + kPoints + R"(}],
                           "camera": {"width": 8, "height": 8}})"),
                       doctest::Contains(("scene.json: volumes[0].volume: the volume file '" + file + "' needs 8388608 "
                                          "bytes, more than the memory budget of 6000000 bytes: a volume that large "
                                          "streams from its file only as a scene's one volume").c_str()),
                       InputError);
  // The compatibility table's row, on the OpenCL renderer
  for (const DeviceInfo& d : test::devices_under_test()) {
    OpenClOptions o;
    o.device = std::to_string(d.index);
    auto r = make_opencl_renderer(o);
    for (const auto& c : std::vector<std::pair<std::string, std::string>>{
             {R"(, "lights": [], "render": {"interpolation": "bspline"})", "render.interpolation: bspline with bricks from the file"},
             {R"(, "lights": [{"type": "directional", "direction": [0, 0, -1]}], "render": {"shadows": true})",
              "render.shadows: shadow rays with bricks from the file"},
             {R"(, "lights": [{"type": "directional", "direction": [0, 0, -1]}], "render": {"gradients": "precomputed"})",
              "render.gradients: precomputed gradients with bricks from the file"}}) {
      INFO(c.first);
      CHECK_THROWS_WITH_AS(r->render(load(dir, scene_over(false, c.first))), doctest::Contains(c.second.c_str()), InputError);
    }
  }
}

}  // TEST_SUITE
