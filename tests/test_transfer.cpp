// Transfer functions and the stable opacity correction (docs/model.md section 5).
#include <doctest/doctest.h>

#include <cmath>

#include "reference/reference.h"
#include "volcast/error.h"
#include "volcast/scene.h"
#include "volcast/transfer_function.h"

using namespace volcast;

TEST_SUITE("transfer") {

TEST_CASE("control points interpolate every channel linearly and clamp outside") {
  const TransferFunction tf = TransferFunction::from_points(
      {{10, {0, 0, 0, 0}}, {20, {1, 2, 4, 0.5}}, {40, {1, 0, 0, 1}}});
  const reference::PointsClassifier<double> ref(tf);
  // x = 15 is halfway between the first two points
  const Rgba m = tf.lookup(15);
  CHECK(m.r == doctest::Approx(0.5));
  CHECK(m.g == doctest::Approx(1.0));
  CHECK(m.b == doctest::Approx(2.0));
  CHECK(m.a == doctest::Approx(0.25));
  // x = 25 is a quarter of the way from 20 to 40
  const auto s = ref(25);
  CHECK(s.color.x == doctest::Approx(1.0));
  CHECK(s.color.y == doctest::Approx(1.5));
  CHECK(s.color.z == doctest::Approx(3.0));
  CHECK(s.opacity == doctest::Approx(0.625));
  // Clamped below the first and above the last point
  CHECK(ref(-100).opacity == 0.0);
  CHECK(ref(1e9).opacity == 1.0);
  CHECK(tf.lookup(1e9).r == 1.0);
}

TEST_CASE("two points at one value make a step, the later point winning at and above it") {
  const TransferFunction tf =
      TransferFunction::from_points({{0, {0, 0, 0, 0}}, {5, {0, 0, 0, 0}}, {5, {1, 1, 1, 1}}, {10, {1, 1, 1, 1}}});
  const reference::PointsClassifier<double> ref(tf);
  CHECK(ref(4.999).opacity == 0.0);
  CHECK(ref(5.0).opacity == 1.0);
  CHECK(tf.lookup(5.0).a == 1.0);
  CHECK(tf.lookup(4.999).a == 0.0);
}

TEST_CASE("a label map looks up exact labels; unlisted labels are transparent") {
  const TransferFunction tf = TransferFunction::from_labels({{1, {1, 1, 1, 0.1}}, {3, {1, 1, 0, 0.5}}});
  const reference::LabelClassifier<float> ref(tf, DataType::uint8);
  CHECK(ref(1).opacity == doctest::Approx(0.1f));
  CHECK(ref(2).opacity == 0.0f);
  CHECK(ref(3).color.y == 1.0f);
  CHECK(ref(255).opacity == 0.0f);
  const reference::LabelClassifier<double> neg(TransferFunction::from_labels({{-32768, {1, 0, 0, 1}}}), DataType::int16);
  CHECK(neg(-32768).opacity == 1.0);
  CHECK(neg(32767).opacity == 0.0);
}

TEST_CASE("segment opacity is 1 - (1 - a)^(d / unit), stable at the extremes") {
  using reference::segment_alpha;
  // a slab of exactly the unit distance has opacity a
  CHECK(segment_alpha(0.3, 2.0, 2.0) == doctest::Approx(0.3));
  // two units: 1 - 0.7^2 = 0.51
  CHECK(segment_alpha(0.3, 4.0, 2.0) == doctest::Approx(0.51));
  // a = 1 is opaque at any length, with no NaN, in float and double
  CHECK(segment_alpha(1.0, 1e-9, 1.0) == 1.0);
  CHECK(segment_alpha(1.0f, 1e-9f, 1.0f) == 1.0f);
  CHECK(segment_alpha(0.0, 5.0, 1.0) == 0.0);
  // tiny a and tiny d keep full relative precision: alpha ~ a d for a d << 1
  const double tiny = segment_alpha(1e-12, 1e-6, 1.0);
  CHECK(tiny == doctest::Approx(1e-18).epsilon(1e-9));
  const float tiny_f = segment_alpha(1e-7f, 1e-3f, 1.0f);
  CHECK(tiny_f == doctest::Approx(1e-10).epsilon(1e-5));
  // Composition law: two half segments compose to one full segment
  const double a = 0.8, h = segment_alpha(a, 0.5, 1.0);
  CHECK(1 - (1 - h) * (1 - h) == doctest::Approx(a).epsilon(1e-14));
}

TEST_CASE("transfer function input errors name the entry") {
  auto message = [](auto&& make) {
    try {
      make();
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CHECK(message([] { TransferFunction::from_points({}); }).find("at least one") != std::string::npos);
  CHECK(message([] { TransferFunction::from_points({{1, {0, 0, 0, 0}}, {0, {0, 0, 0, 0}}}); })
            .find("points[1]: values must be non-decreasing") != std::string::npos);
  CHECK(message([] { TransferFunction::from_points({{0, {0, 0, 0, 1.5}}}); }).find("points[0]: opacity") !=
        std::string::npos);
  CHECK(message([] { TransferFunction::from_points({{0, {-1, 0, 0, 0}}}); }).find("points[0]: colour") !=
        std::string::npos);
  CHECK(message([] { TransferFunction::from_points({{0, {0, 0, 0, 0}}}, 0.0); }).find("opacity_unit_distance") !=
        std::string::npos);
  CHECK(message([] { TransferFunction::from_labels({{4, {0, 0, 0, NAN}}}); }).find("labels.\"4\"") !=
        std::string::npos);
}

namespace {

double srgb_decoded(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }

// A scene around a generated constant volume of `type` holding `lo`
Scene preset_scene(const std::string& transfer, const std::string& type = "float32", double lo = 10) {
  return parse_scene(R"({"volume": {"generator": "constant", "dims": [4, 4, 4], "dtype": ")" + type +
                         R"(", "value": )" + std::to_string(lo) + R"(}, "transfer": )" + transfer + "}",
                     "s.json", "");
}

}  // namespace

TEST_CASE("a preset at its own window is its points; window and level move and scale them exactly") {
  const TransferPreset& bone = find_preset("ct-bone");
  CHECK(bone.hounsfield);
  CHECK(bone.points[2].value == 641.385);
  CHECK(bone.window == doctest::Approx(641.385 + 16.4458));
  CHECK(bone.points[2].rgba.g == doctest::Approx(srgb_decoded(0.815686)).epsilon(1e-12));  // sRGB decoded
  CHECK(bone.points[2].rgba.a == 0.715686);                                                 // opacity as given
  Scene s = preset_scene(R"({"preset": "ct-bone"})", "int16", 0);
  REQUIRE(s.transfer.points().size() == bone.points.size());
  for (std::size_t i = 0; i < bone.points.size(); ++i)
    CHECK(s.transfer.points()[i].value == doctest::Approx(bone.points[i].value).epsilon(1e-12));
  // Twice the window, the level 100 HU up: x' = L0 + 100 + 2 (x - L0)
  s = preset_scene(R"({"preset": "ct-bone", "window": )" + std::to_string(2 * bone.window) + R"(, "level": )" +
                       std::to_string(bone.level + 100) + "}",
                   "int16", 0);
  for (std::size_t i = 0; i < bone.points.size(); ++i) {
    const double x = bone.level + 100 + 2 * (bone.points[i].value - bone.level);
    CHECK(s.transfer.points()[i].value == doctest::Approx(x).epsilon(1e-6));
    // The colour and opacity at the moved point are the preset's at the original one
    CHECK(s.transfer.lookup(x).a == doctest::Approx(bone.points[i].rgba.a).epsilon(1e-9));
  }
  // range [lo, hi] is level (lo + hi) / 2 and window hi - lo
  s = preset_scene(R"({"preset": "ct-lung", "range": [-800, -200]})", "int16", 0);
  const TransferPreset& lung = find_preset("ct-lung");
  CHECK(s.transfer.points()[1].value == doctest::Approx(-500 + (-600 - lung.level) * 600 / lung.window).epsilon(1e-9));
}

TEST_CASE("presets over the value range span the volume's range unless given one") {
  const TransferPreset& viridis = find_preset("viridis");
  CHECK_FALSE(viridis.hounsfield);
  CHECK(viridis.points.size() == 9);
  CHECK(viridis.points[8].rgba.r == doctest::Approx(srgb_decoded(0.9932)).epsilon(1e-12));
  Scene s = parse_scene(R"({"volume": {"generator": "sphere", "dims": [16, 16, 16], "dtype": "uint8", "value": 200},
                           "transfer": {"preset": "viridis"}})",
                        "s.json", "");
  const auto [lo, hi] = s.volume->range();
  REQUIRE(hi > lo);
  CHECK(s.transfer.points().front().value == doctest::Approx(lo));
  CHECK(s.transfer.points().back().value == doctest::Approx(hi));
  s = parse_scene(R"({"volume": {"generator": "sphere", "dims": [16, 16, 16], "dtype": "uint8", "value": 200},
                      "transfer": {"preset": "mri-default", "range": [50, 150], "opacity_unit_distance": 2}})",
                  "s.json", "");
  CHECK(s.transfer.points().front().value == doctest::Approx(50));
  CHECK(s.transfer.points().back().value == doctest::Approx(150));
  CHECK(s.transfer.opacity_unit_distance() == 2);
}

TEST_CASE("bad presets, windows and ranges are refused with the key path") {
  auto refuse = [](const std::string& transfer, const std::string& part) {
    INFO(transfer);
    CHECK_THROWS_WITH_AS(preset_scene(transfer), doctest::Contains(part.c_str()), InputError);
  };
  refuse(R"({"preset": "ct-bones"})", "transfer.preset: unknown preset 'ct-bones', expected one of: ct-bone, ct-skin");
  refuse(R"({"preset": 3})", "transfer.preset");
  refuse(R"({"preset": "ct-bone", "window": 0})", "transfer.window: expected a number > 0, got 0");
  refuse(R"({"preset": "ct-bone", "window": -5, "level": 40})", "transfer.window: expected a number > 0");
  refuse(R"({"preset": "ct-bone", "range": [300, 300]})", "transfer.range: expected [lo, hi] with lo < hi");
  refuse(R"({"preset": "ct-bone", "range": [1, 2, 3]})", "transfer.range");
  refuse(R"({"preset": "ct-bone", "range": [0, 400], "level": 40})", "give either 'range' or 'window' and 'level', not both");
  refuse(R"({"points": [[0, 1, 1, 1, 0]], "window": 400})", "transfer.window: moves and scales a preset; it needs 'preset'");
  refuse(R"({"points": [[0, 1, 1, 1, 0]], "preset": "ct-bone"})", "expected exactly one of 'points', 'labels', 'preset' or 'boxes'");
  // Overflows named no file or key ("points[0]: value must be finite", "window must be a
  // finite number > 0 ..."): the file, the key that moved the preset, the values, what was expected
  refuse(R"({"preset": "ct-bone", "window": 1e308})",
         "s.json: transfer.window: window 1e+308 and level 312.4696 move the ct-bone preset's point 0 (-3024) to -inf: "
         "expected a window and level whose points stay finite");
  refuse(R"({"preset": "ct-bone", "window": 1e308, "level": -1.7e308})", "s.json: transfer.window: window 1e+308 and level -1.7e+308 move");
  refuse(R"({"preset": "ct-lung", "level": 1.7e308, "window": 1e307})", "s.json: transfer.window: window 1e+307 and level 1.7e+308");
  refuse(R"({"preset": "mri-default", "range": [-1e308, 1e308]})",
         "s.json: transfer.range: window inf and level 0: expected a finite window > 0 and a finite level");
}

TEST_CASE("without a transfer function, Hounsfield-like values get ct-bone and others the ramp; the note says which") {
  std::string note;
  const TransferFunction ct = default_transfer(-1000, 1200, true, &note);
  CHECK(note.find("ct-bone") != std::string::npos);
  CHECK(ct.points().size() == find_preset("ct-bone").points.size());
  const TransferFunction ramp = default_transfer(-1000, 1200, false, &note);  // unsigned: not CT
  CHECK(note.find("opacity ramp") != std::string::npos);
  CHECK(ramp.points().size() == 2);
  CHECK(default_transfer(0, 1200, true, &note).points().size() == 2);  // no air
  CHECK(default_transfer(-1000, 200, true, &note).points().size() == 2);  // no bone
  CHECK(default_transfer(-3e38, 3e38, true, &note).points().size() == 2);  // not Hounsfield units
  CHECK(default_transfer(-3024, 3071, true, &note).points().size() == 4);  // outside the field of view
  // A scene file of a float volume (0 to 1) names its choice in notes
  const Scene scan = parse_scene(R"({"volume": {"generator": "linear", "dims": [8, 8, 8], "dtype": "float32"}})", "s.json", "");
  REQUIRE(scan.notes.size() == 3);  // (and the default camera's and light's)
  CHECK(scan.notes[0].rfind("transfer: a white opacity ramp over 0 to 1 (the 2nd to 99.8th percentile", 0) == 0);
  CHECK(scan.notes[1].rfind("camera: ", 0) == 0);
  CHECK(scan.notes[2].rfind("lights: a headlight", 0) == 0);
}

}  // TEST_SUITE
