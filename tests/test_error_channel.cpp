// volcast render --error-channel (docs/model.md section 18, "Per pixel"): the EXR's `error`
// channel against a closed form at every pixel and against a converged oracle over the image,
// on the scalar renderer and the OpenCL devices; the termination part; bad flags.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "support/cli.h"
#include "support/devices.h"
#include "support/temp_dir.h"
#include "volcast/image.h"
#include "volcast/renderer.h"
#include "volcast/scene.h"

using namespace volcast;

TEST_SUITE("error channel") {

namespace {

// The slab of test_error_estimate.cpp as a scene file: 4 x 4 x 33 voxels valued z / 32, white,
// opacity per unit from a0 at 0 to a1 at 1, seen straight down by an orthographic camera, so
// every channel of every pixel is 1 - exp(int_0^32 log(1 - a(z)) dz)
constexpr double kA0 = 0.02, kA1 = 0.3, kDepth = 32;

std::string slab_scene(const test::TempDir& dir, double step, double termination) {
  std::vector<float> v;
  for (int k = 0; k <= 32; ++k)
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 4; ++i) v.push_back(float(k / kDepth));
  std::ofstream(dir.file("slab.raw"), std::ios::binary)
      .write(reinterpret_cast<const char*>(v.data()), std::streamsize(v.size() * sizeof(float)));
  char json[900];
  std::snprintf(json, sizeof json,
                R"({"volume": {"file": "slab.raw", "dims": [4, 4, 33], "dtype": "float32"},
    "transfer": {"points": [[0, 1, 1, 1, %g], [1, 1, 1, 1, %g]]},
    "camera": {"projection": "orthographic", "eye": [1.5, 1.5, 100], "center": [1.5, 1.5, 16], "up": [0, 1, 0],
               "view_height": 2, "width": 6, "height": 6},
    "render": {"step": %g, "early_termination": %g, "transfer_table": 0}, "lights": []})",
                kA0, kA1, step, termination);
  return dir.write("slab.json", json);
}

double slab_alpha() {
  auto g = [](double u) { return u * std::log(u) - u; };
  return 1 - std::exp(kDepth / (kA1 - kA0) * (g(1 - kA0) - g(1 - kA1)));
}

// The backends the CLI renders with here: the scalar renderer, and OpenCL where a device is
std::vector<std::string> cli_backends() {
  std::vector<std::string> b = {"scalar"};
  if (!test::devices_under_test().empty()) b.push_back("opencl");
  return b;
}

Image render_with_channel(const std::string& scene, const std::string& backend, const std::string& out) {
  const test::Run r = test::run_cli("render --backend " + backend + " --error-channel '" + scene + "' -o '" + out + "'");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  return read_exr(out);
}

}  // namespace

TEST_CASE("the channel is within 0.8-1.25x of the closed form's error at every pixel, and says what it holds") {
  test::TempDir dir;
  const double exact = slab_alpha();
  for (const std::string& backend : cli_backends())
    for (double step : {8.0, 4.0, 2.0}) {
      CAPTURE(backend);
      CAPTURE(step);
      const Image image = render_with_channel(slab_scene(dir, step, 1), backend, dir.file("s.exr"));
      REQUIRE(image.error().size() == 36);
      for (std::size_t i = 0; i < 36; ++i) {
        const double truth = std::abs(double(image.rgba()[4 * i + 3]) - exact);
        CAPTURE(i);
        CHECK(image.error()[i] >= 0.8 * truth);
        CHECK(image.error()[i] <= 1.25 * truth);
      }
      REQUIRE(image.metadata.strings.count("error_channel") == 1);
      CHECK(image.metadata.strings.at("error_channel").rfind("rms over R, G, B, A of ", 0) == 0);
      CHECK(image.metadata.numbers.count("error_channel_time_s") == 1);
    }
}

TEST_CASE("over a shaded Marschner-Lobb frame its RMS is within 0.7-1.4x of the true RMSE; 0 where rays miss") {
  test::TempDir dir;
  const std::string scene = dir.write("lobb.json", R"({"volume": {"generator": "marschner-lobb", "dims": [41, 41, 41], "dtype": "float32"},
    "transfer": {"points": [[0, 0.1, 0.2, 0.9, 0], [0.45, 0.2, 0.6, 0.9, 0.05], [0.55, 1, 0.7, 0.2, 0.6], [1, 1, 1, 1, 0.9]]},
    "camera": {"eye": [70, 55, 45], "center": [20, 20, 20], "up": [0, 0, 1], "fov_y": 35, "width": 48, "height": 40},
    "render": {"step": 2, "early_termination": 1, "transfer_table": 0, "gradients": "on-the-fly"}})");
  Scene converged = load_scene(scene);
  converged.render.step = 2.0 / 32;
  const Image truth = make_scalar_renderer()->render(converged).image;
  for (const std::string& backend : cli_backends()) {
    CAPTURE(backend);
    const Image image = render_with_channel(scene, backend, dir.file("l.exr"));
    REQUIRE(image.error().size() == truth.depth().size());
    double channel = 0, true_sum = 0;
    int missed = 0;
    for (std::size_t i = 0; i < image.error().size(); ++i) {
      channel += double(image.error()[i]) * double(image.error()[i]);
      for (int c = 0; c < 4; ++c) {
        const double d = double(image.rgba()[4 * i + c]) - double(truth.rgba()[4 * i + c]);
        true_sum += d * d / 4;
      }
      if (image.rgba()[4 * i + 3] == 0) {
        ++missed;
        CHECK(image.error()[i] == 0);
      }
    }
    const double rms = std::sqrt(channel / double(image.error().size()));
    const double rmse = std::sqrt(true_sum / double(image.error().size()));
    CHECK(missed > 0);  // (the corners: rays that miss the volume)
    CHECK(rms >= 0.7 * rmse);
    CHECK(rms <= 1.4 * rmse);
  }
}

TEST_CASE("where the march stopped early the channel holds at least the transmittance left") {
  test::TempDir dir;
  // (early termination at 0.9 stops every ray inside the slab, its alpha reaching 0.999 whole)
  const std::string scene = slab_scene(dir, 1, 0.9);
  for (const std::string& backend : cli_backends()) {
    CAPTURE(backend);
    const Image image = render_with_channel(scene, backend, dir.file("t.exr"));
    for (std::size_t i = 0; i < 36; ++i) {
      const double left = 1 - double(image.rgba()[4 * i + 3]);
      REQUIRE(left <= 0.1);
      CHECK(image.error()[i] >= left);
      CHECK(image.error()[i] >= std::abs(double(image.rgba()[4 * i + 3]) - slab_alpha()));
    }
    CHECK(image.metadata.strings.at("error_channel").find("plus 1 - A where the march stopped early") !=
          std::string::npos);
  }
}

TEST_CASE("without the flag no channel; the flag without an EXR or with --no-estimate exits non-zero, naming it") {
  test::TempDir dir;
  const std::string scene = slab_scene(dir, 4, 1);
  const test::Run plain = test::run_cli("render --backend scalar '" + scene + "' -o '" + dir.file("p.exr") + "'");
  REQUIRE(plain.exit_code == 0);
  CHECK(read_exr(dir.file("p.exr")).error().empty());
  const std::string kept = dir.write("kept.exr", "an existing file");
  const test::Run off = test::run_cli("render --backend scalar --error-channel --no-estimate '" + scene + "' -o '" + kept + "'");
  CHECK(off.exit_code == 1);
  CHECK(off.output.find("--error-channel: the per-pixel estimate takes the error estimate's step factor; drop "
                        "--no-estimate") != std::string::npos);
  CHECK(test::read_file(kept) == "an existing file");
  const test::Run png = test::run_cli("render --backend scalar --error-channel '" + scene + "' --png '" + dir.file("q.png") + "'");
  CHECK(png.exit_code == 1);
  CHECK(png.output.find("--error-channel: the channel is written into the EXR; give -o OUT.exr") != std::string::npos);
  CHECK(!test::file_exists(dir.file("q.png")));
}

}  // TEST_SUITE
