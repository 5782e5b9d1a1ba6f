// volcast render (apps/volcast_render.h): a scene and its overrides, the frames asked for, their
// outputs as one transaction, each frame written while the next renders.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <algorithm>
#include <cctype>
#include <chrono>
#include <future>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <cerrno>
#include <csignal>
#include <iostream>
#include <map>
#include <new>
#include <optional>
#include <sstream>
#include <string>
#include <vector>
#include <sys/stat.h>

#include "app_support.h"
#include "volcast/check.h"
#include "volcast/devices.h"
#include "volcast/error.h"
#include "volcast/frames.h"
#include "volcast/renderer.h"
#include "volcast/scene.h"
#include "volcast/version.h"
#include "volcast_commands.h"
#include "volcast_render.h"
#include "volcast_render_flags.h"
#include "volcast_movie.h"
#include "volcast_render_look.h"
#include "volcast_estimate.h"
#if VOLCAST_WITH_MPI
#include "volcast_mpi.h"
#endif

using namespace volcast;

namespace {

class ProgressBar {
 public:
  explicit ProgressBar(bool enabled) : enabled_(enabled) {}
  void update(double fraction) {
    if (!enabled_) return;
    const int percent = int(fraction * 100);
    if (percent == last_) return;
    last_ = percent;
    const int filled = percent * 40 / 100;
    std::fprintf(stderr, "\rrendering [%s%s] %3d%%", std::string(std::size_t(filled), '#').c_str(),
                 std::string(std::size_t(40 - filled), ' ').c_str(), percent);
    std::fflush(stderr);
  }
  void finish() {
    if (enabled_ && last_ >= 0) std::fprintf(stderr, "\r%60s\r", "");
  }

 private:
  bool enabled_;
  int last_ = -1;
};

double seconds_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Frame t of `--time all`: the step number before the extension, at least 4 digits
// (out.exr: out_0000.exr, out_0001.exr, ...)
std::string frame_path(const std::string& path, int t, int steps) {
  const std::size_t slash = path.find_last_of('/');
  const std::size_t dot = path.find_last_of('.');
  const std::size_t at = dot == std::string::npos || (slash != std::string::npos && dot < slash) || dot == slash + 1 ? path.size() : dot;
  std::string digits = std::to_string(t);
  const std::size_t width = std::max<std::size_t>(4, std::to_string(std::max(steps - 1, 0)).size());
  if (digits.size() < width) digits.insert(0, width - digits.size(), '0');
  return path.substr(0, at) + "_" + digits + path.substr(at);
}


#if VOLCAST_WITH_MPI
using MpiSession = mpi::Session;
#else
struct MpiSession {
  int rank() const { return 0; }
  int size() const { return 1; }
};
#endif

// The scene as the command line has it: read (over MPI each rank its brick where the scene
// allows, docs/scaling.md), its warnings and notes shown, the flags applied over it
Scene load_render_scene(const RenderArgs& a, MpiSession* session, bool writer) {
  const double load_start = seconds_now();
#if VOLCAST_WITH_MPI
  // Over MPI each rank reads only its brick where the scene allows (docs/scaling.md)
  std::string whole_because;
  Scene scene = session ? mpi::load_scene(*session, a.scene_path, &whole_because)
                : a.scene_path.empty() ? default_scene()
                                       : load_scene(a.scene_path);
  if (session) {
    const double read = mpi::slowest(*session, seconds_now() - load_start);
    if (writer && !a.quiet)
      std::fprintf(stderr, "volcast: mpi: %d ranks; read %.3f s (the slowest rank), %s\n", session->size(), read,
                   scene.brick_of ? "each rank its brick" : ("every rank the whole volume: " + whole_because).c_str());
  }
#else
  Scene scene = a.scene_path.empty() ? default_scene() : load_scene(a.scene_path);
#endif
  if (!a.quiet && writer)
    for (const std::string& w : scene.warnings) std::cerr << "volcast: warning: " << w << "\n";
  if (!a.quiet && writer)
    for (const std::string& n : scene.notes) std::cerr << "volcast: " << n << "\n";
  // Command-line values override the scene's
  // A quality preset first, so that the explicit flags below refine it
  if (!a.quality.empty()) {
    const Vec3d sp = scene.geometry().spacing;
    scene.render.apply_quality(parse_flag("--quality", parse_quality, a.quality), std::min({sp.x, sp.y, sp.z}));
    // (the preset's settings are the user's: a tolerance keeps them)
    for (const char* key : {"render.step", "render.early_termination", "render.interpolation", "render.quadrature"})
      if (std::find(scene.given.begin(), scene.given.end(), key) == scene.given.end()) scene.given.push_back(key);
  }
  if (!a.size.empty()) std::tie(scene.camera.width, scene.camera.height) = parse_size(a.size);
  apply_setting_flags(a, scene);
  apply_transfer_flags(a, scene);
  apply_colormap_flag(a, scene);
  apply_lut_flag(a, scene);
  scene.camera.validate("--size/camera");
  std::string view_note;
  apply_camera_flags(a, scene, &view_note);
  if (!a.quiet && writer && !view_note.empty()) std::cerr << "volcast: " << view_note << "\n";
  apply_light_flag(a, scene);
  // render.level auto follows the camera and size the flags gave (docs/model.md 15.2)
  apply_level(scene);
  if (!a.quiet && writer && scene.levels && scene.levels->grids.size() > 1)
    std::cerr << "volcast: " << scene.levels->path << ": " << describe_level(scene) << "\n";
  if (!a.depth_in.empty()) {
    scene.host = std::make_shared<HostLayer>(read_host_layer(a.depth_in, scene.camera.width, scene.camera.height));
    scene.inputs.push_back(a.depth_in);  // an input: never an output of this render
  }
  return scene;
}

// The frames to render: one (the scene's own time step, or the one --time picks), every time
// step (--time all), or a batch (--frames), all of it or one --shard of it. Each frame is set
// from the scene as loaded (FrameBatch::apply), so shards render what a serial run does
struct FramePlan {
  std::optional<FrameBatch> batch;
  std::vector<int> frames;
};

FramePlan plan_frames(const RenderArgs& a, const Scene& scene) {
  FramePlan plan;
  std::optional<FrameBatch>& batch = plan.batch;
  if (!a.frames.empty()) {
    if (!a.time.empty())
      throw InputError("--frames '" + a.frames + "' and --time '" + a.time +
                       "': give one of them (--frames time renders every step of a series)");
    batch.emplace(a.frames, scene, "--frames");
  } else if (a.time == "all") {
    batch.emplace("time", scene, "--time all");
  }
  if (!a.shard.empty() && !batch)
    throw InputError("--shard '" + a.shard + "' splits a batch of frames: give --frames (or --time all) too");
  std::vector<int>& frames = plan.frames;
  frames = {scene.time};
  if (batch) frames = shard_frames(batch->count(), a.shard.empty() ? Shard{} : parse_shard(a.shard));
  else if (!a.time.empty())
    frames = {parse_flag("--time", [&](const std::string& text) { return parse_time(text, scene.time_steps()); }, a.time)};
  return plan;
}

// Every output, checked before rendering: the EXRs and PNGs of every frame, one transaction
// (all the frames or none), none of them one of the files the scene was read from
// (io/output_files.h)
// Whether the frames are written as EXRs: always, unless --png is given without -o
bool writes_exr(const RenderArgs& a) {
  return (a.png.empty() || (a.output_option && a.output_option->count() > 0)) && !is_movie(a.output);
}

// A file name's extension, lower case ("" without one)
std::string extension_of(const std::string& path) {
  const std::size_t slash = path.find_last_of('/'), dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string e = path.substr(dot);
  for (char& c : e) c = char(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

// The output's extension is its format: -o writes OpenEXR, --png PNG; another extension is
// refused rather than written as the wrong format (a device such as /dev/null is taken as it is)
void check_output_format(const std::string& path, const char* flag, const std::string& format) {
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) return;
  const std::string e = extension_of(path);
  if (e == format) return;
  const bool movie = e == ".mp4" || e == ".gif" || e == ".webm" || e == ".mov" || e == ".avi" || e == ".mkv";
  throw InputError(std::string(flag) + " '" + path + "': writes " + (format == ".exr" ? "OpenEXR" : "PNG") + " images, named " +
                   format + (e.empty() ? "; the name has no extension" : ", not " + e) +
                   (movie ? ": volcast writes a movie as -o OUT.mp4, OUT.webm or OUT.gif with --frames (or --time all)"
                          : ""));
}

// Every output, checked before rendering: the EXRs and PNGs of every frame, one transaction
// (all the frames or none), none of them one of the files the scene was read from
// (io/output_files.h)
std::vector<io::OutputSpec> plan_outputs(const RenderArgs& a, const FramePlan& plan) {
  const std::optional<FrameBatch>& batch = plan.batch;
  const bool exr = writes_exr(a);
  if (batch) {
    // One file a frame, named from -o and --png: a device or other non-regular file has no
    // numbered siblings to write (-o /dev/null_0000 would be a new file beside the device)
    const std::string what = a.frames.empty() ? "--time all" : "--frames";
    for (const auto& [path, flag] : {std::pair<std::string, const char*>{exr ? a.output : "", "-o"}, {a.png, "--png"}}) {
      struct stat st {};
      if (!path.empty() && ::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode))
        throw InputError(what + ": " + flag + " '" + path +
                         "' is not a regular file; every frame is written to its own file named from it (OUT_0000.exr, "
                         "...): give a file name");
    }
  }
  std::vector<io::OutputSpec> outputs;
  for (int i : plan.frames) {
    if (exr) outputs.push_back({batch ? frame_path(a.output, i, batch->count()) : a.output, "-o"});
    if (!a.png.empty()) outputs.push_back({batch ? frame_path(a.png, i, batch->count()) : a.png, "--png"});
  }
  if (is_movie(a.output)) outputs.push_back({a.output, "-o"});  // (the movie of every frame: the last output)
  return outputs;
}

// The renderer --backend and --device ask for; over MPI, each rank's OpenCL renderer. `note`
// gets what --backend auto chose (said by the caller)
std::unique_ptr<Renderer> make_render_renderer(const RenderArgs& a, MpiSession* session, std::string& note) {
  OpenClOptions cl_options;
  cl_options.device = a.device;
  std::unique_ptr<Renderer> renderer;
#if VOLCAST_WITH_MPI
  if (session) {
    if (a.backend != "auto" && a.backend != "opencl")
      throw InputError("--backend " + a.backend + ": a frame over MPI (mpirun) renders on OpenCL; use --backend opencl");
    renderer = mpi::make_renderer(cl_options, *session, !a.quiet);
  }
#endif
  if (!renderer) renderer = make_renderer(parse_backend(a.backend), &note, cl_options);
  return renderer;
}

// A thread's alternate signal stack, put back when this goes: PoCL's LLVM gives the thread that
// starts the OpenCL platform one of its own (malloc'ed), and the address sanitizer's runtime,
// which unmaps the thread's own stack when the thread ends, then failed on LLVM's ("unable to
// unmap") and ended the process
class KeptSignalStack {
 public:
  KeptSignalStack() : kept_(sigaltstack(nullptr, &own_) == 0) {}
  ~KeptSignalStack() {
    if (kept_) sigaltstack(&own_, nullptr);
  }
  KeptSignalStack(const KeptSignalStack&) = delete;
  KeptSignalStack& operator=(const KeptSignalStack&) = delete;

 private:
  stack_t own_{};
  bool kept_;
};

// The renderer made on its own thread while the scene and its volume are read (the OpenCL
// platform's start-up, tens of milliseconds, overlaps the read: docs/performance.md); got,
// with its error if it failed, where the frame needs it, after the scene's own errors. Over
// MPI it is made in place (every rank joins the session's calls in order).
class EarlyRenderer {
 public:
  EarlyRenderer(const RenderArgs& a, MpiSession* session) : a_(a), session_(session) {
    if (!session && a.backend != "scalar")
      made_ = std::async(std::launch::async, [this] {
        const KeptSignalStack kept;
        return make_render_renderer(a_, nullptr, note_);
      });
  }
  std::unique_ptr<Renderer> get() {
    std::unique_ptr<Renderer> r = made_.valid() ? made_.get() : make_render_renderer(a_, session_, note_);
    if (!a_.quiet && a_.backend == "auto" && !session_) std::cerr << "volcast: " << note_ << "\n";
    return r;
  }

 private:
  const RenderArgs& a_;
  MpiSession* session_;
  std::string note_;
  std::future<std::unique_ptr<Renderer>> made_;  // (last: its thread is joined before note_ goes)
};

// The summary line of a frame written
void report_frame(const RenderArgs& a, const Scene& scene, const FramePlan& plan, std::size_t f, const RenderResult& frame,
                  const std::vector<io::OutputSpec>& outputs, bool reads, double read_seconds) {
  const std::optional<FrameBatch>& batch = plan.batch;
  const std::vector<int>& frames = plan.frames;
  const bool exr = writes_exr(a);
  const std::size_t per_frame = std::size_t(exr) + std::size_t(!a.png.empty());
  const bool time_batch = batch && (a.frames.empty() || a.frames == "time");
  const double rate = frame.stats.seconds > 0 ? double(frame.stats.samples) / frame.stats.seconds : 0.0;
  char opencl[96] = "";
  if (!frame.stats.build_options.empty())
    std::snprintf(opencl, sizeof opencl, " (kernel %.3f s, build %.2f s)", frame.stats.kernel_seconds,
                  frame.stats.build_seconds);
  char series[160] = "";
  if (batch && !time_batch)
    std::snprintf(series, sizeof series, "frame %d of %d (%s), ", frames[f], batch->count(),
                  batch->describe(frames[f]).c_str());
  else if (scene.series && reads)
    std::snprintf(series, sizeof series, "time step %d of %d (read %.3f s), ", scene.time, scene.time_steps(), read_seconds);
  else if (scene.series)
    std::snprintf(series, sizeof series, "time step %d of %d, ", scene.time, scene.time_steps());
  std::string written;
  for (std::size_t i = f * per_frame; i < (f + 1) * per_frame; ++i) written += (written.empty() ? "" : ", ") + outputs[i].path;
  if (is_movie(a.output)) written += (written.empty() ? "" : ", ") + a.output + " (frame " + std::to_string(f + 1) + ")";
  std::fprintf(stderr, "volcast: %s%dx%d, %s on %s, %.3f s%s, %.1f M samples/s%s -> %s\n", series, scene.camera.width,
               scene.camera.height, frame.stats.backend.c_str(), frame.stats.device.c_str(), frame.stats.seconds,
               opencl, rate / 1e6, estimate_summary(frame).c_str(), written.c_str());
}

// render.tolerance (docs/model.md 18.1): the settings chosen and set in `scene`, said on stderr
std::optional<ToleranceChoice> choose_for_tolerance(const RenderArgs& a, Scene& scene, bool writer) {
  if (!(scene.render.tolerance > 0)) return std::nullopt;
  ToleranceChoice choice = apply_tolerance(scene, a.backend);
  if (a.quiet || !writer) return choice;
  std::cerr << "volcast: tolerance " << scene.render.tolerance << ": " << choice.describe() << "\n";
  if (!choice.met)
    std::cerr << "volcast: warning: render.tolerance " << scene.render.tolerance << " is predicted missed (estimate "
              << describe_estimate(choice.estimate) << ")"
              << (choice.kept.empty() ? "" : "; the settings the scene gives are kept") << "\n";
  return choice;
}

// `session`: a data-parallel frame over MPI (every rank runs this; rank 0 writes the files)
int run_render_in(const RenderArgs& a, MpiSession* session) {
  const bool writer = !session || session->rank() == 0;
  EarlyRenderer early(a, session);
  Scene scene = load_render_scene(a, session, writer);
  // A tolerance chooses the settings once, before the batch is planned (every frame the same)
  const std::optional<ToleranceChoice> tolerance = choose_for_tolerance(a, scene, writer);
  FramePlan plan = plan_frames(a, scene);
  std::optional<FrameBatch>& batch = plan.batch;
  const std::vector<int>& frames = plan.frames;
#if VOLCAST_WITH_MPI
  // Ranks given other arguments hung or composited a wrong image: every rank compares first
  if (session) {
    std::string which = "--frames '" + a.frames + "', --time '" + a.time + "', --shard '" + a.shard + "': frames";
    for (int i : frames) which += " " + std::to_string(i);
    mpi::check_ranks_agree(*session, scene, which);
  }
#endif
  const std::vector<io::OutputSpec> outputs = plan_outputs(a, plan);
  if (frames.empty() && !a.quiet)
    std::cerr << "volcast: shard " << a.shard << " of a batch of " << batch->count() << " frames has no frames to render\n";
  io::OutputFiles files(writer ? outputs : std::vector<io::OutputSpec>{}, scene.inputs);
  // (after the output rules, whose reasons come first: an input, a directory, a symlink)
  if (writes_exr(a)) check_output_format(a.output, "-o", ".exr");
  if (a.error_channel && !writes_exr(a))
    throw InputError("--error-channel: the channel is written into the EXR; give -o OUT.exr");
  if (a.error_channel && a.no_estimate)
    throw InputError("--error-channel: the per-pixel estimate takes the error estimate's step factor; drop --no-estimate");
  if (is_movie(a.output)) check_movie(a, batch.has_value());
  std::unique_ptr<MovieWriter> movie = is_movie(a.output) && writer ? std::make_unique<MovieWriter>(a.output, a.fps) : nullptr;
  if (!a.png.empty()) check_output_format(a.png, "--png", ".png");

  const std::unique_ptr<Renderer> renderer = early.get();
  ProgressBar bar(!a.quiet && writer && isatty(STDERR_FILENO));
  const bool exr = writes_exr(a);
  const std::size_t per_frame = std::size_t(exr) + std::size_t(!a.png.empty());
  const bool time_batch = batch && (a.frames.empty() || a.frames == "time");
  std::future<void> writing;  // the previous frame's files (after `files`: waited for before its rollback)
  // The frames in order, the next time step read ahead of its frame (render_frames); each
  // frame is written while the next one renders (one write in flight: the previous frame's
  // finishes, or throws, first); the transaction commits after the last
  auto write_frame = [&](RenderedFrame& rendered) {
    const std::size_t f = rendered.position;
    if (!a.quiet && writer)
      for (const std::string& w : rendered.warnings) std::cerr << "volcast: warning: " << w << "\n";
    if (!writer) return;  // (the frame is rank 0's to write)
    RenderResult& result = rendered.result;
    if (tolerance) record_tolerance(*tolerance, result);
    // The frame's error estimate (docs/model.md, "Error estimate"), `scene` being the frame's
    if (!a.no_estimate) {
      ErrorEstimate estimate;
      const std::string why = record_estimate(scene, renderer->name(), result, &estimate);
      if (!why.empty() && a.error_channel) throw InputError("--error-channel: no error estimate: " + why);
      if (!why.empty() && !a.quiet) std::cerr << "volcast: no error estimate: " << why << "\n";
      if (a.error_channel) add_error_channel(*renderer, scene, estimate, result);
    }
    if (batch && !time_batch)
      result.image.metadata.strings["frame"] =
          std::to_string(frames[f]) + " of " + std::to_string(batch->count()) + " (" + a.frames + ": " + batch->describe(frames[f]) + ")";
    if (writing.valid()) writing.get();
    auto frame = std::make_shared<RenderResult>(std::move(result));
    writing = std::async(std::launch::async, [&files, &outputs, &a, &movie, frame, f, per_frame, exr,
                                              background = scene.render.background] {
      const std::size_t first = f * per_frame;
      if (exr)
        files.write(first, [&](const std::string& temp) {
          io::write_exr_file(frame->image, outputs[first].path, temp, a.half ? ExrPixelType::half : ExrPixelType::float32);
        });
      if (!a.png.empty())
        files.write(first + std::size_t(exr), [&](const std::string& temp) {
          io::write_png_file(frame->image, outputs[first + std::size_t(exr)].path, temp, background);
        });
      if (movie) {  // (the frames in order: one write in flight at a time)
        const int w = frame->image.width(), h = frame->image.height();
        if (!movie->started())
          files.write(outputs.size() - 1, [&](const std::string& temp) { movie->start(temp, w, h); });
        movie->add(srgb8(frame->image, background), w, h);
      }
    });
    if (!a.quiet) {
      bar.finish();
      report_frame(a, scene, plan, f, *frame, outputs, rendered.read, rendered.read_seconds);
    }
  };
  // (the renderers' checks name key paths; the message names the scene too)
  try {
    render_frames(*renderer, scene, batch ? &*batch : nullptr, frames, write_frame,
                  [&](std::size_t f, double p) { bar.update((double(f) + p) / double(frames.size())); });
  } catch (const InputError& e) {
    const std::string m = e.what();
    if (m.rfind(scene.source + ":", 0) == 0) throw;
    throw InputError(scene.source + ": " + m);
  }
  bar.finish();
  const double write_start = seconds_now();
  if (writing.valid()) writing.get();
  if (movie && movie->started()) movie->finish();
  files.commit();
  if (session && writer && !a.quiet)
    std::fprintf(stderr, "volcast: mpi: write %.3f s (rank 0; the last frame's, after its render)\n", seconds_now() - write_start);
  return 0;
}

}  // namespace

int run_render(const RenderArgs& a) {
#if VOLCAST_WITH_MPI
  // Started by mpirun: a data-parallel frame; an error on any rank ends every rank
  if (mpi::launched()) {
    mpi::Session session;
    try {
      return run_render_in(a, &session);
    } catch (const std::exception& e) {
      session.abort(e.what());
    }
  }
#else
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
    if (std::getenv(v))
      throw RuntimeError("volcast render was started by an MPI launcher, but this volcast was built without MPI "
                         "(install libopenmpi-dev and build again: CMake finds MPI by itself)");
#endif
  return run_render_in(a, nullptr);
}
