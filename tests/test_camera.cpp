// Camera frame, pixel-centre rays and camera input errors (docs/model.md section 2).
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <limits>

#include "reference/reference.h"
#include "support/analytic.h"
#include "support/backends.h"
#include "volcast/camera.h"
#include "volcast/error.h"
#include "volcast/scene.h"

using namespace volcast;

TEST_SUITE("camera") {

namespace {

Camera looking_down_minus_z(Projection projection) {
  Camera c;
  c.eye = {0, 0, 10};
  c.center = {0, 0, 0};
  c.up = {0, 1, 0};
  c.projection = projection;
  c.view_height = 4;
  c.fov_y = 90;
  c.width = 4;
  c.height = 2;
  return c;
}

}  // namespace

TEST_CASE("the camera frame is the paper's RotationMatrix: w to the eye, u right, v up") {
  const Camera c = looking_down_minus_z(Projection::orthographic);
  // eye - center = +z, so w = (0, 0, 1); u = up x w = y x z = x; v = w x u = z x x = y
  CHECK(c.w() == Vec3d(0, 0, 1));
  CHECK(c.u() == Vec3d(1, 0, 0));
  CHECK(c.v() == Vec3d(0, 1, 0));
}

TEST_CASE("orthographic rays start on the eye plane at pixel centres, row 0 at the top") {
  const Camera c = looking_down_minus_z(Projection::orthographic);
  const reference::CameraRays<double> rays(c, c.eye);  // anchored at the eye: rays start on the eye plane
  // view_height 4, aspect 2 -> the image spans x in [-4, 4], y in [-2, 2];
  // pixel (0, 0) is the top-left: centre at x = -4 + 1 = -3, y = 2 - 1 = 1
  const auto r00 = rays.ray(0, 0);
  CHECK(r00.origin.x == doctest::Approx(-3.0));
  CHECK(r00.origin.y == doctest::Approx(1.0));
  CHECK(r00.origin.z == doctest::Approx(10.0));
  CHECK(r00.direction == Vec3d(0, 0, -1));
  // pixel (3, 1) is bottom-right: x = 3, y = -1
  const auto r31 = rays.ray(3, 1);
  CHECK(r31.origin.x == doctest::Approx(3.0));
  CHECK(r31.origin.y == doctest::Approx(-1.0));
}

TEST_CASE("perspective rays leave the eye through the pixel centres of the fov_y frustum") {
  const Camera c = looking_down_minus_z(Projection::perspective);
  const reference::CameraRays<double> rays(c, c.eye);  // anchored at the eye: rays start on the eye plane
  // fov_y 90 -> tan(45) = 1; pixel (0, 0): sx = -0.75, sy = 0.5, aspect 2
  // -> direction ~ (-0.75 * 2, 0.5, -1) normalised
  const auto r = rays.ray(0, 0);
  const double n = std::sqrt(1.5 * 1.5 + 0.25 + 1);
  CHECK(r.origin == c.eye);
  CHECK(r.direction.x == doctest::Approx(-1.5 / n));
  CHECK(r.direction.y == doctest::Approx(0.5 / n));
  CHECK(r.direction.z == doctest::Approx(-1 / n));
  CHECK(length(r.direction) == doctest::Approx(1.0));
}

TEST_CASE("the reference camera matches an independent long-double camera at oblique angles") {
  for (Projection p : {Projection::orthographic, Projection::perspective}) {
    Camera c;
    c.eye = {7.5, -3.25, 4.0};
    c.center = {0.3, 0.2, -0.1};
    c.up = {0.1, 0.2, 1.0};
    c.projection = p;
    c.view_height = 3.5;
    c.fov_y = 37;
    c.width = 13;
    c.height = 9;
    const reference::CameraRays<double> rays(c, c.eye);  // anchored at the eye: rays start on the eye plane
    for (int py = 0; py < c.height; py += 4)
      for (int px = 0; px < c.width; px += 3) {
        const auto r = rays.ray(px, py);
        const test::RayL e = test::camera_ray_l(c, px, py);
        INFO("projection ", int(p), " pixel ", px, ",", py);
        for (int a = 0; a < 3; ++a) {
          CHECK(r.origin[a] == doctest::Approx(double(e.o[a])).epsilon(1e-12));
          CHECK(r.direction[a] == doctest::Approx(double(e.d[a])).epsilon(1e-12));
        }
      }
  }
}

TEST_CASE("camera input errors name the key") {
  auto expect_error = [](Camera c, const char* key) {
    INFO("key ", key);
    try {
      c.validate("camera");
      FAIL("expected an InputError");
    } catch (const InputError& e) {
      CHECK(std::string(e.what()).find(std::string("camera.") + key) != std::string::npos);
    }
  };
  const Camera good = looking_down_minus_z(Projection::perspective);
  CHECK_NOTHROW(good.validate());
  Camera c = good;
  c.center = c.eye;
  expect_error(c, "center");
  c = good;
  c.up = {0, 0, 2};  // parallel to w
  expect_error(c, "up");
  c = good;
  c.up = {0, 0, 0};
  expect_error(c, "up");
  c = good;
  c.eye.x = std::numeric_limits<double>::quiet_NaN();
  expect_error(c, "eye");
  c = good;
  c.center.y = std::numeric_limits<double>::infinity();
  expect_error(c, "center");
  for (double fov : {0.0, 180.0, -5.0, 200.0}) {
    c = good;
    c.fov_y = fov;
    expect_error(c, "fov_y");
  }
  c = looking_down_minus_z(Projection::orthographic);
  c.view_height = 0;
  expect_error(c, "view_height");
  c.view_height = -1;
  expect_error(c, "view_height");
  c = good;
  c.width = 0;
  expect_error(c, "width");
}

TEST_CASE("the default camera frames a box of any size: spacing 1e-8 renders the image of spacing 1") {
  // A 9^3 box of spacing 1e-8 (8e-8 world units) was framed by the radius floor of 1e-6: a
  // speck in a 32x32 image, exit 0. Everything scaled by s (spacing, the default step of one
  // voxel, opacity_unit_distance and the default camera's distance) keeps every ray's
  // samples and optical depths, so the image must be the image of spacing 1
  auto scene_at = [](double spacing, const Vec3d& origin) {
    auto v = std::make_shared<Volume>(DataType::float32, Grid{{9, 9, 9}, {spacing, spacing, spacing}, origin});
    for (std::uint64_t k = 0; k < 9; ++k)
      for (std::uint64_t j = 0; j < 9; ++j)
        for (std::uint64_t i = 0; i < 9; ++i) v->set_value(i, j, k, double(i) + 0.5 * double(j * k) - double(k));
    char unit[32];
    std::snprintf(unit, sizeof unit, "%.17g", 2 * spacing);
    return make_scene(v, R"({"transfer": {"points": [[-8, 0, 0, 1, 0], [4, 1, 0.5, 0, 0.4], [40, 1, 1, 1, 0.9]],
                                          "opacity_unit_distance": )" + std::string(unit) + R"(},
                            "camera": {"width": 32, "height": 32}, "render": {"early_termination": 1}})");
  };
  const Scene unit = scene_at(1, {0, 0, 0});
  for (const auto& at : {std::pair<double, Vec3d>{1e-8, {0, 0, 0}}, {1e-8, {-4e-8, 1e-7, 3e-8}}, {1e-30, {0, 0, 0}},
                         {1e20, {0, 0, 0}}}) {
    // (not a structured binding: INFO captures these in a lambda, which clang refuses for bindings)
    const double spacing = at.first;
    const Vec3d origin = at.second;
    const Scene tiny = scene_at(spacing, origin);
    // The eye is the unit box's, scaled: distance from the centre = s x the unit box's
    const double d_unit = length(unit.camera.eye - unit.camera.center);
    CHECK(length(tiny.camera.eye - tiny.camera.center) == doctest::Approx(spacing * d_unit).epsilon(1e-12));
    for (const test::Backend& b : test::backends()) {
      if (b.is_float() && spacing < 1e-20) continue;  // (float renderers refuse lengths under 1e-30)
      INFO(b.name << ", spacing " << spacing << ", origin " << origin.x);
      const Image a = b.render(unit).image, c = b.render(tiny).image;
      // The unit image holds something to compare: a visible box on a black background
      float alpha_max = 0, diff = 0;
      for (std::size_t i = 0; i < a.rgba().size(); ++i) {
        if (i % 4 == 3) alpha_max = std::max(alpha_max, a.rgba()[i]);
        diff = std::max(diff, std::abs(a.rgba()[i] - c.rgba()[i]));
      }
      CHECK(alpha_max > 0.3f);
      CHECK(diff <= (b.is_float() ? 2e-4f : 1e-6f));
    }
  }
}

}  // TEST_SUITE
