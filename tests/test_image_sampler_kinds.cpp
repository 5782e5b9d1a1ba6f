// The image sampler with pre-classification and half storage (docs/model.md sections 4, 5(e)
// and 15): pre-classification reads its cell's eight voxels from the image unfiltered, so an
// unshaded pre-classified frame through the image is the buffer's, bit for bit, on the one-ray
// driver; under storage half the image holds the half-rounded values as float, so its frame is
// the half buffer's within the trilinear filter's tolerance and far from the native values';
// every kind against the oracle within `volcast check`'s limits on both kernel drivers (the
// packet driver does not cover the image sampler: its renderer runs the one-ray kernel); the
// device budget counts the image's own bytes, 4 a voxel under storage half.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "check/cases.h"
#include "check/tolerances.h"
#include "frame_budget.h"
#include "support/backends.h"
#include "support/devices.h"
#include "support/within_check.h"
#include "volcast/check.h"
#include "volcast/image.h"
#include "volcast/renderer.h"
#include "volcast/scene.h"

using namespace volcast;

TEST_SUITE("image sampler kinds") {

namespace {

// A voxel type and the span its values take (the image formats differ by type: normalised
// 8- and 16-bit integers read back times 255 or 65535, int16 and float32 as float)
struct VoxelKind {
  const char* name;
  DataType type;
  double lo, hi;
};
const VoxelKind kKinds[] = {{"uint8", DataType::uint8, 0, 255},
                            {"uint16", DataType::uint16, 0, 60000},
                            {"int16", DataType::int16, -20000, 20000},
                            {"float32", DataType::float32, -0.5, 1.5}};

// A blob over a ramp (every cell has something to blend) spanning [lo, hi], classified by
// control points over the span, seen orthographically, 32 x 28 pixels
Scene blob_scene(const VoxelKind& kind) {
  const Grid g{{21, 19, 17}, {1, 1.1, 0.9}, {0, 0, 0}};
  auto v = std::make_shared<Volume>(kind.type, g);
  for (std::uint64_t k = 0; k < 17; ++k)
    for (std::uint64_t j = 0; j < 19; ++j)
      for (std::uint64_t i = 0; i < 21; ++i) {
        const double dx = double(i) - 10, dy = double(j) - 9, dz = double(k) - 8;
        const double u = 0.8 * std::exp(-(dx * dx + dy * dy + dz * dz) / 30) + 0.2 * double(i) / 20;
        v->set_value(i, j, k, kind.lo + (kind.hi - kind.lo) * u);
      }
  Scene s;
  s.volume = v;
  const auto at = [&](double u) { return kind.lo + (kind.hi - kind.lo) * u; };
  s.transfer = TransferFunction::from_points({{at(0), {0, 0, 0, 0}},
                                              {at(0.15), {0.2, 0.4, 1, 0.05}},
                                              {at(0.45), {1, 0.6, 0.2, 0.3}},
                                              {at(0.7), {0.3, 1, 0.4, 0.1}},
                                              {at(1), {1, 1, 1, 0.8}}},
                                             2.0);
  s.camera.projection = Projection::orthographic;
  s.camera.center = v->box_centre();
  s.camera.eye = s.camera.center + Vec3d(11, -17, 23);
  s.camera.up = {0, 0, 1};
  s.camera.view_height = 26;
  s.camera.width = 32;
  s.camera.height = 28;
  s.render.step = 0.8;
  s.render.early_termination = 1;
  s.render.background = Vec3d(0.1, 0.1, 0.15);
  s.lights.clear();
  return s;
}

void add_light(Scene& s) {
  Light l;
  l.type = Light::Type::directional;
  l.direction = normalize(Vec3d(-0.3, 0.5, -1));
  s.lights.push_back(l);
}

// The loosest limits `volcast check` gives a case of `kind` over `pixels` pixels (`hardware`:
// the device filters the sampler image in hardware, as GPUs do)
check::Tolerance loosest_limits(check::Kind kind, std::size_t pixels, bool hardware) {
  check::Measured m{0, 0};
  for (const check::Case& c : check::portability_cases())
    if (c.kind == kind) m = {std::max(m.max_abs, c.measured.max_abs), std::max(m.rmse, c.measured.rmse)};
  return check::limits(kind, m, pixels, hardware);
}

std::size_t pixels_of(const Scene& s) { return std::size_t(s.camera.width) * std::size_t(s.camera.height); }

RenderResult render_on(const DeviceInfo& d, int packets, const Scene& s) {
  OpenClOptions o;
  o.device = std::to_string(d.index);
  o.packets = packets;
  return make_opencl_renderer(o)->render(s);
}

float brightest(const Image& img) { return *std::max_element(img.rgba().begin(), img.rgba().end()); }

}  // namespace

TEST_CASE("pre-classified through the image sampler, an unshaded frame is the buffer sampler's bit for bit") {
  // The eight voxels read unfiltered are the buffer's values (a normalised integer rounded back
  // to its integer, a float image exact), so the one-ray kernel classifies and blends the same
  // numbers; under storage half both hold the half-rounded values
  for (const DeviceInfo& d : test::devices_under_test())
    for (const VoxelKind& kind : kKinds)
      for (Classification c : {Classification::pre, Classification::pre_weighted})
        for (Storage storage : {Storage::native, Storage::half}) {
          INFO(d.label(), ", ", kind.name, ", ", std::string(to_string(c)), ", storage ", std::string(to_string(storage)));
          Scene buffer = blob_scene(kind);
          buffer.render.classification = c;
          buffer.render.storage = storage;
          Scene image = buffer;
          image.render.sampler = Sampler::image;
          const RenderResult expected = render_on(d, 0, buffer);
          CHECK(brightest(expected.image) > 0.2f);
          for (int packets : {-1, 0}) {
            INFO((packets == 0 ? "[one ray]" : "[default driver]"));
            const RenderResult actual = render_on(d, packets, image);
            CHECK(actual.image.rgba() == expected.image.rgba());
            CHECK(actual.image.depth() == expected.image.depth());
          }
        }
}

TEST_CASE("pre, pre-weighted and half storage through the image sampler are within check's limits of the oracle") {
  const std::shared_ptr<Renderer> oracle = make_scalar_renderer();
  struct Variant {
    const char* name;
    Classification classification;
    Storage storage;
  };
  const Variant variants[] = {{"pre", Classification::pre, Storage::native},
                              {"pre-weighted", Classification::pre_weighted, Storage::native},
                              {"half storage", Classification::post, Storage::half},
                              {"pre, half storage", Classification::pre, Storage::half},
                              {"pre-weighted, half storage", Classification::pre_weighted, Storage::half}};
  for (const VoxelKind& kind : kKinds)
    for (const Variant& v : variants)
      for (Gradients lit : {Gradients::automatic, Gradients::on_the_fly, Gradients::precomputed}) {
        Scene s = blob_scene(kind);
        s.render.sampler = Sampler::image;
        s.render.classification = v.classification;
        s.render.storage = v.storage;
        // (automatic: unlit; otherwise a light and its gradients)
        if (lit != Gradients::automatic) add_light(s), s.render.gradients = lit;
        const Image expected = oracle->render(s).image;
        CHECK(brightest(expected) > 0.2f);
        for (const DeviceInfo& d : test::devices_under_test()) {
          const check::Tolerance t = loosest_limits(check::Kind::image, pixels_of(s), d.type != "cpu");
          for (int packets : {-1, 0}) {
            INFO(kind.name, ", ", v.name, ", gradients ", std::string(to_string(lit)), " on ", d.label(), packets == 0 ? " [one ray]" : "");
            test::check_within(expected, render_on(d, packets, s).image, s, t);
          }
        }
      }
}

TEST_CASE("under half storage the sampler image holds the half-rounded values: the half buffer's frame, not the native one") {
  // float32 values in [1024, 1088]: binary16's spacing there is 1, so half storage moves each
  // value by up to 1/2, and the control points' colours change over every few units
  VoxelKind wide{"float32 near 1024", DataType::float32, 1024, 1088};
  Scene native = blob_scene(wide);
  native.render.sampler = Sampler::image;
  Scene half = native;
  half.render.storage = Storage::half;
  Scene buffer = half;
  buffer.render.sampler = Sampler::buffer;
  const Image oracle_half = make_scalar_renderer()->render(half).image;
  for (const DeviceInfo& d : test::devices_under_test()) {
    INFO(d.label());
    const check::Tolerance t = loosest_limits(check::Kind::image, pixels_of(half), d.type != "cpu");
    const Image images = render_on(d, -1, half).image;
    test::check_within(render_on(d, 0, buffer).image, images, half, t);
    test::check_within(oracle_half, images, half, t);
    // (the native values' frame lies far outside those limits: the image is not of them)
    CHECK(diff_images(images, render_on(d, -1, native).image).max_abs > 20 * t.max_abs);
  }
}

TEST_CASE("the device budget counts the sampler image's own bytes: 4 a voxel under storage half, as the bricks take them") {
  Scene s = blob_scene(kKinds[0]);  // uint8
  s.render.sampler = Sampler::image;
  CHECK(device_bytes_per_voxel(s).total == 1);  // (UNORM_INT8)
  s.render.storage = Storage::half;
  CHECK(device_bytes_per_voxel(s).total == 4);  // (the half-rounded values as FLOAT)
  Scene buffer = s;
  buffer.render.sampler = Sampler::buffer;
  CHECK(device_bytes_per_voxel(buffer).total == 2);  // (binary16)
  Scene uint16 = blob_scene(kKinds[1]), int16 = blob_scene(kKinds[2]);
  uint16.render.sampler = int16.render.sampler = Sampler::image;
  CHECK(device_bytes_per_voxel(uint16).total == 2);
  CHECK(device_bytes_per_voxel(int16).total == 4);
  const std::uint64_t voxels = s.volume->voxel_count();
  for (const DeviceInfo& d : test::devices_under_test()) {
    INFO(d.label());
    s.render.max_device_bytes = 4 * voxels;
    const RenderResult whole = render_on(d, -1, s);
    CHECK(whole.stats.bricks.empty());
    // Room for the half buffer's 2 bytes a voxel only: the buffer fits, the image goes in bricks
    buffer.render.max_device_bytes = s.render.max_device_bytes = 2 * voxels;
    CHECK(render_on(d, -1, buffer).stats.bricks.empty());
    const RenderResult bricked = render_on(d, -1, s);
    CHECK(!bricked.stats.bricks.empty());
    CHECK(bricked.image.rgba() == whole.image.rgba());
    CHECK(bricked.image.depth() == whole.image.depth());
  }
}

}  // TEST_SUITE
