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
#if VOLCAST_WITH_MPI
#include "volcast_mpi.h"
#endif

using namespace volcast;

namespace {

// "WxH" with W, H >= 1
std::pair<int, int> parse_size(const std::string& s) {
  const std::size_t x = s.find('x');
  auto parse = [&](const std::string& part) {
    std::size_t used = 0;
    long v = 0;
    try {
      v = std::stol(part, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != part.size() || v < 1 || v > 65536)
      throw InputError("--size: expected WIDTHxHEIGHT with each in [1, 65536], got '" + s + "'");
    return int(v);
  };
  if (x == std::string::npos) throw InputError("--size: expected WIDTHxHEIGHT (e.g. 640x480), got '" + s + "'");
  return {parse(s.substr(0, x)), parse(s.substr(x + 1))};
}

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

// Parses a flag's value with `parse`, naming the flag in the error.
template <class Parse>
auto parse_flag(const char* name, Parse parse, const std::string& value) {
  try {
    return parse(value);
  } catch (const InputError& e) {
    throw InputError(std::string(name) + ": " + e.what());
  }
}

double seconds_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// --time's step: an integer in [0, steps)
int parse_time(const std::string& text, int steps) {
  std::size_t used = 0;
  long t = -1;
  try {
    t = std::stol(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size())
    throw InputError("expected a time step (an integer) or 'all', got '" + text + "'");
  if (t < 0 || t >= steps)
    throw InputError("time step " + text + " does not exist: " +
                     (steps == 1 ? std::string("the scene's volume is one step, 0 (a series is volume.files or a 4D NIfTI)")
                                 : "the series has steps 0 to " + std::to_string(steps - 1)));
  return int(t);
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


// The render-setting flags given, as the scene file's "render" object, applied with
// update_scene (as Python's keyword settings are); errors name the flag and the key
void apply_setting_flags(const RenderArgs& a, Scene& scene) {
  nlohmann::json render = nlohmann::json::object();
  for (const RenderKey& k : render_keys())
    if (a.setting_options.at(k.key)->count() > 0) render[k.key] = flag_value(k, a.settings.at(k.key));
  if (render.empty()) return;
  const std::string name = "the command line";
  try {
    update_scene(scene, nlohmann::json{{"render", render}}.dump(), name);
  } catch (const InputError& e) {
    std::string m = e.what();
    for (const RenderKey& k : render_keys()) {
      const std::string prefix = name + ": render." + k.key + ":";
      if (m.rfind(prefix, 0) == 0) throw InputError(k.flag() + " (render." + k.key + "):" + m.substr(prefix.size()));
    }
    throw;
  }
}

// An update_scene from the command line, its errors naming the flag beside the key:
// `flags` maps a key path ("transfer.preset") to its flag
void update_from_flags(Scene& scene, const nlohmann::json& sections, const std::map<std::string, std::string>& flags) {
  const std::string name = "the command line";
  try {
    update_scene(scene, sections.dump(), name);
  } catch (const InputError& e) {
    std::string m = e.what();
    for (const auto& [key, flag] : flags) {
      const std::string prefix = name + ": " + key + ":";
      if (m.rfind(prefix, 0) == 0) throw InputError(flag + " (" + key + "):" + m.substr(prefix.size()));
    }
    throw;
  }
}

// --preset NAME, --window W, --level L: the scene's transfer function as a scene file's
// {"preset": NAME, "window": W, "level": L}
void apply_transfer_flags(const RenderArgs& a, Scene& scene) {
  if (a.preset.empty()) {
    if (a.window || a.level)
      throw InputError(std::string(a.window ? "--window" : "--level") +
                       ": moves and scales a preset: give --preset NAME too (volcast presets lists them)");
    return;
  }
  nlohmann::json t{{"preset", a.preset}};
  if (a.window) t["window"] = *a.window;
  if (a.level) t["level"] = *a.level;
  update_from_flags(scene, {{"transfer", t}},
                    {{"transfer.preset", "--preset"}, {"transfer.window", "--window"}, {"transfer.level", "--level"},
                     {"transfer", "--preset"}});
}

// --light headlight: one directional light along the view (turning with the eye in an
// orbit); --light none: no lights (unshaded unless render.shading says otherwise)
void apply_light_flag(const RenderArgs& a, Scene& scene) {
  if (a.light.empty()) return;
  nlohmann::json lights = nlohmann::json::array();
  if (a.light == "headlight") {
    const Vec3d d = scene.camera.center - scene.camera.eye;
    lights.push_back({{"type", "directional"}, {"direction", {d.x, d.y, d.z}}});
  } else if (a.light != "none") {
    throw InputError("--light: expected headlight or none, got '" + a.light + "'");
  }
  update_from_flags(scene, {{"lights", lights}}, {{"lights", "--light"}});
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
  }
  if (!a.size.empty()) std::tie(scene.camera.width, scene.camera.height) = parse_size(a.size);
  apply_setting_flags(a, scene);
  apply_transfer_flags(a, scene);
  scene.camera.validate("--size/camera");
  apply_light_flag(a, scene);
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
bool writes_exr(const RenderArgs& a) { return a.png.empty() || (a.output_option && a.output_option->count() > 0); }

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
                   (movie ? ": volcast does not write movies yet; write the frames as PNGs (--frames ... --png OUT.png) "
                            "and join them with ffmpeg (ffmpeg -i OUT_%04d.png movie" + e + ")"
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
  return outputs;
}

// The renderer --backend and --device ask for; over MPI, each rank's OpenCL renderer
std::unique_ptr<Renderer> make_render_renderer(const RenderArgs& a, MpiSession* session) {
  std::string note;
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
  if (!a.quiet && a.backend == "auto" && !session) std::cerr << "volcast: " << note << "\n";
  return renderer;
}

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
  std::fprintf(stderr, "volcast: %s%dx%d, %s on %s, %.3f s%s, %.1f M samples/s -> %s\n", series, scene.camera.width,
               scene.camera.height, frame.stats.backend.c_str(), frame.stats.device.c_str(), frame.stats.seconds,
               opencl, rate / 1e6, written.c_str());
}

// `session`: a data-parallel frame over MPI (every rank runs this; rank 0 writes the files)
int run_render_in(const RenderArgs& a, MpiSession* session) {
  const bool writer = !session || session->rank() == 0;
  Scene scene = load_render_scene(a, session, writer);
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
  if (!a.png.empty()) check_output_format(a.png, "--png", ".png");

  const std::unique_ptr<Renderer> renderer = make_render_renderer(a, session);
  ProgressBar bar(!a.quiet && writer && isatty(STDERR_FILENO));
  const bool exr = writes_exr(a);
  const std::size_t per_frame = std::size_t(exr) + std::size_t(!a.png.empty());
  const bool time_batch = batch && (a.frames.empty() || a.frames == "time");
  std::future<void> writing;  // the previous frame's files (after `files`: waited for before its rollback)
  for (std::size_t f = 0; f < frames.size(); ++f) {
    std::vector<std::string> warnings;
    const int step = batch && !time_batch ? scene.time : frames[f];  // the time step this frame shows
    const bool reads = scene.series && step != scene.time;             // (the scene's own step was read with it)
    const double read_start = seconds_now();
    if (batch) batch->apply(scene, frames[f], &warnings);
    else set_time(scene, frames[f], &warnings);
    const double read_seconds = seconds_now() - read_start;
    if (!a.quiet && writer)
      for (const std::string& w : warnings) std::cerr << "volcast: warning: " << w << "\n";
    // (the renderers' checks name key paths; the message names the scene too)
    RenderResult result;
    try {
      result = renderer->render(scene, [&](double p) { bar.update((double(f) + p) / double(frames.size())); });
    } catch (const InputError& e) {
      const std::string m = e.what();
      if (m.rfind(scene.source + ":", 0) == 0) throw;
      throw InputError(scene.source + ": " + m);
    }
    if (!writer) continue;  // (the frame is rank 0's to write)
    if (batch && !time_batch)
      result.image.metadata.strings["frame"] =
          std::to_string(frames[f]) + " of " + std::to_string(batch->count()) + " (" + a.frames + ": " + batch->describe(frames[f]) + ")";
    // The frame is written while the next one renders (one write in flight: the previous
    // frame's finishes, or throws, first); the transaction commits after the last
    if (writing.valid()) writing.get();
    auto frame = std::make_shared<RenderResult>(std::move(result));
    writing = std::async(std::launch::async, [&files, &outputs, &a, frame, f, per_frame, exr,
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
    });
    if (!a.quiet) {
      bar.finish();
      report_frame(a, scene, plan, f, *frame, outputs, reads, read_seconds);
    }
  }
  bar.finish();
  const double write_start = seconds_now();
  if (writing.valid()) writing.get();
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


// The render subcommand and its flags, filling `r`
CLI::App* add_render_command(CLI::App& app, RenderArgs& r) {
  CLI::App* render = app.add_subcommand("render", "render a scene (the built-in paper scene without one) to EXR");
  render->add_option("scene", r.scene_path,
                     "scene JSON file ('-': standard input), or a volume file (.nrrd, .nhdr, .mha, .mhd, .nii, .nii.gz, or a DICOM directory or .dcm slice) rendered with defaults");
  r.output_option = render->add_option("-o,--output", r.output,
                                       "output EXR (default volcast.exr; none when --png is given without -o)");
  render->add_option("--png", r.png, "write an 8-bit sRGB PNG (beside the EXR when -o is given)");
  render->add_option("--backend", r.backend, "auto | scalar | opencl (default auto)");
  render->add_option("--device", r.device, "OpenCL device: index or name substring, a comma-separated list of them or 'all' (the image split across "
                     "them by speed); default VOLCAST_DEVICE, else the first GPU, else the first device");
  render->add_option("--size", r.size, "image size WIDTHxHEIGHT, overrides the scene");
  render->add_option("--quality", r.quality,
                     "draft | interactive | reference: a measured preset of step, interpolation, early termination "
                     "and quadrature (docs/accuracy.md); the setting flags below refine it");
  // Every render setting of the scene file's "render" object, as --key-with-dashes
  for (const RenderKey& k : render_keys())
    r.setting_options[k.key] = render->add_option(k.flag(), r.settings[k.key], k.help + "; overrides render." + k.key);
  render->add_option("--depth-in", r.depth_in,
                     "opaque geometry to render into: an EXR whose Z (t along the primary ray) ends the rays and whose RGBA, "
                     "when present, the volume composites over (docs/model.md section 10)");
  render->add_option("--time", r.time,
                     "a time series' step to render (default the scene's volume.time), or 'all': every step, to "
                     "OUT_0000.exr, OUT_0001.exr, ... (PNGs likewise), all written or none");
  render->add_option("--frames", r.frames,
                     "a batch of frames, to OUT_0000.exr, OUT_0001.exr, ... (PNGs likewise), all written or none: "
                     "orbit:N[:DEGREES] (the eye and lights turned about camera.up), KEY:A:B:N (a render setting from A "
                     "to B, e.g. iso_value:100:300:8), shift:A:B:N (the transfer function slid along the values) or "
                     "time (every step of the series)");
  render->add_option("--shard", r.shard,
                     "K/N: render only frames K, K+N, K+2N, ... of the batch (K from 0), for a job array or GNU "
                     "parallel; the frames equal a serial run's bit for bit");
  render->add_option("--preset", r.preset,
                     "a named transfer function (volcast presets lists them), as the scene's "
                     "\"transfer\": {\"preset\": NAME}; overrides the scene's transfer function");
  render->add_option("--window", r.window, "the preset's window (the width of values it spans), with --preset");
  render->add_option("--level", r.level, "the preset's level (the value at its centre), with --preset");
  render->add_option("--light", r.light,
                     "headlight: one directional light along the view; none: no lights; replaces the scene's lights");
  render->add_flag("--half", r.half, "write half-float EXR channels instead of 32-bit float");
  render->add_flag("-q,--quiet", r.quiet, "no progress bar and no summary line");
  return render;
}
