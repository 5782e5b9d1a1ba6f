// Pre-classification (docs/model.md section 5(e)): the paper's classified voxels blended
// trilinearly (`pre`) and the opacity-weighted blend (`pre-weighted`), held to closed forms
// on the double and float oracles and every OpenCL device.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "support/backends.h"
#include "volcast/error.h"
#include "volcast/scene.h"

using namespace volcast;

TEST_SUITE("preclassification") {

namespace {

const Rgba kFirst{1.0, 0.2, 0.1, 0.6}, kSecond{0.1, 0.3, 1.0, 0.3};

// A uint8 volume of 2 x 3 x 3 voxels, spacing 1: label 1 at x = 0, label 2 at x = 1, so
// along x every sample blends the two labels with the weight of its x
Scene two_labels(bool second_listed) {
  auto v = std::make_shared<Volume>(DataType::uint8, Grid{{2, 3, 3}, {1, 1, 1}, {0, 0, 0}});
  for (std::uint64_t k = 0; k < 3; ++k)
    for (std::uint64_t j = 0; j < 3; ++j) {
      v->set_value(0, j, k, 1);
      v->set_value(1, j, k, 2);
    }
  Scene s;
  s.volume = v;
  std::map<std::int64_t, Rgba> labels{{1, kFirst}};
  if (second_listed) labels[2] = kSecond;
  s.transfer = TransferFunction::from_labels(labels);
  s.render.early_termination = 1.0;
  return s;
}

// One orthographic pixel on the ray from `eye` towards `center`
Camera one_ray(const Vec3d& eye, const Vec3d& center) {
  Camera c;
  c.eye = eye;
  c.center = center;
  c.up = std::abs(center.y - eye.y) > 0 ? Vec3d(0, 0, 1) : Vec3d(0, 1, 0);
  c.projection = Projection::orthographic;
  c.view_height = 0.01;
  c.width = c.height = 1;
  return c;
}

double tol(const test::Backend& b) { return b.is_float() ? 2e-5 : 3e-7; }

double channel(const Rgba& c, int ch) { return ch == 0 ? c.r : ch == 1 ? c.g : c.b; }

// The front-to-back composite of segments of length d at the midpoints x_k of [0, 1], each
// with straight colour c(x) and opacity a(x): sum T_k c alpha_k, 1 - prod(1 - alpha_k)
template <class Colour, class Opacity>
std::array<double, 4> composite(int segments, Colour colour, Opacity opacity) {
  const double d = 1.0 / segments;
  std::array<double, 4> out{0, 0, 0, 0};
  double T = 1;
  for (int k = 0; k < segments; ++k) {
    const double x = (k + 0.5) * d;
    const double alpha = 1 - std::pow(1 - opacity(x), d);
    for (int ch = 0; ch < 3; ++ch) out[std::size_t(ch)] += T * colour(x, ch) * alpha;
    T *= 1 - alpha;
  }
  out[3] = 1 - T;
  return out;
}

void check_pixel(const Image& img, const std::array<double, 4>& want, double tolerance) {
  for (int ch = 0; ch < 4; ++ch)
    CHECK(img.pixel(0, 0)[ch] == doctest::Approx(want[std::size_t(ch)]).epsilon(tolerance));
}

}  // namespace

TEST_CASE("across two labels pre blends colour and opacity linearly, pre-weighted the opacity-weighted colour") {
  // The ray runs along x through y = z = 1: the sample at x has a = (1 - x) a1 + x a2
  const auto a = [](double x) { return (1 - x) * kFirst.a + x * kSecond.a; };
  const auto pre_colour = [](double x, int ch) { return (1 - x) * channel(kFirst, ch) + x * channel(kSecond, ch); };
  const auto weighted_colour = [&](double x, int ch) {
    return ((1 - x) * kFirst.a * channel(kFirst, ch) + x * kSecond.a * channel(kSecond, ch)) / a(x);
  };
  // Post-classification samples the labels nearest: label 1 below x = 0.5, label 2 from it
  const auto post_colour = [](double x, int ch) { return channel(x < 0.5 ? kFirst : kSecond, ch); };
  const auto post_a = [](double x) { return x < 0.5 ? kFirst.a : kSecond.a; };
  for (const test::Backend& b : test::backends())
    for (int segments : {4, 10}) {
      INFO("backend ", b.name, ", ", segments, " segments");
      Scene s = two_labels(true);
      s.camera = one_ray({-3, 1, 1}, {0.5, 1, 1});
      s.render.step = 1.0 / segments;
      s.render.classification = Classification::pre;
      check_pixel(b.render(s).image, composite(segments, pre_colour, a), tol(b));
      s.render.classification = Classification::pre_weighted;
      check_pixel(b.render(s).image, composite(segments, weighted_colour, a), tol(b));
      s.render.classification = Classification::post;
      check_pixel(b.render(s).image, composite(segments, post_colour, post_a), tol(b));
    }
}

TEST_CASE("next to a transparent label pre bleeds its black into the colour, pre-weighted does not") {
  // A ray down z at x = f: every sample blends label 1 with weight 1 - f and the unlisted
  // label 2, (0, 0, 0, 0), with weight f, so a = (1 - f) a1 along the whole chord of 2
  for (const test::Backend& b : test::backends())
    for (double f : {0.25, 0.6}) {
      INFO("backend ", b.name, ", x = ", f);
      Scene s = two_labels(false);
      s.camera = one_ray({f, 1, 5}, {f, 1, 0});
      s.render.step = 0.3;  // any step: the medium is homogeneous along the ray
      const double a = (1 - f) * kFirst.a, A = 1 - std::pow(1 - a, 2.0);
      s.render.classification = Classification::pre;
      check_pixel(b.render(s).image,
                  {(1 - f) * kFirst.r * A, (1 - f) * kFirst.g * A, (1 - f) * kFirst.b * A, A}, tol(b));
      s.render.classification = Classification::pre_weighted;
      check_pixel(b.render(s).image, {kFirst.r * A, kFirst.g * A, kFirst.b * A, A}, tol(b));
    }
}

TEST_CASE("pre-classification classifies the voxels: two transparent voxel values stay transparent between them") {
  // Control points: opaque only around 5; voxels 0 and 10 alternate along x, so every
  // trilinear sample between them passes through 5 (post sees opacity there), while both
  // voxels classify transparent (pre, pre-weighted: nothing at all)
  auto v = std::make_shared<Volume>(DataType::float32, Grid{{4, 2, 2}, {1, 1, 1}, {0, 0, 0}});
  for (std::uint64_t k = 0; k < 2; ++k)
    for (std::uint64_t j = 0; j < 2; ++j)
      for (std::uint64_t i = 0; i < 4; ++i) v->set_value(i, j, k, i % 2 ? 10.0 : 0.0);
  Scene s;
  s.volume = v;
  s.transfer = TransferFunction::from_points({{0, {1, 1, 1, 0}}, {5, {1, 1, 1, 0.8}}, {10, {1, 1, 1, 0}}});
  s.camera = one_ray({-3, 0.5, 0.5}, {1.5, 0.5, 0.5});
  s.render.step = 0.1;
  for (const test::Backend& b : test::backends()) {
    INFO("backend ", b.name);
    for (Classification c : {Classification::pre, Classification::pre_weighted}) {
      s.render.classification = c;
      const Image img = b.render(s).image;
      for (int ch = 0; ch < 4; ++ch) CHECK(img.pixel(0, 0)[ch] == 0.0f);
    }
    s.render.classification = Classification::post;
    CHECK(b.render(s).image.pixel(0, 0)[3] > 0.5f);
  }
}

TEST_CASE("with nearest sampling both pre-classifications are post-classification to the bit") {
  Scene s = default_scene();
  s.camera.width = s.camera.height = 24;
  s.render.interpolation = Interpolation::nearest;
  for (const test::Backend& b : test::backends()) {
    INFO("backend ", b.name);
    s.render.classification = Classification::post;
    const Image post = b.render(s).image;
    for (Classification c : {Classification::pre, Classification::pre_weighted}) {
      s.render.classification = c;
      const Image pre = b.render(s).image;
      CHECK(pre.rgba() == post.rgba());
    }
  }
}

TEST_CASE("packets of 8 and of 16 rays pre-classify as the oracle and one ray per work-item do") {
  // Labels and control points, pre and pre-weighted, unshaded and shaded (in vector lanes, and
  // lane by lane with shadow rays), trilinear and nearest, skipping along the rays on and off
  // (and empty-space skipping off, which must change no pixel).
  // Widths that are not multiples of 8 or 16 leave lanes of a row's last packet without a pixel.
  const std::string paper = R"("volume": {"generator": "paper", "dims": [48, 48, 48]})";
  const std::string ml = R"("volume": {"generator": "marschner-lobb", "dims": [41, 41, 41]},
      "transfer": {"points": [[0, 0, 0, 0, 0], [0.5, 0, 0, 0, 0], [0.6, 1, 0.6, 0.2, 0.4], [1, 1, 1, 1, 0.8]],
                   "opacity_unit_distance": 4})";
  const std::string light = R"("lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}])";
  const std::vector<std::pair<std::string, std::string>> scenes = {
      {"paper labels pre", "{" + paper + R"(, "camera": {"width": 37, "height": 30}, "render": {"classification": "pre"}})"},
      {"paper labels pre-weighted shaded", "{" + paper + ", " + light +
           R"(, "camera": {"width": 29, "height": 26}, "render": {"classification": "pre-weighted", "step": 0.7}})"},
      {"paper labels pre nearest", "{" + paper +
           R"(, "camera": {"width": 27, "height": 20}, "render": {"classification": "pre", "interpolation": "nearest"}})"},
      // The label map through control points: cells of one value between labels' blends
      {"paper points pre-weighted", "{" + paper + R"(, "transfer": {"points": [[0, 0, 0, 0, 0], [1, 1, 1, 1, 0.05],
           [2, 1, 0, 0, 0.2], [3, 1, 1, 0, 0.6]]}, "camera": {"width": 35, "height": 27},
           "render": {"classification": "pre-weighted"}})"},
      {"ml points pre", "{" + ml + R"(, "camera": {"width": 33, "height": 31}, "render": {"classification": "pre", "step": 0.5}})"},
      {"ml points pre-weighted shaded", "{" + ml + ", " + light +
           R"(, "camera": {"width": 30, "height": 29}, "render": {"classification": "pre-weighted", "step": 0.6}})"},
      {"ml points pre shaded, shadows, jittered", "{" + ml + ", " + light +
           R"(, "camera": {"width": 26, "height": 21}, "render": {"classification": "pre", "shadows": true,
              "quadrature": "jittered", "seed": 3, "step": 0.8}})"},
      {"ml points pre-weighted nearest orthographic", "{" + ml +
           R"(, "camera": {"projection": "orthographic", "width": 31, "height": 23},
              "render": {"classification": "pre-weighted", "interpolation": "nearest", "step": 1.3}})"},
  };
  // A float kernel against the double oracle: the portability cases of pre-classification
  // measure up to 3.7e-6 on PoCL (engine/src/check/cases.cpp); the check's headroom of 16x
  constexpr double kAgainstOracle = 6e-5;
  for (const DeviceInfo& d : test::devices_under_test())
    for (int along : {0, 1}) {
      for (int lanes : {8, 16}) {
        OpenClOptions one, eight;
        one.device = eight.device = std::to_string(d.index);
        one.skip_along_rays = eight.skip_along_rays = along;
        one.packets = 0;
        eight.packets = 1;
        eight.packet_lanes = lanes;
        auto scalar = make_opencl_renderer(one), packets = make_opencl_renderer(eight);
        for (const auto& entry : scenes) {
          const std::string& name = entry.first;
          const std::string& json = entry.second;
          INFO("device ", d.label(), ", skip_along_rays ", along, ", lanes ", lanes, ", scene ", name);
          Scene s = parse_scene(json, name, "");
          const RenderResult a = scalar->render(s), b = packets->render(s);
          CHECK(b.stats.build_options.find("-DVC_PACKETS=1 -DVC_LANES=" + std::to_string(lanes)) != std::string::npos);
          const bool nearest = s.render.interpolation == Interpolation::nearest;
          CHECK((b.stats.build_options.find("-DVC_PRECLASSIFIED=0") == std::string::npos) == !nearest);
          CHECK(a.stats.samples == b.stats.samples);
          Scene exact = s;
          exact.render.precision = Precision::float64;
          const Image oracle = make_scalar_renderer()->render(exact).image;
          double worst = 0, worst_oracle = 0, sum = 0;
          for (std::size_t i = 0; i < a.image.rgba().size(); ++i) {
            worst = std::max(worst, double(std::abs(a.image.rgba()[i] - b.image.rgba()[i])));
            worst_oracle = std::max(worst_oracle, std::abs(double(b.image.rgba()[i]) - oracle.rgba()[i]));
            sum += b.image.rgba()[i];
          }
          // The same float arithmetic per lane; only contraction into fused multiply-adds may differ
          CHECK(worst <= 1e-5);
          CHECK(worst_oracle <= kAgainstOracle);
          CHECK(sum > 0);  // something was rendered
          // Empty-space skipping (model 6) takes only samples of opacity 0: off, the same image
          s.render.empty_space_block = 0;
          const RenderResult off = packets->render(s);
          CHECK(off.image.rgba() == b.image.rgba());
          CHECK(off.stats.samples > b.stats.samples);
        }
      }
    }
}

TEST_CASE("an integer volume pre-classifies through the host's value rows as a float volume does in the kernel") {
  // int16 voxels (and a uint16 copy moved up by 400) from -350 to 549: a uniform slab (one value a cell), a checkerboard of two
  // values (cells of two values: the two-row blend) and a scatter (cells of up to eight)
  auto ints = std::make_shared<Volume>(DataType::int16, Grid{{40, 36, 32}, {1, 1, 1}, {0, 0, 0}});
  auto floats = std::make_shared<Volume>(DataType::float32, ints->grid());
  auto shifted = std::make_shared<Volume>(DataType::uint16, ints->grid());  // the values + 400
  for (std::uint64_t z = 0; z < 32; ++z)
    for (std::uint64_t y = 0; y < 36; ++y)
      for (std::uint64_t x = 0; x < 40; ++x) {
        const double v = z < 8 ? 400.0 : z < 16 ? ((x / 3 + y / 3) % 2 ? 450.0 : -200.0)
                                                : double(std::int64_t((x * 37 + y * 91 + z * 53) % 900) - 350);
        ints->set_value(x, y, z, v);
        floats->set_value(x, y, z, v);
        shifted->set_value(x, y, z, v + 400);
      }
  Scene s;
  s.volume = ints;
  s.transfer = TransferFunction::from_points({{-400, {0, 0, 0, 0}}, {0, {0, 0, 0, 0}}, {200, {1, 0.5, 0.2, 0.3}},
                                              {500, {0.9, 0.9, 1, 0.8}}, {600, {1, 1, 1, 0.9}}}, 6.0);
  s.camera.eye = {80, -40, 75};
  s.camera.center = {20, 18, 16};
  s.camera.up = {0, 0, 1};
  s.camera.width = 29;
  s.camera.height = 23;
  s.render.step = 0.8;
  s.render.early_termination = 1.0;
  constexpr double kAgainstOracle = 6e-5;  // as the packets' test above
  for (Classification c : {Classification::pre, Classification::pre_weighted}) {
    s.render.classification = c;
    Scene exact = s;
    exact.render.precision = Precision::float64;
    const Image oracle = make_scalar_renderer()->render(exact).image;
    for (const DeviceInfo& d : test::devices_under_test())
      for (int packets : {0, 1}) {
        INFO("device ", d.label(), ", packets ", packets, ", ", c == Classification::pre ? "pre" : "pre-weighted");
        OpenClOptions o;
        o.device = std::to_string(d.index);
        o.packets = packets;
        auto renderer = make_opencl_renderer(o);
        Scene as_floats = s;
        as_floats.volume = floats;
        // (uint16: the volume and the points moved up by 400, the same classes)
        Scene as_uint16 = s;
        as_uint16.volume = shifted;
        std::vector<ControlPoint> moved = s.transfer.points();
        for (ControlPoint& cp : moved) cp.value += 400;
        as_uint16.transfer = TransferFunction::from_points(moved, s.transfer.opacity_unit_distance());
        const RenderResult rows = renderer->render(s), kernel = renderer->render(as_floats),
                           rows16 = renderer->render(as_uint16);
        CHECK(rows.stats.build_options.find("-DVC_VALUE_ROWS=1") != std::string::npos);
        CHECK(rows16.stats.build_options.find("-DVC_VALUE_ROWS=1") != std::string::npos);
        CHECK(kernel.stats.build_options.find("-DVC_VALUE_ROWS=0") != std::string::npos);
        double worst_oracle = 0, worst_floats = 0, worst16 = 0, sum = 0;
        for (std::size_t i = 0; i < rows.image.rgba().size(); ++i) {
          worst_oracle = std::max(worst_oracle, std::abs(double(rows.image.rgba()[i]) - oracle.rgba()[i]));
          worst_floats = std::max(worst_floats, double(std::abs(rows.image.rgba()[i] - kernel.image.rgba()[i])));
          worst16 = std::max(worst16, double(std::abs(rows.image.rgba()[i] - rows16.image.rgba()[i])));
          sum += rows.image.rgba()[i];
        }
        CHECK(worst_oracle <= kAgainstOracle);
        CHECK(worst_floats <= 1e-5);  // the same classification, rounded otherwise
        CHECK(worst16 <= 1e-5);
        CHECK(sum > 10);
        // Empty-space skipping takes only samples of opacity 0: off, the same image
        Scene off = s;
        off.render.empty_space_block = 0;
        CHECK(renderer->render(off).image.rgba() == rows.image.rgba());
      }
  }
}

TEST_CASE("pre-classification refuses what it cannot blend, naming render.classification") {
  Scene s = two_labels(true);
  s.camera = one_ray({-3, 1, 1}, {0.5, 1, 1});
  s.render.classification = Classification::pre;
  auto message = [&](const Scene& bad) -> std::string {
    try {
      make_scalar_renderer()->render(bad);
    } catch (const InputError& e) {
      return e.what();
    }
    return "(no error)";
  };
  Scene mip = s;
  mip.render.mode = RenderMode::mip;
  CHECK(message(mip).find("render.mode: mip with pre cannot be: pre-classification blends classified voxels along composite rays") != std::string::npos);
  Scene cubic = s;
  cubic.render.interpolation = Interpolation::catmull_rom;
  cubic.render.classification = Classification::pre_weighted;
  CHECK(message(cubic).find("render.interpolation: catmull-rom with pre-weighted cannot be") != std::string::npos);
  CHECK(message(cubic).find("catmull-rom") != std::string::npos);
  // (the label map itself refuses the image sampler; control points take it, pre-classified)
  Scene image = s;
  image.render.sampler = Sampler::image;
  CHECK(message(image).find("transfer: label map with image sampler cannot be") != std::string::npos);
  image.transfer = TransferFunction::from_points({{0, kFirst}, {2, kSecond}});
  CHECK(message(image) == "(no error)");
}

}  // TEST_SUITE
