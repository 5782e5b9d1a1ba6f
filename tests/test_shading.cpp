// Shading, shadows, projections, isosurfaces, Whitted recursion and depth against closed
// forms (docs/model.md sections 7 to 10), on the double and float oracles and every OpenCL
// device (tests/support/backends.h): the kernel is held to mathematics, not only to the oracle.
#include <doctest/doctest.h>

#include <cmath>
#include <memory>

#include "reference/shading.h"
#include "support/analytic.h"
#include "support/backends.h"
#include "support/scenes.h"
#include "support/tolerances.h"

using namespace volcast;

TEST_SUITE("shading") {

namespace {

constexpr double kPiD = 3.14159265358979323846;

using test::field_volume;

// Colour (0.8, 0.6, 0.4) everywhere, opacity a(x) = x / 10 over [0, 10]
TransferFunction grey_ramp() {
  return TransferFunction::from_points({{0, {0.8, 0.6, 0.4, 0}}, {10, {0.8, 0.6, 0.4, 1}}});
}

// Orthographic camera looking straight down -z at (cx, cy), covering a small square.
Camera top_down(double cx, double cy, double z, int n, double view) {
  Camera c;
  c.eye = {cx, cy, z};
  c.center = {cx, cy, 0};
  c.up = {0, 1, 0};
  c.projection = Projection::orthographic;
  c.view_height = view;
  c.width = c.height = n;
  return c;
}

// The iso plane z = iso of f = z (9 x 9 x 11), seen straight down through (4, 4) by n x n pixels
Scene iso_plane(double iso, int n, double view) {
  Scene s;
  s.volume = field_volume({9, 9, 11}, [](double, double, double z) { return z; });
  s.transfer = grey_ramp();
  s.camera = top_down(4, 4, 20, n, view);
  s.render.mode = RenderMode::isosurface;
  s.render.iso_value = iso;
  return s;
}

// Relative: images store float, so even the double oracle is compared to float rounding
double tol(const test::Backend& b) { return b.is_float() ? 2e-5 : 3e-7; }

}  // namespace

TEST_CASE("an isosurface of a linear ramp is a plane lit exactly ka Ia c + I kd c (N.L)") {
  for (const test::Backend& prec : test::backends()) {
    Scene s;
    s.volume = field_volume({9, 9, 11}, [](double, double, double z) { return z; });  // f = z
    s.transfer = grey_ramp();
    s.camera = top_down(4, 4, 20, 5, 4);
    s.render.mode = RenderMode::isosurface;
    s.render.iso_value = 4.3;
    s.material.ka = 0.2;
    s.material.kd = 0.7;
    s.material.ks = 0;
    s.ambient = {0.5, 0.5, 0.5};
    const double theta = 0.6;  // the light travels at 0.6 rad from -z
    Light light;
    light.type = Light::Type::directional;
    light.direction = {-std::sin(theta), 0, -std::cos(theta)};
    light.intensity = {1.5, 1.0, 0.5};
    s.lights = {light};
    INFO("backend ", prec.name);
    const Image img = prec.render(s).image;
    // -> plane z = 4.3, N = (0, 0, 1), N.L = cos(theta); depth 20 - 4.3 from the eye plane
    const double c[3] = {0.8, 0.6, 0.4}, I[3] = {1.5, 1.0, 0.5};
    for (int y = 0; y < 5; ++y)
      for (int x = 0; x < 5; ++x) {
        for (int ch = 0; ch < 3; ++ch)
          CHECK(img.pixel(x, y)[ch] == doctest::Approx(0.2 * 0.5 * c[ch] + I[ch] * 0.7 * c[ch] * std::cos(theta)).epsilon(tol(prec)));
        CHECK(img.pixel(x, y)[3] == 1.0f);
        CHECK(img.depth(x, y) == doctest::Approx(15.7).epsilon(tol(prec)));
      }
  }
}

TEST_CASE("a point light shows the exact 1/d^2 falloff and Cook-Torrance at normal incidence is ks F0 / (pi m^2)") {
  for (const test::Backend& prec : test::backends()) {
    INFO("backend ", prec.name);
    auto render_centre = [&](double height, const Material& m) {
      Scene s;
      s.volume = field_volume({9, 9, 11}, [](double, double, double z) { return z; });
      s.transfer = grey_ramp();
      s.camera = top_down(4, 4, 20, 1, 1);  // one ray, straight down through (4, 4)
      s.render.mode = RenderMode::isosurface;
      s.render.iso_value = 4.0;
      s.render.max_depth = 0;
      s.material = m;
      Light light;
      light.position = {4, 4, 4.0 + height};  // straight above the hit: N = V = L
      light.intensity = {2, 2, 2};
      s.lights = {light};
      return prec.render(s).image.pixel(0, 0)[0];
    };
    // Diffuse only: I kd c / d^2
    Material diffuse;
    diffuse.ka = 0;
    diffuse.kd = 0.7;
    diffuse.ks = 0;
    const double near = render_centre(2.0, diffuse), far = render_centre(5.0, diffuse);
    CHECK(near == doctest::Approx(2 * 0.7 * 0.8 / 4.0).epsilon(tol(prec)));
    CHECK(near / far == doctest::Approx(25.0 / 4.0).epsilon(tol(prec)));
    // Specular only, Cook-Torrance at normal incidence: F = F0, D = 1 / m^2, G = 1
    Material spec;
    spec.ka = 0;
    spec.kd = 0;
    spec.ks = 0.5;
    spec.roughness = 0.4;
    spec.ior = 1.5;  // F0 = (0.5 / 2.5)^2 = 0.04
    CHECK(render_centre(2.0, spec) == doctest::Approx(2.0 / 4.0 * 0.5 * 0.04 / (kPiD * 0.16)).epsilon(tol(prec)));
    // Blinn-Phong at normal incidence: N.H = 1, spec = ks
    spec.model = SpecularModel::blinn_phong;
    CHECK(render_centre(2.0, spec) == doctest::Approx(2.0 / 4.0 * 0.5).epsilon(tol(prec)));
  }
}

TEST_CASE("Blinn-Phong at an oblique half vector is ks (N.H)^shininess for whole, odd, fractional and zero powers") {
  // One ray straight down onto the iso plane z = 4 (N = V = +z), a point light off to the
  // side: L = (3, 0, 4) / 5 from the hit, H = normalize(L + V), spec = I ks (N.H)^n / d^2.
  // The kernels take whole powers by repeated squaring and the rest by powr: both branches,
  // and n = 0 (x^0 = 1, as std::pow; powr(0, 0) would be NaN).
  const Vec3d L{0.6, 0, 0.8}, H = normalize(L + Vec3d{0, 0, 1});
  for (const test::Backend& prec : test::backends())
    for (double n : {7.0, 32.0, 7.5, 0.0}) {
      INFO("backend ", prec.name, ", shininess ", n);
      Scene s = iso_plane(4.0, 1, 1);
      s.render.max_depth = 0;
      s.material.model = SpecularModel::blinn_phong;
      s.material.ka = s.material.kd = 0;
      s.material.ks = 0.5;
      s.material.shininess = n;
      Light light;
      light.position = {4 + 3, 4, 4 + 4};  // d = 5
      light.intensity = {2, 2, 2};
      s.lights = {light};
      const double expected = 2.0 / 25.0 * 0.5 * std::pow(H.z, n);
      CHECK(prec.render(s).image.pixel(0, 0)[0] == doctest::Approx(expected).epsilon(tol(prec)));
    }
}

TEST_CASE("Cook-Torrance terms match a hand computation at an oblique angle") {
  // N = z, V at 30 degrees, L at 50 degrees on the other side, in the xz plane
  const double v = 30 * kPiD / 180, l = 50 * kPiD / 180;
  const Vec3d N{0, 0, 1}, V{std::sin(v), 0, std::cos(v)}, L{-std::sin(l), 0, std::cos(l)};
  const Vec3d H = normalize(L + V);  // 10 degrees from N towards -x: half of (50 - 30)
  const double nh = std::cos(10 * kPiD / 180), vh = std::cos(40 * kPiD / 180);
  CHECK(dot(N, H) == doctest::Approx(nh));
  CHECK(dot(V, H) == doctest::Approx(vh));
  const double m = 0.3, f0 = 0.04, ks = 1;
  const double F = f0 + (1 - f0) * std::pow(1 - vh, 5);
  const double tan2 = std::pow(std::tan(10 * kPiD / 180), 2);
  const double D = std::exp(-tan2 / (m * m)) / (m * m * std::pow(nh, 4));
  const double G = std::min({1.0, 2 * nh * std::cos(v) / vh, 2 * nh * std::cos(l) / vh});
  CHECK(reference::cook_torrance_specular(std::cos(v), std::cos(l), nh, vh, ks, f0, m) ==
        doctest::Approx(F * D * G / (kPiD * std::cos(v))).epsilon(1e-12));
  // Grazing view: N.V -> 0 is guarded, finite
  CHECK(std::isfinite(reference::cook_torrance_specular(0.0, 0.5, 0.7, 0.7, 1.0, 0.04, 0.3)));
}

TEST_CASE("a shadow ray through a medium of known optical depth attenuates by exactly (1 - a)^(L / u)") {
  const Vec3d lo{0, 0, 0}, hi{10, 10, 10}, p{5, 5, 3};
  const double a = 0.2, unit = 0.5;
  auto alpha = [&](const Vec3d&, double d) { return reference::segment_alpha(a, d, unit); };
  // A directional light along +z: 7 units of medium to the top face
  CHECK(reference::shadow_transmittance(p, Vec3d(0, 0, 1), HUGE_VAL, lo, hi, 0.3, 1.0, alpha) ==
        doctest::Approx(std::pow(1 - a, 7 / unit)).epsilon(1e-12));
  // A point light inside the volume 2.5 units away: only those 2.5 units
  CHECK(reference::shadow_transmittance(p, Vec3d(0, 0, 1), 2.5, lo, hi, 0.7, 1.0, alpha) ==
        doctest::Approx(std::pow(1 - a, 2.5 / unit)).epsilon(1e-12));
  // No occluder: exactly 1
  auto clear = [](const Vec3d&, double) { return 0.0; };
  CHECK(reference::shadow_transmittance(p, Vec3d(0, 0, 1), HUGE_VAL, lo, hi, 0.3, 1.0, clear) == 1.0);
  // Float, oblique: 7 / cos units
  const Vec3f L = normalize(Vec3f(0.3f, 0.0f, 1.0f));
  auto alpha_f = [&](const Vec3f&, float d) { return reference::segment_alpha(0.2f, d, 0.5f); };
  CHECK(reference::shadow_transmittance(Vec3f(p), L, HUGE_VALF, Vec3f(lo), Vec3f(hi), 0.3f, 1.0f, alpha_f) ==
        doctest::Approx(std::pow(1 - a, (7 / L.z) / unit)).epsilon(1e-5));
}

TEST_CASE("shadows darken lit samples behind an occluder and never brighten any") {
  Scene s;
  s.volume = field_volume({17, 17, 17}, [](double x, double y, double z) {
    return std::sqrt((x - 8) * (x - 8) + (y - 8) * (y - 8) + (z - 8) * (z - 8)) < 5 ? 10.0 : 0.0;
  });
  s.transfer = TransferFunction::from_points({{0, {1, 1, 1, 0}}, {10, {1, 1, 1, 0.3}}});
  s.camera = top_down(8, 8, 40, 16, 16);
  Light light;
  light.type = Light::Type::directional;
  light.direction = {0.3, 0.2, -1};
  s.lights = {light};
  const Image lit = test::render_scalar(s).image;
  s.render.shadows = true;
  const Image shadowed = test::render_scalar(s).image;
  int darker = 0;
  for (std::size_t i = 0; i < lit.rgba().size(); ++i) {
    CHECK(shadowed.rgba()[i] <= lit.rgba()[i] + 1e-7f);
    darker += shadowed.rgba()[i] < lit.rgba()[i] - 1e-4f;
  }
  CHECK(darker > 10);
}

TEST_CASE("a homogeneous volume with shading on equals the unshaded image: finite, no black") {
  for (const test::Backend& prec : test::backends()) {
    Scene s = test::homogeneous_scene(Grid{{9, 7, 5}, {1, 1, 1}, {0, 0, 0}}, {0.9, 0.5, 0.2, 0.3}, 1.0);
    s.camera.eye = {20, 15, 12};
    s.camera.center = {4, 3, 2};
    s.camera.up = {0, 0, 1};
    s.camera.width = s.camera.height = 16;
    const Image plain = prec.render(s).image;
    Light light;
    light.position = {4, 3, 30};
    s.lights = {light};
    s.render.shadows = true;
    const Image shaded = prec.render(s).image;
    // -> |grad| = 0 everywhere: w = 0, the unshaded colour exactly
    CHECK(plain.rgba() == shaded.rgba());
    for (float v : shaded.rgba()) CHECK(std::isfinite(v));
  }
}

TEST_CASE("MIP, MinIP and average of a linear ramp are its far end, near end and chord midpoint") {
  // f = 8 - 0.6 z on z in [0, 10] (decreasing upwards), viewed from above in perspective
  for (const test::Backend& prec : test::backends()) {
    for (RenderMode mode : {RenderMode::mip, RenderMode::minip, RenderMode::average}) {
      Scene s;
      s.volume = field_volume({11, 11, 11}, [](double, double, double z) { return 8 - 0.6 * z; });
      s.transfer = TransferFunction::from_points({{0, {0, 0, 0, 0}}, {10, {1, 0.5, 0.25, 1}}});
      s.camera.eye = {5.5, 4.5, 25};
      s.camera.center = {5, 5, 0};
      s.camera.up = {0, 1, 0};
      s.camera.fov_y = 20;
      s.camera.width = s.camera.height = 9;
      s.render.mode = mode;
      s.render.step = 0.7;
      INFO("mode ", to_string(mode), " backend ", prec.name);
      const Image img = prec.render(s).image;
      const long double lo[3] = {0, 0, 0}, hi[3] = {10, 10, 10};
      int hits = 0;
      for (int py = 0; py < 9; ++py)
        for (int px = 0; px < 9; ++px) {
          const test::RayL r = test::camera_ray_l(s.camera, px, py);
          const auto [t0, t1] = test::chord_l(r, lo, hi);
          if (!(t1 > t0)) continue;
          ++hits;
          auto f_at = [&](long double t) { return double(8 - 0.6L * (r.o[2] + t * r.d[2])); };
          // mip: the largest value is at the far (lowest) end; minip: the near end; average: the middle
          const long double t = mode == RenderMode::mip ? t1 : mode == RenderMode::minip ? t0 : (t0 + t1) / 2;
          const double x = f_at(t), a = x / 10;
          const float* p = img.pixel(px, py);
          CHECK(p[3] == doctest::Approx(a).epsilon(tol(prec) * 10));
          CHECK(p[0] == doctest::Approx(a * a).epsilon(tol(prec) * 10));
          CHECK(p[1] == doctest::Approx(a * a * 0.5).epsilon(tol(prec) * 10));
          CHECK(img.depth(px, py) == doctest::Approx(double(t)).epsilon(tol(prec) * 10));
        }
      CHECK(hits > 40);
    }
  }
}

TEST_CASE("composite depth is the midpoint of the segment where 1 - T first reaches 0.5") {
  // A slab z in [0, 8] of a = 0.1 per unit, step 1, from above: T after n segments = 0.9^n;
  // 1 - 0.9^n >= 0.5 first at n = 7 -> the 7th segment spans depth [12 + 6, 12 + 7]
  Scene s = test::homogeneous_scene(Grid{{9, 9, 9}, {1, 1, 1}, {0, 0, 0}}, {1, 1, 1, 0.1}, 1.0);
  s.camera = top_down(4, 4, 20, 3, 2);
  s.render.step = 1;
  const Image img = test::render_scalar(s).image;
  CHECK(img.depth(1, 1) == doctest::Approx(18.5));
  // An almost transparent medium never reaches 0.5: infinity; a miss too
  s.transfer = TransferFunction::from_points({{0, {1, 1, 1, 0.01}}, {2, {1, 1, 1, 0.01}}});
  s.camera = top_down(4, 4, 20, 3, 40);
  const Image thin = test::render_scalar(s).image;
  CHECK(std::isinf(thin.depth(1, 1)));
  CHECK(std::isinf(thin.depth(0, 0)));
}

namespace {

// f = |z - 5| on z in [0, 10]: the iso value 3 gives the planes z = 2 and z = 8; trilinear
// interpolation is exact because the kink lies on the voxel plane z = 5.
Scene two_planes() {
  Scene s;
  s.volume = field_volume({21, 7, 11}, [](double, double, double z) { return std::abs(z - 5); });
  s.transfer = TransferFunction::from_points({{0, {0.8, 0.6, 0.4, 1}}, {10, {0.8, 0.6, 0.4, 1}}});
  s.render.mode = RenderMode::isosurface;
  s.render.iso_value = 3;
  s.render.step = 0.25;
  s.render.iso_refinements = 4;
  return s;
}

}  // namespace

TEST_CASE("Whitted: a mirror shows the second surface's shaded colour; max_depth 0 removes it") {
  const double phi = 40 * kPiD / 180;
  for (const test::Backend& prec : test::backends()) {
    INFO("backend ", prec.name);
    Scene s = two_planes();
    // Between the planes, looking down at phi from the vertical, towards +x
    s.camera.projection = Projection::orthographic;
    s.camera.eye = {4, 3, 5};
    s.camera.center = s.camera.eye + Vec3d(std::sin(phi), 0, -std::cos(phi));
    s.camera.up = {0, 1, 0};
    s.camera.view_height = 0.5;
    s.camera.width = s.camera.height = 3;
    s.material.ka = 0.3;
    s.material.kd = 0.6;
    s.material.ks = 0.5;
    s.material.roughness = 0.05;  // highlights are exp(-tan^2 / m^2) ~ 1e-23 here: none
    s.ambient = {1, 1, 1};
    Light down, up;
    down.type = up.type = Light::Type::directional;
    down.direction = {0, 0, -1};  // lights the lower plane from above
    down.intensity = {1, 0.5, 0.25};
    up.direction = {0, 0, 1};     // lights the upper plane from below
    up.intensity = {0.25, 0.5, 1};
    s.lights = {down, up};
    const double c[3] = {0.8, 0.6, 0.4};
    // -> lower plane A: ka c + I_down kd c (N.L = 1); upper plane B: ka c + I_up kd c
    double A[3], B[3];
    for (int ch = 0; ch < 3; ++ch) {
      A[ch] = 0.3 * c[ch] + down.intensity[ch] * 0.6 * c[ch];
      B[ch] = 0.3 * c[ch] + up.intensity[ch] * 0.6 * c[ch];
    }
    s.render.max_depth = 1;
    const Image one = prec.render(s).image;
    s.render.max_depth = 0;
    const Image zero = prec.render(s).image;
    for (int ch = 0; ch < 3; ++ch) {
      // max_depth 1: A + ks B (B's own reflection is past max_depth: black)
      CHECK(one.pixel(1, 1)[ch] == doctest::Approx(A[ch] + 0.5 * B[ch]).epsilon(tol(prec)));
      CHECK(zero.pixel(1, 1)[ch] == doctest::Approx(A[ch]).epsilon(tol(prec)));
    }
    // Depth is the primary hit: 3 / cos(phi) from the eye plane
    CHECK(one.depth(1, 1) == doctest::Approx(3 / std::cos(phi)).epsilon(tol(prec)));
  }
}

TEST_CASE("Whitted: a transmitted ray bends by Snell's law at a flat interface") {
  // From above the box, through the upper plane z = 8 (leaving f > iso: eta = ior) to the
  // lower plane z = 2, lit by a point light between the planes whose falloff depends on
  // where the bent ray lands.
  const double phi = 30 * kPiD / 180, ior = 1.2;
  const double theta = std::asin(ior * std::sin(phi));  // Snell: sin(theta) = ior sin(phi)
  for (const test::Backend& prec : test::backends()) {
    INFO("backend ", prec.name);
    Scene s = two_planes();
    s.camera.projection = Projection::orthographic;
    const Vec3d A{4, 3, 8};  // where the centre ray meets the upper plane
    const Vec3d d{std::sin(phi), 0, -std::cos(phi)};
    s.camera.eye = A - 10.0 * d;
    s.camera.center = A;
    s.camera.up = {0, 1, 0};
    s.camera.view_height = 0.01;
    s.camera.width = s.camera.height = 1;
    s.material.ka = 0;
    s.material.kd = 1;
    s.material.ks = 0;
    s.material.kt = 0.7;
    s.material.ior = ior;
    s.render.max_depth = 1;
    Light light;
    light.position = {9, 3, 5};
    light.intensity = {9, 9, 9};
    s.lights = {light};
    // -> B = A + 6 (tan(theta), 0, -1); the light is below A's plane (N.L < 0 there)
    const Vec3d B{A.x + 6 * std::tan(theta), 3, 2};
    const Vec3d to_light = light.position - B;
    const double dist = length(to_light), n_dot_l = to_light.z / dist;
    const double expected = 0.7 * 9 * 1.0 * 0.8 * n_dot_l / (dist * dist);
    const Image img = prec.render(s).image;
    CHECK(img.pixel(0, 0)[0] == doctest::Approx(expected).epsilon(tol(prec) * 10));
    // Without the bend the ray would land at x = 4 + 6 tan(phi): a clearly different value
    const Vec3d straight{A.x + 6 * std::tan(phi), 3, 2};
    const Vec3d ts = light.position - straight;
    CHECK(std::abs(expected - 0.7 * 9 * 0.8 * (ts.z / length(ts)) / dot(ts, ts)) > 1e-3);
    // Binary shadows: a light above the upper plane lights A directly, but the upper plane
    // hides it from B -> the pixel is A's own colour alone
    s.lights[0].position = {9, 3, 9.5};
    const Vec3d a_to_light = s.lights[0].position - A;
    const double a_dist = length(a_to_light);
    const double a_local = 9 * 1.0 * 0.8 * (a_to_light.z / a_dist) / (a_dist * a_dist);
    s.render.shadows = true;
    CHECK(prec.render(s).image.pixel(0, 0)[0] == doctest::Approx(a_local).epsilon(tol(prec) * 10));
    s.render.shadows = false;
    CHECK(prec.render(s).image.pixel(0, 0)[0] > a_local + 1e-3);
  }
}

TEST_CASE("refraction obeys Snell's law and reports total internal reflection") {
  const Vec3d N{0, 0, 1};
  const double phi = 0.5;
  const Vec3d D{std::sin(phi), 0, -std::cos(phi)};
  const auto T = reference::refract(D, N, 1 / 1.33);
  REQUIRE(T);
  CHECK(T->x == doctest::Approx(std::sin(phi) / 1.33));  // sin(theta) = sin(phi) / n
  CHECK(length(*T) == doctest::Approx(1.0));
  // From glass to air beyond the critical angle: no transmitted ray
  CHECK_FALSE(reference::refract(Vec3d{std::sin(1.2), 0, -std::cos(1.2)}, N, 1.5));
  // Reflection mirrors the normal component
  const Vec3d R = reference::reflect(D, N);
  CHECK(R.x == doctest::Approx(D.x));
  CHECK(R.z == doctest::Approx(-D.z));
}

TEST_CASE("the isosurface search is exact for a field linear along the ray") {
  auto f = [](double t) { return 2.0 + 0.37 * t; };
  for (int refinements : {0, 3, 8})
    for (double step : {0.3, 1.0, 4.0}) {
      const auto t = reference::find_iso_hit(0.5, 20.0, step, 5.0, refinements, f);
      REQUIRE(t);
      CHECK(*t == doctest::Approx(3.0 / 0.37).epsilon(1e-12));
    }
  CHECK_FALSE(reference::find_iso_hit(0.0, 1.0, 0.3, 100.0, 8, f));
}

TEST_CASE("the transmitted highlight: a light straight behind a plane seen head-on adds I kt (1 - F0) / d^2") {
  // The plane z = 4.3 of f = z seen from above (V = N = +z); a point light below it, on the
  // axis (L = -N): H' = N, N.H' = 1, F = F0. No mirror (ks 0); the transmitted ray finds
  // nothing below (black), so the pixel is ka Ia c plus the highlight.
  for (const test::Backend& prec : test::backends()) {
    INFO("backend ", prec.name);
    Scene s = iso_plane(4.3, 3, 0.2);
    s.material.ka = 0.2;
    s.material.ks = 0;
    s.material.kt = 0.6;
    s.material.ior = 1.33;
    s.material.shininess = 20;
    s.ambient = {0.5, 0.5, 0.5};
    Light light;
    light.position = {4, 4, -10};
    light.intensity = {300, 200, 100};
    s.lights = {light};
    const double c[3] = {0.8, 0.6, 0.4}, I[3] = {300, 200, 100}, d = 14.3;
    const double F0 = std::pow((1.33 - 1) / (1.33 + 1), 2);
    const Image off = prec.render(s).image;
    s.material.transmitted_highlight = true;
    const Image on = prec.render(s).image;
    for (int ch = 0; ch < 3; ++ch) {
      CHECK(off.pixel(1, 1)[ch] == doctest::Approx(0.2 * 0.5 * c[ch]).epsilon(tol(prec)));
      CHECK(on.pixel(1, 1)[ch] == doctest::Approx(0.2 * 0.5 * c[ch] + I[ch] * 0.6 * (1 - F0) / (d * d)).epsilon(tol(prec)));
    }
  }
}

TEST_CASE("the transmitted highlight at an oblique light follows H' = sign(1 - beta) normalize(V + beta L)") {
  // A directional light shining up through the plane at theta from the normal, seen from
  // above: beta = eta behind / eta in front = 1 / ior (the viewer is in f > iso)
  const double theta = 0.35, ior = 1.5, kt = 0.7;
  for (double shininess : {7.0, 7.5}) {
    const double L[3] = {-std::sin(theta), 0, -std::cos(theta)}, beta = 1 / ior;
    double h[3] = {beta * L[0], beta * L[1], 1 + beta * L[2]};
    const double len = std::sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
    for (double& x : h) x /= len;  // sign(1 - beta) = +1
    const double F0 = std::pow((ior - 1) / (ior + 1), 2), F = F0 + (1 - F0) * std::pow(1 - std::abs(h[2]), 5);
    const double highlight = kt * (1 - F) * std::pow(h[2], shininess);
    for (const test::Backend& prec : test::backends()) {
      INFO("backend ", prec.name, ", shininess ", shininess);
      Scene s = iso_plane(4.3, 3, 0.2);
      s.material.ka = 0;
      s.material.ks = 0;
      s.material.kt = kt;
      s.material.ior = ior;
      s.material.shininess = shininess;
      s.material.transmitted_highlight = true;
      Light light;
      light.type = Light::Type::directional;
      light.direction = {std::sin(theta), 0, std::cos(theta)};  // travels up through the plane
      light.intensity = {1, 0.5, 0.25};
      s.lights = {light};
      const Image img = prec.render(s).image;
      const double I[3] = {1, 0.5, 0.25};
      for (int ch = 0; ch < 3; ++ch) CHECK(img.pixel(1, 1)[ch] == doctest::Approx(I[ch] * highlight).epsilon(tol(prec)));
    }
  }
}

}  // TEST_SUITE
