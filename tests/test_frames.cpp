// Batches of frames (volcast/frames.h; README, "batches of frames"): an orbit turns the eye
// and the lights about camera.up by the closed-form angle, a sweep's frames take the values
// A + (B - A) i / (N - 1) ends included, shift slides the transfer function, shards split a
// batch into disjoint parts that cover it, the CLI's shards write the serial run's frames
// bit for bit, and every bad spec or shard is an error naming it, with nothing written.
#include <doctest/doctest.h>

#include <cmath>
#include <set>
#include <string>
#include <vector>

#include "settings_table.h"
#include "support/cli.h"
#include "support/scenes.h"
#include "support/temp_dir.h"
#include "volcast/error.h"
#include "volcast/frames.h"
#include "volcast/image.h"
#include "volcast/scene.h"

using namespace volcast;

TEST_SUITE("frames") {

namespace {

Scene small_scene(const std::string& json = "{}") {
  return make_scene(test::field_volume({9, 9, 9}, [](double x, double, double) { return x; }), json);
}

// The angle from a to b about the unit axis k, in degrees in [0, 360)
double angle_about(const Vec3d& a, const Vec3d& b, const Vec3d& k) {
  const double deg = std::atan2(dot(k, cross(a, b)), dot(a, b)) * 180.0 / M_PI;
  return deg < 0 ? deg + 360.0 : deg;
}

std::string error_of(const std::string& spec, const Scene& scene) {
  try {
    FrameBatch batch(spec, scene, "--frames");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("an orbit turns the eye and the lights about camera.up through the centre by DEGREES i / N") {
  Scene scene = small_scene(R"({"camera": {"eye": [4, 10, 30], "center": [4, 4, 4], "up": [0.3, 1, 0.1]},
                                "lights": [{"type": "point", "position": [20, 0, 4]},
                                           {"type": "directional", "direction": [0, 0, -1]}]})");
  const Camera base = scene.camera;
  const std::vector<Light> lights = scene.lights;
  const Vec3d k = normalize(base.up);
  for (const auto& c : {std::pair<std::string, double>{"orbit:12", 360.0}, {"orbit:5:90", 90.0}, {"orbit:3:-45", -45.0}}) {
    const std::string spec = c.first;
    const double degrees = c.second;
    INFO(spec);
    FrameBatch batch(spec, scene);
    const int n = batch.count();
    for (int i = 0; i < n; ++i) {
      Scene frame = scene;
      batch.apply(frame, i);
      const Vec3d a = base.eye - base.center, b = frame.camera.eye - base.center;
      CHECK(length(b) == doctest::Approx(length(a)).epsilon(1e-12));  // the distance to the centre
      CHECK(dot(b, k) == doctest::Approx(dot(a, k)).epsilon(1e-12));  // the height along the axis
      double expected = std::fmod(degrees * i / n + 720.0, 360.0);
      double got = angle_about(a - dot(a, k) * k, b - dot(b, k) * k, k);
      if (std::abs(got - expected) > 180) got += got < expected ? 360 : -360;
      CHECK(got == doctest::Approx(expected).epsilon(1e-9));
      CHECK(frame.camera.center.x == base.center.x);
      CHECK(frame.camera.up.y == base.up.y);
      // The lights turn with the eye: the same angle about the same axis
      const Vec3d lp = lights[0].position - base.center, fp = frame.lights[0].position - base.center;
      CHECK(length(fp) == doctest::Approx(length(lp)).epsilon(1e-12));
      double light_angle = angle_about(lp - dot(lp, k) * k, fp - dot(fp, k) * k, k);
      if (std::abs(light_angle - expected) > 180) light_angle += light_angle < expected ? 360 : -360;
      CHECK(light_angle == doctest::Approx(expected).epsilon(1e-9));
      CHECK(length(frame.lights[1].direction) == doctest::Approx(1.0));
      CHECK(dot(frame.lights[1].direction, k) == doctest::Approx(dot(lights[1].direction, k)).epsilon(1e-12));
    }
  }
  // Frame 0 is the scene's own view, exactly; applying frames in any order gives each frame
  FrameBatch batch("orbit:8", scene);
  Scene frame = scene;
  batch.apply(frame, 5);
  batch.apply(frame, 0);
  CHECK(frame.camera.eye.x == base.eye.x);
  CHECK(frame.camera.eye.y == base.eye.y);
  CHECK(frame.camera.eye.z == base.eye.z);
  CHECK(frame.lights[0].position.x == lights[0].position.x);
  CHECK(batch.describe(2) == "orbit 90 degrees");
}

TEST_CASE("a sweep sets a render setting from A to B, ends included; integer settings' frames between take the nearest integer") {
  Scene scene = small_scene();
  FrameBatch iso("iso_value:1:2.5:4", scene);
  CHECK(iso.count() == 4);
  const double expected[] = {1.0, 1.5, 2.0, 2.5};
  for (int i = 0; i < 4; ++i) {
    Scene frame = scene;
    iso.apply(frame, i);
    CHECK(frame.render.iso_value == doctest::Approx(expected[i]).epsilon(1e-15));
  }
  Scene last = scene;
  iso.apply(last, 3);
  CHECK(last.render.iso_value == 2.5);  // exactly B
  CHECK(iso.describe(1) == "render.iso_value 1.5");
  FrameBatch refinements("iso_refinements:2:5:3", scene);  // 2, 3.5 -> 4, 5
  const int rounded[] = {2, 4, 5};
  for (int i = 0; i < 3; ++i) {
    Scene frame = scene;
    refinements.apply(frame, i);
    CHECK(frame.render.iso_refinements == rounded[i]);
  }
  FrameBatch one("step:0.25:4:1", scene);
  Scene frame = scene;
  one.apply(frame, 0);
  CHECK(frame.render.step == 0.25);
}

TEST_CASE("an integer sweep's ends must be whole numbers in the key's range, named with the key and the part") {
  // seed:0:1e300:2 printed render.seed -9223372036854775808 (1e300 converted to int64), and
  // iso_refinements:1.6:5.5:2 rendered 2 and 6 silently; every integer key is refused so
  const Scene scene = small_scene();
  const std::pair<const char*, const char*> cases[] = {
      {"seed:0:1e300:2", "B (the last frame's value): render.seed is an integer from 0 to 4294967295, got '1e300' (out of range)"},
      {"seed:-1:3:2", "A (the first frame's value): render.seed is an integer from 0 to 4294967295, got '-1'"},
      {"iso_refinements:1.6:5:2", "A (the first frame's value): render.iso_refinements is an integer from 0 to 64, got '1.6' (not a whole number)"},
      {"iso_refinements:1:5.5:2", "B (the last frame's value): render.iso_refinements is an integer from 0 to 64, got '5.5'"},
      {"max_device_bytes:0:1e19:2", "render.max_device_bytes is an integer from 0 to 4611686018427387904, got '1e19'"},
  };
  for (const auto& c : cases) {
    INFO(c.first);
    const std::string e = error_of(c.first, scene);
    CHECK_MESSAGE(e.find(c.second) != std::string::npos, e);
    CHECK(e.rfind(std::string("--frames '") + c.first + "'", 0) == 0);
  }
  // Every integer key takes whole ends in range and refuses a fractional one
  for (const RenderKey& k : render_keys()) {
    if (k.kind != RenderKey::Kind::integer) continue;
    INFO(k.key);
    CHECK(error_of(k.key + ":" + std::to_string(k.lo) + ":" + std::to_string(k.lo) + ":1", scene).empty());
    CHECK(error_of(k.key + ":" + std::to_string(k.lo) + ".5:" + std::to_string(k.lo) + ":1", scene).find("not a whole number") !=
          std::string::npos);
    CHECK(error_of(k.key + ":0:1e300:2", scene).find("render." + k.key + " is an integer from") != std::string::npos);
  }
}

TEST_CASE("shift slides control points and 2D boxes along the value axis") {
  Scene points = small_scene(R"({"transfer": {"points": [[1, 1, 0, 0, 0], [3, 1, 1, 1, 0.5]]}})");
  FrameBatch shift("shift:-1:2:4", points);
  for (int i = 0; i < 4; ++i) {
    Scene frame = points;
    shift.apply(frame, i);
    REQUIRE(frame.transfer.points().size() == 2);
    CHECK(frame.transfer.points()[0].value == doctest::Approx(1.0 - 1 + i));
    CHECK(frame.transfer.points()[1].value == doctest::Approx(3.0 - 1 + i));
    CHECK(frame.transfer.points()[1].rgba.a == 0.5);
    // The function moves with its points: the value d above the old one classifies as it did
    CHECK(frame.transfer.lookup(2.0 - 1 + i).a == doctest::Approx(points.transfer.lookup(2.0).a));
  }
  Scene boxes = small_scene(R"({"transfer": {"boxes": [{"value": [2, 4], "rgba": [1, 1, 1, 0.3]}]}})");
  FrameBatch box_shift("shift:10:10:1", boxes);
  Scene frame = boxes;
  box_shift.apply(frame, 0);
  REQUIRE(frame.transfer.boxes().size() == 1);
  CHECK(frame.transfer.boxes()[0].value_lo == 12);
  CHECK(frame.transfer.boxes()[0].value_hi == 14);
}

TEST_CASE("every bad spec is an error naming it and what was expected") {
  const Scene scene = small_scene();
  const Scene labels = default_scene();  // the paper's label map
  const std::pair<const char*, const char*> cases[] = {
      {"orbit", "expected orbit:N or orbit:N:DEGREES"},
      {"orbit:0", "the frame count N: expected an integer from 1 to 1000000, got '0'"},
      {"orbit:1000001", "expected an integer from 1 to 1000000"},
      {"orbit:2.5", "got '2.5'"},
      {"orbit:4:x", "DEGREES: expected a finite number, got 'x'"},
      {"orbit:4:nan", "DEGREES: expected a finite number, got 'nan'"},
      {"orbit:4:1e999", "got '1e999'"},
      {"orbit:4:90:1", "expected orbit:N or orbit:N:DEGREES"},
      {"", "'' is none of them"},
      {"iso_value:1:2", "expected orbit:N[:DEGREES], KEY:A:B:N"},
      {"iso_value:1::3", "B (the last frame's value): expected a finite number, got ''"},
      {"iso_value:inf:2:3", "A (the first frame's value): expected a finite number"},
      {"nokey:1:2:3", "'nokey' is not a render setting"},
      {"mode:1:2:3", "render.mode is not a number"},
      {"step:0:1:3", "--frames 'step:0:1:3', frame 0: render.step"},
      {"step:1:-1:3", "frame 2: render.step"},
      {"early_termination:0.5:2:2", "frame 1: render.early_termination"},
      {"time:2", "'time' takes no arguments"},
  };
  for (const auto& c : cases) {
    const std::string spec = c.first, message = c.second;
    INFO(spec);
    const std::string e = error_of(spec, scene);
    CHECK_MESSAGE(e.find(message) != std::string::npos, e);
    CHECK(e.rfind(std::string("--frames '") + spec + "'", 0) == 0);
  }
  CHECK(error_of("shift:0:1:2", labels).find("a label map's colours are per label") != std::string::npos);
  CHECK(error_of("time", scene).empty());  // one step: one frame
  CHECK(FrameBatch("time", scene).count() == 1);
  FrameBatch batch("orbit:3", scene);
  Scene frame = scene;
  CHECK_THROWS_WITH_AS(batch.apply(frame, 3), doctest::Contains("the batch has frames 0 to 2"), InputError);
}

TEST_CASE("shards are disjoint, cover the batch and take every N-th frame") {
  for (int count : {1, 5, 12}) {
    for (int n : {1, 2, 3, 7}) {
      std::set<int> seen;
      std::size_t total = 0;
      for (int k = 0; k < n; ++k) {
        const std::vector<int> frames = shard_frames(count, parse_shard(std::to_string(k) + "/" + std::to_string(n)));
        for (std::size_t j = 0; j < frames.size(); ++j) CHECK(frames[j] == k + int(j) * n);
        total += frames.size();
        seen.insert(frames.begin(), frames.end());
      }
      CHECK(total == std::size_t(count));
      CHECK(seen.size() == std::size_t(count));
    }
  }
  const std::pair<const char*, const char*> bad[] = {
      {"2/2", "K must be below N = 2"}, {"0/0", "the shard count N"}, {"1", "expected K/N"}, {"a/2", "the shard K"},
      {"-1/2", "the shard K"},        {"1/2/3", "expected K/N"},    {"/2", "the shard K"},  {"1/", "the shard count N"}};
  for (const auto& c : bad) {
    const std::string text = c.first, message = c.second;
    INFO(text);
    CHECK_THROWS_WITH_AS(parse_shard(text), doctest::Contains(message.c_str()), InputError);
  }
}

TEST_CASE("volcast render --frames: shards write the serial run's frames bit for bit, bad input writes nothing") {
  test::TempDir dir;
  for (const char* backend : {"scalar", "auto"}) {
    INFO(backend);
    const std::string common = "render --backend " + std::string(backend) + " --size 24x16 -q --frames orbit:5:250 ";
    test::Run serial = test::run_cli(common + "-o '" + dir.file(std::string("s-") + backend + ".exr") + "'");
    REQUIRE_MESSAGE(serial.exit_code == 0, serial.output);
    for (int k = 0; k < 2; ++k) {
      test::Run shard = test::run_cli(common + "--shard " + std::to_string(k) + "/2 -o '" +
                                      dir.file(std::string("p-") + backend + ".exr") + "'");
      REQUIRE_MESSAGE(shard.exit_code == 0, shard.output);
    }
    for (int i = 0; i < 5; ++i) {
      const std::string n = "_000" + std::to_string(i) + ".exr";
      const Image s = read_exr(dir.file(std::string("s-") + backend + n)), p = read_exr(dir.file(std::string("p-") + backend + n));
      CHECK(s.rgba() == p.rgba());
      CHECK(s.depth() == p.depth());
      CHECK(s.metadata.strings.at("frame") == std::to_string(i) + " of 5 (orbit:5:250: orbit " + std::to_string(50 * i) + " degrees)");
      if (i > 0) CHECK(s.rgba() != read_exr(dir.file(std::string("s-") + backend + "_0000.exr")).rgba());
    }
  }
  // Bad input: exit 1, the flag named, nothing written
  const std::pair<std::string, std::string> bad[] = {
      {"--frames orbit:0", "--frames 'orbit:0'"},
      {"--frames step:1:0:3", "--frames 'step:1:0:3', frame 2: render.step"},
      {"--frames orbit:2 --shard 2/2", "--shard '2/2'"},
      {"--shard 0/2", "--shard '0/2' splits a batch of frames: give --frames"},
      {"--frames orbit:2 --time 0", "give one of them"},
  };
  for (const auto& c : bad) {
    const std::string args = c.first, message = c.second;
    INFO(args);
    test::Run r = test::run_cli("render --backend scalar --size 8x8 -q " + args + " -o '" + dir.file("bad.exr") + "'");
    CHECK(r.exit_code == 1);
    CHECK_MESSAGE(r.output.find(message) != std::string::npos, r.output);
    CHECK_FALSE(test::file_exists(dir.file("bad.exr")));
    CHECK_FALSE(test::file_exists(dir.file("bad_0000.exr")));
  }
  test::Run device = test::run_cli("render --backend scalar --size 8x8 -q --frames orbit:2 -o /dev/null");
  CHECK(device.exit_code == 1);
  CHECK(device.output.find("--frames: -o '/dev/null' is not a regular file") != std::string::npos);
  // A shard with no frames of its own writes nothing and says so
  test::Run empty = test::run_cli("render --backend scalar --size 8x8 --frames orbit:2 --shard 2/3 -o '" + dir.file("e.exr") + "'");
  CHECK(empty.exit_code == 0);
  CHECK(empty.output.find("shard 2/3 of a batch of 2 frames has no frames to render") != std::string::npos);
  CHECK_FALSE(test::file_exists(dir.file("e_0000.exr")));
}

}  // TEST_SUITE
