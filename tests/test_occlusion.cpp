// Local ambient occlusion (docs/model.md section 7): the occlusion coefficient f of the
// ambient term against closed forms, on the double and float oracles and every OpenCL device.
#include <doctest/doctest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "occlusion_directions.h"
#include "support/backends.h"
#include "support/scenes.h"
#include "volcast/error.h"

using namespace volcast;

TEST_SUITE("occlusion") {

namespace {

using test::field_volume;

Camera looking_down(double x, double y, double z) {
  Camera c;
  c.eye = {x, y, z};
  c.center = {x, y, z - 1};
  c.up = {0, 1, 0};
  c.projection = Projection::orthographic;
  c.view_height = 0.01;
  c.width = c.height = 1;
  return c;
}

double tol(const test::Backend& b) { return b.is_float() ? 2e-5 : 3e-7; }

}  // namespace

TEST_CASE("the occlusion directions are the spherical Fibonacci set: unit, z evenly spaced, longitudes a golden angle apart") {
  for (int n : {1, 2, 16, 256}) {
    const std::vector<Vec3d> d = occlusion_directions(n);
    REQUIRE(d.size() == std::size_t(n));
    for (int i = 0; i < n; ++i) {
      CHECK(length(d[std::size_t(i)]) == doctest::Approx(1).epsilon(1e-15));
      CHECK(d[std::size_t(i)].z == doctest::Approx(1 - (2.0 * i + 1) / n).epsilon(1e-15));
    }
  }
  // The longitudes advance by the golden angle pi (3 - sqrt(5))
  const std::vector<Vec3d> d = occlusion_directions(5);
  for (int i = 1; i < 5; ++i) {
    const double r0 = std::hypot(d[std::size_t(i - 1)].x, d[std::size_t(i - 1)].y), r1 = std::hypot(d[std::size_t(i)].x, d[std::size_t(i)].y);
    const double turn = std::remainder(std::atan2(d[std::size_t(i)].y, d[std::size_t(i)].x) -
                                           std::atan2(d[std::size_t(i - 1)].y, d[std::size_t(i - 1)].x),
                                       2 * 3.14159265358979323846);
    CHECK(r0 > 0);
    CHECK(r1 > 0);
    CHECK(std::remainder(turn - 3.14159265358979323846 * (3 - std::sqrt(5.0)), 2 * 3.14159265358979323846) ==
          doctest::Approx(0).scale(1).epsilon(1e-12));
  }
}

TEST_CASE("in a homogeneous medium each sample's f is the mean of (1 - a)^(l_i / u), l_i = min(R, the box exit along d_i)") {
  // Opacity a per unit u everywhere (constant transfer function over a ramp in x, so the
  // gradient is 1 and every sample is fully shaded); no lights: the colour is f ka Ia c.
  // Down z through the centre of the 41^3 box, x and y are 20 from the faces, beyond R.
  const double a = 0.08, u = 1.0, R = 6, step = 0.5;
  const Rgba c{0.9, 0.6, 0.3, a};
  Scene s;
  s.volume = field_volume({41, 41, 41}, [](double x, double, double) { return x; });
  s.transfer = TransferFunction::from_points({{0, c}, {40, c}}, u);
  s.camera = looking_down(20, 20, 60);
  s.render.step = step;
  s.render.early_termination = 1;
  s.render.shading = true;
  s.render.gradient_threshold = 0.5;
  s.ambient = {1, 1, 1};
  s.material.ka = 0.8;
  for (int n : {1, 16}) {
    s.render.ambient_occlusion = AmbientOcclusion{R, n};
    const std::vector<Vec3d> dirs = occlusion_directions(n);
    // The composite of the 80 midpoint segments from z = 40 down to z = 0
    double want[4] = {0, 0, 0, 0}, T = 1;
    const double alpha = 1 - std::pow(1 - a, step / u);
    for (int k = 0; k < 80; ++k) {
      const double z = 40 - (k + 0.5) * step;
      double f = 0;
      for (const Vec3d& d : dirs) {
        double l = R;
        if (d.z > 0) l = std::min(l, (40 - z) / d.z);
        if (d.z < 0) l = std::min(l, -z / d.z);
        f += std::pow(1 - a, l / u);
      }
      f /= double(n);
      for (int ch = 0; ch < 3; ++ch) want[ch] += T * (f * 0.8 * (ch == 0 ? c.r : ch == 1 ? c.g : c.b)) * alpha;
      T *= 1 - alpha;
    }
    want[3] = 1 - T;
    for (const test::Backend& b : test::backends()) {
      INFO("backend ", b.name, ", ", n, " directions");
      const Image img = b.render(s).image;
      for (int ch = 0; ch < 4; ++ch) CHECK(img.pixel(0, 0)[ch] == doctest::Approx(want[ch]).epsilon(tol(b)));
    }
  }
}

TEST_CASE("without ambient_occlusion f = 1: the image is the unoccluded one to the bit, and occlusion darkens it") {
  Scene s;
  s.volume = field_volume({20, 20, 20}, [](double x, double y, double z) { return (x + 2 * y + 3 * z) / 120; });
  s.transfer = TransferFunction::from_points({{0, {1, 0.5, 0.2, 0}}, {0.5, {0.2, 0.6, 1, 0.3}}, {1, {1, 1, 1, 0.6}}});
  s.camera.eye = {40, 30, 50};
  s.camera.center = {9.5, 9.5, 9.5};
  s.camera.width = s.camera.height = 12;
  Light light;
  light.type = Light::Type::directional;
  light.direction = {-1, -0.5, -0.7};
  s.lights = {light};
  for (const test::Backend& b : test::backends()) {
    INFO("backend ", b.name);
    const Image plain = b.render(s).image;
    Scene o = s;
    o.render.ambient_occlusion = AmbientOcclusion{4, 8};
    const Image occluded = b.render(o).image;
    double sum_plain = 0, sum_occluded = 0;
    for (std::size_t i = 0; i < plain.rgba().size(); i += 4) {
      sum_plain += plain.rgba()[i];
      sum_occluded += occluded.rgba()[i];
      CHECK(occluded.rgba()[i] <= plain.rgba()[i] + 1e-6f);  // f <= 1 only darkens
      CHECK(occluded.rgba()[i + 3] == plain.rgba()[i + 3]);   // and changes no opacity
    }
    CHECK(sum_occluded < 0.99 * sum_plain);
  }
}

TEST_CASE("at an isosurface f is the share of the hemisphere that sees no surface within R") {
  // v = 10 - |z - 10|: the iso 7 surface is the planes z = 7 and z = 13. From an eye at
  // z = 12 (inside, between them) looking down, the ray hits z = 7 facing up; a hemisphere
  // direction of height d_z meets z = 13 at 6 / d_z, within R = 12 when d_z >= 1/2: of the
  // 16 directions, |z_i| = 1/16, 3/16, ..., 15/16 twice, half are below 1/2, so f = 1/2.
  // Alone on the lower plane (eye below it, looking up at z = 7 from beneath), f = 1.
  Scene s;
  s.volume = field_volume({31, 31, 21}, [](double, double, double z) { return 10 - std::abs(z - 10); });
  s.transfer = TransferFunction::from_points({{0, {0.8, 0.6, 0.4, 1}}, {10, {0.8, 0.6, 0.4, 1}}});
  s.render.mode = RenderMode::isosurface;
  s.render.iso_value = 7;
  s.render.step = 0.25;
  s.ambient = {0.5, 0.5, 0.5};
  s.material.ka = 0.6;
  s.material.ks = 0;  // no Whitted mirror: the hit's own colour alone
  s.render.ambient_occlusion = AmbientOcclusion{12, 16};
  const double plain[3] = {0.6 * 0.5 * 0.8, 0.6 * 0.5 * 0.6, 0.6 * 0.5 * 0.4};  // ka Ia c
  for (const test::Backend& b : test::backends()) {
    INFO("backend ", b.name);
    s.camera = looking_down(15, 15, 12);
    Image img = b.render(s).image;
    for (int ch = 0; ch < 3; ++ch) CHECK(img.pixel(0, 0)[ch] == doctest::Approx(0.5 * plain[ch]).epsilon(tol(b)));
    s.camera.eye = {15, 15, -5};
    s.camera.center = {15, 15, 0};
    img = b.render(s).image;
    for (int ch = 0; ch < 3; ++ch) CHECK(img.pixel(0, 0)[ch] == doctest::Approx(plain[ch]).epsilon(tol(b)));
  }
}

TEST_CASE("ambient_occlusion reads an object of radius and directions and refuses bad values, naming the key") {
  const std::string vol = R"("volume": {"generator": "sphere", "dims": [8, 8, 8]})";
  auto error = [&](const std::string& ao) -> std::string {
    try {
      parse_scene("{" + vol + R"(, "render": {"ambient_occlusion": )" + ao + "}}", "s.json", "");
    } catch (const InputError& e) {
      return e.what();
    }
    return "(no error)";
  };
  const Scene ok = parse_scene("{" + vol + R"(, "render": {"ambient_occlusion": {"radius": 2.5, "directions": 12}}})", "s.json", "");
  REQUIRE(ok.render.ambient_occlusion);
  CHECK(ok.render.ambient_occlusion->radius == 2.5);
  CHECK(ok.render.ambient_occlusion->directions == 12);
  CHECK_FALSE(parse_scene("{" + vol + R"(, "render": {"ambient_occlusion": null}})", "s.json", "").render.ambient_occlusion);
  CHECK(error(R"({"radius": 0, "directions": 4})").find("render.ambient_occlusion.radius") != std::string::npos);
  CHECK(error(R"({"radius": -1, "directions": 4})").find("> 0") != std::string::npos);
  CHECK(error(R"({"radius": 1, "directions": 0})").find("render.ambient_occlusion.directions") != std::string::npos);
  CHECK(error(R"({"radius": 1, "directions": 257})").find("[1, 256]") != std::string::npos);
  CHECK(error(R"({"radius": 1, "directions": 2.5})").find("render.ambient_occlusion.directions") != std::string::npos);
  CHECK(error(R"({"radius": 1})").find("render.ambient_occlusion.directions: is required") != std::string::npos);
  CHECK(error(R"({"radius": 1, "directions": 4, "samples": 3})").find("unknown key 'samples'") != std::string::npos);
  CHECK(error(R"(3)").find("render.ambient_occlusion") != std::string::npos);
}

}  // TEST_SUITE
