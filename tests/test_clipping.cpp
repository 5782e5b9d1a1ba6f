// Clip planes and the crop box (docs/model.md section 3) against closed forms, on the double
// and float oracles and every OpenCL device: the chord is cut analytically, so a homogeneous
// medium gives exactly 1 - (1 - a)^(L / unit) with L what the clip keeps.
#include <doctest/doctest.h>

#include <cmath>
#include <memory>
#include <string>

#include "support/backends.h"
#include "support/scenes.h"
#include "volcast/error.h"

using namespace volcast;

TEST_SUITE("clipping") {

namespace {

const Rgba kMedium{0.9, 0.5, 0.2, 0.1};

// A homogeneous 16^3 box [0, 16]^3, looked at straight down -z through (x, y) by one pixel
Scene homogeneous_cube(double x, double y) {
  Scene s = test::homogeneous_scene(Grid{{17, 17, 17}, {1, 1, 1}, {0, 0, 0}}, kMedium);
  Camera& c = s.camera;
  c.eye = {x, y, 40};
  c.center = {x, y, 0};
  c.up = {0, 1, 0};
  c.projection = Projection::orthographic;
  c.view_height = 0.01;
  c.width = c.height = 1;
  s.render.step = 0.7;  // segments never line up with the cuts: the last one of each piece is short
  return s;
}

double tol(const test::Backend& b) { return b.is_float() ? 2e-5 : 3e-7; }

// The pixel of a homogeneous chord of kept length L: C = c A, A = 1 - (1 - a)^L (unit 1)
void check_length(const test::Backend& b, const Scene& s, double L) {
  const Image img = b.render(s).image;
  const double A = 1 - std::pow(1 - kMedium.a, L);
  CHECK(img.pixel(0, 0)[0] == doctest::Approx(kMedium.r * A).epsilon(tol(b)));
  CHECK(img.pixel(0, 0)[1] == doctest::Approx(kMedium.g * A).epsilon(tol(b)));
  CHECK(img.pixel(0, 0)[3] == doctest::Approx(A).epsilon(tol(b)));
}

ClipPlane plane(Vec3d point, Vec3d normal) {
  ClipPlane p;
  p.point = point;
  p.normal = normal;
  return p;
}

}  // namespace

TEST_CASE("a clip plane keeps the chord on its normal's side: L from the plane, oblique or parallel to the ray") {
  for (const test::Backend& b : test::backends()) {
    INFO("backend ", b.name);
    // n = (0, 0, -1) through z = 5 keeps z <= 5: L = 5
    Scene s = homogeneous_cube(8, 8);
    s.render.clip_planes = {plane({8, 8, 5}, {0, 0, -1})};
    check_length(b, s, 5);
    // Oblique, n = (0.3, 0, -1) through (8, 8, 5), seen at x = 10: z <= 5 + 0.3 * 2 = 5.6
    s = homogeneous_cube(10, 8);
    s.render.clip_planes = {plane({8, 8, 5}, {0.3, 0, -1})};
    check_length(b, s, 5.6);
    // Two planes: also z >= 1.5 (n = (0, 0, 2), unnormalised): L = 5.6 - 1.5
    s.render.clip_planes.push_back(plane({0, 0, 1.5}, {0, 0, 2}));
    check_length(b, s, 4.1);
    // Parallel to the ray (n . d = 0): the whole chord on the kept side, nothing on the other
    s = homogeneous_cube(10, 8);
    s.render.clip_planes = {plane({8, 0, 0}, {1, 0, 0})};
    check_length(b, s, 16);
    s.render.clip_planes = {plane({12, 0, 0}, {1, 0, 0})};
    check_length(b, s, 0);
  }
}

TEST_CASE("the crop box keeps its inside, or cut away leaves the two pieces around it") {
  for (const test::Backend& b : test::backends()) {
    INFO("backend ", b.name);
    Scene s = homogeneous_cube(8, 8);
    CropBox box;
    box.min = {0, 0, 3};
    box.max = {16, 16, 11};
    s.render.crop = box;
    check_length(b, s, 8);
    s.render.crop->invert = true;  // [0, 3] and [11, 16]
    check_length(b, s, 8);
    s.render.crop->min.z = -5;  // the box covers the bottom: [11, 16] alone
    check_length(b, s, 5);
    s.render.crop->min = {9, 9, 3};  // the ray misses the box: nothing is cut away
    check_length(b, s, 16);
    s.render.crop->invert = false;  // and nothing is kept
    check_length(b, s, 0);
  }
}

TEST_CASE("projections over a cut-away chord take both pieces: mip, minip and the length-weighted average") {
  // f = z on [0, 16], the box cutting away (6, 12) along the ray: kept [0, 6] and [12, 16]
  Scene s = homogeneous_cube(8, 8);
  s.volume = test::field_volume({17, 17, 17}, [](double, double, double z) { return z; });
  s.transfer = TransferFunction::from_points({{0, {1, 1, 1, 0}}, {16, {1, 1, 1, 1}}});  // a = f / 16
  CropBox box;
  box.min = {0, 0, 6};
  box.max = {16, 16, 12};
  box.invert = true;
  s.render.crop = box;
  for (const test::Backend& b : test::backends()) {
    INFO("backend ", b.name);
    s.render.mode = RenderMode::average;  // (int_0^6 z dz + int_12^16 z dz) / 10 = 7.4
    CHECK(b.render(s).image.pixel(0, 0)[3] == doctest::Approx(7.4 / 16).epsilon(tol(b)));
    s.render.mode = RenderMode::mip;  // the top of the upper piece, z = 16, 24 from the eye
    RenderResult r = b.render(s);
    CHECK(r.image.pixel(0, 0)[3] == doctest::Approx(1.0).epsilon(tol(b)));
    CHECK(r.image.depth(0, 0) == doctest::Approx(24).epsilon(tol(b)));
    s.render.crop->min.z = -1;  // cut away z < 12: the mip is still 16, the minip 12
    s.render.mode = RenderMode::minip;
    r = b.render(s);
    CHECK(r.image.pixel(0, 0)[3] == doctest::Approx(12.0 / 16).epsilon(tol(b)));
    CHECK(r.image.depth(0, 0) == doctest::Approx(28).epsilon(tol(b)));
    s.render.crop->min.z = 6;
  }
}

TEST_CASE("a clipped isosurface is searched from the cut: the surface is found below it and missed above it") {
  // f = z, iso 4.3: seen from above, a plane keeping z <= 6 leaves the surface; one keeping
  // z <= 3 cuts it away (the ray starts below it, where f < iso all the way down)
  Scene s = homogeneous_cube(4, 4);
  s.volume = test::field_volume({9, 9, 11}, [](double, double, double z) { return z; });
  s.transfer = TransferFunction::from_points({{0, {0.8, 0.6, 0.4, 1}}, {10, {0.8, 0.6, 0.4, 1}}});
  s.render.mode = RenderMode::isosurface;
  s.render.iso_value = 4.3;
  s.render.step = 0.25;
  for (const test::Backend& b : test::backends()) {
    INFO("backend ", b.name);
    s.render.clip_planes = {plane({0, 0, 6}, {0, 0, -1})};
    RenderResult r = b.render(s);
    CHECK(r.image.pixel(0, 0)[3] == 1.0f);
    CHECK(r.image.depth(0, 0) == doctest::Approx(40 - 4.3).epsilon(tol(b)));
    s.render.clip_planes = {plane({0, 0, 3}, {0, 0, -1})};
    r = b.render(s);
    CHECK(r.image.pixel(0, 0)[3] == 0.0f);
    CHECK(std::isinf(r.image.depth(0, 0)));
  }
}

TEST_CASE("clip_planes and crop refuse bad values, naming the key") {
  const std::string vol = R"({"volume": {"generator": "sphere", "dims": [8, 8, 8]}, "render": )";
  auto error = [&](const std::string& render) -> std::string {
    try {
      parse_scene(vol + render + "}", "s.json", "");
    } catch (const InputError& e) {
      return e.what();
    }
    return "(no error)";
  };
  CHECK(error(R"({"clip_planes": {"point": [0, 0, 0]}})").find("render.clip_planes: expected an array") != std::string::npos);
  CHECK(error(R"({"clip_planes": [{"point": [0, 0, 0]}]})").find("render.clip_planes[0].normal: is required") != std::string::npos);
  CHECK(error(R"({"clip_planes": [{"point": [0, 0, 0], "normal": [0, 0, 0]}]})").find("render.clip_planes[0].normal") != std::string::npos);
  CHECK(error(R"({"clip_planes": [{"point": [0, 0], "normal": [0, 0, 1]}]})").find("render.clip_planes[0].point") != std::string::npos);
  CHECK(error(R"({"clip_planes": [{"point": [0, 0, 0], "normal": [0, 0, 1], "side": 1}]})").find("unknown key 'side'") != std::string::npos);
  std::string nine = "[";
  for (int i = 0; i < 9; ++i) nine += std::string(i ? ", " : "") + R"({"point": [0, 0, 0], "normal": [0, 0, 1]})";
  CHECK(error(R"({"clip_planes": )" + nine + "]}").find("at most 8 planes, got 9") != std::string::npos);
  CHECK(error(R"({"crop": {"min": [0, 0, 0], "max": [1, 0, 1]}})").find("render.crop: min must be below max on every axis; on y") != std::string::npos);
  CHECK(error(R"({"crop": {"min": [0, 0, 0]}})").find("render.crop.max: is required") != std::string::npos);
  CHECK(error(R"({"crop": {"min": [0, 0, 0], "max": [1, 1, 1], "invert": 1}})").find("render.crop.invert") != std::string::npos);
  const Scene ok = parse_scene(vol + R"({"crop": {"min": [0, 0, 0], "max": [1, 1, 1], "invert": true}, "clip_planes": []})" + "}", "s.json", "");
  REQUIRE(ok.render.crop);
  CHECK(ok.render.crop->invert);
  CHECK(ok.render.clip_planes.empty());
}

}  // TEST_SUITE
