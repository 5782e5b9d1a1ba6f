// A tolerance picks the settings (volcast/tolerance.h, docs/model.md 18.1): on a closed-form
// slab, a closed-form label scene and the Marschner-Lobb against a converged oracle, the
// chosen settings' true RMSE is under each tolerance; explicit settings are kept; a looser
// tolerance never takes a smaller step; bad values are refused naming the key; volcast render
// writes the choice in the EXR header.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <utility>

#include "reference/reference.h"
#include "support/backends.h"
#include "support/cli.h"
#include "support/estimate_scenes.h"
#include "support/scenes.h"
#include "support/temp_dir.h"
#include "volcast/error.h"
#include "volcast/image.h"
#include "volcast/tolerance.h"

using namespace volcast;

TEST_SUITE("tolerance") {

namespace {

constexpr double kTolerances[] = {1e-2, 3e-3, 1e-3};

ToleranceOptions in_double() {
  ToleranceOptions o;
  o.float_arithmetic = false;  // the scalar renderer in double renders the choice
  return o;
}

// A slab along z, 33 voxels deep, valued z / 32 (trilinear is exact on it), seen straight
// down; white, opacity per unit from a0 to a1: alpha = 1 - exp(int_0^32 log(1 - a(z)) dz) in
// every channel. The volcast defaults for the knobs (step one voxel, early termination 0.99,
// table 4096), none given.
constexpr double kA0 = 0.05, kA1 = 0.6, kDepth = 32;

Scene ramp_slab() {
  Scene s;
  s.volume = test::field_volume({4, 4, 33}, [](double, double, double z) { return z / kDepth; });
  s.transfer = TransferFunction::from_points({{0, {1, 1, 1, kA0}}, {1, {1, 1, 1, kA1}}});
  s.camera.projection = Projection::orthographic;
  s.camera.eye = {1.5, 1.5, 100};
  s.camera.center = {1.5, 1.5, 16};
  s.camera.up = {0, 1, 0};
  s.camera.view_height = 2;
  s.camera.width = s.camera.height = 6;
  s.render.step = 1;
  return s;
}

double slab_alpha() {
  auto g = [](double u) { return u * std::log(u) - u; };
  return 1 - std::exp(kDepth / (kA1 - kA0) * (g(1 - kA0) - g(1 - kA1)));
}

Image uniform_image(int w, int h, double v) {
  Image out(w, h);
  for (float& x : out.rgba()) x = float(v);
  return out;
}

// The converged oracle: double, no termination, no table, step 1/32 voxel
Image converged(Scene s) {
  s.render.step = 1.0 / 32;
  s.render.early_termination = 1;
  s.render.transfer_table = 0;
  s.render.precision = Precision::float64;
  return test::render_scalar(s).image;
}

// The chosen scene's true RMSE against `truth` under each tolerance, in double (and for the
// Marschner-Lobb also in float, the precision part in the estimate)
void check_tolerances(const Scene& scene, const Image& truth, const char* name) {
  double previous_step = 1e300;
  for (double tol : kTolerances) {
    const ToleranceChoice c = choose_settings_for_tolerance(scene, tol, in_double());
    const double truth_rmse = diff_images(test::render_scalar(c.scene).image, truth).rmse;
    INFO(std::string(name) << ": tolerance " << tol << ": " << c.describe() << "; estimate " << c.estimate.rmse << ", true "
              << truth_rmse);
    CHECK(truth_rmse <= tol);
    CHECK(c.met);
    CHECK(c.scene.render.step <= previous_step);  // (tighter: never a larger step)
    previous_step = c.scene.render.step;
  }
}

}  // namespace

TEST_CASE("on a closed-form slab the chosen settings' true RMSE is under each tolerance") {
  const Scene s = ramp_slab();
  check_tolerances(s, uniform_image(6, 6, slab_alpha()), "slab");
}

TEST_CASE("on a closed-form label scene the chosen settings' true RMSE is under each tolerance") {
  const Scene s = test::two_labels_scene();
  check_tolerances(s, test::two_labels_exact(s), "labels");
}

TEST_CASE("on the Marschner-Lobb the chosen settings' true RMSE against the converged oracle is under each tolerance") {
  Scene s = test::lobb_scene();
  s.render.step = 1;
  const Image truth = converged(s);
  // (the oracle converged: halving its step again moves it far less than the tightest tolerance)
  Scene finer = s;
  finer.render.step = 1.0 / 64;
  finer.render.early_termination = 1;
  finer.render.transfer_table = 0;
  REQUIRE(diff_images(test::render_scalar(finer).image, truth).rmse < 5e-5);
  check_tolerances(s, truth, "marschner-lobb");
  // Rendered in float (the float oracle and both kernel drivers), the precision part counted
  for (double tol : kTolerances) {
    const ToleranceChoice c = choose_settings_for_tolerance(s, tol);
    for (const test::Rendered& r : test::render_everywhere(c.scene)) {
      const double truth_rmse = diff_images(r.image, truth).rmse;
      INFO(r.backend << ": tolerance " << tol << ": " << c.describe() << "; true " << truth_rmse);
      CHECK(truth_rmse <= tol);
    }
  }
}

TEST_CASE("a looser tolerance chooses a step at least as large, and a tight one turns the knobs exact where they matter") {
  const Scene s = test::lobb_scene();
  const double loose = choose_settings_for_tolerance(s, 3e-2, in_double()).scene.render.step;
  const double tight = choose_settings_for_tolerance(s, 3e-4, in_double()).scene.render.step;
  CHECK(loose >= tight);
  CHECK(loose > 2 * tight);  // (an order-2 step: 100x the tolerance is 10x the step, within the caps)
  // A coarse table and early termination at 0.5: both parts above E / 10, both made exact or near
  Scene coarse = test::lobb_scene();
  coarse.render.step = 1;
  coarse.render.early_termination = 0.5;
  coarse.render.transfer_table = 8;
  const ToleranceChoice c = choose_settings_for_tolerance(coarse, 1e-3, in_double());
  INFO(c.describe() << "; first estimate: table " << c.first.transfer_table.rmse << ", termination "
                    << c.first.early_termination.rmse);
  CHECK(c.first.transfer_table.rmse > 1e-4);
  CHECK(c.first.early_termination.rmse > 1e-4);
  CHECK(c.scene.render.transfer_table == 0);
  CHECK(c.scene.render.early_termination > 0.99);
  CHECK(diff_images(test::render_scalar(c.scene).image, converged(coarse)).rmse <= 1e-3);
}

TEST_CASE("settings the scene gives are kept") {
  const std::string text = R"({"volume": {"generator": "marschner-lobb", "dims": [21, 21, 21], "dtype": "float32"},
    "transfer": {"points": [[0, 1, 1, 1, 0], [1, 1, 0.6, 0.2, 0.5]]}, "camera": {"width": 24, "height": 20},
    "render": {"step": 0.8, "early_termination": 0.9}})";
  const Scene s = parse_scene(text, "s.json", "");
  CHECK(std::count(s.given.begin(), s.given.end(), "render.step") == 1);
  const ToleranceChoice c = choose_settings_for_tolerance(s, 1e-3, in_double());
  CHECK(c.scene.render.step == 0.8);
  CHECK(c.scene.render.early_termination == 0.9);
  CHECK(c.kept.size() == 2);
  CHECK(c.describe().find("step 0.8 (kept)") != std::string::npos);
  // Given by an update (the CLI's flags): kept too; the others chosen
  Scene u = parse_scene(R"({"volume": {"generator": "marschner-lobb", "dims": [21, 21, 21], "dtype": "float32"},
    "transfer": {"points": [[0, 1, 1, 1, 0], [1, 1, 0.6, 0.2, 0.5]]}, "camera": {"width": 24, "height": 20}})", "u.json", "");
  CHECK(u.given.empty());
  update_scene(u, R"({"render": {"transfer_table": 64}})", "flags");
  const ToleranceChoice d = choose_settings_for_tolerance(u, 1e-3, in_double());
  CHECK(d.scene.render.transfer_table == 64);
  CHECK(d.scene.render.step != u.render.step);  // (the default one voxel is not 1e-3's step)
}

TEST_CASE("bad tolerances are refused naming render.tolerance") {
  Scene s = test::lobb_scene();
  for (double bad : {-1.0, 0.0, std::nan(""), HUGE_VAL})
    CHECK_THROWS_WITH_AS(choose_settings_for_tolerance(s, bad), doctest::Contains("render.tolerance"), InputError);
  s.render.tolerance = -1;
  CHECK_THROWS_WITH_AS(s.render.validate(), doctest::Contains("render.tolerance: must be a finite number > 0"), InputError);
  test::TempDir dir;
  const std::string scene = dir.write("s.json", R"({"volume": {"generator": "marschner-lobb", "dims": [11, 11, 11],
    "dtype": "float32"}, "camera": {"width": 8, "height": 8}})");
  const std::pair<const char*, const char*> flags[] = {
      {"-1", "--tolerance (render.tolerance): must be a finite number > 0 (an RMSE bound), or 0 for off, got -1"},
      {"nan", "--tolerance: expected a finite number, got 'nan'"},
      {"inf", "--tolerance: expected a finite number, got 'inf'"},
      {"abc", "--tolerance: expected a finite number, got 'abc'"}};
  for (const auto& [flag, message] : flags) {
    const std::string text = flag, expected = message;
    const test::Run r = test::run_cli("render --backend scalar '" + scene + "' --tolerance " + text + " -o '" + dir.file("a.exr") + "'");
    INFO(text << ": " << r.output);
    CHECK(r.exit_code != 0);
    CHECK(r.output.find(expected) != std::string::npos);
    CHECK(!test::file_exists(dir.file("a.exr")));
  }
  const std::string words = dir.write("w.json", R"({"volume": {"generator": "marschner-lobb", "dims": [11, 11, 11],
    "dtype": "float32"}, "render": {"tolerance": "abc"}})");
  const test::Run r = test::run_cli("render --backend scalar '" + words + "' -o '" + dir.file("a.exr") + "'");
  INFO(r.output);
  CHECK(r.exit_code != 0);
  CHECK(r.output.find("w.json: render.tolerance: expected a number, got string \"abc\"") != std::string::npos);
  // A batch chooses once: sweeping the tolerance over frames is refused, naming it
  const test::Run swept = test::run_cli("render --backend scalar '" + scene + "' --frames tolerance:0.01:0.001:2 -o '" +
                                        dir.file("f.exr") + "'");
  CHECK(swept.exit_code != 0);
  CHECK(swept.output.find("render.tolerance is not swept") != std::string::npos);
  // 0 is off: the scene's own settings, no choice recorded
  const test::Run off = test::run_cli("render --backend scalar '" + scene + "' --tolerance 0 -o '" + dir.file("b.exr") + "'");
  INFO(off.output);
  REQUIRE(off.exit_code == 0);
  CHECK(off.output.find("tolerance") == std::string::npos);
  const Image b = read_exr(dir.file("b.exr"));
  CHECK(b.metadata.numbers.count("tolerance") == 0);
  CHECK(b.metadata.numbers.at("step") == load_scene(scene).render.step);
}

TEST_CASE("volcast render --tolerance renders the chosen settings and writes them in the EXR header and the summary line") {
  test::TempDir dir;
  const std::string scene = dir.write("s.json", R"({"volume": {"generator": "marschner-lobb", "dims": [21, 21, 21],
    "dtype": "float32"}, "transfer": {"points": [[0, 1, 1, 1, 0], [1, 1, 0.6, 0.2, 0.5]]},
    "camera": {"width": 24, "height": 20}})");
  const test::Run r = test::run_cli("render --backend scalar '" + scene + "' --tolerance 3e-3 -o '" + dir.file("a.exr") + "'");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const Image a = read_exr(dir.file("a.exr"));
  // The engine's choice for the same scene (the scalar renderer in double)
  Scene s = load_scene(scene);
  const ToleranceChoice c = choose_settings_for_tolerance(s, 3e-3, in_double());
  CHECK(a.metadata.numbers.at("step") == doctest::Approx(c.scene.render.step).epsilon(1e-12));
  CHECK(a.metadata.numbers.at("step") != s.render.step);
  CHECK(a.metadata.numbers.at("tolerance") == doctest::Approx(3e-3));
  CHECK(a.metadata.numbers.at("transfer_table") == c.scene.render.transfer_table);
  CHECK(a.metadata.strings.at("tolerance_choice") == c.describe());
  CHECK(a.metadata.strings.count("error_estimate") == 1);
  CHECK(r.output.find(", tolerance 0.003: step ") != std::string::npos);
  // The frame is the chosen scene's render
  CHECK(diff_images(a, test::render_scalar(c.scene).image).max_abs == 0);
  // A flag's step is kept; a tolerance it cannot meet is rendered at it, and warned about
  const test::Run kept = test::run_cli("render --backend scalar '" + scene + "' --step 0.5 --tolerance 1e-5 -o '" +
                                       dir.file("b.exr") + "'");
  INFO(kept.output);
  REQUIRE(kept.exit_code == 0);
  CHECK(kept.output.find("tolerance 1e-05: step 0.5 (kept)") != std::string::npos);
  CHECK(kept.output.find("warning: render.tolerance 1e-05 is predicted missed") != std::string::npos);
  CHECK(read_exr(dir.file("b.exr")).metadata.numbers.at("step") == 0.5);
}

}  // TEST_SUITE
