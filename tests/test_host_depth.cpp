// Opaque geometry from the host (docs/model.md section 10) against closed forms, on the
// double and float oracles and every OpenCL device (one ray per work-item and packets): a
// surface at t_h ends the primary ray, so a homogeneous medium gives 1 - (1 - a)^(L / unit)
// with L the chord up to the surface, and the pixel is the volume over the host's colour.
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "support/backends.h"
#include "support/scenes.h"
#include "volcast/error.h"

using namespace volcast;

TEST_SUITE("host depth") {

namespace {

const Rgba kMedium{0.9, 0.5, 0.2, 0.1};
constexpr double kInf = std::numeric_limits<double>::infinity();

// A homogeneous box [0, 16]^3 seen from (8, 8, 40) looking down -z, n x n pixels: orthographic
// 6 units tall, or perspective of 10 degrees (every ray enters the top face and leaves the
// bottom one)
Scene cube(Projection projection, int n) {
  Scene s = test::homogeneous_scene(Grid{{17, 17, 17}, {1, 1, 1}, {0, 0, 0}}, kMedium);
  Camera& c = s.camera;
  c.eye = {8, 8, 40};
  c.center = {8, 8, 0};
  c.up = {0, 1, 0};
  c.projection = projection;
  c.view_height = 6;
  c.fov_y = 10;
  c.width = c.height = n;
  s.render.step = 0.7;  // segments never line up with the surface: the last one is short
  return s;
}

// The t at which pixel (px, py)'s primary ray reaches the plane z = h (Camera::ray)
double t_at_height(const Camera& c, int px, int py, double h) {
  const Camera::Ray r = c.ray(px, py);
  return (h - r.origin.z) / r.direction.z;
}

// Per pixel a surface at one of several heights (above the box, inside it, below it, none),
// so neighbouring lanes of a packet end at different depths
double surface_height(int px, int py) {
  const double heights[] = {20, 13.3, 9.1, 5, 2.2, -1, kInf};
  return heights[std::size_t(px + 3 * py) % 7];
}

std::shared_ptr<HostLayer> layer_for(const Camera& c, bool colour) {
  auto layer = std::make_shared<HostLayer>();
  for (int py = 0; py < c.height; ++py)
    for (int px = 0; px < c.width; ++px) {
      const double h = surface_height(px, py);
      layer->depth.push_back(std::isinf(h) ? float(kInf) : float(t_at_height(c, px, py, h)));
      if (colour) {
        const float a = float(0.25 + 0.5 * ((px + py) % 2));  // premultiplied
        for (float v : {0.6f * a, 0.3f * a, 0.1f * a, a}) layer->rgba.push_back(v);
      }
    }
  return layer;
}

double tol(const test::Backend& b) { return b.is_float() ? 3e-5 : 3e-7; }

}  // namespace

TEST_CASE("a host surface ends the chord: L up to the surface, both projections, with and without its colour") {
  for (const test::Backend& b : test::backends()) {
    for (Projection projection : {Projection::orthographic, Projection::perspective})
      for (bool colour : {false, true})
        for (bool background : {false, true}) {
          INFO("backend ", b.name, ", ", to_string(projection), colour ? ", host colour" : ", depth only",
               background ? ", background" : "");
          Scene s = cube(projection, 9);
          if (background) s.render.background = Vec3d(0.1, 0.2, 0.3);
          const auto layer = layer_for(s.camera, colour);
          Scene over = s;
          over.host = layer;
          const Image img = b.render(over).image;
          for (int py = 0; py < 9; ++py)
            for (int px = 0; px < 9; ++px) {
              INFO("pixel ", px, ", ", py);
              const double h = surface_height(px, py);
              const double t_in = t_at_height(s.camera, px, py, 16);
              const double t_end = std::isinf(h) ? t_at_height(s.camera, px, py, 0) : t_at_height(s.camera, px, py, std::max(h, 0.0));
              const double L = std::max(0.0, t_end - t_in);
              const double A = 1 - std::pow(1 - kMedium.a, L), T = 1 - A;
              const std::size_t i = std::size_t(py) * 9 + std::size_t(px);
              const double ha = colour ? layer->rgba[4 * i + 3] : 0, hr = colour ? layer->rgba[4 * i] : 0;
              double r = kMedium.r * A + T * hr, alpha = 1 - T * (1 - ha);
              if (background) {
                r += T * (1 - ha) * 0.1;
                alpha = 1;
              }
              const float* p = img.pixel(px, py);
              CHECK(p[0] == doctest::Approx(r).epsilon(tol(b)));
              CHECK(p[3] == doctest::Approx(alpha).epsilon(tol(b)));
              // The depth: the volume's where it reaches 1 - T >= 0.5, else the host's
              if (A < 0.49) CHECK(img.depth(px, py) == doctest::Approx(double(layer->depth[i])).epsilon(1e-6));
              if (A > 0.51) CHECK(img.depth(px, py) < layer->depth[i]);
            }
        }
  }
}

TEST_CASE("projections and isosurfaces stop at the host surface; the rays behind it see nothing") {
  // f = z, seen from below looking up +z: the ray meets z = 0 first
  const auto ramp = test::field_volume({5, 5, 17}, [](double, double, double z) { return z; });
  Scene s;
  s.volume = ramp;
  s.transfer = TransferFunction::from_points({{0, {1, 1, 1, 0}}, {16, {1, 1, 1, 1}}});
  s.camera.eye = {2, 2, -40};
  s.camera.center = {2, 2, 0};
  s.camera.up = {0, 1, 0};
  s.camera.projection = Projection::orthographic;
  s.camera.view_height = 0.01;
  s.camera.width = s.camera.height = 1;
  s.render.step = 0.3;
  auto surface_at = [](double z) {
    auto layer = std::make_shared<HostLayer>();
    layer->depth = {float(z + 40)};
    layer->rgba = {0.0f, 0.25f, 0.0f, 0.5f};
    return layer;
  };
  for (const test::Backend& b : test::backends()) {
    INFO("backend ", b.name);
    // mip over [0, 5]: the maximum is f at the surface, 5, classified to a = 5 / 16
    Scene mip = s;
    mip.render.mode = RenderMode::mip;
    mip.host = surface_at(5);
    Image img = b.render(mip).image;
    const double a = 5.0 / 16;
    CHECK(img.pixel(0, 0)[0] == doctest::Approx(a).epsilon(tol(b)));
    CHECK(img.pixel(0, 0)[1] == doctest::Approx(a + (1 - a) * 0.25).epsilon(tol(b)));
    CHECK(img.pixel(0, 0)[3] == doctest::Approx(1 - (1 - a) * 0.5).epsilon(tol(b)));
    // average over [0, 5]: 2.5
    mip.render.mode = RenderMode::average;
    img = b.render(mip).image;
    CHECK(img.pixel(0, 0)[0] == doctest::Approx(2.5 / 16).epsilon(tol(b)));
    CHECK(img.depth(0, 0) == doctest::Approx(40 + 2.5).epsilon(1e-6));
    // The isosurface f = 7.5 lies behind a surface at z = 5: the host's colour and depth show
    Scene iso = s;
    iso.render.mode = RenderMode::isosurface;
    iso.render.iso_value = 7.5;
    iso.host = surface_at(5);
    img = b.render(iso).image;
    CHECK(img.pixel(0, 0)[1] == doctest::Approx(0.25).epsilon(1e-6));
    CHECK(img.pixel(0, 0)[3] == doctest::Approx(0.5).epsilon(1e-6));
    CHECK(img.depth(0, 0) == doctest::Approx(45).epsilon(1e-6));
    // ... and in front of one at z = 10: the surface is hit at z = 7.5, opaque
    iso.host = surface_at(10);
    img = b.render(iso).image;
    CHECK(img.pixel(0, 0)[3] == 1.0f);
    CHECK(img.depth(0, 0) == doctest::Approx(47.5).epsilon(1e-5));
  }
}

TEST_CASE("a host surface in front of the box leaves the host's pixel; a far one changes nothing") {
  for (const test::Backend& b : test::backends()) {
    INFO("backend ", b.name);
    Scene s = cube(Projection::perspective, 4);
    const RenderResult plain = b.render(s);
    // Beyond the box: every chord is whole, the image is the volume's to the bit
    auto far = std::make_shared<HostLayer>();
    far->depth.assign(16, 1000.0f);
    Scene over = s;
    over.host = far;
    const RenderResult beyond = b.render(over);
    CHECK(beyond.image.rgba() == plain.image.rgba());
    CHECK(beyond.image.depth() == plain.image.depth());
    // At the eye (t = 0): nothing of the volume, no samples taken
    auto near = std::make_shared<HostLayer>();
    near->depth.assign(16, 0.0f);
    near->rgba.assign(64, 0.5f);
    over.host = near;
    const RenderResult front = b.render(over);
    for (float v : front.image.rgba()) CHECK(v == 0.5f);
    for (float z : front.image.depth()) CHECK(z == 0.0f);
    CHECK(front.stats.samples == 0);
  }
}

TEST_CASE("a host layer of the wrong size or with bad values is refused, naming the pixel") {
  Scene s = cube(Projection::orthographic, 3);
  auto refuse = [&](const HostLayer& layer, const std::string& part) {
    Scene over = s;
    over.host = std::make_shared<HostLayer>(layer);
    for (const test::Backend& b : test::backends()) {
      INFO("backend ", b.name, ": ", part);
      CHECK_THROWS_WITH_AS(b.render(over), doctest::Contains(part.c_str()), InputError);
    }
  };
  HostLayer good;
  good.depth.assign(9, 10.0f);
  HostLayer l = good;
  l.depth.resize(8);
  refuse(l, "the depth has 8 values; the image of 3 x 3 pixels needs 9");
  l = good;
  l.depth[4] = std::nanf("");
  refuse(l, "at pixel (1, 1)");
  l = good;
  l.depth[5] = -0.5f;
  refuse(l, "depth -0.500000 at pixel (2, 1); expected t >= 0");
  l = good;
  l.rgba.assign(35, 0.0f);
  refuse(l, "the colour has 35 values; the image needs 4 x 9 = 36");
  l.rgba.assign(36, 0.0f);
  l.rgba[4 * 7 + 3] = 1.5f;
  refuse(l, "colour A = 1.500000 at pixel (1, 2); expected an alpha in [0, 1]");
  l.rgba[4 * 7 + 3] = 1.0f;
  l.rgba[0] = float(kInf);
  refuse(l, "colour R = inf at pixel (0, 0); expected a finite premultiplied colour");
}

TEST_CASE("Camera::ray is the model's primary ray: its depth convention is the renderers'") {
  // A ray's Z from the renderer (the first 1 - T >= 0.5 sample) lies on Camera::ray
  for (Projection projection : {Projection::orthographic, Projection::perspective}) {
    Scene s = cube(projection, 5);
    s.camera.eye = {30, -20, 35};
    const Camera::Ray r = s.camera.ray(4, 1);
    CHECK(length(r.direction) == doctest::Approx(1).epsilon(1e-15));
    // The direction of pixel (2, 2) of an odd image is the view direction
    const Camera::Ray mid = s.camera.ray(2, 2);
    const Vec3d w = normalize(s.camera.center - s.camera.eye);
    CHECK(dot(mid.direction, w) == doctest::Approx(1).epsilon(1e-15));
    if (projection == Projection::perspective) CHECK(r.origin == s.camera.eye);
    else CHECK(std::abs(dot(r.origin - s.camera.eye, w)) < 1e-12);
    // The oracle's depth of that pixel is a t along that ray inside the box
    const Image img = test::render_scalar(s).image;
    const double t = img.depth(4, 1);
    REQUIRE(std::isfinite(t));
    const Vec3d p = r.origin + t * r.direction;
    for (int a = 0; a < 3; ++a) {
      CHECK(p[a] >= -1e-4);
      CHECK(p[a] <= 16 + 1e-4);
    }
  }
}

}  // TEST_SUITE
