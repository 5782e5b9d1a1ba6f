// Several volumes, each with its own kind of transfer function (docs/model.md section 14): a
// label map (model 5(b)) and 2D boxes (5(f)) mix by extinction with the other volumes as
// control points do, exactly for two homogeneous boxes; a label-map volume or a 2D-box volume
// beside a transparent one gives its image alone, whatever the filter, the shading and the
// gradients, on every backend within check's limits; what stays refused names its entry. The
// first volume may be a time series (its step t beside static volumes renders as the scene
// built from step t) or have functions by label (beside a transparent volume, as the by-label
// scene alone, in every mode); a series or labels in a later entry name it.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "check/cases.h"
#include "check/tolerances.h"
#include "support/backends.h"
#include "support/scenes.h"
#include "support/temp_dir.h"
#include "volcast/check.h"
#include "volcast/error.h"
#include "volcast/scene.h"

using namespace volcast;

TEST_SUITE("volumes kinds") {

namespace {

// A volume of `type` on n^3 voxels one apart at `origin`, voxel (i, j, k) = f(i, j, k)
template <class F>
std::shared_ptr<const Volume> volume_of(DataType type, std::uint64_t n, const Vec3d& origin, F f) {
  Grid g;
  g.dims = {n, n, n};
  g.origin = origin;
  std::vector<float> values(g.voxel_count());
  for (std::uint64_t k = 0; k < n; ++k)
    for (std::uint64_t j = 0; j < n; ++j)
      for (std::uint64_t i = 0; i < n; ++i) values[i + n * (j + n * k)] = float(f(double(i), double(j), double(k)));
  if (type == DataType::float32) return std::make_shared<const Volume>(Volume::copy(type, g, values.data()));
  std::vector<std::uint8_t> bytes(values.begin(), values.end());
  return std::make_shared<const Volume>(Volume::copy(type, g, bytes.data()));
}

// A transparent float volume of 0 whose box [-4, 16]^3 holds the others' (its faces cut no
// chord inside them, so their samples fall where they fall alone)
void add_transparent(Scene& s) {
  Grid g;
  g.dims = {5, 5, 5};
  g.origin = {-4, -4, -4};
  g.spacing = {5, 5, 5};
  const std::vector<float> zeros(g.voxel_count(), 0.0f);
  add_volume(s, std::make_shared<const Volume>(Volume::copy(DataType::float32, g, zeros.data())),
             TransferFunction::from_points({{0, {1, 1, 1, 0}}}));
}

// A scene of `volume` and `tf` seen in perspective, lit by a point and a directional light
Scene lit_scene(std::shared_ptr<const Volume> volume, TransferFunction tf) {
  Scene s;
  s.volume = std::move(volume);
  s.transfer = std::move(tf);
  s.camera.eye = {30, -20, 25};
  s.camera.center = {6, 5.5, 5};
  s.camera.up = {0, 0, 1};
  s.camera.width = 24;
  s.camera.height = 20;
  s.render.step = 0.6;
  Light point;
  point.type = Light::Type::point;
  point.position = {40, 30, 35};
  point.intensity = {900, 900, 900};
  Light sun;
  sun.type = Light::Type::directional;
  sun.direction = normalize(Vec3d(-1, -0.5, -0.7));
  s.lights = {point, sun};
  return s;
}

// The largest error the portability suite measured on a case of `kind` (the loosest limit
// `volcast check` gives such a case), as the pairwise test takes it
check::Measured loosest(check::Kind kind) {
  check::Measured m{0, 0};
  for (const check::Case& c : check::portability_cases())
    if (c.kind == kind) m = {std::max(m.max_abs, c.measured.max_abs), std::max(m.rmse, c.measured.rmse)};
  return m;
}

// `actual` against the double oracle's `expected` within check's limits of `kind`; the double
// oracle itself to 1e-6
void check_within_limits(const Image& expected, const Image& actual, const Scene& s, check::Kind kind, const test::Backend& b) {
  if (!b.is_float()) {
    double worst = 0;
    for (std::size_t i = 0; i < expected.rgba().size(); ++i)
      worst = std::max(worst, double(std::abs(expected.rgba()[i] - actual.rgba()[i])));
    CHECK(worst < 1e-6);
    return;
  }
  const std::size_t pixels = std::size_t(s.camera.width) * std::size_t(s.camera.height);
  const check::Tolerance t = check::limits(kind, loosest(kind), pixels, false);
  CaseResult r;
  r.max_abs_limit = t.max_abs, r.rmse_limit = t.rmse, r.outlier_limit = t.outliers, r.outlier_cap = t.outlier_max_abs;
  check::compare_colour(expected, actual, t, r);
  INFO(describe(r));
  CHECK(r.max_abs <= r.max_abs_limit);
  CHECK(r.rmse <= r.rmse_limit);
  CHECK(r.outliers <= r.outlier_limit);
  CHECK(r.outlier_max_abs <= r.outlier_cap);
}

// A uint8 label volume on 12^3: 0 outside a ball, labels 1 to 3 in its parts
std::shared_ptr<const Volume> label_ball() {
  return volume_of(DataType::uint8, 12, {0, 0, 0}, [](double x, double y, double z) {
    const double r2 = (x - 5.3) * (x - 5.3) + (y - 5.6) * (y - 5.6) + (z - 5.2) * (z - 5.2);
    return r2 > 22 ? 0.0 : 1.0 + (x > 5 ? 1 : 0) + (y > 6 ? 1 : 0);
  });
}

TransferFunction ball_labels() {
  return TransferFunction::from_labels(
      {{1, {1, 0.2, 0.1, 0.3}}, {2, {0.1, 0.8, 0.2, 0.5}}, {3, {0.2, 0.3, 1, 0.8}}}, 3);
}

// A smooth float blob over a ramp on 14^3, its gradient magnitude from 0 to about 0.2
std::shared_ptr<const Volume> blob() {
  return volume_of(DataType::float32, 14, {0, 0, 0}, [](double x, double y, double z) {
    const double r2 = (x - 6.2) * (x - 6.2) + (y - 6.6) * (y - 6.6) + (z - 6.1) * (z - 6.1);
    return std::exp(-r2 / 20) + 0.02 * x;
  });
}

TransferFunction blob_boxes() {
  return TransferFunction::from_boxes(
      {{0.1, 0.55, 0, 1e300, {0.3, 0.5, 1, 0.2}}, {0.3, 1.5, 0.06, 1e300, {1, 0.8, 0.3, 0.6}}}, 3);
}

}  // namespace

TEST_CASE("a label map and 2D boxes mix by extinction as control points do: two overlapping boxes, exactly for any step") {
  // A: [0, 8]^3 uint8 of label 1, red, a = 0.1 per unit 1; B: [4, 12] x [0, 8]^2 float 1, the box
  // [0.5, 1.5] x [0, inf] blue, a = 0.2 per unit 2 (its constant field has m = 0, so a box from
  // m 0.5 adds nothing); along -x through y = z = 4 as the two control-point boxes of
  // test_volumes.cpp: T = 0.8^(4/2) exp(-(w_a + w_b) 4) 0.9^4
  const double wa = -std::log(0.9), wb = -std::log(0.8) / 2;
  const double tb = std::pow(0.8, 4.0 / 2), to = std::exp(-(wa + wb) * 4), ta = std::pow(0.9, 4.0);
  const double red = tb * (1 - to) * wa / (wa + wb) + tb * to * (1 - ta);
  const double blue = (1 - tb) + tb * (1 - to) * wb / (wa + wb);
  Scene s;
  s.volume = volume_of(DataType::uint8, 9, {0, 0, 0}, [](double, double, double) { return 1.0; });
  s.transfer = TransferFunction::from_labels({{1, {1, 0, 0, 0.1}}, {2, {0, 1, 0, 0.9}}}, 1);
  add_volume(s, volume_of(DataType::float32, 9, {4, 0, 0}, [](double, double, double) { return 1.0; }),
             TransferFunction::from_boxes({{0.5, 1.5, 0, 1e300, {0, 0, 1, 0.2}}, {0.5, 1.5, 0.5, 1e300, {0, 1, 0, 0.9}}}, 2));
  s.camera = test::looking_down({4, 4, 4}, 40, 0.01, 1, 1);
  s.camera.eye = {40, 4, 4};
  s.camera.up = {0, 0, 1};
  s.render.early_termination = 1;
  for (const double step : {0.7, 1.0, 0.25, 3.0}) {
    s.render.step = step;
    for (const test::Backend& b : test::backends()) {
      INFO("step ", step, ", backend ", b.name);
      const double tol = b.is_float() ? 2e-5 : 3e-7;
      const Image img = b.render(s).image;
      CHECK(img.pixel(0, 0)[3] == doctest::Approx(1 - tb * to * ta).epsilon(tol));
      CHECK(img.pixel(0, 0)[0] == doctest::Approx(red).epsilon(tol));
      CHECK(img.pixel(0, 0)[1] == doctest::Approx(0).epsilon(tol));
      CHECK(img.pixel(0, 0)[2] == doctest::Approx(blue).epsilon(tol));
    }
  }
}

TEST_CASE("a label-map volume beside a transparent one renders as the label map alone, whatever the filter") {
  // Labels sampled nearest on their own grid and shaded by their trilinear field's differences
  // (model 5(b), 7) under every filter; a projection of the nearest labels
  struct Variant {
    const char* name;
    Interpolation filter;
    RenderMode mode;
    bool lit;
  };
  const Variant variants[] = {{"trilinear, unlit", Interpolation::trilinear, RenderMode::composite, false},
                              {"trilinear, lit", Interpolation::trilinear, RenderMode::composite, true},
                              {"catmull-rom, lit", Interpolation::catmull_rom, RenderMode::composite, true},
                              {"bspline, lit", Interpolation::bspline, RenderMode::composite, true},
                              {"nearest, lit", Interpolation::nearest, RenderMode::composite, true},
                              {"catmull-rom, mip", Interpolation::catmull_rom, RenderMode::mip, false}};
  for (const Variant& v : variants) {
    Scene alone = lit_scene(label_ball(), ball_labels());
    alone.render.interpolation = v.filter;
    alone.render.mode = v.mode;
    if (!v.lit) alone.lights.clear();
    Scene both = alone;
    add_transparent(both);
    const Image truth = test::backends()[0].render(alone).image;
    for (const test::Backend& b : test::backends()) {
      INFO(v.name, ", backend ", b.name);
      check_within_limits(truth, b.render(both).image, both, check::Kind::discrete, b);
    }
  }
}

TEST_CASE("a 2D-box volume beside a transparent one renders as it alone, classified by its own gradient") {
  // Its value and its own gradient's magnitude (model 5(f)), on the fly or precomputed as asked
  // in both (one volume's auto would precompute them), with half storage and shadow rays
  struct Variant {
    const char* name;
    Interpolation filter;
    Gradients gradients;
    Storage storage;
    bool shadows;
  };
  const Variant variants[] = {
      {"trilinear, on the fly", Interpolation::trilinear, Gradients::on_the_fly, Storage::native, false},
      {"trilinear, precomputed", Interpolation::trilinear, Gradients::precomputed, Storage::native, false},
      {"catmull-rom, on the fly", Interpolation::catmull_rom, Gradients::on_the_fly, Storage::native, false},
      {"trilinear, half, shadows", Interpolation::trilinear, Gradients::on_the_fly, Storage::half, true}};
  for (const Variant& v : variants) {
    Scene alone = lit_scene(blob(), blob_boxes());
    alone.render.interpolation = v.filter;
    alone.render.gradients = v.gradients;
    alone.render.storage = v.storage;
    alone.render.shadows = v.shadows;
    Scene both = alone;
    add_transparent(both);
    const Image truth = test::backends()[0].render(alone).image;
    // (the boxes show: a control-point reading of the volume would not give this image)
    CHECK(truth.pixel(12, 10)[3] > 0.05f);
    for (const test::Backend& b : test::backends()) {
      INFO(v.name, ", backend ", b.name);
      check_within_limits(truth, b.render(both).image, both, check::Kind::discrete, b);
    }
  }
}

TEST_CASE("what stays refused for a label map or 2D boxes among several volumes names the entry") {
  Scene s = lit_scene(blob(), blob_boxes());
  add_volume(s, label_ball(), ball_labels());
  CHECK_NOTHROW(s.validate());
  Scene half = s;
  half.render.storage = Storage::half;
  CHECK_THROWS_WITH_AS(half.validate(), doctest::Contains("render.storage: half storage with label map cannot be"), InputError);
  Scene mip = s;
  mip.render.mode = RenderMode::mip;
  CHECK_THROWS_WITH_AS(mip.validate(), doctest::Contains("render.mode: mip with 2D boxes cannot be"), InputError);
  Scene image = s;
  image.render.sampler = Sampler::image;
  CHECK_THROWS_WITH_AS(image.validate(), doctest::Contains("volumes[1].transfer: label map with image sampler cannot be"),
                       InputError);
  // A label map needs integer voxels, in every entry: add_volume refuses it, the scene left as
  // it was, and so does every renderer of a scene that holds it
  Scene floats = lit_scene(label_ball(), ball_labels());
  const char* expected = "volumes[1].transfer.labels: a label map needs an integer volume";
  CHECK_THROWS_WITH_AS(add_volume(floats, blob(), ball_labels()), doctest::Contains(expected), InputError);
  CHECK(floats.more_volumes.empty());
  floats.more_volumes.push_back({blob(), ball_labels(), "blob"});
  for (const test::Backend& b : test::backends()) {
    INFO("backend ", b.name);
    CHECK_THROWS_WITH_AS(b.render(floats), doctest::Contains(expected), InputError);
  }
}

TEST_CASE("step t of the first volume's series beside a static volume renders as the scene built from step t directly") {
  // One renderer moving between the steps sends the volumes again (the first's voxels changed)
  // and shows the step; each step's frame is the frame of a scene of that step and the static
  // volume, which stays as it was
  auto step = [](double shift) {
    return volume_of(DataType::uint8, 12, {0, 0, 0}, [shift](double x, double y, double z) {
      const double r2 = (x - 4 - shift) * (x - 4 - shift) + (y - 5.5) * (y - 5.5) + (z - 5) * (z - 5);
      return std::min(255.0, std::round(220 * std::exp(-r2 / 9) + 2 * y));
    });
  };
  const std::shared_ptr<const Volume> step0 = step(0), step1 = step(3.5);
  const TransferFunction points = TransferFunction::from_points({{0, {0, 0, 0, 0}}, {60, {0.2, 0.4, 1, 0.1}}, {255, {1, 0.8, 0.3, 0.7}}}, 2);
  const TransferFunction other = TransferFunction::from_points({{0.3, {0, 0, 0, 0}}, {1, {0.9, 0.3, 0.1, 0.5}}}, 3);
  auto direct = [&](const std::shared_ptr<const Volume>& v) {
    Scene s = lit_scene(v, points);
    add_volume(s, blob(), other);
    return s;
  };
  Scene series = direct(step0);
  set_time_series(series, {step0, step1}, 0);
  const Scene d0 = direct(step0), d1 = direct(step1);
  const Image truth1 = test::backends()[0].render(d1).image;
  auto worst = [](const Image& a, const Image& b) {
    double w = 0;
    for (std::size_t i = 0; i < a.rgba().size(); ++i) w = std::max(w, double(std::abs(a.rgba()[i] - b.rgba()[i])));
    return w;
  };
  CHECK(worst(test::backends()[0].render(d0).image, truth1) > 0.02);  // (the step shows)
  for (const test::Backend& b : test::backends()) {
    INFO("backend ", b.name);
    std::shared_ptr<Renderer> r;
    if (b.device >= 0) {
      OpenClOptions o;
      o.device = std::to_string(b.device);
      o.packets = b.packets;
      r = make_opencl_renderer(o);
    }
    auto render = [&](Scene s) {
      if (r) return r->render(s).image;
      return b.render(std::move(s)).image;
    };
    Scene s = series;
    CHECK(worst(render(s), render(d0)) <= 1e-6);
    set_time(s, 1);
    CHECK(s.more_volumes.size() == 1);
    CHECK(worst(render(s), render(d1)) <= 1e-6);
    check_within_limits(truth1, render(s), s, check::Kind::smooth, b);
  }
}

TEST_CASE("the first volume by label beside a transparent one renders as the by-label scene alone, in every mode") {
  // Its samples by the function of their label (model 5(g)): composite at each sample, a
  // projection's value at its depth's point, a surface at its hit; the other by its own points
  const std::shared_ptr<const Volume> field = volume_of(DataType::uint8, 12, {0, 0, 0}, [](double x, double y, double z) {
    const double r2 = (x - 5.4) * (x - 5.4) + (y - 5.1) * (y - 5.1) + (z - 5.7) * (z - 5.7);
    return std::min(255.0, std::round(200 * std::exp(-r2 / 14) + 3 * x));
  });
  Scene alone = lit_scene(field, TransferFunction::from_points({{0, {0, 0, 0, 0}}}, 2));
  set_label_transfer(alone, label_ball(),
                     {{1, TransferFunction::from_points({{0, {0, 0, 0, 0}}, {255, {1, 0.3, 0.2, 0.6}}}, 2)},
                      {2, TransferFunction::from_points({{40, {0, 0, 0, 0}}, {200, {0.2, 1, 0.4, 0.9}}}, 2)},
                      {3, TransferFunction::from_points({{0, {0.3, 0.3, 1, 0.2}}}, 2)}});
  struct Variant {
    const char* name;
    RenderMode mode;
    bool lit, shadows;
    check::Kind kind;
  };
  const Variant variants[] = {{"composite, unlit", RenderMode::composite, false, false, check::Kind::discrete},
                              {"composite, shadows", RenderMode::composite, true, true, check::Kind::discrete},
                              {"mip", RenderMode::mip, false, false, check::Kind::discrete},
                              {"average", RenderMode::average, false, false, check::Kind::discrete},
                              {"isosurface", RenderMode::isosurface, true, false, check::Kind::surface}};
  for (const Variant& v : variants) {
    Scene one = alone;
    one.render.mode = v.mode;
    one.render.iso_value = 90;
    one.render.shadows = v.shadows;
    if (!v.lit) one.lights.clear();
    Scene both = one;
    add_transparent(both);
    REQUIRE(both.by_label);
    const Image truth = test::backends()[0].render(one).image;
    for (const test::Backend& b : test::backends()) {
      INFO(v.name, ", backend ", b.name);
      check_within_limits(truth, b.render(both).image, both, v.kind, b);
    }
  }
}

TEST_CASE("a series or functions by label after the first entry are errors naming it; the first takes both") {
  test::TempDir dir;
  for (const char* name : {"a.raw", "b.raw"}) dir.write(name, std::string(64, char(name[0] == 'a' ? 10 : 200)));
  dir.write("l.raw", std::string(64, char(1)));
  const std::string series = R"({"files": ["a.raw", "b.raw"], "dims": [4, 4, 4], "dtype": "uint8")";
  const std::string labels = R"("label_volume": {"file": "l.raw", "dims": [4, 4, 4], "dtype": "uint8"})";
  const std::string by_label = R"("transfer": {"by_label": {"1": {"points": [[0, 1, 0, 0, 0.1]]}}})";
  const std::string other = R"({"volume": {"generator": "constant", "dims": [5, 5, 5], "value": 1}})";
  // The first: a series at time 1 with its functions by label, beside a static volume
  const Scene s = parse_scene(R"({"volumes": [{"volume": )" + series + R"(, "time": 1}, )" + labels + ", " + by_label +
                                  "}, " + other + "]}",
                              "s.json", dir.path());
  CHECK(s.time_steps() == 2);
  CHECK(s.time == 1);
  CHECK(s.volume->value(0, 0, 0) == 200);
  REQUIRE(s.by_label);
  CHECK(s.by_label->functions.count(1) == 1);
  CHECK(s.more_volumes.size() == 1);
  CHECK(std::count(s.inputs.begin(), s.inputs.end(), dir.file("a.raw")) == 1);
  CHECK_NOTHROW(s.validate());
  // A later entry
  auto error_of = [&](const std::string& text) { return test::scene_error(text, dir.path()); };
  CHECK(error_of(R"({"volumes": [)" + other + R"(, {"volume": )" + series + "}}]}").find(
            "s.json: volumes[1].volume: is a time series: only the first volume (volumes[0]) may be one") !=
        std::string::npos);
  CHECK(error_of(R"({"volumes": [)" + other + R"(, {"volume": {"file": "a.raw", "dims": [4, 4, 4], "dtype": "uint8"}, )" +
                 labels + ", " + by_label + "}]}")
            .find("s.json: volumes[1].label_volume: only the first volume (volumes[0]) may have functions by label") !=
        std::string::npos);
  // The first's labels on another grid than its volume's name the entry
  CHECK(error_of(R"({"volumes": [{"volume": )" + other.substr(11, other.size() - 12) + ", " + labels + ", " + by_label +
                 "}, " + other + "]}")
            .find("volumes[0].label_volume: has dims") != std::string::npos);
}

}  // TEST_SUITE
