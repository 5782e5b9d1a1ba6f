// Levels of detail (volcast/levels.h, docs/model.md section 15.2): voxel_pixels against its
// closed forms; render.level reads a store's level, auto the coarsest whose voxel projects to
// at most the pixels given, and follows the camera (update_scene, apply_level); levels compose
// with a time axis, the memory budget and a renderer made before the level changed (scalar
// and every OpenCL driver); bad values are errors naming the key, and the CLI writes nothing then.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <memory>
#include <string>
#include <vector>

#include "io/zarr.h"
#include "settings_table.h"
#include "support/cli.h"
#include "support/devices.h"
#include "support/memory_cap.h"
#include "support/temp_dir.h"
#include "support/zarr_store.h"
#include "volcast/error.h"
#include "volcast/image.h"
#include "volcast/levels.h"
#include "volcast/renderer.h"
#include "volcast/scene.h"

using namespace volcast;

TEST_SUITE("levels") {

namespace {

constexpr double kPi = 3.14159265358979323846;

// A sphere of 132^3 uint8 voxels (spacing 1, origin 0) as `s.ome.zarr` in `dir`: levels of
// 132, 66 and 33 voxels a side (spacing 1, 2, 4), chunks uncompressed
void write_store(const test::TempDir& dir) {
  const Scene g = parse_scene(R"({"volume": {"generator": "sphere", "dims": [132, 132, 132], "dtype": "uint8"}})", "gen", "");
  io::ZarrWriteOptions o;
  o.raw = true;
  o.chunk = 32;
  io::write_zarr(*g.volume, dir.file("s.ome.zarr"), {}, o);
}

// The store seen orthographically along z, `height` pixels over a view 132 units high: a voxel
// of level l covers 2^l height / 132 pixels
std::string scene_at(int height, const std::string& level) {
  return R"({"volume": {"file": "s.ome.zarr"}, "transfer": {"points": [[0, 0, 0, 0, 0], [255, 1, 0.8, 0.6, 0.5]]},
             "camera": {"projection": "orthographic", "eye": [65.5, 65.5, 400], "center": [65.5, 65.5, 65.5],
                        "up": [0, 1, 0], "view_height": 132, "width": )" +
         std::to_string(height) + R"(, "height": )" + std::to_string(height) + R"(}, "lights": [],
             "render": {"level": )" + level + "}}";
}

std::vector<std::uint8_t> voxels(const Volume& v) {
  const auto* p = reinterpret_cast<const std::uint8_t*>(v.data());
  return {p, p + v.size_bytes()};
}

doctest::Contains has(const std::string& s) { return doctest::Contains(s.c_str()); }

}  // namespace

TEST_CASE("voxel_pixels is a voxel's size on screen at the box's nearest depth") {
  Grid g;
  g.dims = {11, 11, 11};
  g.spacing = {1, 2, 0.5};  // (the largest, 2, counts)
  Camera c;
  c.projection = Projection::orthographic;
  c.eye = {5, 10, 105};
  c.center = {5, 10, 2.5};
  c.up = {0, 1, 0};
  c.view_height = 40;
  c.width = 100;
  c.height = 200;
  CHECK(voxel_pixels(c, g) == doctest::Approx(2.0 * 200 / 40));
  c.projection = Projection::perspective;
  c.fov_y = 30;
  // (the box's nearest corners lie at z = 5, 100 in front of the eye)
  CHECK(voxel_pixels(c, g) == doctest::Approx(2.0 * 200 / (2 * 100 * std::tan(15 * kPi / 180))));
  c.eye = {5, 10, 205};
  CHECK(voxel_pixels(c, g) == doctest::Approx(2.0 * 200 / (2 * 200 * std::tan(15 * kPi / 180))));
  // Along x from beyond the box: the corners at x = 10
  c.eye = {60, 10, 2.5};
  c.up = {0, 0, 1};
  CHECK(voxel_pixels(c, g) == doctest::Approx(2.0 * 200 / (2 * 50 * std::tan(15 * kPi / 180))));
  // An eye inside the box: unbounded
  c.eye = {5, 10, 3};
  c.center = {5, 10, 0};
  CHECK(std::isinf(voxel_pixels(c, g)));
}

TEST_CASE("render.level reads a store's level, and auto the coarsest whose voxel projects to at most the pixels given") {
  test::TempDir dir;
  write_store(dir);
  const auto level_alone = [&](int l) {
    return parse_scene(R"({"volume": {"file": "s.ome.zarr", "level": )" + std::to_string(l) + "}}", "scene.json", dir.path());
  };
  struct Case {
    int height;
    std::string level;
    int want;
  };
  // (a voxel of level l: 2^l height / 132 pixels)
  for (const Case& c : {Case{132, "\"auto\"", 0}, Case{64, "\"auto\"", 1}, Case{32, "\"auto\"", 2}, Case{16, "\"auto\"", 2},
                        Case{64, R"({"auto": 2})", 2}, Case{132, R"({"auto": 2})", 1}, Case{64, "2", 2}, Case{16, "0", 0}}) {
    INFO(c.height, " pixels, render.level ", c.level);
    const Scene s = parse_scene(scene_at(c.height, c.level), "scene.json", dir.path());
    REQUIRE(s.levels);
    CHECK(s.levels->grids.size() == 3);
    CHECK(s.levels->level == c.want);
    const Scene alone = level_alone(c.want);
    CHECK(s.volume->grid().dims == alone.volume->grid().dims);
    CHECK(s.volume->spacing() == alone.volume->spacing());
    CHECK(s.volume->origin() == alone.volume->origin());
    CHECK(voxels(*s.volume) == voxels(*alone.volume));
    // The default step is the level's voxel
    CHECK(s.render.step == double(1 << c.want));
    CHECK(describe_level(s).rfind("level " + std::to_string(c.want) + " of 3", 0) == 0);
  }
  // The level follows the camera where the scene is updated or apply_level is called
  Scene s = parse_scene(scene_at(32, "\"auto\""), "scene.json", dir.path());
  REQUIRE(s.levels->level == 2);
  s.camera.width = s.camera.height = 132;
  update_scene(s, R"({"render": {"step": 1}})");  // (an update without render.level reads nothing)
  CHECK(s.levels->level == 2);
  update_scene(s, R"({"render": {"level": "auto"}})");
  CHECK(s.levels->level == 0);
  CHECK(s.volume->dims() == Dims{132, 132, 132});
  s.camera.width = s.camera.height = 64;
  apply_level(s);
  CHECK(s.levels->level == 1);
  update_scene(s, R"({"render": {"level": 2}})");
  CHECK(s.volume->dims() == Dims{33, 33, 33});
  CHECK(s.render.step == 1);  // (a step the scene was given stays)
}

TEST_CASE("levels compose with a time axis and the memory budget, and a renderer follows the level") {
  test::TempDir dir;
  // A t, z, y, x store of two steps and two levels: level 1 holds 1000 + the level 0 formula
  const std::string store = dir.file("t.ome.zarr");
  test::write_group(store, R"([{"name": "t", "type": "time"}, {"name": "z", "type": "space"},
      {"name": "y", "type": "space"}, {"name": "x", "type": "space"}])", {"[1, 1, 1, 1]", "[1, 2, 2, 2]"},
                    {"[0, 0, 0, 0]", "[0, 0.5, 0.5, 0.5]"});
  for (int l = 0; l < 2; ++l) {
    test::StoreArray a;
    const std::uint64_t n = l == 0 ? 8 : 4;
    a.shape = {2, n, n, n};
    a.chunks = {1, 4, 4, 4};
    a.value = [l](const std::vector<std::uint64_t>& i) { return double(1000 * l + 100 * i[0] + 9 * i[1] + 3 * i[2] + i[3]); };
    test::write_array(store + "/" + std::to_string(l), a);
  }
  Scene s = parse_scene(R"({"volume": {"file": "t.ome.zarr", "time": 1}, "render": {"level": 1}})", "scene.json", dir.path());
  REQUIRE(s.volume->dims() == Dims{4, 4, 4});
  CHECK(s.time_steps() == 2);
  CHECK(s.volume->value(3, 2, 1) == 1000 + 100 + 9 + 6 + 3);
  set_time(s, 0);
  CHECK(s.volume->value(3, 2, 1) == 1000 + 9 + 6 + 3);
  update_scene(s, R"({"render": {"level": 0}})");  // (the step shown stays)
  CHECK(s.time == 0);
  CHECK(s.volume->value(7, 2, 1) == 9 + 6 + 7);

  // Level 0 of the sphere (2.3 MB) is beyond a budget of 1 MB and streams; level 1 (287 kB) is read whole
  write_store(dir);
  {
    test::MemoryCap cap("1000000");
    const Scene fine = parse_scene(scene_at(132, "\"auto\""), "scene.json", dir.path());
    CHECK(fine.levels->level == 0);
    CHECK(fine.streamed);
    const Scene coarse = parse_scene(scene_at(64, "\"auto\""), "scene.json", dir.path());
    CHECK(coarse.levels->level == 1);
    CHECK_FALSE(coarse.streamed);
    CHECK(coarse.volume->dims() == Dims{66, 66, 66});
  }

  // A level read before is taken from the scene's cache of levels (a viewer's drafts and its
  // full frames alternate): level 1's chunks moved away, it still comes back whole; under a
  // budget that cannot keep it (its 287 kB above a quarter of 1 MB) it is read again
  for (const bool kept : {true, false}) {
    INFO("kept ", kept);
    std::optional<test::MemoryCap> cap;
    if (!kept) cap.emplace("1000000");
    Scene back = parse_scene(scene_at(64, "\"auto\""), "scene.json", dir.path());
    REQUIRE(back.levels->level == 1);
    const std::vector<std::uint8_t> level1 = voxels(*back.volume);
    update_scene(back, R"({"render": {"level": 2}})");
    std::filesystem::rename(dir.file("s.ome.zarr/1"), dir.file("s.ome.zarr/1-away"));
    if (kept) {
      update_scene(back, R"({"render": {"level": 1}})");
      CHECK(voxels(*back.volume) == level1);
    } else {
      CHECK_THROWS_AS(update_scene(back, R"({"render": {"level": 1}})"), InputError);  // (its .zarray is gone)
    }
    std::filesystem::rename(dir.file("s.ome.zarr/1-away"), dir.file("s.ome.zarr/1"));
  }

  // A renderer made for one level renders the next one as a fresh renderer does: the scalar
  // renderer and every OpenCL driver
  std::vector<std::pair<std::string, std::function<std::unique_ptr<Renderer>()>>> makers{
      {"scalar", [] { return make_scalar_renderer(); }}};
  for (const DeviceInfo& d : test::devices_under_test())
    for (bool packets : {false, true})
      makers.push_back({d.label() + (packets ? ", packets" : ", one ray"), [d, packets] {
                          OpenClOptions o;
                          o.device = std::to_string(d.index);
                          o.packets = packets;
                          return make_opencl_renderer(o);
                        }});
  for (const auto& maker : makers) {
    const std::string& name = maker.first;
    const auto& make = maker.second;
    INFO(name);
    Scene scene = parse_scene(scene_at(32, "\"auto\""), "scene.json", dir.path());
    const std::unique_ptr<Renderer> r = make();
    const RenderResult coarse = r->render(scene);
    scene.camera.width = scene.camera.height = 64;
    apply_level(scene);
    REQUIRE(scene.levels->level == 1);
    const RenderResult kept = r->render(scene);
    const RenderResult fresh = make()->render(scene);
    CHECK(kept.image.rgba() == fresh.image.rgba());
    CHECK(kept.image.metadata.strings.at("level").rfind("level 1 of 3 (auto", 0) == 0);
    CHECK(coarse.image.metadata.strings.at("level").rfind("level 2 of 3 (auto", 0) == 0);
    float most = 0;
    for (float v : kept.image.rgba()) most = std::max(most, v);
    CHECK(most > 0.1f);
  }
}

TEST_CASE("bad render.level values are errors naming the key and what was expected, and nothing is written") {
  test::TempDir dir;
  write_store(dir);
  const auto fails = [&](const std::string& text, const std::string& message) {
    INFO(text);
    CHECK_THROWS_WITH_AS(parse_scene(text, "s.json", dir.path()), has(message), InputError);
  };
  const std::string expected = "s.json: render.level: expected a level (an integer in [0, 64]), \"auto\" or {\"auto\": PIXELS}, got ";
  fails(scene_at(64, "-1"), expected + "-1");
  fails(scene_at(64, "1.5"), expected + "1.5");
  fails(scene_at(64, "65"), expected + "65");
  fails(scene_at(64, "\"fine\""), expected + "'fine'");
  fails(scene_at(64, "true"), expected + "true");
  fails(scene_at(64, "[1]"), expected + "[1]");
  fails(scene_at(64, R"({"auto": 0})"), "s.json: render.level.auto: the pixels a voxel may cover must be a finite number > 0, got 0");
  fails(scene_at(64, R"({"auto": "x"})"), "s.json: render.level.auto:");
  fails(scene_at(64, R"({"pixels": 1})"), "s.json: render.level.pixels: unknown key 'pixels', expected one of: auto");
  fails(scene_at(64, R"({})"), "s.json: render.level.auto: is required");
  fails(scene_at(64, "3"), "s.json: render.level: level 3 is past the last of '" + dir.file("s.ome.zarr") + "', 2 (it has 3 levels)");
  fails(R"({"volume": {"file": "s.ome.zarr", "level": 1}, "render": {"level": 2}})",
        "s.json: render.level: the volume section gives its level (volume.level 1); give one of volume.level and render.level");
  // A volume of one level: auto is level 0, another level an error
  const Scene gen = parse_scene(R"({"volume": {"generator": "sphere", "dims": [8, 8, 8]}, "render": {"level": "auto"}})", "s.json", "");
  CHECK(gen.levels->level == 0);
  fails(R"({"volume": {"generator": "sphere", "dims": [8, 8, 8]}, "render": {"level": 1}})",
        "s.json: render.level: level 1 is past the last of the volume, 0 (it has one level: levels come from an OME-Zarr");
  fails(R"({"volumes": [{"volume": {"file": "s.ome.zarr"}}, {"volume": {"file": "s.ome.zarr"}}], "render": {"level": 1}})",
        "cannot be read here: a scene of several volumes gives each its level (volumes[i].level");
  CHECK_THROWS_WITH_AS(make_scene(gen.volume, R"({"render": {"level": 1}})"), has("cannot be read here: the volume is the host's"),
                       InputError);
  // An update that fails leaves the scene as it was
  Scene s = parse_scene(scene_at(64, "\"auto\""), "s.json", dir.path());
  const auto volume = s.volume;
  CHECK_THROWS_WITH_AS(update_scene(s, R"({"render": {"level": 5}})", "update"), has("update: render.level: level 5 is past the last"),
                       InputError);
  CHECK(s.volume == volume);
  CHECK(s.levels->level == 1);
  CHECK(s.render.level_auto);
  // The CLI's flag: its values, the header, and nothing written on a bad one
  const RenderKey* key = nullptr;
  for (const RenderKey& k : render_keys())
    if (k.key == "level") key = &k;
  REQUIRE(key);
  CHECK(key->flag() == "--data-level");
  CHECK(flag_value(*key, "auto") == "auto");
  CHECK(flag_value(*key, "auto:2.5") == nlohmann::json{{"auto", 2.5}});
  CHECK(flag_value(*key, "3") == 3);
  CHECK_THROWS_WITH_AS(flag_value(*key, "fine"), has("--data-level: expected a level (an integer >= 0), auto or auto:PIXELS, got 'fine'"),
                       InputError);
  const std::string scene = dir.write("s.json", scene_at(64, "0"));
  test::Run r = test::run_cli("render '" + scene + "' -o '" + dir.file("a.exr") + "' --backend scalar --data-level 2");
  REQUIRE(r.exit_code == 0);
  CHECK(r.output.find("s.ome.zarr: level 2 of 3") != std::string::npos);
  CHECK(read_exr(dir.file("a.exr")).metadata.strings.at("level") == "level 2 of 3");
  for (const char* bad : {"3", "auto:0", "x"}) {
    INFO(bad);
    r = test::run_cli("render '" + scene + "' -o '" + dir.file("b.exr") + "' --backend scalar --data-level " + bad);
    CHECK(r.exit_code == 1);
    CHECK(r.output.find("--data-level") != std::string::npos);
    CHECK_FALSE(test::file_exists(dir.file("b.exr")));
  }
}

}  // TEST_SUITE
