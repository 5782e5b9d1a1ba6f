// The embedding API (docs/api.md): volumes over host memory, reuse across frames, rendering
// into host memory, scenes around a host volume.
#include <doctest/doctest.h>

#include <functional>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <thread>
#include <vector>

#include "support/backends.h"
#include "support/scenes.h"
#include "support/devices.h"
#include "volcast/volcast.h"

using namespace volcast;

TEST_SUITE("api") {

namespace {

Grid cube_grid(std::uint64_t n) {
  Grid g;
  g.dims = {n, n, n};
  return g;
}

}  // namespace

TEST_CASE("api: Volume::wrap reads the host's memory without a copy and keeps its owner alive") {
  auto field = std::make_shared<std::vector<float>>(8 * 8 * 8, 0.5f);
  std::weak_ptr<std::vector<float>> watch = field;
  std::shared_ptr<const Volume> v;
  {
    v = std::make_shared<Volume>(Volume::wrap(DataType::float32, cube_grid(8), field->data(), field));
    field.reset();
  }
  CHECK_FALSE(watch.expired());  // the volume holds the host's vector
  CHECK(static_cast<const void*>(v->data()) == static_cast<const void*>(watch.lock()->data()));
  (*watch.lock())[3] = 2.0f;  // seen through the volume: the same memory
  CHECK(v->value(3, 0, 0) == 2.0);
  v.reset();
  CHECK(watch.expired());  // released with the last volume
}

TEST_CASE("api: wrap and copy refuse bad host voxels with the reason") {
  std::vector<float> f(27, 1.0f);
  f[13] = std::numeric_limits<float>::quiet_NaN();
  CHECK_THROWS_WITH_AS(Volume::wrap(DataType::float32, cube_grid(3), f.data()),
                       doctest::Contains("voxel (1, 1, 1) is nan"), InputError);
  f[13] = -std::numeric_limits<float>::infinity();
  CHECK_THROWS_WITH_AS(Volume::copy(DataType::float32, cube_grid(3), f.data()), doctest::Contains("must be finite"),
                       InputError);
  CHECK_THROWS_WITH_AS(Volume::wrap(DataType::uint8, cube_grid(3), nullptr), doctest::Contains("null"), InputError);
  std::vector<std::uint16_t> u(28);
  CHECK_THROWS_WITH_AS(Volume::wrap(DataType::uint16, cube_grid(3), reinterpret_cast<const std::uint8_t*>(u.data()) + 1),
                       doctest::Contains("not aligned to 2 bytes"), InputError);
  Grid zero = cube_grid(3);
  zero.dims[1] = 0;
  CHECK_THROWS_AS(Volume::wrap(DataType::uint16, zero, u.data()), InputError);
  Grid bad_spacing = cube_grid(3);
  bad_spacing.spacing.y = -1;
  CHECK_THROWS_WITH_AS(Volume::copy(DataType::uint16, bad_spacing, u.data()), doctest::Contains("spacing"), InputError);
  // copy owns its voxels
  std::vector<std::int16_t> s(27, 7);
  const Volume c = Volume::copy(DataType::int16, cube_grid(3), s.data());
  s[0] = 9;
  CHECK(c.value(0, 0, 0) == 7);
}

TEST_CASE("api: make_scene builds the scene-file defaults around a host volume and names bad keys") {
  std::vector<std::uint8_t> voxels(16 * 16 * 16, 10);
  auto v = std::make_shared<Volume>(Volume::wrap(DataType::uint8, cube_grid(16), voxels.data()));
  const Scene s = make_scene(v, R"({"camera": {"width": 32, "height": 24}, "render": {"step": 0.25}})", "host");
  CHECK(s.volume.get() == static_cast<const Volume*>(v.get()));
  CHECK(s.camera.width == 32);
  CHECK(s.render.step == 0.25);
  CHECK(s.transfer.points().size() == 2);  // the default ramp over the range
  CHECK_THROWS_WITH_AS(make_scene(v, R"({"render": {"step": -1}})", "host"), doctest::Contains("host: render.step"),
                       InputError);
  CHECK_THROWS_WITH_AS(make_scene(v, R"({"volume": {"generator": "sphere"}})", "host"),
                       doctest::Contains("host: volume: is not allowed here"), InputError);
  CHECK_THROWS_WITH_AS(make_scene(v, "{oops", "host"), doctest::Contains("host: invalid JSON"), InputError);
  CHECK_THROWS_WITH_AS(make_scene(nullptr), doctest::Contains("null"), InputError);
}

TEST_CASE("api: render_into writes the image into host memory with a row stride") {
  Scene s = default_scene();
  s.camera.width = 12;
  s.camera.height = 7;
  auto r = make_scalar_renderer();
  const RenderResult ref = r->render(s);
  const std::size_t stride = 4 * 12 + 5;
  std::vector<float> out(stride * 7, -1.0f), depth(12 * 7);
  r->render_into(s, out.data(), stride, depth.data());
  for (int y = 0; y < 7; ++y) {
    for (int x = 0; x < 12; ++x) {
      for (int c = 0; c < 4; ++c) CHECK(out[std::size_t(y) * stride + 4 * x + c] == ref.image.pixel(x, y)[c]);
      CHECK((depth[std::size_t(y) * 12 + x] == ref.image.depth(x, y) ||
             (std::isinf(depth[std::size_t(y) * 12 + x]) && std::isinf(ref.image.depth(x, y)))));
    }
    for (std::size_t pad = 48; pad < stride; ++pad) CHECK(out[std::size_t(y) * stride + pad] == -1.0f);  // untouched
  }
  CHECK_THROWS_WITH_AS(r->render_into(s, out.data(), 47), doctest::Contains("less than 4 x width = 48"), InputError);
  CHECK_THROWS_AS(r->render_into(s, nullptr), InputError);
  // A scene the renderer rejects writes nothing
  std::vector<float> untouched(4 * 12 * 7, -1.0f);
  s.render.step = -1;
  CHECK_THROWS_AS(r->render_into(s, untouched.data()), InputError);
  CHECK(untouched[0] == -1.0f);
}

TEST_CASE("api: the OpenCL renderer uploads a volume once, and again only after touch()") {
  if (test::devices_under_test().empty()) return;
  std::vector<std::uint8_t> voxels(24 * 24 * 24, 0);
  auto v = std::make_shared<Volume>(Volume::wrap(DataType::uint8, cube_grid(24), voxels.data()));
  // (unlit: shading would upload gradients too)
  Scene s = make_scene(v, R"({"camera": {"width": 16, "height": 16}, "render": {"early_termination": 1}, "lights": []})");
  s.transfer = TransferFunction::from_points({{0, {1, 1, 1, 0}}, {255, {1, 1, 1, 1}}});
  auto r = make_opencl_renderer();
  RenderResult a = r->render(s);
  CHECK(a.stats.upload_bytes == voxels.size());
  CHECK(a.image.pixel(8, 8)[3] == 0.0f);
  s.camera.eye = s.camera.eye + Vec3d(3, -2, 1);  // a new camera: the volume stays
  CHECK(r->render(s).stats.upload_bytes == 0);
  s.transfer = TransferFunction::from_points({{0, {1, 0, 0, 0}}, {255, {1, 0, 0, 0.5}}});  // and a new transfer function
  CHECK(r->render(s).stats.upload_bytes == 0);
  // The host changes its voxels in place: without touch() the renderer keeps the upload
  // (documented), with it the new voxels are rendered and match the scalar oracle
  std::fill(voxels.begin() + 24 * 24 * 8, voxels.begin() + 24 * 24 * 16, std::uint8_t(255));
  v->touch();
  const RenderResult b = r->render(s);
  CHECK(b.stats.upload_bytes == voxels.size());
  CHECK(b.image.pixel(8, 8)[3] > 0.5f);
  const RenderResult oracle = make_scalar_renderer()->render(s);
  CHECK(diff_images(b.image, oracle.image).max_abs < 1e-5);  // (4.3e-7 measured on PoCL)
}

TEST_CASE("api: generations follow the voxels: shared by copies, unique per volume, renewed by touch()") {
  std::vector<std::uint8_t> a(8, 1), b(8, 2);
  Grid g;
  g.dims = {2, 2, 2};
  const Volume va = Volume::wrap(DataType::uint8, g, a.data()), vb = Volume::wrap(DataType::uint8, g, b.data());
  CHECK(va.generation() != vb.generation());
  const Volume copy = va;
  CHECK(copy.generation() == va.generation());
  const std::uint64_t before = va.generation();
  copy.touch();  // on a copy: the shared voxels changed
  CHECK(va.generation() != before);
  CHECK(va.generation() == copy.generation());
}

TEST_CASE("api: the default gradient threshold follows the voxels' range across volumes and touch()") {
  // 0.01 (max - min) / smallest spacing; the range is remembered between frames, keyed by
  // the voxels and their generation, so it must follow a touch() and a switch of volume
  auto ramp = [](double top) {
    auto v = std::make_shared<Volume>(DataType::float32, Grid{{4, 3, 2}, {0.5, 1, 2}, {0, 0, 0}});
    for (std::uint64_t k = 0; k < 2; ++k)
      for (std::uint64_t j = 0; j < 3; ++j)
        for (std::uint64_t i = 0; i < 4; ++i) v->set_value(i, j, k, top * double(i) / 3.0);
    return v;
  };
  Scene a, b;
  a.volume = ramp(10);
  b.volume = ramp(40);
  CHECK(a.gradient_threshold() == doctest::Approx(0.01 * 10 / 0.5));
  CHECK(b.gradient_threshold() == doctest::Approx(0.01 * 40 / 0.5));
  CHECK(a.gradient_threshold() == doctest::Approx(0.01 * 10 / 0.5));
  auto changed = std::const_pointer_cast<Volume>(a.volume);
  changed->set_value(0, 0, 0, -90);
  changed->touch();
  CHECK(a.gradient_threshold() == doctest::Approx(0.01 * 100 / 0.5));
}

TEST_CASE("api: a volume assigned over another, or touched through a copy, is uploaded again") {
  if (test::devices_under_test().empty()) return;
  std::vector<std::uint8_t> small(8 * 8 * 8, 0), large(40 * 40 * 40, 200);
  auto v = std::make_shared<Volume>(Volume::wrap(DataType::uint8, cube_grid(8), small.data()));
  Scene s = make_scene(v, R"({"camera": {"width": 16, "height": 16}, "lights": []})");  // (unlit: no gradients)
  s.transfer = TransferFunction::from_points({{0, {1, 1, 1, 0}}, {255, {1, 1, 1, 1}}});
  OpenClOptions o;
  o.skip_along_rays = 0;
  auto r = make_opencl_renderer(o);
  CHECK(r->render(s).stats.upload_bytes == small.size());
  *v = Volume::wrap(DataType::uint8, cube_grid(40), large.data());  // the same Volume object, other voxels
  s.camera = default_camera(*v);
  s.camera.width = s.camera.height = 16;
  const RenderResult after = r->render(s);
  CHECK(after.stats.upload_bytes == large.size());
  CHECK(diff_images(after.image, make_scalar_renderer()->render(s).image).max_abs < 1e-4);  // (1.3e-5 measured)
  // touch() through a copy of the scene's volume
  const Volume copy = *v;
  std::fill(large.begin(), large.end(), std::uint8_t(0));
  copy.touch();
  const RenderResult cleared = r->render(s);
  CHECK(cleared.stats.upload_bytes == large.size());
  CHECK(cleared.image.pixel(8, 8)[3] == 0.0f);
}

namespace {

// Counts this render in and waits (at most 20 s) until the other of two has come too
void arrive_and_wait(std::atomic<int>& arrived) {
  ++arrived;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (arrived < 2 && std::chrono::steady_clock::now() < until) std::this_thread::yield();
}

}  // namespace

TEST_CASE("api: concurrent scalar renders on one renderer are independent; cancel() stops those in progress") {
  Scene s = default_scene();
  s.camera.width = s.camera.height = 48;
  auto r = make_scalar_renderer();
  const RenderResult ref = r->render(s);
  // Two renders on the one renderer at once: each waits in its first progress report until
  // the other has reported too (so they overlap), and each gives the image of a render alone
  // (progress reports of one render come one at a time, from any of its workers)
  std::atomic<int> started{0};
  std::vector<Image> images(2);
  {
    std::vector<std::thread> both;
    for (int i = 0; i < 2; ++i)
      both.emplace_back([&, i] {
        bool first = true;
        images[std::size_t(i)] = r->render(s, [&](double) {
                                    if (!first) return;
                                    first = false;
                                    arrive_and_wait(started);
                                  }).image;
      });
    for (std::thread& t : both) t.join();
  }
  CHECK(started == 2);
  for (const Image& img : images) CHECK(diff_images(img, ref.image).max_abs == 0);
  // Two overlapping renders again: once both are in progress one calls cancel(), and both stop
  Scene big = s;
  big.camera.width = big.camera.height = 160;
  std::atomic<int> running{0}, cancelled{0};
  std::vector<std::thread> both;
  for (int i = 0; i < 2; ++i)
    both.emplace_back([&, i] {
      bool first = true;
      try {
        r->render(big, [&](double) {
          if (!first) return;
          first = false;
          arrive_and_wait(running);
          if (i == 0) r->cancel();
        });
      } catch (const Cancelled&) {
        ++cancelled;
      }
    });
  for (std::thread& t : both) t.join();
  CHECK(running == 2);
  CHECK(cancelled == 2);
  // A render started after the cancel is unaffected
  CHECK(diff_images(r->render(s).image, ref.image).max_abs == 0);
}

TEST_CASE("api: renders on several threads at once give each scene's image bit for bit, shared renderer or not") {
  // Four views of the paper scene, each rendered alone first
  std::vector<Scene> scenes;
  for (int i = 0; i < 4; ++i) {
    Scene s = default_scene();
    s.camera.width = 40;
    s.camera.height = 32;
    s.camera.eye = s.camera.eye + Vec3d(30.0 * i, -20.0 * i, 10.0 * i);
    scenes.push_back(s);
  }
  const bool opencl = !test::devices_under_test().empty();
  std::vector<Image> alone_scalar, alone_opencl;
  for (const Scene& s : scenes) {
    alone_scalar.push_back(make_scalar_renderer()->render(s).image);
    if (opencl) alone_opencl.push_back(make_opencl_renderer()->render(s).image);
  }
  // Every thread waits for the others, then renders: the renders overlap
  auto together = [](int n, const std::function<void(int)>& work) {
    std::atomic<int> ready{0};
    std::vector<std::thread> threads;
    for (int i = 0; i < n; ++i)
      threads.emplace_back([&, i] {
        ++ready;
        while (ready.load() < n) std::this_thread::yield();
        work(i);
      });
    for (std::thread& t : threads) t.join();
  };
  std::vector<Image> got(4);
  // One renderer per thread, scalar and OpenCL mixed
  together(4, [&](int i) {
    got[std::size_t(i)] = (opencl && i % 2 ? make_opencl_renderer() : make_scalar_renderer())->render(scenes[std::size_t(i)]).image;
  });
  for (std::size_t i = 0; i < 4; ++i) {
    INFO("own renderer, scene ", i);
    CHECK(diff_images(got[i], opencl && i % 2 ? alone_opencl[i] : alone_scalar[i]).max_abs == 0);
  }
  // One scalar renderer shared by all threads (independent renders, docs/api.md)
  const auto shared_scalar = make_scalar_renderer();
  together(4, [&](int i) { got[std::size_t(i)] = shared_scalar->render(scenes[std::size_t(i)]).image; });
  for (std::size_t i = 0; i < 4; ++i) {
    INFO("shared scalar renderer, scene ", i);
    CHECK(diff_images(got[i], alone_scalar[i]).max_abs == 0);
  }
  // One OpenCL renderer shared (renders serialised on its upload)
  if (opencl) {
    const auto shared_cl = make_opencl_renderer();
    together(4, [&](int i) { got[std::size_t(i)] = shared_cl->render(scenes[std::size_t(i)]).image; });
    for (std::size_t i = 0; i < 4; ++i) {
      INFO("shared OpenCL renderer, scene ", i);
      CHECK(diff_images(got[i], alone_opencl[i]).max_abs == 0);
    }
  }
}

TEST_CASE("api: update_scene changes only the keys given and leaves the scene as it was on an error") {
  Scene s = default_scene();
  const RenderSettings before = s.render;
  update_scene(s, R"({"render": {"step": 0.5}, "ambient": 0.25})", "host");
  CHECK(s.render.step == 0.5);
  CHECK(s.render.background == before.background);  // kept
  CHECK(s.render.shadows == before.shadows);
  CHECK(s.ambient.x == 0.25);
  CHECK(s.lights.size() == 1);
  CHECK_THROWS_WITH_AS(update_scene(s, R"({"render": {"mode": "isosurface", "iso_value": 1.5}})"),
                       doctest::Contains("render.mode: isosurface with label map cannot be"), InputError);  // the paper scene's labels
  s.transfer = TransferFunction::from_points({{0, {1, 1, 1, 0}}, {3, {1, 1, 1, 1}}});
  update_scene(s, R"({"render": {"mode": "isosurface", "iso_value": 1.5}})");
  update_scene(s, R"({"render": {"iso_refinements": 4}})");  // still isosurface: iso_value kept
  CHECK(s.render.iso_value == 1.5);
  CHECK_THROWS_WITH_AS(update_scene(s, R"({"render": {"step": -1}, "ambient": 2})", "host"),
                       doctest::Contains("host: render.step"), InputError);
  CHECK(s.render.step == 0.5);
  CHECK(s.ambient.x == 0.25);
  CHECK_THROWS_WITH_AS(update_scene(s, R"({"camera": {}})", "host"), doctest::Contains("camera"), InputError);
  // The transfer function as a scene file's; where the scene has one a volume, refused
  update_scene(s, R"({"transfer": {"points": [[0, 1, 0, 0, 0], [3, 1, 0, 0, 1]]}})");
  CHECK(s.transfer.points().size() == 2);
  CHECK(s.transfer.points()[1].rgba.g == 0);
  CHECK_THROWS_WITH_AS(update_scene(s, R"({"transfer": {"preset": "nosuch"}})", "host"),
                       doctest::Contains("host: transfer.preset: unknown preset 'nosuch'"), InputError);
  CHECK(s.transfer.points().size() == 2);
  Scene two = s;
  two.render.mode = RenderMode::composite;
  add_volume(two, s.volume, s.transfer, "again");
  CHECK_THROWS_WITH_AS(update_scene(two, R"({"transfer": {"preset": "viridis"}})", "host"),
                       doctest::Contains("host: transfer: this scene has a transfer function per volume"), InputError);
}

TEST_CASE("an exception in a progress callback reaches the caller, not std::terminate") {
  Scene s = test::homogeneous_scene(Grid{{9, 9, 9}, {1, 1, 1}, {0, 0, 0}}, {1, 1, 1, 0.2});
  s.camera.eye = {20, 15, 12};
  s.camera.center = {4, 4, 4};
  s.camera.up = {0, 0, 1};
  s.camera.width = s.camera.height = 64;
  s.render.threads = 2;
  auto renderer = make_scalar_renderer();
  CHECK_THROWS_WITH(renderer->render(s, [](double) { throw std::runtime_error("stop from the callback"); }),
                    "stop from the callback");
  CHECK(renderer->render(s).image.width() == 64);
}

}  // TEST_SUITE
