// Batches of frames rendered in order with the next time step read ahead (volcast/frames.h,
// render_frames)
#include <chrono>
#include <future>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "volcast/frames.h"

namespace volcast {
namespace {

double seconds_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// The time step frame `frame` shows
int step_of(const Scene& scene, const FrameBatch* batch, int frame) {
  return !batch || batch->steps_time() ? frame : scene.time;
}

// A time step read ahead of its frame (and prefetched for its renderer)
struct Ahead {
  int step = -1;
  std::shared_ptr<const Volume> volume;
  std::vector<std::string> warnings;
};

// Reads step `step` of `scene`'s series and prefetches the scene at that step for `renderer`
// (a prefetch that throws is left to the frame's render, which reports what it throws)
Ahead read_ahead(Renderer& renderer, Scene scene, int step) {
  Ahead a;
  a.step = step;
  a.volume = std::make_shared<const Volume>(scene.series->read(step, &a.warnings));
  scene.volume = a.volume;
  scene.time = step;
  try {
    renderer.prefetch(scene);
  } catch (const std::exception&) {
  }
  return a;
}

}  // namespace

void render_frames(Renderer& renderer, Scene& scene, const FrameBatch* batch, const std::vector<int>& frames,
                   const FrameDoneFn& done, const FrameProgressFn& progress) {
  std::future<Ahead> ahead;
  for (std::size_t f = 0; f < frames.size(); ++f) {
    RenderedFrame out;
    out.position = f;
    out.index = frames[f];
    const int step = step_of(scene, batch, frames[f]);
    out.read = scene.series && step != scene.time;  // (the scene's own step was read with it)
    const double start = seconds_now();
    if (ahead.valid()) {
      Ahead a = ahead.get();  // (a read's error is this frame's)
      out.warnings = std::move(a.warnings);
      if (a.step == step && step != scene.time) set_time(scene, step, std::move(a.volume));
    }
    if (batch) batch->apply(scene, frames[f], &out.warnings);
    else set_time(scene, frames[f], &out.warnings);
    out.read_seconds = seconds_now() - start;
    // The next frame's step, read and prefetched while this frame renders
    if (f + 1 < frames.size() && scene.series) {
      const int next = step_of(scene, batch, frames[f + 1]);
      if (next != scene.time) ahead = std::async(std::launch::async, read_ahead, std::ref(renderer), scene, next);
    }
    out.result = render_passes(renderer, scene, progress ? ProgressFn([&](double p) { progress(f, p); }) : ProgressFn());
    done(out);
  }
}

}  // namespace volcast
