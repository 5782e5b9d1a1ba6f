// Batches rendered in order with the next time step read ahead (volcast/frames.h,
// render_frames) and a renderer's prefetch (Renderer::prefetch): on both renderers every frame
// of a series, of a time batch and of an orbit over a series' step is the frame of applying it
// and rendering, bit for bit, in order, with the warnings and reads of its own step; a step's
// read error is thrown at its frame after the frames before it were done; on every OpenCL device
// a frame after a prefetch of its volume is the frame without one, bit for bit (shaded with
// precomputed gradients, half storage, B-spline), and makes neither the block ranges nor the
// gradients again, while a prefetch of another volume is left unused.
#include <doctest/doctest.h>

#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "gradient_volume.h"
#include "opencl/skipping.h"
#include "support/devices.h"
#include "volcast/error.h"
#include "volcast/frames.h"
#include "volcast/generators.h"
#include "volcast/renderer.h"
#include "volcast/scene.h"

using namespace volcast;

TEST_SUITE("frame runs") {

namespace {

// A series of `steps` Gaussian blobs of 33^3 float32 voxels, step t's sigma 0.2 + 0.05 t, lit
Scene series_scene(int steps, const std::string& render = "") {
  Scene s = parse_scene(R"({"volume": {"generator": "gaussian", "dims": [33, 33, 33], "dtype": "float32"},
      "transfer": {"points": [[0, 0, 0, 0, 0], [0.2, 0, 0, 0, 0], [0.5, 1, 0.6, 0.2, 0.3], [1, 1, 1, 1, 0.7]]},
      "lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}],
      "camera": {"width": 32, "height": 28}, "render": {"step": 0.8)" + render + "}}",
                        "runs", "");
  std::vector<std::shared_ptr<const Volume>> volumes;
  for (int t = 0; t < steps; ++t) {
    GeneratorParams p;
    p.kind = GeneratorKind::gaussian;
    p.grid = s.volume->grid();
    p.type = DataType::float32;
    p.sigma = 0.2 + 0.05 * t;
    volumes.push_back(std::make_shared<const Volume>(generate(p)));
  }
  set_time_series(s, volumes);
  return s;
}

std::vector<std::shared_ptr<Renderer>> renderers() {
  std::vector<std::shared_ptr<Renderer>> out{make_scalar_renderer()};
#ifdef VOLCAST_WITH_OPENCL
  for (const DeviceInfo& d : test::devices_under_test()) {
    OpenClOptions o;
    o.device = std::to_string(d.index);
    out.push_back(make_opencl_renderer(o));
  }
#endif
  return out;
}

}  // namespace

TEST_CASE("render_frames renders each frame as applying it and rendering does, in order, the next step read ahead") {
  for (const std::shared_ptr<Renderer>& r : renderers()) {
    const Scene base = series_scene(4);
    for (const char* spec : {"time", "orbit:3", ""}) {
      INFO(r->name(), ", --frames '", std::string(spec), "'");
      Scene scene = base;
      const std::string given = spec;
      std::optional<FrameBatch> batch;
      if (!given.empty()) batch.emplace(given, scene);
      // Frames out of order and a step twice: what a shard or --time list gives
      const std::vector<int> frames = given.empty() ? std::vector<int>{2, 0, 3, 3, 1} : std::vector<int>{0, 2, 1};
      std::vector<std::size_t> order;
      render_frames(*r, scene, batch ? &*batch : nullptr, frames, [&](RenderedFrame& done) {
        order.push_back(done.position);
        CHECK(done.index == frames[done.position]);
        // The frame alone: applied to the scene as loaded, rendered by a renderer of its own
        Scene alone = base;
        if (batch) batch->apply(alone, done.index);
        else set_time(alone, done.index);
        CHECK(scene.time == alone.time);
        const RenderResult expected = render_passes(*make_scalar_renderer(), alone);
        if (r->name() == "scalar") CHECK(done.result.image.rgba() == expected.image.rgba());
        else CHECK(diff_images(done.result.image, expected.image).max_abs <= 2e-3);
        CHECK(done.result.image.rgba() == render_passes(*r, alone).image.rgba());
      });
      CHECK(order.size() == frames.size());
      for (std::size_t i = 0; i < order.size(); ++i) CHECK(order[i] == i);
    }
  }
}

TEST_CASE("a step's read error is thrown at its frame, after the frames before it") {
  Scene scene = series_scene(4);
  const auto read = scene.series->read;
  auto series = std::make_shared<TimeSeries>(*scene.series);
  series->read = [read](int t, std::vector<std::string>* warnings) {
    if (t == 2) throw InputError("s.json: volume.files[2]: cannot open volume file 'gone.raw'");
    if (warnings) warnings->push_back("step " + std::to_string(t) + " read");
    return read(t, warnings);
  };
  scene.series = series;
  const FrameBatch batch("time", scene);
  std::vector<int> done;
  std::vector<std::string> warnings;
  CHECK_THROWS_WITH_AS(render_frames(*make_scalar_renderer(), scene, &batch, {0, 1, 2, 3},
                                     [&](RenderedFrame& f) {
                                       done.push_back(f.index);
                                       for (const std::string& w : f.warnings) warnings.push_back(w);
                                       CHECK(f.read == (f.index != 0));
                                     }),
                       "s.json: volume.files[2]: cannot open volume file 'gone.raw'", InputError);
  CHECK(done == std::vector<int>{0, 1});
  CHECK(warnings == std::vector<std::string>{"step 1 read"});
}

#ifdef VOLCAST_WITH_OPENCL
TEST_CASE("a frame after a prefetch of its volume is the frame without one, and makes nothing again") {
  for (const DeviceInfo& d : test::devices_under_test()) {
    for (const char* render : {R"(, "gradients": "precomputed")", R"(, "storage": "half", "gradients": "precomputed")",
                               R"(, "interpolation": "bspline")", R"(, "sampler": "image", "storage": "half")"}) {
      INFO(d.label(), ": ", std::string(render));
      OpenClOptions o;
      o.device = std::to_string(d.index);
      Scene scene = series_scene(3, render);
      const std::shared_ptr<Renderer> plain = make_opencl_renderer(o), ahead = make_opencl_renderer(o);
      plain->render(scene);
      ahead->render(scene);
      // A prefetch of another volume: left unused, the frame made as without it
      Scene other = scene;
      set_time(other, 2);
      ahead->prefetch(other);
      set_time(scene, 1);
      CHECK(ahead->render(scene).image.rgba() == plain->render(scene).image.rgba());
      // The next step prefetched: the same frame, its ranges and gradients not made again
      set_time(scene, 2);
      ahead->prefetch(scene);
      const std::uint64_t ranges = ocl::block_ranges_made(), gradients = gradient_volumes_made();
      const RenderResult after = ahead->render(scene);
      CHECK(ocl::block_ranges_made() == ranges);
      CHECK(gradient_volumes_made() == gradients);
      const RenderResult without = plain->render(scene);
      CHECK(after.image.rgba() == without.image.rgba());
      CHECK(after.image.depth() == without.image.depth());
    }
  }
}
#endif

}  // TEST_SUITE
