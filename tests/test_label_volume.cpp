// Transfer functions by label (docs/model.md section 5(g)): a label volume over the intensity
// volume picks each sample's transfer function by its nearest label voxel. Closed forms on two
// labels over a constant field, on every backend; the fallback of labels not listed; and every
// bad label volume or by_label entry an error naming its key.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "support/backends.h"
#include "support/scenes.h"
#include "support/temp_dir.h"
#include "volcast/error.h"
#include "volcast/scene.h"

using namespace volcast;

TEST_SUITE("label volume") {

namespace {

// 17^3 labels: `low` for x <= 7, `high` for x >= 8 (the boundary on the midplane x = 7.5)
std::string halves(const test::TempDir& dir, const std::string& name, std::uint8_t low, std::uint8_t high) {
  std::string bytes(17 * 17 * 17, char(0));
  for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = char(i % 17 <= 7 ? low : high);
  return dir.write(name, bytes);
}

// A constant field of 100 over the labels, seen along -x through (8, 8, 8) with steps of 0.5, so
// segment ends fall on the boundary: a chord of 8.5 in the x >= 8 half first, then 7.5
std::string scene_text(const std::string& labels_file, const std::string& by_label, const std::string& render = "") {
  return R"({"volume": {"generator": "constant", "dims": [17, 17, 17], "dtype": "uint8", "value": 100},
    "label_volume": {"file": ")" + labels_file + R"(", "dims": [17, 17, 17], "dtype": "uint8"},
    "transfer": {"by_label": )" + by_label + R"(},
    "camera": {"eye": [40, 8, 8], "center": [8, 8, 8], "up": [0, 0, 1], "projection": "orthographic",
               "view_height": 0.01, "width": 1, "height": 1},
    "render": {"step": 0.5, "early_termination": 1.0)" + render + "}}";
}

const char* kRed = R"({"points": [[0, 1, 0, 0, 0.1], [255, 1, 0, 0, 0.1]]})";
const char* kBlue = R"({"points": [[0, 0, 0, 1, 0.05]]})";
// Opacity by value: 0.002 v, so 0.2 at the field's 100
const char* kRamp = R"({"points": [[0, 0, 1, 0, 0], [255, 0, 1, 0, 0.51]]})";

std::string error_of(const std::string& text, const std::string& dir) { return test::scene_error(text, dir); }

double tol(const test::Backend& b) { return b.is_float() ? 2e-5 : 3e-7; }

}  // namespace

TEST_CASE("each sample takes its label's function: two labels along a chord, 1 - (1 - a_1)^7.5 (1 - a_2)^8.5") {
  test::TempDir dir;
  halves(dir, "l.raw", 1, 2);
  const Scene s = parse_scene(scene_text("l.raw", std::string(R"({"1": )") + kRed + R"(, "2": )" + kBlue + "}"), "s.json",
                              dir.path());
  REQUIRE(s.by_label);
  CHECK(s.by_label->functions.size() == 2);
  CHECK(std::count(s.inputs.begin(), s.inputs.end(), dir.file("l.raw")) == 1);
  // Front to back: 8.5 of blue (label 2, x >= 8), then 7.5 of red
  const double T2 = std::pow(0.95, 8.5), T1 = std::pow(0.9, 7.5);
  for (const test::Backend& b : test::backends()) {
    INFO("backend ", b.name);
    const Image img = b.render(s).image;
    CHECK(img.pixel(0, 0)[3] == doctest::Approx(1 - T1 * T2).epsilon(tol(b)));
    CHECK(img.pixel(0, 0)[2] == doctest::Approx(1 - T2).epsilon(tol(b)));
    CHECK(img.pixel(0, 0)[0] == doctest::Approx(T2 * (1 - T1)).epsilon(tol(b)));
  }
  // The value still classifies: label 1 by a ramp, a(100) = 0.2
  const Scene ramp = parse_scene(scene_text("l.raw", std::string(R"({"1": )") + kRamp + "}"), "s.json", dir.path());
  for (const test::Backend& b : test::backends()) {
    INFO("backend ", b.name);
    CHECK(b.render(ramp).image.pixel(0, 0)[3] == doctest::Approx(1 - std::pow(1 - 100 * 0.51 / 255, 7.5)).epsilon(tol(b)));
  }
}

TEST_CASE("a label not listed takes label 0's function, or none; shading and shadow rays classify by label") {
  test::TempDir dir;
  halves(dir, "l.raw", 1, 7);  // 7 is not listed
  const Scene without_zero = parse_scene(scene_text("l.raw", std::string(R"({"1": )") + kRed + "}"), "s.json", dir.path());
  const Scene with_zero =
      parse_scene(scene_text("l.raw", std::string(R"({"1": )") + kRed + R"(, "0": )" + kBlue + "}"), "s.json", dir.path());
  for (const test::Backend& b : test::backends()) {
    INFO("backend ", b.name);
    CHECK(b.render(without_zero).image.pixel(0, 0)[3] == doctest::Approx(1 - std::pow(0.9, 7.5)).epsilon(tol(b)));
    CHECK(b.render(with_zero).image.pixel(0, 0)[3] ==
          doctest::Approx(1 - std::pow(0.9, 7.5) * std::pow(0.95, 8.5)).epsilon(tol(b)));
  }
  // Shaded over a constant field the gradient is 0, so shading leaves the colour (model 7);
  // with shadows towards a light across the labels the image is the oracle's on every backend
  Scene lit = with_zero;
  lit.lights = {Light{}};
  lit.lights[0].type = Light::Type::directional;
  lit.lights[0].direction = {-1, 0.3, 0.2};
  lit.render.shadows = true;
  lit.camera.width = lit.camera.height = 9;
  lit.camera.view_height = 18;
  const Image oracle = test::backends()[0].render(lit).image;
  for (const test::Backend& b : test::backends()) {
    INFO("backend ", b.name);
    const Image img = b.render(lit).image;
    CHECK(diff_images(img, oracle).max_abs <= 1e-6);  // (6e-8 measured on PoCL, both drivers)
  }
}

TEST_CASE("bad label volumes and by_label entries are errors naming the key") {
  test::TempDir dir;
  halves(dir, "l.raw", 1, 2);
  dir.write("short.raw", std::string(17 * 17 * 16, '\1'));
  dir.write("f.raw", std::string(17 * 17 * 17 * 4, '\0'));
  const std::string red = kRed;
  struct Case {
    std::string text;
    std::string expected;
  };
  const std::string volume = R"("volume": {"generator": "constant", "dims": [17, 17, 17], "dtype": "uint8", "value": 100})";
  const std::string labels = R"("label_volume": {"file": "l.raw", "dims": [17, 17, 17], "dtype": "uint8"})";
  const Case cases[] = {
      {"{" + volume + ", " + labels + "}", "s.json: label_volume: needs transfer.by_label"},
      {"{" + volume + R"(, "transfer": {"by_label": {"1": )" + red + "}}}", "s.json: transfer.by_label: needs a label_volume"},
      {"{" + volume + ", " + labels + R"(, "transfer": {"by_label": {}}})", "s.json: transfer.by_label: expected an object mapping labels"},
      {"{" + volume + ", " + labels + R"(, "transfer": {"by_label": [1]}})", "s.json: transfer.by_label: expected an object mapping labels"},
      {"{" + volume + ", " + labels + R"(, "transfer": {"by_label": {"one": )" + red + "}}}",
       "s.json: transfer.by_label.one: label keys must be integers"},
      {"{" + volume + ", " + labels + R"(, "transfer": {"by_label": {"300": )" + red + "}}}",
       "s.json: transfer.by_label.300: label 300 is outside the range of uint8 [0, 255]"},
      {"{" + volume + ", " + labels + R"(, "transfer": {"by_label": {"1": {"labels": {"300": [1, 1, 1, 1]}}}}})",
       "s.json: transfer.by_label.1.labels.300: label 300 is outside the range of uint8 [0, 255]"},
      {"{" + volume + ", " + labels + R"(, "transfer": {"by_label": {"1": {"points": [[0, 1, 1, 1, 1]], "opacity_unit_distance": 2}}}})",
       "s.json: transfer.by_label.1.opacity_unit_distance: is set once for every label"},
      {"{" + volume + ", " + labels + R"(, "transfer": {"by_label": {"1": {"points": [[0, 1, 1, 1, 2]]}}}})",
       "s.json: transfer.by_label.1.points[0]"},
      {"{" + volume + ", " + labels + R"(, "transfer": {"by_label": {"1": )" + red + R"(}, "points": [[0, 0, 0, 0, 0]]}})",
       "s.json: transfer.points: unknown key 'points'"},
      {"{" + volume + R"(, "label_volume": {"file": "short.raw", "dims": [17, 17, 16], "dtype": "uint8"}, "transfer": {"by_label": {"1": )" +
           red + "}}}",
       "s.json: label_volume: has dims 17 x 17 x 16, the volume 17 x 17 x 17; the labels lie on the volume's grid"},
      {"{" + volume + R"(, "label_volume": {"file": "l.raw", "dims": [17, 17, 17], "dtype": "uint8", "spacing": [1, 1, 2]}, "transfer": {"by_label": {"1": )" +
           red + "}}}",
       "s.json: label_volume: has spacing (1, 1, 2), the volume (1, 1, 1)"},
      {"{" + volume + R"(, "label_volume": {"file": "f.raw", "dims": [17, 17, 17], "dtype": "float32"}, "transfer": {"by_label": {"1": )" +
           red + "}}}",
       "s.json: label_volume: expected integer labels (uint8, uint16, int16), got float32 voxels"},
      {"{" + volume + R"(, "label_volume": {"file": "missing.raw", "dims": [17, 17, 17], "dtype": "uint8"}, "transfer": {"by_label": {"1": )" +
           red + "}}}",
       "s.json: label_volume.file"},
  };
  std::string many;
  for (int l = 0; l < 256; ++l) many += (l ? ", \"" : "\"") + std::to_string(l) + "\": " + red;
  const std::string too_many = "{" + volume + ", " + labels + R"(, "transfer": {"by_label": {)" + many + "}}}";
  CHECK(error_of(too_many, dir.path()).find("s.json: transfer.by_label: has 256 labels; at most 255 are supported") !=
        std::string::npos);
  for (const Case& c : cases) {
    INFO(c.text);
    const std::string e = error_of(c.text, dir.path());
    CHECK_MESSAGE(e.find(c.expected) != std::string::npos, e);
  }
  // What a renderer refuses: other classifications (the other modes it takes:
  // test_label_modes.cpp)
  Scene s = parse_scene(scene_text("l.raw", std::string(R"({"1": )") + kRed + "}"), "s.json", dir.path());
  for (const test::Backend& b : test::backends()) {
    INFO("backend ", b.name);
    Scene pre = s;
    pre.render.classification = Classification::pre;
    CHECK_THROWS_WITH_AS(b.render(pre), doctest::Contains("render.classification: pre with by label is not supported yet"),
                         InputError);
    // A host that swapped the volume for one on another grid
    Scene other = s;
    other.volume = std::make_shared<const Volume>(Volume::copy(DataType::uint8, Grid{{17, 17, 9}, {1, 1, 1}, {0, 0, 0}},
                                                               std::vector<std::uint8_t>(17 * 17 * 9, 1).data()));
    CHECK_THROWS_WITH_AS(b.render(other), doctest::Contains("label_volume: its grid"), InputError);
  }
}

}  // TEST_SUITE
