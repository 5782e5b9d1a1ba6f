// The volcast CLI: parse arguments, call the engine, report. Exit 1 for bad input, 2 for
// device or runtime failures.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <algorithm>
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

#include "io/image_files.h"
#include "io/output_files.h"
#include "io/volume_io.h"
#include "settings_table.h"
#include "volcast/check.h"
#include "volcast/devices.h"
#include "volcast/error.h"
#include "volcast/frames.h"
#include "volcast/renderer.h"
#include "volcast/scene.h"
#include "volcast/version.h"
#if VOLCAST_WITH_MPI
#include "volcast_mpi.h"
#endif

namespace {

using namespace volcast;

std::string vec_str(const Vec3d& v) {
  std::ostringstream o;
  o << "(" << v.x << ", " << v.y << ", " << v.z << ")";
  return o.str();
}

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

// Fails before rendering when an output's directory does not exist.
void check_output_dir(const std::string& path, const std::string& flag) {
  const std::size_t slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
  struct stat st {};
  if (stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
    throw InputError(flag + ": the directory '" + dir + "' of '" + path + "' does not exist");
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

struct RenderArgs {
  std::string scene_path;
  std::string output = "volcast.exr";
  std::string png;
  std::string backend = "auto";
  std::string device;
  std::string size;
  std::string quality;
  std::string depth_in;  // the host's opaque geometry: an EXR's Z and RGBA (docs/model.md section 10)
  std::string time;      // a time step of a series, or "all" (README, "time series")
  std::string frames;    // a batch of frames (volcast/frames.h): orbit:N, KEY:A:B:N, shift:A:B:N, time
  std::string shard;     // K/N: the batch's frames K, K + N, ... only
  // One flag per render setting (settings_table.h): key -> the flag's text, when given
  std::map<std::string, std::string> settings;
  std::map<std::string, CLI::Option*> setting_options;
  bool half = false;
  bool quiet = false;
};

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

#if VOLCAST_WITH_MPI
using MpiSession = mpi::Session;
#else
struct MpiSession {
  int rank() const { return 0; }
  int size() const { return 1; }
};
#endif

// `session`: a data-parallel frame over MPI (every rank runs this; rank 0 writes the files)
int run_render_in(const RenderArgs& a, MpiSession* session) {
  const bool writer = !session || session->rank() == 0;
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
  scene.camera.validate("--size/camera");
  if (!a.depth_in.empty()) {
    scene.host = std::make_shared<HostLayer>(read_host_layer(a.depth_in, scene.camera.width, scene.camera.height));
    scene.inputs.push_back(a.depth_in);  // an input: never an output of this render
  }
  // The frames to render: one (the scene's own time step, or the one --time picks), every
  // time step (--time all), or a batch (--frames), all of it or one --shard of it. Each frame
  // is set from the scene as loaded (FrameBatch::apply), so shards render what a serial run does
  std::optional<FrameBatch> batch;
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
  std::vector<int> frames{scene.time};
  if (batch) frames = shard_frames(batch->count(), a.shard.empty() ? Shard{} : parse_shard(a.shard));
  else if (!a.time.empty())
    frames = {parse_flag("--time", [&](const std::string& text) { return parse_time(text, scene.time_steps()); }, a.time)};
#if VOLCAST_WITH_MPI
  // Ranks given other arguments hung or composited a wrong image: every rank compares first
  if (session) {
    std::string which = "--frames '" + a.frames + "', --time '" + a.time + "', --shard '" + a.shard + "': frames";
    for (int i : frames) which += " " + std::to_string(i);
    mpi::check_ranks_agree(*session, scene, which);
  }
#endif
  if (batch) {
    // One file a frame, named from -o and --png: a device or other non-regular file has no
    // numbered siblings to write (-o /dev/null_0000 would be a new file beside the device)
    const std::string what = a.frames.empty() ? "--time all" : "--frames";
    for (const auto& [path, flag] : {std::pair<std::string, const char*>{a.output, "-o"}, {a.png, "--png"}}) {
      struct stat st {};
      if (!path.empty() && ::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode))
        throw InputError(what + ": " + flag + " '" + path +
                         "' is not a regular file; every frame is written to its own file named from it (OUT_0000.exr, "
                         "...): give a file name");
    }
  }
  // Every output checked before rendering: the EXRs and PNGs are one transaction (all the
  // frames or none), and none may be one of the files the scene was read from (io/output_files.h)
  std::vector<io::OutputSpec> outputs;
  for (int i : frames) {
    outputs.push_back({batch ? frame_path(a.output, i, batch->count()) : a.output, "-o"});
    if (!a.png.empty()) outputs.push_back({batch ? frame_path(a.png, i, batch->count()) : a.png, "--png"});
  }
  if (frames.empty() && !a.quiet)
    std::cerr << "volcast: shard " << a.shard << " of a batch of " << batch->count() << " frames has no frames to render\n";
  io::OutputFiles files(writer ? outputs : std::vector<io::OutputSpec>{}, scene.inputs);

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
  ProgressBar bar(!a.quiet && writer && isatty(STDERR_FILENO));
  const std::size_t per_frame = a.png.empty() ? 1 : 2;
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
    writing = std::async(std::launch::async, [&files, &outputs, &a, frame, f, per_frame, background = scene.render.background] {
      const std::string& exr = outputs[f * per_frame].path;
      files.write(f * per_frame, [&](const std::string& temp) {
        io::write_exr_file(frame->image, exr, temp, a.half ? ExrPixelType::half : ExrPixelType::float32);
      });
      if (!a.png.empty())
        files.write(f * per_frame + 1, [&](const std::string& temp) {
          io::write_png_file(frame->image, outputs[f * per_frame + 1].path, temp, background);
        });
    });
    if (!a.quiet) {
      bar.finish();
      const double rate = frame->stats.seconds > 0 ? double(frame->stats.samples) / frame->stats.seconds : 0.0;
      char opencl[96] = "";
      if (!frame->stats.build_options.empty())
        std::snprintf(opencl, sizeof opencl, " (kernel %.3f s, build %.2f s)", frame->stats.kernel_seconds,
                      frame->stats.build_seconds);
      char series[160] = "";
      if (batch && !time_batch)
        std::snprintf(series, sizeof series, "frame %d of %d (%s), ", frames[f], batch->count(),
                      batch->describe(frames[f]).c_str());
      else if (scene.series && reads)
        std::snprintf(series, sizeof series, "time step %d of %d (read %.3f s), ", scene.time, scene.time_steps(), read_seconds);
      else if (scene.series)
        std::snprintf(series, sizeof series, "time step %d of %d, ", scene.time, scene.time_steps());
      const std::string& png = a.png.empty() ? a.png : outputs[f * per_frame + 1].path;
      std::fprintf(stderr, "volcast: %s%dx%d, %s on %s, %.3f s%s, %.1f M samples/s -> %s%s%s\n", series, scene.camera.width,
                   scene.camera.height, frame->stats.backend.c_str(), frame->stats.device.c_str(), frame->stats.seconds,
                   opencl, rate / 1e6, outputs[f * per_frame].path.c_str(), png.empty() ? "" : ", ", png.c_str());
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

// The named transfer functions (docs/model.md section 5), one a line: name, units, the
// window and level they come with, what they show
int run_presets() {
  for (const TransferPreset& p : transfer_presets()) {
    char span[96];
    if (p.hounsfield) std::snprintf(span, sizeof span, "HU, window %g level %g", p.window, p.level);
    else std::snprintf(span, sizeof span, "over the value range");
    std::printf("%-12s %-34s %s\n", p.name.c_str(), span, p.description.c_str());
  }
  std::printf("\nuse: \"transfer\": {\"preset\": NAME} with \"window\" and \"level\" or \"range\": [lo, hi] to move it; "
              "docs/images/presets.png shows each\n");
  return 0;
}

// Every render setting: key, flag, default and help (settings_table.h); --markdown prints
// the README's reference of them
int run_settings(bool markdown) {
  if (markdown) {
    std::cout << render_keys_markdown();
    return 0;
  }
  const RenderSettings defaults;
  for (const RenderKey& k : render_keys())
    std::printf("%-20s %-22s default %-10s %s\n", k.key.c_str(), k.flag().c_str(),
                k.derived_default ? "derived" : k.show(defaults).c_str(),
                k.help.c_str());
  return 0;
}

int run_convert(const std::string& in, const std::string& out) {
  // (the outputs checked before the read as well, so a bad one fails before a long read)
  io::OutputFiles early({{out, "output"}}, {in});
  const Scene s = load_scene(in);
  for (const std::string& w : s.warnings) std::cerr << "volcast: warning: " << w << "\n";
  for (const std::string& written : io::write_volume_file(*s.volume, out, s.inputs))
    std::cerr << "volcast: wrote " << written << "\n";
  return 0;
}

int run_info(const std::string& path) {
  const Scene s = load_scene(path);
  for (const std::string& w : s.warnings) std::cerr << "volcast: warning: " << w << "\n";
  const Volume& v = *s.volume;
  const auto [lo, hi] = v.range();
  std::cout << "scene:        " << s.source << "\n"
            << "volume:       " << s.volume_source << "\n";
  if (s.series)
    std::cout << "  time steps: " << s.time_steps() << " (step " << s.time << " shown below; render --time picks one or all)\n";
  std::cout
            << "  dims:       " << v.dims()[0] << " x " << v.dims()[1] << " x " << v.dims()[2] << " ("
            << v.voxel_count() << " voxels, " << v.size_bytes() << " bytes)\n"
            << "  dtype:      " << to_string(v.type()) << "\n"
            << "  range:      [" << lo << ", " << hi << "]\n"
            << "  spacing:    " << vec_str(v.spacing()) << "\n"
            << "  origin:     " << vec_str(v.origin()) << "\n"
            << "  box:        " << vec_str(v.box_lo()) << " - " << vec_str(v.box_hi()) << "\n";
  // A summary of the value distribution: the share of voxels in 8 equal bins over the range
  {
    std::uint64_t bins[8] = {};
    const Dims n = v.dims();
    for (std::uint64_t k = 0; k < n[2]; ++k)
      for (std::uint64_t j = 0; j < n[1]; ++j)
        for (std::uint64_t i = 0; i < n[0]; ++i) {
          const double x = v.value(i, j, k);
          const int b = hi > lo ? std::min(7, int((x - lo) / (hi - lo) * 8)) : 0;
          ++bins[b];
        }
    std::cout << "  histogram:  8 bins over the range, % of voxels:";
    char cell[32];
    for (std::uint64_t b : bins) {
      std::snprintf(cell, sizeof cell, " %.1f", 100.0 * double(b) / double(v.voxel_count()));
      std::cout << cell;
    }
    std::cout << "\n";
  }
  const TransferFunction& t = s.transfer;
  if (s.by_label) {
    std::cout << "transfer:     by label, " << s.by_label->functions.size() << " labels' control points (labels";
    for (const auto& entry : s.by_label->functions) std::cout << " " << entry.first;
    std::cout << ") from the label volume " << s.by_label->source;
  } else if (t.kind() == TransferFunction::Kind::points) {
    std::cout << "transfer:     " << t.points().size() << " control points over [" << t.points().front().value << ", "
              << t.points().back().value << "]";
  } else if (t.kind() == TransferFunction::Kind::boxes) {
    std::cout << "transfer:     2D, " << t.boxes().size() << " boxes over value and gradient magnitude";
  } else {
    std::cout << "transfer:     label map of " << t.labels().size() << " labels";
  }
  std::cout << ", opacity_unit_distance " << t.opacity_unit_distance() << "\n";
  const Camera& c = s.camera;
  std::cout << "camera:       " << to_string(c.projection) << ", "
            << (c.projection == Projection::perspective ? "fov_y " + std::to_string(c.fov_y) + " deg"
                                                        : "view_height " + std::to_string(c.view_height))
            << ", " << c.width << "x" << c.height << "\n"
            << "  eye:        " << vec_str(c.eye) << "\n"
            << "  center:     " << vec_str(c.center) << "\n"
            << "  up:         " << vec_str(c.up) << "\n";
  const RenderSettings& r = s.render;
  // Every render key as the settings table prints it, a few a line ("derived": resolved below)
  std::cout << "render:      ";
  int on_line = 0;
  for (const RenderKey& k : render_keys()) {
    if (on_line == 4) {
      std::cout << "\n             ";
      on_line = 0;
    }
    std::cout << (on_line ? ", " : " ") << k.key << " " << k.show(r);
    ++on_line;
  }
  std::cout << "\n"
            << "shading:      " << (s.shading_enabled() ? "on" : "off") << ", " << s.lights.size() << " lights, shadows "
            << (r.shadows ? "on (step " + std::to_string(s.shadow_step()) + ")" : std::string("off"))
            << ", gradient_threshold " << s.gradient_threshold() << "\n";
  for (std::size_t i = 0; i < s.lights.size(); ++i) {
    const Light& l = s.lights[i];
    std::cout << "  light " << i << ":    "
              << (l.type == Light::Type::point ? "point at " + vec_str(l.position)
                                               : "directional along " + vec_str(l.direction))
              << ", intensity " << vec_str(l.intensity) << "\n";
  }
  const Material& m = s.material;
  std::cout << "material:     " << to_string(m.model) << ", ka " << m.ka << ", kd " << m.kd << ", ks " << m.ks << ", kt "
            << m.kt << ", roughness " << m.roughness << ", F0 " << m.fresnel_f0() << ", ior " << m.refraction_index()
            << ", shininess " << m.shininess << "; ambient " << vec_str(s.ambient) << "\n";
  return 0;
}

// Exit 3 when --max-abs is given and exceeded (or a value is NaN)
int run_diff(const std::string& a, const std::string& b, std::optional<double> max_abs) {
  const Image image_a = read_exr(a);
  const Image image_b = read_exr(b);
  const ImageDiff d = diff_images(image_a, image_b);
  std::printf("max_abs %.9g\nrmse %.9g\npsnr %.3f dB\n", d.max_abs, d.rmse, d.psnr);
  if (d.non_finite > 0)
    std::printf("non-finite %llu channels are NaN or an infinity in one image only\n",
                static_cast<unsigned long long>(d.non_finite));
  if (max_abs && !(d.max_abs <= *max_abs)) {
    std::printf("FAIL: max_abs %.9g exceeds --max-abs %.9g\n", d.max_abs, *max_abs);
    return 3;
  }
  return 0;
}

std::string mib(std::uint64_t bytes) { return std::to_string(bytes / (1024 * 1024)) + " MiB"; }

int run_devices() {
  if (!opencl_compiled_in()) {
    std::cout << "no OpenCL device found: this build of volcast has no OpenCL backend\n";
    return 0;
  }
  const std::vector<DeviceInfo> devices = list_devices();
  if (devices.empty()) {
    std::cout << "no OpenCL device found (is an ICD such as pocl-opencl-icd installed?)\n";
    return 0;
  }
  for (const DeviceInfo& d : devices) {
    std::cout << d.index << ": " << d.name << "\n"
              << "    platform:        " << d.platform << "\n"
              << "    type:            " << d.type << "\n"
              << "    compute units:   " << d.compute_units << "\n"
              << "    global memory:   " << mib(d.global_memory) << "\n"
              << "    max allocation:  " << mib(d.max_allocation) << "\n"
              << "    image support:   " << (d.image_support ? "yes" : "no") << "\n"
              << "    double support:  " << (d.double_support ? "yes" : "no") << "\n"
              << "    OpenCL C:        " << d.opencl_c_version << "\n"
              << "    driver:          " << d.driver_version << "\n";
  }
  return 0;
}

int run_check(const std::string& device, const std::string& failures, bool verbose) {
  std::vector<int> indices;
  if (!device.empty()) {
    indices.push_back(select_device(device).index);
  } else {
    for (const DeviceInfo& d : list_devices()) indices.push_back(d.index);
  }
  if (indices.empty()) throw RuntimeError("volcast check: no OpenCL device found (is an ICD such as pocl-opencl-icd installed?)");
  if (!failures.empty()) check_output_dir(failures + "/x", "--failures");
  const auto reports = check_devices(indices, failures, [&](const DeviceInfo& d, const CaseResult& c) {
    if (!verbose) return;
    std::printf("  %s %-62s %s%s%s\n", c.pass ? "ok  " : "FAIL", c.name.c_str(), describe(c).c_str(),
                c.error.empty() ? "" : "  ", c.error.c_str());
    (void)d;
  });
  bool all = true;
  for (const DeviceReport& r : reports) {
    std::cout << r.verdict() << "\n";
    all = all && r.pass();
  }
  return all ? 0 : 2;
}

// `volcast view ARGS...`: the browser viewer, python3 -m volcast_view ARGS... (its options are
// its own: volcast view --help) with the module's directory on PYTHONPATH
int run_view(int argc, char** argv) {
#ifdef VOLCAST_PYTHON_EXECUTABLE
  // The installed volcast runs the installed viewer; the build tree's, the build tree's
  std::string self(4096, '\0');
  const ssize_t n = readlink("/proc/self/exe", self.data(), self.size() - 1);
  self.resize(n > 0 ? std::size_t(n) : 0);
  const bool installed = self.rfind(std::string(VOLCAST_INSTALLED_BIN_DIR) + "/", 0) == 0;
  std::vector<std::string> dirs{VOLCAST_PYTHON_BUILD_DIR, VOLCAST_PYTHON_INSTALLED_DIR};
  if (installed) std::swap(dirs[0], dirs[1]);
  if (const char* given = std::getenv("VOLCAST_PYTHONPATH")) dirs.insert(dirs.begin(), given);
  std::string dir;
  struct stat st{};
  for (const std::string& d : dirs)
    if (stat((d + "/volcast_view.py").c_str(), &st) == 0) {
      dir = d;
      break;
    }
  if (dir.empty()) {
    std::cerr << "volcast: error: view: volcast_view.py is in none of " << dirs[0] << ", " << dirs[1]
              << " (build the Python module: cmake --build build)\n";
    return 1;
  }
  const char* old = std::getenv("PYTHONPATH");
  const std::string path = dir + (old && *old ? std::string(":") + old : std::string());
  setenv("PYTHONPATH", path.c_str(), 1);
  std::vector<char*> args{const_cast<char*>(VOLCAST_PYTHON_EXECUTABLE), const_cast<char*>("-m"),
                          const_cast<char*>("volcast_view")};
  for (int i = 2; i < argc; ++i) args.push_back(argv[i]);
  args.push_back(nullptr);
  execv(VOLCAST_PYTHON_EXECUTABLE, args.data());
  std::cerr << "volcast: error: view: cannot run " << VOLCAST_PYTHON_EXECUTABLE << ": " << std::strerror(errno) << "\n";
  return 1;
#else
  (void)argc;
  (void)argv;
  std::cerr << "volcast: error: view needs the Python module, which this build does not have (configure with "
               "-DVOLCAST_PYTHON=ON and pybind11, NumPy; .ci/setup installs them)\n";
  return 1;
#endif
}

}  // namespace

int main(int argc, char** argv) {
  // The viewer's arguments are its own (python3 -m volcast_view): passed on whole
  if (argc >= 2 && std::string(argv[1]) == "view") return run_view(argc, argv);
  CLI::App app{"volcast: volume ray casting to OpenEXR"};
  app.set_version_flag("--version", std::string("volcast ") + VOLCAST_VERSION);
  app.require_subcommand(1);
  RenderArgs r;
  auto* render = app.add_subcommand("render", "render a scene (the built-in paper scene without one) to EXR");
  render->add_option("scene", r.scene_path,
                     "scene JSON file ('-': standard input), or a volume file (.nrrd, .nhdr, .mha, .mhd, .nii, .nii.gz, or a DICOM directory or .dcm slice) rendered with defaults");
  render->add_option("-o,--output", r.output, "output EXR (default volcast.exr)");
  render->add_option("--png", r.png, "also write an 8-bit sRGB PNG preview");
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
  render->add_flag("--half", r.half, "write half-float EXR channels instead of 32-bit float");
  render->add_flag("-q,--quiet", r.quiet, "no progress bar and no summary line");
  std::string info_path;
  auto* info = app.add_subcommand("info", "print what a scene resolves to, without rendering");
  info->add_option("scene", info_path, "scene JSON file ('-': standard input), or a volume file (.nrrd, .nhdr, .mha, .mhd, .nii, .nii.gz, or a DICOM directory or .dcm slice)")
      ->required();
  std::string diff_a, diff_b;
  std::string convert_in, convert_out;
  auto* convert = app.add_subcommand("convert", "write a volume (a volume file or a scene's) as .raw with a JSON "
                                                "sidecar scene, .nrrd, .mha, .nii or .nii.gz");
  convert->add_option("input", convert_in, "volume file (.nrrd, .nhdr, .mha, .mhd, .nii, .nii.gz, or a DICOM directory or .dcm slice) or scene JSON")
      ->required();
  convert->add_option("output", convert_out, "OUT.raw (+ OUT.raw.json), OUT.nrrd, OUT.mha, OUT.nii or OUT.nii.gz")->required();
  auto* diff = app.add_subcommand("diff", "compare two EXR images: max abs, RMSE, PSNR");
  diff->add_option("a", diff_a, "first EXR")->required();
  diff->add_option("b", diff_b, "second EXR")->required();
  std::optional<double> diff_max_abs;
  diff->add_option("--max-abs", diff_max_abs, "exit 3 when the largest difference exceeds this")
      ->check(CLI::NonNegativeNumber);

  app.add_subcommand("view", "explore a scene or volume in the browser, rendered by volcast (volcast view --help)");
  app.add_subcommand("devices", "list the OpenCL devices found");
  app.add_subcommand("presets", "list the named transfer functions (\"transfer\": {\"preset\": NAME})");
  bool settings_markdown = false;
  auto* settings = app.add_subcommand("settings", "list every render setting: its scene key, its flag, its default");
  settings->add_flag("--markdown", settings_markdown, "print the README's reference of the render keys");
  std::string check_device, check_failures;
  bool check_verbose = false;
  auto* check = app.add_subcommand("check", "render the portability suite on each OpenCL device and compare with the "
                                            "scalar oracle; exit 0 only if every device passes");
  check->add_option("--device", check_device, "only this device (index or name substring)");
  check->add_option("--failures", check_failures, "write expected, actual and diff EXRs of failing cases here");
  check->add_flag("-v,--verbose", check_verbose, "print every case's metrics");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "volcast: error: " << e.what() << "\n" << "run 'volcast --help' for usage\n";
    return 1;
  }
  try {
    if (*render) return run_render(r);
    if (*info) return run_info(info_path);
    if (*convert) return run_convert(convert_in, convert_out);
    if (*diff) return run_diff(diff_a, diff_b, diff_max_abs);
    if (app.got_subcommand("devices")) return run_devices();
    if (app.got_subcommand("presets")) return run_presets();
    if (*settings) return run_settings(settings_markdown);
    if (*check) return run_check(check_device, check_failures, check_verbose);
  } catch (const InputError& e) {
    std::cerr << "volcast: error: " << e.what() << "\n";
    return 1;
  } catch (const std::bad_alloc&) {
    std::cerr << "volcast: error: out of memory: an allocation failed although the memory check passed (the machine's "
                 "free memory changed, or a limit volcast does not see); nothing was written\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "volcast: error: " << e.what() << "\n";
    return 2;
  }
  return 1;
}
