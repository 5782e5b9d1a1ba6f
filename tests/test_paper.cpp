// The paper scene: a white cube holding a red sphere holding a yellow cube.
#include <doctest/doctest.h>

#include <cmath>

#include "support/scenes.h"
#include "volcast/generators.h"

using namespace volcast;

TEST_SUITE("paper") {

namespace {

// 65^3 voxels (box [0, 64]^3), orthographic from +z, one pixel per voxel column:
// pixel px covers normalised s_x = 2 (px + 0.5) / 64 - 1.
Scene paper_from_above() {
  GeneratorParams p;
  p.grid = Grid{{65, 65, 65}, {1, 1, 1}, {0, 0, 0}};
  Scene s;
  s.volume = std::make_shared<const Volume>(generate(p));
  s.transfer = paper_transfer_function();
  s.camera.center = {32, 32, 32};
  s.camera.eye = {32, 32, 1000};
  s.camera.up = {0, 1, 0};
  s.camera.projection = Projection::orthographic;
  s.camera.view_height = 64;
  s.camera.width = s.camera.height = 64;
  s.render.early_termination = 1.0;
  return s;
}

}  // namespace

TEST_CASE("the paper generator places the labels where the field says") {
  GeneratorParams p;
  p.grid = Grid{{33, 33, 33}, {1, 1, 1}, {0, 0, 0}};
  const Volume v = generate(p);
  const Field f = make_field(p);
  // The exact field at the voxels is what the volume holds
  for (std::uint64_t k = 0; k < 33; k += 4)
    for (std::uint64_t j = 0; j < 33; j += 2)
      for (std::uint64_t i = 0; i < 33; ++i) CHECK(v.value(i, j, k) == f(p.grid.position(i, j, k)));
  CHECK(v.value(16, 16, 16) == 3);  // core
  CHECK(v.value(16, 16, 24) == 2);  // s_z = 0.5: in the sphere
  CHECK(v.value(16, 16, 28) == 1);  // s_z = 0.75: in the cube
  CHECK(v.value(16, 16, 31) == 0);  // s_z = 0.94: outside
}

TEST_CASE("paper scene pixels over the core, the sphere and the cube have the expected colours") {
  for (Precision prec : {Precision::float64, Precision::float32}) {
    Scene s = paper_from_above();
    s.render.precision = prec;
    INFO("precision ", to_string(prec));
    const Image img = test::render_scalar(s).image;
    // Over the core (s_x = 0.016): yellow (1, 1, 0) adds green but no blue -> R >= G > B
    const float* core = img.pixel(32, 32);
    CHECK(core[1] > core[2] + 0.1f);
    CHECK(core[0] >= core[1]);
    // Over the sphere only (s_x = 0.45): red adds to R alone; G and B come from the white
    // cube alone, through the same operations -> G == B exactly, R > G
    const float* sphere = img.pixel(46, 32);
    CHECK(sphere[1] == sphere[2]);
    CHECK(sphere[0] > sphere[1] + 0.1f);
    // Over the cube only (s_x = 0.70): white -> R == G == B, and A = 1 - (1 - 0.006)^L with
    // L the cube's thickness in voxels, 1.6 * 32 = 51.2, within a voxel (nearest sampling)
    const float* cube = img.pixel(54, 32);
    CHECK(cube[0] == cube[1]);
    CHECK(cube[1] == cube[2]);
    CHECK(cube[3] >= 1 - std::pow(1 - 0.006, 50.2));
    CHECK(cube[3] <= 1 - std::pow(1 - 0.006, 52.2));
    // Outside the cube (s_x = 0.89): empty space, exactly transparent
    const float* outside = img.pixel(60, 32);
    for (int c = 0; c < 4; ++c) CHECK(outside[c] == 0.0f);
  }
}

TEST_CASE("the float renderer agrees with the double oracle on the paper scene") {
  Scene s = paper_from_above();
  s.render.early_termination = 0.99;
  const Image d = test::render_scalar(s).image;
  s.render.precision = Precision::float32;
  const Image f = test::render_scalar(s).image;
  const ImageDiff diff = diff_images(d, f);
  CHECK(diff.max_abs < 4e-6);  // (1.8e-7 measured)
}

}  // TEST_SUITE
