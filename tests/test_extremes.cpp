// Numerical stability at the extremes (part of issue 5): each case on the double and float
// oracle and on every OpenCL device, against a closed form or the double oracle.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include "reference/reference.h"
#include "support/devices.h"
#include "support/analytic.h"
#include "support/backends.h"
#include "support/scenes.h"
#include "support/temp_dir.h"
#include "volcast/devices.h"
#include "volcast/error.h"

#ifdef VOLCAST_WITH_OPENCL
#include "opencl/opencl_renderer.h"
#endif

using namespace volcast;

TEST_SUITE("extremes") {

namespace {

using test::all_finite;
using test::looking_down;
using test::render_everywhere;
using test::Rendered;

Scene homogeneous(const Grid& grid, Rgba rgba, double unit = 1.0) { return test::homogeneous_scene(grid, rgba, unit); }

}  // namespace

TEST_CASE("extremes: an empty volume gives exactly the background") {
  Scene s = homogeneous(Grid{{9, 9, 9}, {1, 1, 1}, {0, 0, 0}}, {1, 1, 1, 0});
  s.camera = looking_down({4, 4, 4}, 20, 12, 7, 5);
  for (bool bg : {false, true}) {
    if (bg) s.render.background = Vec3d(0.3, 0.6, 0.9);
    for (const Rendered& r : render_everywhere(s)) {
      INFO(r.backend, " background ", bg);
      for (int y = 0; y < 5; ++y)
        for (int x = 0; x < 7; ++x) {
          const float* p = r.image.pixel(x, y);
          CHECK(p[0] == (bg ? 0.3f : 0.0f));
          CHECK(p[1] == (bg ? 0.6f : 0.0f));
          CHECK(p[2] == (bg ? 0.9f : 0.0f));
          CHECK(p[3] == (bg ? 1.0f : 0.0f));
          CHECK(std::isinf(r.image.depth(x, y)));
        }
    }
  }
}

TEST_CASE("extremes: the opaque limit (optical depth 1e4) gives transmittance 0 and nothing non-finite") {
  // a per unit with -log(1 - a) * 8 = 1e4 over the chord of 8 -> a = 1 - exp(-1250)
  Scene s = homogeneous(Grid{{9, 9, 9}, {1, 1, 1}, {0, 0, 0}}, {0.5, 1.0, 2.0, 1 - 1e-300});
  s.camera = looking_down({4, 4, 4}, 20, 4, 4, 4);
  for (const Rendered& r : render_everywhere(s)) {
    INFO(r.backend);
    CHECK(all_finite(r.image));
    for (int y = 0; y < 4; ++y)
      for (int x = 0; x < 4; ++x) {
        CHECK(r.image.pixel(x, y)[3] == 1.0f);
        CHECK(r.image.pixel(x, y)[2] == doctest::Approx(2.0).epsilon(1e-6));
      }
  }
}

TEST_CASE("extremes: a step longer than the chord and chords that are not whole steps") {
  const Grid grid{{9, 9, 9}, {1, 1, 1}, {0, 0, 0}};
  for (double step : {100.0, 8.0, 3.0, 0.37}) {
    Scene s = homogeneous(grid, {1, 1, 1, 0.25});
    s.camera = looking_down({4, 4, 4}, 20, 4, 3, 3);
    s.render.step = step;
    // -> chord 8: A = 1 - 0.75^8 whatever the step
    const double A = 1 - std::pow(0.75, 8);
    for (const Rendered& r : render_everywhere(s)) {
      INFO(r.backend, " step ", step);
      CHECK(r.image.pixel(1, 1)[3] == doctest::Approx(A).epsilon(r.is_float ? 1e-5 : 1e-7));
    }
  }
}

TEST_CASE("extremes: opacity exactly 1 stops at the first segment at steps down to 1e-9; exactly 0 adds nothing") {
  Scene s = homogeneous(Grid{{9, 9, 9}, {1, 1, 1}, {0, 0, 0}}, {0.25, 0.5, 0.75, 1.0});
  s.camera = looking_down({4, 4, 4}, 20, 4, 2, 2);
  // Step 1e-9 (1.4e10 potential segments): every renderer refuses with a clear error, the
  // double oracle too (issue 19: the same 2^24 segments per ray everywhere, not hours)
  s.render.step = 1e-9;
  CHECK_THROWS_WITH_AS(test::render_scalar(s), doctest::Contains("2^24"), InputError);
  s.render.precision = Precision::float32;
  CHECK_THROWS_WITH_AS(test::render_scalar(s), doctest::Contains("2^24"), InputError);
  for (const DeviceInfo& d : test::devices_under_test()) {
    OpenClOptions o;
    o.device = std::to_string(d.index);
    CHECK_THROWS_WITH_AS(make_opencl_renderer(o)->render(s), doctest::Contains("2^24"), InputError);
  }
  // Step 1e-6 (1.4e7 potential segments, within 2^24) on every backend: exactly the first segment
  s.render.step = 1e-6;
  for (const Rendered& r : render_everywhere(s)) {
    INFO(r.backend);
    const float* p = r.image.pixel(0, 0);
    CHECK(p[0] == 0.25f);
    CHECK(p[1] == 0.5f);
    CHECK(p[3] == 1.0f);
  }
  Scene z = homogeneous(Grid{{9, 9, 9}, {1, 1, 1}, {0, 0, 0}}, {1, 1, 1, 0.0});
  z.camera = looking_down({4, 4, 4}, 20, 4, 2, 2);
  z.render.step = 1e-3;  // 8000 segments per ray, each exactly transparent
  for (const Rendered& r : render_everywhere(z)) {
    INFO(r.backend);
    for (int c = 0; c < 4; ++c) CHECK(r.image.pixel(1, 1)[c] == 0.0f);
  }
}

TEST_CASE("extremes: rays on the min and max faces and along edges agree, finite, on every backend") {
  // Box [0, 4]^3 seen straight down: 2x2 pixels over 8 units put the rays on the four
  // vertical edges; 2x1 pixels over 4 units put them on the faces x = 0 and x = 4
  const Grid grid{{5, 5, 5}, {1, 1, 1}, {0, 0, 0}};
  const double A = 1 - std::pow(0.8, 4);
  for (const auto& c : {std::tuple{8.0, 2, 2}, std::tuple{4.0, 2, 1}}) {
    // (named copies: a structured binding cannot be captured in C++17, and doctest's INFO captures)
    const double view = std::get<0>(c);
    const int w = std::get<1>(c), h = std::get<2>(c);
    Scene s = homogeneous(grid, {1, 1, 1, 0.2});
    s.camera = looking_down({2, 2, 0}, 10, view, w, h);
    for (const Rendered& r : render_everywhere(s)) {
      INFO(r.backend, " view ", view);
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) CHECK(r.image.pixel(x, y)[3] == doctest::Approx(A).epsilon(1e-6));
      CHECK(r.image.pixel(0, 0)[3] == r.image.pixel(w - 1, h - 1)[3]);
    }
  }
}

TEST_CASE("extremes: perspective at fov 1e-3 and 179 degrees matches the closed form") {
  const Grid grid{{9, 7, 11}, {1, 1.5, 0.8}, {-2, 1, 0.5}};
  const long double lo[3] = {-2, 1, 0.5}, hi[3] = {6, 10, 8.5};
  for (double fov : {1e-3, 179.0}) {
    Scene s = homogeneous(grid, {1, 1, 1, 0.3});
    s.camera.projection = Projection::perspective;
    s.camera.fov_y = fov;
    s.camera.center = {2, 5.5, 4.5};
    s.camera.eye = fov < 1 ? Vec3d(2.2, 5.3, 300) : Vec3d(2.2, 5.3, 10);
    s.camera.up = {0, 1, 0};
    s.camera.width = 9;
    s.camera.height = 7;
    for (const Rendered& r : render_everywhere(s)) {
      INFO(r.backend, " fov ", fov);
      CHECK(all_finite(r.image));
      for (int py = 0; py < 7; ++py)
        for (int px = 0; px < 9; ++px) {
          const long double L = test::chord_length_l(test::camera_ray_l(s.camera, px, py), lo, hi);
          const double expected = double(1 - std::pow(0.7L, L));
          // float directions at fov 179 are accurate to ~1e-7 rad; chords up to ~10 units
          CHECK(std::abs(r.image.pixel(px, py)[3] - expected) <= (r.is_float ? 2e-5 : 1e-6));
        }
    }
  }
}

TEST_CASE("extremes: volumes of 1x1x1 and 1xNx1 voxels are refused by every backend; 2x2x2 renders") {
  // A box of zero thickness (model 1) rendered an empty image with exit 0 (issue 19): now an
  // InputError naming the axis on every backend
  for (Dims d : {Dims{1, 1, 1}, Dims{1, 6, 1}, Dims{6, 6, 1}}) {
    Scene s = homogeneous(Grid{d, {1, 1, 1}, {0, 0, 0}}, {1, 1, 1, 0.4});
    CHECK_THROWS_WITH_AS(test::render_scalar(s), doctest::Contains("the volume has one voxel along"), InputError);
    for (const DeviceInfo& info : test::devices_under_test()) {
      OpenClOptions o;
      o.device = std::to_string(info.index);
      CHECK_THROWS_WITH_AS(make_opencl_renderer(o)->render(s), doctest::Contains("the volume has one voxel along"),
                           InputError);
    }
  }
  for (Dims d : {Dims{2, 2, 2}, Dims{2, 6, 2}}) {
    Scene s = homogeneous(Grid{d, {1, 1, 1}, {0, 0, 0}}, {1, 1, 1, 0.4});
    // Looking along -x obliquely so thin boxes still have chords where they have extent
    s.camera.eye = {5, 1.3, 0.7};
    s.camera.center = {0.5, 0.5 * double(d[1] - 1), 0.5};
    s.camera.up = {0, 0, 1};
    s.camera.width = 8;
    s.camera.height = 6;
    s.camera.fov_y = 60;
    std::vector<Rendered> all = render_everywhere(s);
    for (const Rendered& r : all) {
      INFO(r.backend, " dims ", d[0], "x", d[1], "x", d[2]);
      CHECK(all_finite(r.image));
      // Every backend agrees with the double oracle
      CHECK(diff_images(all[0].image, r.image).max_abs <= 1e-5);
    }
  }
}

TEST_CASE("extremes: HDR colour 1e4 and denormal opacities survive unclamped into the EXR") {
  test::TempDir dir;
  Scene s = homogeneous(Grid{{5, 5, 5}, {1, 1, 1}, {0, 0, 0}}, {1e4, 1e4, 1e4, 0.5});
  s.camera = looking_down({2, 2, 2}, 10, 2, 2, 2);
  for (const Rendered& r : render_everywhere(s)) {
    INFO(r.backend);
    write_exr(r.image, dir.file("hdr.exr"));
    const Image back = read_exr(dir.file("hdr.exr"));
    // -> A = 1 - 0.5^4, C = 1e4 A: far above 1, kept
    CHECK(back.pixel(0, 0)[0] == doctest::Approx(1e4 * (1 - 0.0625)).epsilon(1e-5));
  }
  // A denormal opacity (1e-40 in float) gives a tiny positive alpha, never NaN
  Scene d = homogeneous(Grid{{5, 5, 5}, {1, 1, 1}, {0, 0, 0}}, {1, 1, 1, 1e-40});
  d.camera = looking_down({2, 2, 2}, 10, 2, 2, 2);
  for (const Rendered& r : render_everywhere(d)) {
    INFO(r.backend);
    CHECK(all_finite(r.image));
    CHECK(r.image.pixel(0, 0)[3] >= 0.0f);
    CHECK(r.image.pixel(0, 0)[3] < 1e-30f);
  }
}

TEST_CASE("extremes: scaling the world by 1e-6 and 1e6 (opacity unit too) gives the same image") {
  auto scaled = [](double k) {
    Scene s = homogeneous(Grid{{9, 7, 11}, {k, 1.5 * k, 0.8 * k}, {-2 * k, k, 0.5 * k}}, {0.9, 0.5, 2, 0.3}, 0.7 * k);
    s.camera.center = Vec3d(2.1, 5.4, 4.3) * k;
    s.camera.eye = s.camera.center + Vec3d(14, -9, 6.5) * k;
    s.camera.up = {0, 0.2, 1};
    s.camera.fov_y = 50;
    s.camera.width = 12;
    s.camera.height = 9;
    s.render.step = 0.37 * k;
    return s;
  };
  const std::vector<Rendered> unit = render_everywhere(scaled(1));
  for (double k : {1e-6, 1e6}) {
    const std::vector<Rendered> other = render_everywhere(scaled(k));
    REQUIRE(other.size() == unit.size());
    for (std::size_t i = 0; i < unit.size(); ++i) {
      INFO(unit[i].backend, " scale ", k);
      CHECK(diff_images(unit[i].image, other[i].image).max_abs <= (unit[i].is_float ? 2e-5 : 1e-9));
    }
  }
}

TEST_CASE("extremes: image sizes 1x1, 1x4097 and 8191x3 on every backend") {
  for (const auto& size : {std::pair{1, 1}, std::pair{1, 4097}, std::pair{8191, 3}}) {
    const int w = size.first, h = size.second;
    // Orthographic, oblique, framing the box along the image's long side: sizes that are
    // not multiples of any work-group or tile size (a perspective view at aspect 2730 would
    // test grazing-ray precision instead, not the dispatch)
    Scene s = homogeneous(Grid{{9, 9, 9}, {1, 1, 1}, {0, 0, 0}}, {1, 0.5, 0.25, 0.2});
    s.camera.eye = {20, 15, 12};
    s.camera.center = {4, 4, 4};
    s.camera.up = {0, 0, 1};
    s.camera.projection = Projection::orthographic;
    s.camera.view_height = h > w ? 16.0 : 16.0 * h / w;
    s.camera.width = w;
    s.camera.height = h;
    std::vector<Rendered> all = render_everywhere(s);
    for (const Rendered& r : all) {
      INFO(r.backend, " ", w, "x", h);
      REQUIRE(r.image.width() == w);
      CHECK(diff_images(all[0].image, r.image).max_abs <= 2e-5);
    }
    int hit = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) hit += all[0].image.pixel(x, y)[3] > 0;
    CHECK(hit > (w * h) / 4);  // the box fills a good part of the image
  }
}

TEST_CASE("extremes: cameras inside, on a face and 1e5 and 1e6 volume sizes away keep positions to 0.01 voxel") {
  // f = z on a box [0, 10]^3: the MIP of a ray is the z of its far or near end, a direct
  // read-out of where the renderer puts its samples
  auto v = std::make_shared<Volume>(DataType::float32, Grid{{11, 11, 11}, {1, 1, 1}, {0, 0, 0}});
  for (std::uint64_t k = 0; k < 11; ++k)
    for (std::uint64_t j = 0; j < 11; ++j)
      for (std::uint64_t i = 0; i < 11; ++i) v->set_value(i, j, k, double(k));
  const long double lo[3] = {0, 0, 0}, hi[3] = {10, 10, 10};
  struct View {
    const char* name;
    Projection projection;
    double distance;  // eye from the box centre, in box sizes
    double fov_or_height;
  };
  const View views[] = {{"inside", Projection::perspective, 0.2, 60},
                        {"on a face", Projection::perspective, 0.5, 40},
                        {"1e5 away, perspective", Projection::perspective, 1e5, 7.0 / 1e6 * 57.2957795},
                        {"1e6 away, perspective", Projection::perspective, 1e6, 7.0 / 1e7 * 57.2957795},
                        {"1e6 away, orthographic", Projection::orthographic, 1e6, 9}};
  for (const View& view : views) {
    Scene s;
    s.volume = v;
    s.transfer = TransferFunction::from_points({{0, {1, 1, 1, 0}}, {10, {1, 1, 1, 1}}});
    s.render.mode = RenderMode::mip;
    s.render.step = 0.5;
    const Vec3d centre{5, 5, 5}, dir = normalize(Vec3d(0.3, -0.2, 1));
    s.camera.center = centre + Vec3d(0.1, 0.2, -0.3);
    s.camera.eye = view.distance == 0.5 ? Vec3d(5, 5, 10) : centre + (view.distance * 10) * dir;
    s.camera.up = {0, 1, 0};
    s.camera.projection = view.projection;
    s.camera.fov_y = view.fov_or_height;
    s.camera.view_height = view.fov_or_height;
    s.camera.width = 7;
    s.camera.height = 5;
    for (const Rendered& r : render_everywhere(s)) {
      INFO(r.backend, " camera ", std::string(view.name));
      int hits = 0;
      for (int py = 0; py < 5; ++py)
        for (int px = 0; px < 7; ++px) {
          const test::RayL ray = test::camera_ray_l(s.camera, px, py);
          const auto [t0, t1] = test::chord_l(ray, lo, hi);
          if (!(t1 > t0)) continue;
          ++hits;
          // -> the largest z over the chord, at one of its ends; a = x / 10 premultiplied
          const long double z = std::max(ray.o[2] + t0 * ray.d[2], ray.o[2] + t1 * ray.d[2]);
          const double a = double(z) / 10;
          CHECK(std::abs(r.image.pixel(px, py)[3] - a) <= 0.001);  // 0.01 voxel of z
        }
      CHECK(hits > 10);
    }
  }
}

TEST_CASE("extremes: anisotropic spacing 1:1:10 renders as its isotropically resampled equivalent") {
  // A: 9 x 9 x 4 voxels at spacing (1, 1, 10); B: A resampled to spacing 1 (9 x 9 x 31) by
  // trilinear interpolation. A's trilinear field is linear between its z planes, which are
  // voxel planes of B, so B's trilinear field is the same function: the images must agree.
  auto f = [](double x, double y, double z) { return std::sin(0.7 * x) * std::cos(0.5 * y) + 0.03 * z; };
  auto a = std::make_shared<Volume>(DataType::float32, Grid{{9, 9, 4}, {1, 1, 10}, {0, 0, 0}});
  for (std::uint64_t k = 0; k < 4; ++k)
    for (std::uint64_t j = 0; j < 9; ++j)
      for (std::uint64_t i = 0; i < 9; ++i) a->set_value(i, j, k, f(double(i), double(j), 10.0 * double(k)));
  auto b = std::make_shared<Volume>(DataType::float32, Grid{{9, 9, 31}, {1, 1, 1}, {0, 0, 0}});
  for (std::uint64_t k = 0; k < 31; ++k) {
    const std::uint64_t k0 = std::min<std::uint64_t>(k / 10, 2);
    const double t = (double(k) - 10.0 * double(k0)) / 10.0;
    for (std::uint64_t j = 0; j < 9; ++j)
      for (std::uint64_t i = 0; i < 9; ++i)
        b->set_value(i, j, k, (1 - t) * a->value(i, j, k0) + t * a->value(i, j, k0 + 1));
  }
  Scene s;
  s.transfer = TransferFunction::from_points({{-1, {0, 0, 1, 0.02}}, {0, {0, 1, 0, 0.05}}, {2, {1, 0, 0, 0.2}}});
  s.camera.eye = {30, 20, 45};
  s.camera.center = {4, 4, 15};
  s.camera.up = {0, 0, 1};
  s.camera.width = 16;
  s.camera.height = 12;
  s.render.step = 0.5;
  s.volume = a;
  const std::vector<Rendered> ra = render_everywhere(s);
  s.volume = b;
  const std::vector<Rendered> rb = render_everywhere(s);
  for (std::size_t i = 0; i < ra.size(); ++i) {
    INFO(ra[i].backend);
    // B's voxels are float-rounded blends of A's: agreement to float rounding of the values
    CHECK(diff_images(ra[i].image, rb[i].image).max_abs <= 2e-5);
  }
}

TEST_CASE("early termination 1 is exact even when T falls below float's 2^-25") {
  // 64 unit segments of opacity 0.5 straight down, over a background of 1e6: T = 2^-64, so
  // the background adds 1e6 * 2^-64 = 5e-14; stopping at T = 2^-25 would add 0.03
  Scene s = homogeneous(Grid{{3, 3, 65}, {1, 1, 1}, {0, 0, 0}}, {0.25, 0.5, 1.0, 0.5});
  s.camera = looking_down({1, 1, 32}, 100, 1, 1, 1);
  s.render.step = 1;
  s.render.early_termination = 1.0;
  s.render.background = Vec3d(1e6, 1e6, 1e6);
  for (const Rendered& r : render_everywhere(s)) {
    INFO(r.backend);
    CHECK(std::abs(r.image.pixel(0, 0)[0] - 0.25) <= 1e-6);
    CHECK(std::abs(r.image.pixel(0, 0)[2] - 1.0) <= 1e-6);
  }
}

TEST_CASE("a volume far from the world origin renders as well as one at the origin") {
  // Marschner-Lobb at UTM-like coordinates: float renderers work in box-centred coordinates
  auto render_at = [](const Vec3d& origin) {
    Scene s = parse_scene(R"({"volume": {"generator": "marschner-lobb", "dims": [41, 41, 41]},
        "transfer": {"points": [[0, 0, 0, 0, 0], [0.5, 1, 0.6, 0.2, 0.4], [1, 1, 1, 1, 0.8]], "opacity_unit_distance": 4},
        "camera": {"width": 24, "height": 24}, "render": {"mode": "mip", "step": 0.5}})", "s.json", "");
    // Move the volume and the camera together
    Scene t = s;
    Volume v(s.volume->type(), Grid{s.volume->dims(), s.volume->spacing(), origin});
    std::copy(s.volume->data(), s.volume->data() + s.volume->size_bytes(), v.data());
    t.volume = std::make_shared<const Volume>(std::move(v));
    t.camera.eye = s.camera.eye + origin;
    t.camera.center = s.camera.center + origin;
    t.camera.up = {0, 0, 1e20};  // a huge (valid) up vector: the frame is built in double
    return render_everywhere(t);
  };
  const std::vector<Rendered> near = render_at({0, 0, 0}), far = render_at({500000, 4000000, 0});
  for (std::size_t i = 0; i < near.size(); ++i) {
    INFO(near[i].backend);
    CHECK(diff_images(near[0].image, far[i].image).max_abs <= 2e-5);
    for (std::size_t p = 0; p < near[i].image.depth().size(); ++p)
      if (std::isfinite(near[0].image.depth()[p]))
        CHECK(std::abs(far[i].image.depth()[p] - near[0].image.depth()[p]) <= 1e-3);
  }
}

TEST_CASE("extremes: voxels at the limits of their type render as the double oracle on every backend") {
  // A ramp along x from the type's lowest to its highest value (float32: -FLT_MAX/2 .. FLT_MAX/2
  // so the trilinear blend of neighbours stays finite), a transfer function over the
  // whole range, every interpolation; and a label map on the integer types' end values
  struct Case {
    DataType type;
    double lo, hi;
  };
  const double fmax = double(std::numeric_limits<float>::max());
  for (const Case& c : {Case{DataType::uint8, 0, 255}, Case{DataType::uint16, 0, 65535},
                        Case{DataType::int16, -32768, 32767}, Case{DataType::float32, -fmax / 2, fmax / 2}}) {
    Volume v(c.type, Grid{{9, 4, 3}, {1, 1, 1}, {0, 0, 0}});
    for (std::uint64_t k = 0; k < 3; ++k)
      for (std::uint64_t j = 0; j < 4; ++j)
        for (std::uint64_t i = 0; i < 9; ++i) v.set_value(i, j, k, i == 8 ? c.hi : c.lo + (c.hi - c.lo) * double(i) / 8);
    CHECK(v.value(0, 0, 0) == c.lo);
    CHECK(v.value(8, 3, 2) == c.hi);
    Scene s;
    s.volume = std::make_shared<const Volume>(std::move(v));
    s.transfer = TransferFunction::from_points({{c.lo, {0, 0, 1, 0.05}}, {c.hi, {1, 0.5, 0, 0.6}}});
    s.camera = looking_down({4, 1.5, 1}, 20, 5, 18, 8);
    s.camera.eye = {4, -6, 9};
    s.render.step = 0.3;
    s.render.early_termination = 1;
    for (Interpolation interp : {Interpolation::nearest, Interpolation::trilinear, Interpolation::catmull_rom,
                                 Interpolation::bspline}) {
      s.render.interpolation = interp;
      const std::vector<Rendered> all = render_everywhere(s);
      for (const Rendered& r : all) {
        INFO(r.backend, " ", to_string(c.type), " ", to_string(interp));
        CHECK(all_finite(r.image));
        CHECK(diff_images(all[0].image, r.image).max_abs <= 1e-4);
      }
      // Something is drawn: the ramp's visible end
      CHECK(diff_images(all[0].image, Image(18, 8)).max_abs > 0.1);
    }
    if (is_integer(c.type)) {
      // Labels: the low half of the box at the type's lowest value, the high half at its highest
      Volume halves(c.type, s.volume->grid());
      for (std::uint64_t k = 0; k < 3; ++k)
        for (std::uint64_t j = 0; j < 4; ++j)
          for (std::uint64_t i = 0; i < 9; ++i) halves.set_value(i, j, k, i < 4 ? c.lo : c.hi);
      s.volume = std::make_shared<const Volume>(std::move(halves));
      s.transfer = TransferFunction::from_labels({{std::int64_t(c.lo), {1, 0, 0, 0.5}}, {std::int64_t(c.hi), {0, 1, 0, 0.5}}});
      const std::vector<Rendered> all = render_everywhere(s);
      for (const Rendered& r : all) {
        INFO(r.backend, " labels ", to_string(c.type));
        CHECK(diff_images(all[0].image, r.image).max_abs <= 1e-4);
      }
      // Both end labels show: red from the low end, green from the high end
      double red = 0, green = 0;
      for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 18; ++x) {
          red = std::max(red, double(all[0].image.pixel(x, y)[0]));
          green = std::max(green, double(all[0].image.pixel(x, y)[1]));
        }
      CHECK(red > 0.2);
      CHECK(green > 0.2);
    }
  }
}

TEST_CASE("early_termination below float's and double's resolution: every backend stops after the first segment") {
  // A homogeneous cube of opacity a per unit, step 1: alpha of one segment is a; with
  // early_termination 1e-20 (1 - 1e-20 rounds to 1 in both precisions) every backend stops
  // after the first segment that lowers T, so A = a, as at early_termination 1e-3
  const double a = 0.25;
  Scene s = homogeneous(Grid{{9, 9, 9}, {1, 1, 1}, {0, 0, 0}}, {1, 1, 1, a});
  s.camera = looking_down({4, 4, 4}, 20, 4, 2, 2);
  s.render.step = 1;
  for (double et : {1e-20, 1e-12, 1e-3}) {
    s.render.early_termination = et;
    for (const Rendered& r : render_everywhere(s)) {
      INFO(r.backend, " early_termination ", et);
      CHECK(r.image.pixel(0, 0)[3] == doctest::Approx(a).epsilon(1e-6));
    }
  }
}

}  // TEST_SUITE
