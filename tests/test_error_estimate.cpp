// The error estimate (volcast/error_estimate.h, docs/model.md section 18): the pixel list the
// oracle renders, the step's part against a closed form and its order, the knobs' parts against
// full oracle renders, the total against every backend's true error, and bad options.
#include <doctest/doctest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "estimate/estimate_pixels.h"
#include "reference/pixel_list.h"
#include "sampled_volume.h"
#include "reference/reference.h"
#include "support/cli.h"
#include "support/temp_dir.h"
#include "support/backends.h"
#include "support/estimate_scenes.h"
#include "support/scenes.h"
#include "volcast/error.h"
#include "volcast/error_estimate.h"
#include "volcast/image.h"

using namespace volcast;

TEST_SUITE("error estimate") {

namespace {

// A slab along z, 33 voxels deep (z in [0, 32]), valued z / 32, seen straight down by an
// orthographic camera; white, opacity per unit from a0 at 0 to a1 at 1, so every ray's alpha
// is exactly 1 - exp(int_0^32 log(1 - a(z)) dz) and every channel equals it
constexpr double kA0 = 0.02, kA1 = 0.3, kDepth = 32;

Scene ramp_slab(double step) {
  Scene s;
  s.volume = test::field_volume({4, 4, 33}, [](double, double, double z) { return z / kDepth; });
  s.transfer = TransferFunction::from_points({{0, {1, 1, 1, kA0}}, {1, {1, 1, 1, kA1}}});
  s.camera.projection = Projection::orthographic;
  s.camera.eye = {1.5, 1.5, 100};
  s.camera.center = {1.5, 1.5, 16};
  s.camera.up = {0, 1, 0};
  s.camera.view_height = 2;
  s.camera.width = s.camera.height = 6;
  s.render.step = step;
  s.render.early_termination = 1;
  s.render.transfer_table = 0;
  return s;
}

// u = 1 - a(z) falls linearly from 1 - a0 to 1 - a1: int log u dz = (L / (a1 - a0)) [u log u - u]
double slab_alpha() {
  auto g = [](double u) { return u * std::log(u) - u; };
  const double integral = kDepth / (kA1 - kA0) * (g(1 - kA0) - g(1 - kA1));
  return 1 - std::exp(integral);
}

// The RMSE of an image against the slab's exact value in every channel
double rmse_against_slab(const Image& image) {
  const double exact = slab_alpha();
  double sum = 0;
  for (float x : image.rgba()) sum += (double(x) - exact) * (double(x) - exact);
  return std::sqrt(sum / double(image.rgba().size()));
}

EstimateOptions double_frame() {
  EstimateOptions o;
  o.float_arithmetic = false;  // the scalar renderer in double: no precision part
  return o;
}

Scene lobb(double step, bool shaded = false) {
  Scene s = test::lobb_scene(shaded);
  s.render.step = step;
  return s;
}

double image_rmse(const Image& a, const Image& b) { return diff_images(a, b).rmse; }

// test::two_labels_scene at `step`, early termination off
Scene two_labels(double step) {
  Scene s = test::two_labels_scene();
  s.render.step = step;
  s.render.early_termination = 1;
  return s;
}

}  // namespace

TEST_CASE("the oracle's pixel list draws exactly the full render's pixels") {
  Scene s = lobb(0.7);
  s.render.early_termination = 0.95;
  const Image full = test::render_scalar(s).image;
  const std::vector<reference::PixelAt> pixels{{0, 0}, {47, 39}, {20, 17}, {31, 5}, {3, 33}};
  for (Precision p : {Precision::float64, Precision::float32}) {
    s.render.precision = p;
    const Image image = test::render_scalar(s).image;
    const std::vector<reference::RenderedPixel> got = reference::render_pixels(s, pixels);
    REQUIRE(got.size() == pixels.size());
    for (std::size_t i = 0; i < pixels.size(); ++i)
      for (int c = 0; c < 4; ++c) CHECK(got[i].rgba[c] == image.pixel(pixels[i].x, pixels[i].y)[c]);
  }
  CHECK(full.pixel(20, 17)[3] > 0.05f);  // (the pixels checked include some the volume covers)
  // Shaded with precomputed gradients, half storage: the cache's sampled volume and gradients,
  // made by the first render and read by the next, give the full render's pixels too
  Scene shaded = lobb(0.7, true);
  shaded.render.storage = Storage::half;
  reference::PixelCache cache;
  const Image shaded_image = test::render_scalar(shaded).image;
  for (int twice = 0; twice < 2; ++twice) {
    const std::vector<reference::RenderedPixel> got = reference::render_pixels(shaded, pixels, nullptr, &cache);
    for (std::size_t i = 0; i < pixels.size(); ++i)
      for (int c = 0; c < 4; ++c) CHECK(got[i].rgba[c] == shaded_image.pixel(pixels[i].x, pixels[i].y)[c]);
  }
  CHECK(cache.sampled.size() == 1);
  CHECK(cache.gradients.size() == 1);
  // A large volume's gradients computed where the rays read them (reference/lazy_gradients.h):
  // the same bits as the built ones, here forced on the small volume through the cache
  for (Storage storage : {Storage::half, Storage::native}) {
    shaded.render.storage = storage;
    const Image built = test::render_scalar(shaded).image;
    reference::PixelCache lazy;
    const auto sampled = sampled_volume(shaded.volume, shaded.render, false);
    lazy.sampled[{shaded.volume.get(), storage, shaded.render.interpolation}] = sampled;
    lazy.gradients[sampled.get()] = lazy_gradients(*sampled);
    REQUIRE(lazy.gradients[sampled.get()]->data[0].empty());
    const std::vector<reference::RenderedPixel> got = reference::render_pixels(shaded, pixels, nullptr, &lazy);
    for (std::size_t i = 0; i < pixels.size(); ++i)
      for (int c = 0; c < 4; ++c) CHECK(got[i].rgba[c] == built.pixel(pixels[i].x, pixels[i].y)[c]);
  }
  CHECK_THROWS_WITH_AS(reference::render_pixels(s, {{48, 0}}), doctest::Contains("outside the 48x40 camera"), InputError);
}

TEST_CASE("the step's part is within 2x of the true error on a closed form and falls as h^2 (midpoint) or h (left)") {
  double previous = 0;
  for (double step : {4.0, 2.0, 1.0}) {
    const Scene s = ramp_slab(step);
    const double truth = rmse_against_slab(test::render_scalar(s).image);
    const ErrorEstimate e = estimate_error(s, double_frame());
    INFO("step ", step, " true ", truth, " estimate ", e.step.rmse);
    CHECK(e.order == 2);
    CHECK(truth > 1e-7);
    CHECK(e.step.rmse <= 2 * truth);
    CHECK(e.step.rmse >= truth / 2);
    CHECK(e.rmse == doctest::Approx(e.step.rmse));  // (every other knob exact)
    CHECK(e.early_termination.rmse == 0);
    CHECK(e.transfer_table.rmse == 0);
    if (previous > 0) CHECK(previous / e.step.rmse == doctest::Approx(4).epsilon(0.25));
    previous = e.step.rmse;
  }
  previous = 0;
  for (double step : {2.0, 1.0}) {
    Scene s = ramp_slab(step);
    s.render.quadrature = Quadrature::left;
    const double truth = rmse_against_slab(test::render_scalar(s).image);
    const ErrorEstimate e = estimate_error(s, double_frame());
    INFO("left, step ", step, " true ", truth, " estimate ", e.step.rmse);
    CHECK(e.order == 1);
    CHECK(e.step.rmse <= 2 * truth);
    CHECK(e.step.rmse >= truth / 2);
    if (previous > 0) CHECK(previous / e.step.rmse == doctest::Approx(2).epsilon(0.25));
    previous = e.step.rmse;
  }
}

TEST_CASE("the order check: Richardson on smooth data; at a label jump, the erratic regime and still within 2x") {
  const ErrorEstimate smooth = estimate_error(ramp_slab(2), double_frame());
  CHECK(smooth.observed_order == doctest::Approx(2).epsilon(0.05));
  CHECK(smooth.step_correlation > 0.9);
  CHECK(smooth.step_factor == doctest::Approx(4.0 / 3).epsilon(0.05));
  EstimateOptions unchecked = double_frame();
  unchecked.check_order = false;
  CHECK(estimate_error(ramp_slab(2), unchecked).step_factor == 4.0 / 3);
  for (double step : {1.0, 0.5}) {
    const Scene s = two_labels(step);
    const double truth = image_rmse(test::render_scalar(s).image, test::two_labels_exact(s));
    const ErrorEstimate e = estimate_error(s, double_frame());
    INFO("step ", step, ": true ", truth, " estimate ", e.step.rmse, " (p ", e.observed_order, ", c ", e.step_correlation,
         ", k ", e.step_factor, ")");
    CHECK(e.order == 1);
    REQUIRE(truth > 1e-4);
    // The jump's errors at h and h / 2 correlate little (about -1/4, docs/model.md 17), so the
    // factor falls well below Richardson's 2, which would overestimate by about 2.4x
    CHECK(e.step_correlation < 0.5);
    CHECK(e.step_factor < 1.5);
    CHECK(e.step.rmse <= 2 * truth);
    CHECK(e.step.rmse >= truth / 2);
    // Drawn by the frame (more pixels where it changes, at the jump's silhouette), weighted
    const Image frame = test::render_scalar(s).image;
    EstimateOptions guided = double_frame();
    guided.frame = &frame;
    const ErrorEstimate g = estimate_error(s, guided);
    INFO("guided: ", g.step.rmse);
    CHECK(g.step.rmse <= 2 * truth);
    CHECK(g.step.rmse >= truth / 2);
  }
}

TEST_CASE("early termination: the part is the sampled rays' exact difference, bounded by the transmittance left") {
  for (double et : {0.9, 0.99}) {
    Scene s = lobb(0.5);
    s.transfer = TransferFunction::from_points({{0, {1, 1, 1, 0.02}}, {0.5, {1, 0.8, 0.5, 0.4}}, {1, {1, 1, 1, 0.9}}});
    s.render.transfer_table = 0;
    s.render.early_termination = et;
    Scene exact = s;
    exact.render.early_termination = 1;
    const Image stopped = test::render_scalar(s).image, full = test::render_scalar(exact).image;
    const ImageDiff truth = diff_images(stopped, full);
    const ErrorEstimate e = estimate_error(s, double_frame());
    INFO("early termination ", et, " true rmse ", truth.rmse, " max ", truth.max_abs, "; estimate ", e.early_termination.rmse,
         " max ", e.early_termination.max, " bound ", e.early_termination_bound);
    REQUIRE(truth.max_abs > 0);
    // No ray stops with more than 1 - early_termination left; colours here are in [0, 1], so
    // the bound holds for every channel of the whole image, and for the sampled rays' part
    CHECK(truth.max_abs <= 1 - et + 1e-6);
    CHECK(e.early_termination_bound > 0);
    CHECK(e.early_termination_bound <= 1 - et);
    CHECK(e.early_termination.max <= e.early_termination_bound + 1e-6);
    CHECK(e.early_termination.rmse <= 2 * truth.rmse);
    CHECK(e.early_termination.rmse >= truth.rmse / 2);
  }
}

TEST_CASE("the transfer table's and half storage's parts are within 2x of the full renders' differences") {
  Scene s = lobb(0.5);
  s.render.early_termination = 1;
  s.render.transfer_table = 64;
  Scene exact = s;
  exact.render.transfer_table = 0;
  const Image exact_image = test::render_scalar(exact).image;
  const double table_truth = image_rmse(test::render_scalar(s).image, exact_image);
  const ErrorEstimate e = estimate_error(s, double_frame());
  INFO("table: true ", table_truth, " estimate ", e.transfer_table.rmse);
  REQUIRE(table_truth > 1e-6);
  CHECK(e.transfer_table.rmse <= 2 * table_truth);
  CHECK(e.transfer_table.rmse >= table_truth / 2);
  CHECK(e.storage.rmse == 0);

  Scene half = exact;
  half.render.storage = Storage::half;
  const double half_truth = image_rmse(test::render_scalar(half).image, exact_image);
  const ErrorEstimate h = estimate_error(half, double_frame());
  INFO("half: true ", half_truth, " estimate ", h.storage.rmse);
  REQUIRE(half_truth > 1e-7);
  CHECK(h.storage.rmse <= 2 * half_truth);
  CHECK(h.storage.rmse >= half_truth / 2);

  // Shaded, the precomputed half-float gradients (gradients auto) against gradients on the fly
  Scene shaded = lobb(0.5, true);
  shaded.render.early_termination = 1;
  shaded.render.transfer_table = 0;
  Scene on_the_fly = shaded;
  on_the_fly.render.gradients = Gradients::on_the_fly;
  const double gradient_truth = image_rmse(test::render_scalar(shaded).image, test::render_scalar(on_the_fly).image);
  const ErrorEstimate g = estimate_error(shaded, double_frame());
  INFO("gradients: true ", gradient_truth, " estimate ", g.storage.rmse);
  REQUIRE(gradient_truth > 1e-7);
  CHECK(g.storage.rmse <= 2 * gradient_truth);
  CHECK(g.storage.rmse >= gradient_truth / 2);
  CHECK(estimate_error(on_the_fly, double_frame()).storage.rmse == 0);
}

TEST_CASE("the total is within 2x of every backend's true error against the closed form") {
  // The default knobs (early termination 0.99, a table of 4096 nodes) at a coarse step
  Scene s = ramp_slab(2);
  s.render.early_termination = kDefaultEarlyTermination;
  s.render.transfer_table = 4096;
  const ErrorEstimate e = estimate_error(s);
  CHECK(e.early_termination.rmse > 0);
  // Without each source's part (volcast render's header), the same total from fewer renders
  EstimateOptions total_only;
  total_only.per_source = false;
  const ErrorEstimate t = estimate_error(s, total_only);
  CHECK(t.rmse == e.rmse);
  CHECK(t.max == e.max);
  CHECK(t.early_termination_bound == doctest::Approx(e.early_termination_bound).epsilon(0.01));  // (F: the table too)
  CHECK(t.early_termination.rmse == 0);
  CHECK(t.samples < e.samples);
  for (const test::Rendered& r : test::render_everywhere(s)) {
    const double truth = rmse_against_slab(r.image);
    INFO(r.backend, ": true ", truth, " estimate ", e.rmse, " (step ", e.step.rmse, ", termination ",
         e.early_termination.rmse, ", table ", e.transfer_table.rmse, ", precision ", e.precision.rmse, ")");
    CHECK(e.rmse <= 2 * truth);
    CHECK(e.rmse >= truth / 2);
  }
}

TEST_CASE("bad options are refused naming the option; every pixel when the image has fewer") {
  EstimateOptions o;
  o.rays = 8;
  CHECK_THROWS_WITH_AS(estimate_error(ramp_slab(2), o), doctest::Contains("estimate.rays: 8 pixels; expected 16 to 65536 (or 0: the mode's default)"),
                       InputError);
  o.rays = 70000;
  CHECK_THROWS_AS(o.validate(), InputError);
  const ErrorEstimate all = estimate_error(ramp_slab(2), double_frame());
  CHECK(all.rays == 36);  // 6 x 6 pixels, fewer than 256
  EstimateOptions few = double_frame();
  few.rays = 100;
  CHECK(estimate_error(lobb(1), few).rays == 110);  // an 11 x 10 grid over 48 x 40
  CHECK(describe_estimate(all).rfind("rmse ", 0) == 0);
  // The default: 256 pixels, 4096 for an isosurface (a 64 x 64 grid over 128 x 128)
  Scene iso = lobb(1);
  iso.camera.width = iso.camera.height = 128;
  CHECK(estimate_error(iso, double_frame()).rays == 256);
  iso.render.mode = RenderMode::isosurface;
  iso.render.iso_value = 0.5;
  CHECK(estimate_error(iso, double_frame()).rays == 4096);
  const Image small(5, 5);
  EstimateOptions framed = double_frame();
  framed.frame = &small;
  CHECK_THROWS_WITH_AS(estimate_error(lobb(1), framed), doctest::Contains("estimate.frame: 5x5; expected the camera's 48x40"),
                       InputError);
  // A frame without contrast draws uniformly: each pixel stands for its cell (4 x 4 pixels of
  // 48 x 40 in 12 x 10 cells); a frame with an edge draws the edge's pixels, each standing for
  // fewer, so that the weights still sum to the cells' pixels in expectation
  Image flat(48, 40);
  for (float& x : flat.rgba()) x = 0.5f;
  const estimate::PixelSample uniform = estimate::sample_pixels(48, 40, 120, 0, &flat);
  REQUIRE(uniform.pixels.size() == 120);
  for (double weight : uniform.weights) CHECK(weight == doctest::Approx(16));
  Image edge = flat;
  for (int y = 0; y < 40; ++y) edge.pixel(21, y)[3] = 1.0f;  // a vertical line at x = 21
  double on_line = 0, in_edge_cells = 0, total = 0;
  for (std::uint32_t seed = 0; seed < 16; ++seed) {
    const estimate::PixelSample guided = estimate::sample_pixels(48, 40, 120, seed, &edge);
    for (std::size_t i = 0; i < guided.pixels.size(); ++i) {
      if (guided.pixels[i].x / 4 == 5) {  // the cells of x in [20, 24)
        ++in_edge_cells;
        on_line += std::abs(guided.pixels[i].x - 21) <= 1 ? 1 : 0;
      }
      total += guided.weights[i];
    }
  }
  // The line and its neighbours (g = 0.5) are 12 of each edge cell's 16 pixels, their density
  // 1 + 3 g / mean g = 49 against 1: 99% of those cells' draws, against 75% uniformly
  CHECK(in_edge_cells == 16 * 10);
  CHECK(on_line / in_edge_cells > 0.95);
  CHECK(total / 16 == doctest::Approx(48 * 40).epsilon(0.05));
}

TEST_CASE("volcast render records the estimate in the EXR header and the summary line; --no-estimate leaves it out") {
  test::TempDir dir;
  const std::string scene = dir.write("s.json", R"({"volume": {"generator": "marschner-lobb", "dims": [21, 21, 21],
    "dtype": "float32"}, "transfer": {"points": [[0, 1, 1, 1, 0], [1, 1, 0.6, 0.2, 0.5]]},
    "camera": {"width": 24, "height": 20}, "render": {"step": 0.8}})");
  const test::Run r = test::run_cli("render --backend scalar '" + scene + "' -o '" + dir.file("a.exr") + "'");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK(r.output.find(", error estimate rmse ") != std::string::npos);
  const Image a = read_exr(dir.file("a.exr"));
  REQUIRE(a.metadata.strings.count("error_estimate") == 1);
  const std::string text = a.metadata.strings.at("error_estimate");
  CHECK(text.rfind("rmse ", 0) == 0);
  CHECK(text.find(" max ") != std::string::npos);
  CHECK(a.metadata.numbers.count("error_estimate_time_s") == 1);
  // The header's numbers are the engine's for the same scene (the scalar renderer in double),
  // its pixels drawn by the frame (the EXR's, float32 as rendered)
  EstimateOptions o;
  o.float_arithmetic = false;
  o.frame = &a;
  CHECK(text == describe_estimate(estimate_error(load_scene(scene), o)));
  const test::Run off = test::run_cli("render --backend scalar --no-estimate '" + scene + "' -o '" + dir.file("b.exr") + "'");
  REQUIRE(off.exit_code == 0);
  CHECK(off.output.find("error estimate") == std::string::npos);
  const Image b = read_exr(dir.file("b.exr"));
  CHECK(b.metadata.strings.count("error_estimate") == 0);
  CHECK(b.metadata.numbers.count("error_estimate_time_s") == 0);
  CHECK(b.rgba() == a.rgba());  // (the estimate does not touch the image)
}

TEST_CASE("volcast info --estimate prints each source's part; bad flags exit non-zero with clear errors") {
  test::TempDir dir;
  const std::string scene = dir.write("s.json", R"({"volume": {"generator": "marschner-lobb", "dims": [21, 21, 21],
    "dtype": "float32"}, "transfer": {"points": [[0, 1, 1, 1, 0], [1, 1, 0.6, 0.2, 0.5]]},
    "camera": {"width": 24, "height": 20}, "render": {"step": 0.8, "storage": "half"}})");
  // (64 pixels asked: a 9 x 8 grid over 24 x 20)
  const test::Run r = test::run_cli("info '" + scene + "' --estimate --estimate-rays 64");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  for (const char* line : {"estimate:     RMSE ", "(72 pixels", "  step:             RMSE ", "(step 0.8; order 2, observed ",
                           "  early termination: RMSE ", "  transfer table:   RMSE ", "  storage:          RMSE ",
                           "  precision:        RMSE "})
    CHECK(r.output.find(line) != std::string::npos);
  CHECK(test::run_cli("info '" + scene + "'").output.find("estimate:") == std::string::npos);
  const test::Run few = test::run_cli("info '" + scene + "' --estimate --estimate-rays 4");
  CHECK(few.exit_code != 0);
  CHECK(few.output.find("--estimate-rays") != std::string::npos);
  const test::Run alone = test::run_cli("info '" + scene + "' --estimate-rays 64");
  CHECK(alone.exit_code != 0);
  CHECK(alone.output.find("--estimate-rays 64: the pixels of --estimate; give --estimate too") != std::string::npos);
  const test::Run valued = test::run_cli("render '" + scene + "' --no-estimate=maybe -o '" + dir.file("c.exr") + "'");
  CHECK(valued.exit_code != 0);
  CHECK(!test::file_exists(dir.file("c.exr")));
}

}  // TEST_SUITE
