// Several volumes with half storage, the image sampler and precomputed gradients (docs/model.md
// sections 4, 7 and 14): a volume beside a transparent one gives its image alone with either
// storage, either sampler and either gradient; volumes whose voxels are halves already render
// under half storage as under native, and the kernel holds them as halves; half storage rounds
// each volume's values as the oracle does; an image a volume, each read with its own scale,
// renders as the buffer; each volume's precomputed gradients carry their own scale, so two
// linear fields of different slopes fade by the closed form of their gradients, as on the fly;
// a value beyond half's range names its entry.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "support/backends.h"
#include "support/devices.h"
#include "volcast/error.h"
#include "volcast/scene.h"

using namespace volcast;

TEST_SUITE("volumes storage") {

namespace {

double worst_difference(const Image& a, const Image& b) {
  double worst = 0;
  for (std::size_t i = 0; i < a.rgba().size(); ++i) worst = std::max(worst, double(std::abs(a.rgba()[i] - b.rgba()[i])));
  return worst;
}

// A volume of `type` on dims^3 voxels one apart at `origin`, voxel (i, j, k) = f(i, j, k)
template <class F>
std::shared_ptr<const Volume> volume_of(DataType type, std::uint64_t dims, const Vec3d& origin, F f) {
  Grid g;
  g.dims = {dims, dims, dims};
  g.origin = origin;
  std::vector<float> values(g.voxel_count());
  for (std::uint64_t k = 0; k < dims; ++k)
    for (std::uint64_t j = 0; j < dims; ++j)
      for (std::uint64_t i = 0; i < dims; ++i) values[i + dims * (j + dims * k)] = float(f(double(i), double(j), double(k)));
  if (type == DataType::float32) return std::make_shared<const Volume>(Volume::copy(type, g, values.data()));
  std::vector<std::uint8_t> bytes(values.begin(), values.end());
  return std::make_shared<const Volume>(Volume::copy(type, g, bytes.data()));
}

// The Marschner-Lobb signal lit by a point and a directional light, alone and inside the box
// of a second volume, 0 everywhere and transparent (which cuts no chord inside the first and
// has no surface, so the samples fall where they fall alone); `render` adds to the render
// section
const std::string kSignal = R"({"generator": "marschner-lobb", "dims": [33, 33, 33]})";
const std::string kPoints =
    R"({"points": [[0, 0, 0, 0, 0], [0.5, 1, 0.6, 0.2, 0.3], [1, 1, 1, 1, 0.6]], "opacity_unit_distance": 4})";
std::string rest(const std::string& render) {
  return R"("lights": [{"type": "point", "position": [60, 50, 40], "intensity": [800, 800, 800]},
                       {"type": "directional", "direction": [-1, -0.5, -0.7]}],
    "camera": {"width": 24, "height": 20}, "render": {"step": 0.6, "transfer_table": 0, )" + render + "}}";
}

// Two overlapping 9^3 boxes shaded by ambient light only (L_out = ka Ia c = 0.2 c, model 7),
// seen along -z through x = y = 4: A uint8 a x (D_x = 2 a inside), red, opacity 0.1 per unit 1;
// B float32 b y (D_y = 2 b), blue, opacity 0.2 per unit 2; gradient threshold 100
Scene two_ramps(double a, double b, Gradients gradients) {
  Scene s;
  s.volume = volume_of(DataType::uint8, 9, {0, 0, 0}, [&](double x, double, double) { return a * x; });
  s.transfer = TransferFunction::from_points({{0, {1, 0, 0, 0.1}}}, 1);
  add_volume(s, volume_of(DataType::float32, 9, {0, 0, 0}, [&](double, double y, double) { return b * y; }),
             TransferFunction::from_points({{0, {0, 0, 1, 0.2}}}, 2));
  s.camera.projection = Projection::orthographic;
  s.camera.eye = {4, 4, 40};
  s.camera.center = {4, 4, 4};
  s.camera.up = {0, 1, 0};
  s.camera.view_height = 0.01;
  s.camera.width = s.camera.height = 1;
  s.render.step = 0.7;
  s.render.early_termination = 1;
  s.render.shading = true;
  s.render.gradient_threshold = 100;
  s.render.gradients = gradients;
  return s;
}

void add_light_to(Scene& s) {
  Light l;
  l.type = Light::Type::directional;
  l.direction = normalize(Vec3d(-0.3, 0.5, -1));
  s.lights.push_back(l);
}

}  // namespace

TEST_CASE("beside a transparent volume, one looks as it does alone with half storage, images and precomputed gradients") {
  // Alone, the single volume's half voxels and precomputed gradients (model 4 and 7); beside,
  // each of several volumes' own (model 14): the same values, halves and scale
  const std::string transparent =
      R"({"volume": {"generator": "constant", "dims": [9, 9, 9], "spacing": [5.25, 5.25, 5.25], "origin": [-5, -5, -5], "value": 0},
          "transfer": {"points": [[0, 1, 1, 1, 0]]}})";
  for (const std::string render : {R"("storage": "half", "gradients": "on-the-fly")", R"("gradients": "precomputed")",
                                   R"("storage": "half", "gradients": "precomputed")",
                                   R"("storage": "half", "gradients": "on-the-fly", "interpolation": "catmull-rom")",
                                   R"("storage": "half", "gradients": "precomputed", "mode": "isosurface", "iso_value": 0.5)",
                                   R"("sampler": "image", "gradients": "on-the-fly")", R"("sampler": "image", "gradients": "precomputed")",
                                   R"("sampler": "image", "mode": "mip")"}) {
    const Scene alone = parse_scene(R"({"volume": )" + kSignal + R"(, "transfer": )" + kPoints + ", " + rest(render), "s.json", "");
    Scene both = parse_scene(R"({"volumes": [{"volume": )" + kSignal + R"(, "transfer": )" + kPoints + "}, " + transparent +
                                 "], " + rest(render),
                             "s.json", "");
    both.camera = alone.camera;  // (the default camera frames the union)
    const Image truth = test::backends()[0].render(alone).image;
    for (const test::Backend& b : test::backends()) {
      INFO(render, ", backend ", b.name);
      CHECK(worst_difference(b.render(both).image, truth) < (b.is_float() ? 5e-5 : 1e-6));
    }
  }
}

TEST_CASE("volumes whose voxels are halves already render under half storage as under native, held as halves") {
  // uint8 voxels are exact in binary16, so half storage samples the same values (model 4)
  Scene native;
  native.volume = volume_of(DataType::uint8, 12, {0, 0, 0}, [](double x, double y, double z) {
    return std::min(255.0, std::round(200 * std::exp(-((x - 5) * (x - 5) + (y - 6) * (y - 6) + (z - 5) * (z - 5)) / 10) + 3 * x));
  });
  native.transfer = TransferFunction::from_points({{0, {0, 0, 0, 0}}, {60, {0.2, 0.4, 1, 0.1}}, {255, {1, 0.8, 0.3, 0.6}}}, 2);
  add_volume(native, volume_of(DataType::uint8, 10, {3, 2, 1}, [](double x, double y, double) { return 20 * x + 5 * y; }),
             TransferFunction::from_points({{0, {0, 0, 0, 0}}, {240, {0.9, 0.2, 0.1, 0.3}}}, 3));
  native.camera.eye = {30, -20, 25};
  native.camera.center = {6, 6, 5};
  native.camera.up = {0, 0, 1};
  native.camera.width = native.camera.height = 16;
  native.render.step = 0.5;
  add_light_to(native);
  for (const Interpolation filter : {Interpolation::trilinear, Interpolation::nearest, Interpolation::catmull_rom}) {
    Scene n = native;
    n.render.interpolation = filter;
    Scene half = n;
    half.render.storage = Storage::half;
    for (const test::Backend& b : test::backends()) {
      INFO("filter ", int(filter), ", backend ", b.name);
      const RenderResult h = b.render(half);
      CHECK(worst_difference(h.image, b.render(n).image) <= 1e-6);
      // The kernel holds 2 bytes a voxel
      if (b.device >= 0) CHECK(h.stats.upload_bytes == 2 * (12 * 12 * 12 + 10 * 10 * 10));
    }
  }
}

TEST_CASE("half storage rounds each volume's values to binary16 on every backend as on the oracle") {
  // Values near 1500 are 1 / 2^10 apart in binary16 of 0.5 or 1: half storage moves them, and
  // every backend samples the same rounded values as the double oracle
  Scene s;
  s.volume = volume_of(DataType::float32, 10, {0, 0, 0}, [](double x, double y, double z) {
    return 1024 + 480 * std::exp(-((x - 4.5) * (x - 4.5) + (y - 4) * (y - 4) + (z - 5) * (z - 5)) / 8) + 0.37 * x;
  });
  s.transfer = TransferFunction::from_points({{1024, {0, 0, 0, 0}}, {1500, {1, 0.7, 0.2, 0.5}}}, 2);
  add_volume(s, volume_of(DataType::float32, 10, {2, 1, 0}, [](double x, double y, double z) { return 1100 + 41.3 * x - 7.7 * y + z; }),
             TransferFunction::from_points({{1024, {0, 0, 0, 0}}, {1500, {0.1, 0.5, 1, 0.4}}}, 2));
  s.camera.eye = {25, -18, 20};
  s.camera.center = {5, 5, 4.5};
  s.camera.up = {0, 0, 1};
  s.camera.width = s.camera.height = 16;
  s.render.step = 0.5;
  Scene half = s;
  half.render.storage = Storage::half;
  const Image native = test::backends()[0].render(s).image, truth = test::backends()[0].render(half).image;
  CHECK(worst_difference(native, truth) > 1e-4);  // (the rounding shows)
  for (const test::Backend& b : test::backends()) {
    INFO("backend ", b.name);
    CHECK(worst_difference(b.render(half).image, truth) < (b.is_float() ? 2e-5 : 1e-12));
  }
}

TEST_CASE("under the image sampler each volume is an image of its own, read with its own scale, as the buffer") {
  // A uint8 volume (a normalised-integer image, read times 255) and a float32 one (a float
  // image) on PoCL, whose filter weights are float (model 4): the images' frame is the buffer's
  // to float rounding, and both the oracle's
  Scene s;
  s.volume = volume_of(DataType::uint8, 12, {0, 0, 0}, [](double x, double y, double z) {
    return std::min(255.0, std::round(200 * std::exp(-((x - 5) * (x - 5) + (y - 6) * (y - 6) + (z - 5) * (z - 5)) / 10) + 3 * x));
  });
  s.transfer = TransferFunction::from_points({{0, {0, 0, 0, 0}}, {60, {0.2, 0.4, 1, 0.1}}, {255, {1, 0.8, 0.3, 0.6}}}, 2);
  add_volume(s, volume_of(DataType::float32, 10, {3, 2, 1}, [](double x, double y, double z) { return 0.37 * x + 0.11 * y * z; }),
             TransferFunction::from_points({{0, {0, 0, 0, 0}}, {8, {0.9, 0.2, 0.1, 0.4}}}, 3));
  s.camera.eye = {30, -20, 25};
  s.camera.center = {6, 6, 5};
  s.camera.up = {0, 0, 1};
  s.camera.width = s.camera.height = 16;
  s.render.step = 0.5;
  add_light_to(s);
  Scene image = s;
  image.render.sampler = Sampler::image;
  const Image truth = test::backends()[0].render(s).image;
  for (const DeviceInfo& d : test::devices_under_test()) {
    INFO("device ", d.label());
    OpenClOptions o;
    o.device = std::to_string(d.index);
    const RenderResult r = make_opencl_renderer(o)->render(image);
    CHECK(worst_difference(r.image, make_opencl_renderer(o)->render(s).image) < 2e-5);
    CHECK(worst_difference(r.image, truth) < 5e-5);
    CHECK(r.stats.upload_bytes == 12 * 12 * 12 * 1 + 10 * 10 * 10 * 4);  // (uint8 in its bytes)
  }
}

TEST_CASE("each volume's precomputed gradients carry its own scale: two ramps fade by their own slopes, as on the fly") {
  // A's D_x = 2 a = 6 takes s = 2^12, B's D_y = 2 b = 100 takes s = 2^8 (model 7); the ray
  // stays inside both in x and y, so |g_A| = a, |g_B| = b at every sample (the ramps' closed
  // form), w = |g| / 100 and each colour is c (1 - w) + w 0.2 c; the media mix by extinction
  // over the chord of 8 (model 14)
  const double a = 3, b = 50;
  const double wa = -std::log(0.9), wb = -std::log(0.8) / 2, alpha = 1 - std::exp(-(wa + wb) * 8);
  const double red = (1 - 0.8 * a / 100) * wa / (wa + wb) * alpha, blue = (1 - 0.8 * b / 100) * wb / (wa + wb) * alpha;
  for (const Gradients g : {Gradients::precomputed, Gradients::on_the_fly}) {
    const Scene s = two_ramps(a, b, g);
    for (const test::Backend& be : test::backends()) {
      const std::string which = g == Gradients::precomputed ? "precomputed" : "on the fly";
      INFO(which, ", backend ", be.name);
      const RenderResult r = be.render(s);
      const double tol = be.is_float() ? 2e-5 : 1e-6;  // (the image holds floats)
      CHECK(r.image.pixel(0, 0)[0] == doctest::Approx(red).epsilon(tol));
      CHECK(r.image.pixel(0, 0)[2] == doctest::Approx(blue).epsilon(tol));
      CHECK(r.image.pixel(0, 0)[3] == doctest::Approx(alpha).epsilon(tol));
      // The kernel sends each volume's 4 halves a voxel beside its float32 voxels
      if (be.device >= 0)
        CHECK(r.stats.upload_bytes == 2 * 729 * (sizeof(float) + (g == Gradients::precomputed ? 8 : 0)));
    }
  }
}

TEST_CASE("under half storage a volume's value beyond half's range is an error naming its entry") {
  Scene s = two_ramps(3, 50, Gradients::automatic);
  s.more_volumes[0].volume = volume_of(DataType::float32, 9, {0, 0, 0}, [](double x, double, double) { return 9000 * x; });
  s.render.storage = Storage::half;
  for (const test::Backend& b : test::backends()) {
    INFO("backend ", b.name);
    CHECK_THROWS_WITH_AS(b.render(s), doctest::Contains("volumes[1]: render.storage: half holds values in [-65504, 65504]"),
                         InputError);
  }
  // Native storage renders it
  s.render.storage = Storage::native;
  CHECK(test::all_finite(test::backends()[0].render(s).image));
}

}  // TEST_SUITE
