// Time series (README, "time series"; docs/model.md section 13): volume.files as a list or a
// numbered pattern, a 4D NIfTI, volume.time, set_time and the CLI's --time. Each step renders
// as its own volume (a constant cube's closed form on every backend), a renderer that moves
// between steps shows the new step's voxels, and every bad series is an error naming its key.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "support/backends.h"
#include "support/cli.h"
#include "support/scenes.h"
#include "support/temp_dir.h"
#include "volcast/error.h"
#include "volcast/generators.h"
#include "volcast/image.h"
#include "volcast/scene.h"
#include "volcast/volume_file.h"

using namespace volcast;

TEST_SUITE("time series") {

namespace {

// A constant uint8 cube of 17^3 voxels (spacing 1): a chord of 16 straight down -z
std::string raw_cube(const test::TempDir& dir, const std::string& name, std::uint8_t value, std::size_t voxels = 17 * 17 * 17) {
  return dir.write(name, std::string(voxels, char(value)));
}

Volume constant(Dims dims, double value, DataType type = DataType::uint8, Vec3d spacing = {1, 1, 1}) {
  GeneratorParams p;
  p.kind = GeneratorKind::constant;
  p.type = type;
  p.grid.dims = dims;
  p.grid.spacing = spacing;
  p.value = value;
  return generate(p);
}

// The scene around a volume section: white, opacity a(v) = v / 500 per unit length, seen
// straight down through the cube's centre
std::string scene_text(const std::string& volume) {
  return R"({"volume": )" + volume + R"(,
    "transfer": {"points": [[0, 1, 1, 1, 0], [255, 1, 1, 1, 0.51]]},
    "camera": {"eye": [8, 8, 40], "center": [8, 8, 8], "up": [0, 1, 0], "projection": "orthographic",
               "view_height": 0.01, "width": 1, "height": 1},
    "render": {"step": 0.7, "early_termination": 1.0}})";
}

std::string error_of(const std::string& text, const std::string& dir) { return test::scene_error(text, dir); }

// A 4D NIfTI of `steps` int16 volumes of 4 x 3 x 2, step t voxel i = 100 t + i: the writer's
// 3D file with dim[0] = 4, dim[4] = steps and the later steps' voxels appended
std::string nifti_series(const test::TempDir& dir, const std::string& name, int steps) {
  Grid g;
  g.dims = {4, 3, 2};
  std::vector<std::int16_t> voxels(24);
  for (int i = 0; i < 24; ++i) voxels[std::size_t(i)] = std::int16_t(i);
  write_volume(Volume::copy(DataType::int16, g, voxels.data()), dir.file(name));
  std::string bytes = test::read_file(dir.file(name));
  const std::int16_t four = 4, n = std::int16_t(steps);
  std::memcpy(&bytes[40], &four, 2);
  std::memcpy(&bytes[48], &n, 2);
  for (int t = 1; t < steps; ++t) {
    for (int i = 0; i < 24; ++i) voxels[std::size_t(i)] = std::int16_t(100 * t + i);
    bytes.append(reinterpret_cast<const char*>(voxels.data()), 48);
  }
  return dir.write(name, bytes);
}

}  // namespace

TEST_CASE("each step of a series renders as its own volume: a constant cube's 1 - (1 - a(v))^16 on every backend") {
  test::TempDir dir;
  const std::uint8_t values[] = {50, 100, 200};
  for (int t = 0; t < 3; ++t) raw_cube(dir, "c" + std::to_string(t) + ".raw", values[t]);
  Scene s = parse_scene(scene_text(R"({"files": ["c0.raw", "c1.raw", "c2.raw"], "dims": [17, 17, 17], "dtype": "uint8"})"),
                        "s.json", dir.path());
  REQUIRE(s.time_steps() == 3);
  CHECK(s.time == 0);
  // Every step's file is an input no output may overwrite, read yet or not
  for (int t = 0; t < 3; ++t)
    CHECK(std::count(s.inputs.begin(), s.inputs.end(), dir.file("c" + std::to_string(t) + ".raw")) == 1);
  for (int t : {2, 0, 1}) {
    set_time(s, t);
    CHECK(s.time == t);
    CHECK(s.volume_source == dir.file("c" + std::to_string(t) + ".raw"));
    const double a = values[t] / 255.0 * 0.51;
    const double A = 1 - std::pow(1 - a, 16.0);
    for (const test::Backend& b : test::backends()) {
      INFO("step ", t, ", backend ", b.name);
      const Image img = b.render(s).image;
      CHECK(img.pixel(0, 0)[3] == doctest::Approx(A).epsilon(b.is_float() ? 2e-5 : 3e-7));
      CHECK(img.pixel(0, 0)[0] == doctest::Approx(A).epsilon(b.is_float() ? 2e-5 : 3e-7));
    }
  }
  // volume.time: the scene starts at that step
  const Scene at2 = parse_scene(
      scene_text(R"({"files": ["c0.raw", "c1.raw", "c2.raw"], "dims": [17, 17, 17], "dtype": "uint8", "time": 2})"),
      "s.json", dir.path());
  CHECK(at2.time == 2);
  CHECK(at2.volume->value(3, 3, 3) == 200);
}

TEST_CASE("one renderer moving between steps uploads each step's voxels and shows them, as a fresh renderer does") {
  test::TempDir dir;
  for (int t = 0; t < 2; ++t) raw_cube(dir, "c" + std::to_string(t) + ".raw", std::uint8_t(60 + 120 * t));
  Scene s = parse_scene(scene_text(R"({"files": ["c0.raw", "c1.raw"], "dims": [17, 17, 17], "dtype": "uint8"})"), "s.json",
                        dir.path());
  s.camera.width = s.camera.height = 8;
  s.camera.view_height = 20;
  for (const DeviceInfo& d : test::devices_under_test()) {
    INFO("device ", d.label());
    OpenClOptions o;
    o.device = std::to_string(d.index);
    auto renderer = make_opencl_renderer(o);
    set_time(s, 0);
    const RenderResult first = renderer->render(s);
    CHECK(first.stats.upload_bytes > 0);
    set_time(s, 1);
    const RenderResult second = renderer->render(s);
    CHECK(second.stats.upload_bytes == first.stats.upload_bytes);  // the new step's voxels, sent again
    CHECK(second.stats.build_seconds == 0);                        // the program is kept
    const RenderResult fresh = make_opencl_renderer(o)->render(s);
    CHECK(second.image.rgba() == fresh.image.rgba());
    CHECK(second.image.pixel(4, 4)[3] > first.image.pixel(4, 4)[3]);  // denser: not the old step's voxels
    // The same step again: nothing sent
    CHECK(renderer->render(s).stats.upload_bytes == 0);
  }
  // The scalar renderer likewise
  auto scalar = make_scalar_renderer();
  set_time(s, 0);
  const Image zero = scalar->render(s).image;
  set_time(s, 1);
  CHECK(scalar->render(s).image.rgba() == make_scalar_renderer()->render(s).image.rgba());
  CHECK(scalar->render(s).image.rgba() != zero.rgba());
}

TEST_CASE("volume.files takes a numbered pattern: from volume.first, volume.count files or as many as exist") {
  test::TempDir dir;
  for (int n = 1; n <= 4; ++n) {
    char name[32];
    std::snprintf(name, sizeof name, "f_%03d.nrrd", n);
    write_volume(constant({4, 4, 4}, 10 * n), dir.file(name));
  }
  auto load = [&](const std::string& volume) { return parse_scene(R"({"volume": )" + volume + "}", "s.json", dir.path()); };
  Scene s = load(R"({"files": "f_%03d.nrrd", "first": 1})");
  REQUIRE(s.time_steps() == 4);
  CHECK(s.series->steps[3] == dir.file("f_004.nrrd"));
  CHECK(s.volume->value(0, 0, 0) == 10);
  set_time(s, 3);
  CHECK(s.volume->value(0, 0, 0) == 40);
  CHECK(std::count(s.inputs.begin(), s.inputs.end(), dir.file("f_004.nrrd")) == 1);
  CHECK(load(R"({"files": "f_%03d.nrrd", "first": 2, "count": 2})").time_steps() == 2);
  CHECK(load(R"({"files": "f_%03d.nrrd", "first": 2, "count": 2, "time": 1})").volume->value(0, 0, 0) == 30);
  // %d without padding, and %% for a '%' in a name
  write_volume(constant({4, 4, 4}, 7), dir.file("100%_0.nrrd"));
  write_volume(constant({4, 4, 4}, 8), dir.file("100%_1.nrrd"));
  Scene percent = load(R"({"files": "100%%_%d.nrrd"})");
  CHECK(percent.time_steps() == 2);
  set_time(percent, 1);
  CHECK(percent.volume->value(1, 1, 1) == 8);
  // The pattern in "file", as a name no file has: the same series
  Scene in_file = load(R"({"file": "f_%03d.nrrd", "first": 1, "count": 3})");
  CHECK(in_file.time_steps() == 3);
  CHECK(in_file.series->steps[2] == dir.file("f_003.nrrd"));
  CHECK(error_of(R"({"volume": {"file": "f_%03d.nrrd"}})", dir.path()).find("s.json: volume.file: no file matches") == 0);
  // ... while a file whose name holds a '%' is that file
  write_volume(constant({4, 4, 4}, 3), dir.file("50%d.nrrd"));
  const Scene literal = load(R"({"file": "50%d.nrrd"})");
  CHECK_FALSE(literal.series);
  CHECK(literal.volume->value(0, 0, 0) == 3);
  // Numbers that start at 1: the error says so
  CHECK(error_of(R"({"volume": {"files": "f_%03d.nrrd"}})", dir.path()) ==
        "s.json: volume.files: no file matches: the first, '" + dir.file("f_000.nrrd") +
            "', does not exist; the numbers start at 1: set volume.first");
  CHECK(error_of(R"({"volume": {"files": "f_%03d.nrrd", "first": 1, "count": 5}})", dir.path()) ==
        "s.json: volume.files: time step 4's file '" + dir.file("f_005.nrrd") +
            "' does not exist (volume.count = 5 files numbered from 1)");
}

TEST_CASE("a 4D NIfTI is a series on its own; volume.time picks the step the scene starts at") {
  test::TempDir dir;
  const std::string nii = nifti_series(dir, "t.nii", 3);
  Scene s = parse_scene(R"({"volume": {"file": "t.nii", "time": 2}})", "s.json", dir.path());
  REQUIRE(s.time_steps() == 3);
  CHECK(s.time == 2);
  CHECK(s.volume->value(1, 0, 0) == 201);
  CHECK(s.series->steps[1] == nii + " (time step 1)");
  set_time(s, 0);
  CHECK(s.volume->value(3, 2, 1) == 23);
  // The file alone (volcast render t.nii): the series too, from step 0, without a warning
  const Scene alone = load_scene(nii);
  CHECK(alone.time_steps() == 3);
  CHECK(alone.warnings.empty());
  // A file of volume.files is one step
  CHECK_THROWS_WITH_AS(set_time(*std::make_unique<Scene>(parse_scene(R"({"volume": {"files": ["t.nii"]}})", "s.json",
                                                                     dir.path())), 0),
                       doctest::Contains("holds 3 time steps (dim[4]); each file of volume.files is one step"), InputError);
  CHECK(error_of(R"({"volume": {"file": "t.nii", "time": 3}})", dir.path()) ==
        "s.json: volume.time: time step 3 is past the last, 2 (the series has 3 steps)");
}

TEST_CASE("bad series are errors naming the key path; a step on another grid leaves the scene as it was") {
  test::TempDir dir;
  write_volume(constant({8, 8, 8}, 5), dir.file("a.nrrd"));
  write_volume(constant({8, 8, 4}, 5), dir.file("short.nrrd"));
  write_volume(constant({8, 8, 8}, 5, DataType::uint16), dir.file("wide.nrrd"));
  write_volume(constant({8, 8, 8}, 5, DataType::uint8, {1, 1, 2}), dir.file("thick.nrrd"));
  raw_cube(dir, "r.raw", 9, 512);
  const std::string a = dir.file("a.nrrd");
  struct Case {
    std::string volume;
    std::vector<std::string> expected;
  };
  const Case cases[] = {
      {R"({"files": []})", {"s.json: volume.files: is empty; expected the time steps' files"}},
      {R"({"files": 3})", {"s.json: volume.files: expected a list of files or a numbered pattern string", "got integer"}},
      {R"({"files": ["a.nrrd", 7]})", {"s.json: volume.files[1]: expected a string"}},
      {R"({"files": ["a.nrrd", "gone.nrrd"]})", {"s.json: volume.files[1]: '" + dir.file("gone.nrrd") + "' does not exist"}},
      {R"({"files": ["a.nrrd", "r.raw"], "dims": [8, 8, 8], "dtype": "uint8"})",
       {"s.json: volume.files[1]: '" + dir.file("r.raw") + "' is raw data but time step 0 ('" + a +
        "') is nrrd; the steps of a series are of one format"}},
      {R"({"files": ["a.nrrd"], "dims": [8, 8, 8]})", {"s.json: volume.dims: unknown key 'dims'"}},
      {R"({"files": "f_%x.nrrd"})", {"s.json: volume.files:", "the '%' at character 2 starts neither %d, %0Nd"}},
      {R"({"files": "f_%d_%d.nrrd"})", {"has two step numbers"}},
      {R"({"files": "f.nrrd"})", {"s.json: volume.files: 'f.nrrd' has no step number"}},
      {R"({"files": ["a.nrrd"], "first": 1})", {"s.json: volume.first: numbers the files of a pattern string in 'files', not of a list"}},
      {R"({"files": "f_%03d.nrrd", "count": 0})", {"s.json: volume.count:", "0"}},
      {R"({"files": "f_%03d.nrrd", "first": -1})", {"s.json: volume.first:", "-1"}},
      {R"({"file": "a.nrrd", "files": ["a.nrrd"]})", {"s.json: volume: expected exactly one of 'generator', 'file' or 'files'"}},
      {R"({"files": ["a.nrrd", "a.nrrd"], "time": 2})", {"s.json: volume.time: time step 2 is past the last, 1 (the series has 2 steps)"}},
      {R"({"file": "a.nrrd", "time": 1})", {"s.json: volume.time: time step 1 is past the last, 0 (this volume is one step"}},
      {R"({"files": ["a.nrrd"], "time": -1})", {"s.json: volume.time:", "-1"}},
      {R"({"files": ["a.nrrd"], "time": "1"})", {"s.json: volume.time: expected an integer"}},
      {R"({"generator": "constant", "time": 0})", {"s.json: volume.time: unknown key 'time'"}},
  };
  for (const Case& c : cases) {
    INFO(c.volume);
    const std::string e = error_of(R"({"volume": )" + c.volume + "}", dir.path());
    for (const std::string& part : c.expected) CHECK_MESSAGE(e.find(part) != std::string::npos, e);
  }

  // A step on another grid or of another type: read when asked for, refused, nothing changed
  for (const char* other : {"short.nrrd", "wide.nrrd", "thick.nrrd"}) {
    INFO(other);
    Scene s = parse_scene(R"({"volume": {"files": ["a.nrrd", ")" + std::string(other) + R"("]}})", "s.json", dir.path());
    const auto before = s.volume;
    const std::string expected = "s.json: volume: time step 1 ('" + dir.file(other) + "') has ";
    CHECK_THROWS_WITH_AS(set_time(s, 1), doctest::Contains(expected.c_str()), InputError);
    CHECK_THROWS_WITH_AS(set_time(s, 1), doctest::Contains("(time step 0's); every step of a series has one grid and voxel type"),
                         InputError);
    CHECK(s.time == 0);
    CHECK(s.volume == before);
  }
  Scene s = parse_scene(R"({"volume": {"files": ["a.nrrd", "short.nrrd", "wide.nrrd", "thick.nrrd"]}})", "s.json", dir.path());
  CHECK_THROWS_WITH_AS(set_time(s, 1), doctest::Contains("has dims 8 x 8 x 4, the series' are 8 x 8 x 8"), InputError);
  CHECK_THROWS_WITH_AS(set_time(s, 2), doctest::Contains("has voxel type uint16, the series' is uint8"), InputError);
  CHECK_THROWS_WITH_AS(set_time(s, 3), doctest::Contains("has spacing (1, 1, 2), the series' is (1, 1, 1)"), InputError);
  CHECK_THROWS_WITH_AS(set_time(s, 4), doctest::Contains("s.json: time step 4 is outside the series' steps 0 to 3"), InputError);
  CHECK_THROWS_WITH_AS(set_time(s, -1), doctest::Contains("time step -1 is outside"), InputError);
  Scene one = parse_scene(R"({"volume": {"file": "a.nrrd"}})", "s.json", dir.path());
  CHECK_FALSE(one.series);
  CHECK_THROWS_WITH_AS(set_time(one, 1), doctest::Contains("time step 1 does not exist: the volume is one step (0)"), InputError);
  set_time(one, 0);  // the one step there is

  // A raw step of the wrong size: its entry and both sizes, when it is read
  raw_cube(dir, "r_short.raw", 9, 500);
  Scene raw = parse_scene(R"({"volume": {"files": ["r.raw", "r_short.raw"], "dims": [8, 8, 8], "dtype": "uint8"}})", "s.json",
                          dir.path());
  CHECK_THROWS_WITH_AS(set_time(raw, 1), doctest::Contains("s.json: volume.files[1]"), InputError);
  CHECK_THROWS_WITH_AS(set_time(raw, 1), doctest::Contains("500"), InputError);
  CHECK(raw.time == 0);
  // A pattern's step names its number and file
  for (int n = 0; n < 2; ++n) write_volume(constant({8, 8, std::uint64_t(8 - 4 * n)}, 5), dir.file("p" + std::to_string(n) + ".nrrd"));
  Scene pattern = parse_scene(R"({"volume": {"files": "p%d.nrrd"}})", "s.json", dir.path());
  CHECK_THROWS_WITH_AS(set_time(pattern, 1), doctest::Contains("has dims 8 x 8 x 4"), InputError);
}

TEST_CASE("volcast render --time renders one step or all of them, every frame written or none") {
  test::TempDir dir;
  for (int t = 0; t < 3; ++t) raw_cube(dir, "c" + std::to_string(t) + ".raw", std::uint8_t(50 + 70 * t));
  const std::string scene = dir.write(
      "s.json", R"({"volume": {"files": "c%d.raw", "dims": [17, 17, 17], "dtype": "uint8"},
                    "transfer": {"points": [[0, 1, 1, 1, 0], [255, 1, 1, 1, 0.51]]}, "camera": {"width": 12, "height": 8}})");
  // One step: the plain output name
  test::Run one = test::run_cli("render '" + scene + "' --backend scalar --time 2 -o '" + dir.file("two.exr") + "'");
  CHECK_MESSAGE(one.exit_code == 0, one.output);
  CHECK(one.output.find("time step 2 of 3") != std::string::npos);
  const Image two = read_exr(dir.file("two.exr"));
  // All steps: OUT_0000.exr ..., PNGs likewise; frame 2 is the step rendered alone
  test::Run all = test::run_cli("render '" + scene + "' --backend scalar --time all -q -o '" + dir.file("f.exr") + "' --png '" +
                                dir.file("f.png") + "'");
  CHECK_MESSAGE(all.exit_code == 0, all.output);
  for (int t = 0; t < 3; ++t) {
    CHECK(test::file_exists(dir.file("f_000" + std::to_string(t) + ".exr")));
    CHECK(test::file_exists(dir.file("f_000" + std::to_string(t) + ".png")));
  }
  CHECK(read_exr(dir.file("f_0002.exr")).rgba() == two.rgba());
  CHECK(read_exr(dir.file("f_0000.exr")).rgba() != two.rgba());
  CHECK_FALSE(test::file_exists(dir.file("f.exr")));
  // Bad values exit 1 and write nothing
  for (const char* bad : {"3", "-1", "x", "1.5"}) {
    INFO("--time ", bad);
    test::Run r = test::run_cli("render '" + scene + "' --backend scalar -q --time '" + std::string(bad) + "' -o '" +
                                dir.file("bad.exr") + "'");
    CHECK(r.exit_code == 1);
    CHECK(r.output.find("--time") != std::string::npos);
    CHECK_FALSE(test::file_exists(dir.file("bad.exr")));
  }
  test::Run past = test::run_cli("render '" + scene + "' -q --time 3 -o '" + dir.file("bad.exr") + "'");
  CHECK(past.output.find("--time: time step 3 does not exist: the series has steps 0 to 2") != std::string::npos);
  test::Run single = test::run_cli("render -q --time 1 -o '" + dir.file("bad.exr") + "'");
  CHECK(single.exit_code == 1);
  CHECK(single.output.find("the scene's volume is one step, 0") != std::string::npos);
  // A step that cannot be read: no frame written, the earlier ones included
  raw_cube(dir, "c2.raw", 9, 100);
  test::Run broken = test::run_cli("render '" + scene + "' --backend scalar -q --time all -o '" + dir.file("g.exr") + "'");
  CHECK(broken.exit_code == 1);
  CHECK(broken.output.find("volume.files (time step 2, '" + dir.file("c2.raw") + "')") != std::string::npos);
  CHECK_FALSE(test::file_exists(dir.file("g_0000.exr")));
  CHECK_FALSE(test::file_exists(dir.file("g_0001.exr")));
  // An output over a step's file is refused before anything is rendered
  test::Run over = test::run_cli("render '" + scene + "' --backend scalar -q --time 0 -o '" + dir.file("c1.raw") + "'");
  CHECK(over.exit_code == 1);
  CHECK(test::read_file(dir.file("c1.raw")).size() == 17 * 17 * 17);
  // --time all writes a file a frame: a device as -o is refused, nothing written beside it
  test::Run device = test::run_cli("render '" + scene + "' --backend scalar -q --time all -o /dev/null");
  CHECK(device.exit_code == 1);
  CHECK(device.output.find("--time all: -o '/dev/null' is not a regular file") != std::string::npos);
  CHECK_FALSE(test::file_exists("/dev/null_0000"));
  // volcast info names the steps
  test::Run info = test::run_cli("info '" + scene + "'");
  CHECK(info.output.find("time steps: 3") != std::string::npos);
}

TEST_CASE("a host's volumes become a series with set_time_series; steps off the grid are refused") {
  std::vector<std::shared_ptr<const Volume>> steps;
  for (double v : {50, 100, 200}) steps.push_back(std::make_shared<const Volume>(constant({17, 17, 17}, v)));
  Scene s = parse_scene(scene_text(R"({"generator": "constant", "dims": [17, 17, 17], "dtype": "uint8", "value": 50})"),
                        "s.json", "");
  set_time_series(s, steps, 2);
  CHECK(s.time == 2);
  CHECK(s.volume == steps[2]);
  for (int t : {0, 1}) {
    set_time(s, t);
    CHECK(s.volume->data() == steps[std::size_t(t)]->data());  // wrapped, not copied
    const double a = steps[std::size_t(t)]->value(0, 0, 0) / 255.0 * 0.51;
    for (const test::Backend& b : test::backends()) {
      INFO("step ", t, ", backend ", b.name);
      CHECK(b.render(s).image.pixel(0, 0)[3] == doctest::Approx(1 - std::pow(1 - a, 16.0)).epsilon(b.is_float() ? 2e-5 : 3e-7));
    }
  }
  CHECK_THROWS_WITH_AS(set_time_series(s, {}), doctest::Contains("time series: no time steps given"), InputError);
  CHECK_THROWS_WITH_AS(set_time_series(s, steps, 3), doctest::Contains("time step 3 is outside the steps 0 to 2"), InputError);
  steps.push_back(std::make_shared<const Volume>(constant({17, 17, 16}, 1)));
  CHECK_THROWS_WITH_AS(set_time_series(s, steps), doctest::Contains("time step 3 (17 x 17 x 16 uint8) is not on step 0's grid"),
                       InputError);
  steps.back() = std::make_shared<const Volume>(constant({17, 17, 17}, 1, DataType::float32));
  CHECK_THROWS_WITH_AS(set_time_series(s, steps), doctest::Contains("float32) is not on step 0's grid"), InputError);
}

}  // TEST_SUITE
