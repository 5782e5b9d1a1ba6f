// volcast render's flags (apps/volcast_render_flags.h): the render subcommand's options, their
// values parsed and applied over the scene.
#include "volcast_render_flags.h"

#include <CLI/CLI.hpp>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "app_support.h"
#include "volcast/error.h"
#include "volcast/scene.h"
#include "volcast_movie.h"
#include "volcast_render_look.h"

using namespace volcast;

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
    for (const auto& [key, flag] : flags) {  // (a key under a render flag's: "render.level.auto")
      const std::string under = name + ": " + key + ".";
      if (key.rfind("render.", 0) != 0) continue;
      if (m.rfind(under, 0) == 0) {
        const std::string rest = m.substr(name.size() + 2);
        const std::size_t colon = rest.find(':');
        throw InputError(flag + " (" + rest.substr(0, colon) + ")" + rest.substr(colon));
      }
    }
    throw;
  }
}

// The render-setting flags given, as the scene file's "render" object, applied with
// update_scene (as Python's keyword settings are); errors name the flag and the key
void apply_setting_flags(const RenderArgs& a, Scene& scene) {
  nlohmann::json render = nlohmann::json::object();
  std::map<std::string, std::string> flags;
  for (const RenderKey& k : render_keys()) {
    if (a.setting_options.at(k.key)->count() > 0) render[k.key] = flag_value(k, a.settings.at(k.key));
    flags["render." + k.key] = k.flag();
  }
  if (!render.empty()) update_from_flags(scene, {{"render", render}}, flags);
}

// --preset NAME, --window W, --level L: the scene's transfer function as a scene file's
// {"preset": NAME, "window": W, "level": L}
void apply_transfer_flags(const RenderArgs& a, Scene& scene) {
  if (a.preset.empty()) {
    if ((a.window || a.level) && a.colormap.empty())
      throw InputError(std::string(a.window ? "--window" : "--level") +
                       ": moves and scales a preset or a colour map: give --preset NAME or --colormap NAME too (volcast "
                       "presets lists the presets)");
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

// The render subcommand and its flags, filling `r`
CLI::App* add_render_command(CLI::App& app, RenderArgs& r) {
  CLI::App* render = app.add_subcommand("render", "render a scene (the built-in paper scene without one) to EXR");
  render->add_option("scene", r.scene_path,
                     "scene JSON file ('-': standard input), or a volume file (.nrrd, .nhdr, .mha, .mhd, .nii, .nii.gz, an OME-Zarr store, or a DICOM directory or .dcm slice) rendered with defaults");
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
  render->add_option("--window", r.window,
                     "the preset's or colour map's window (the width of values it spans), with --preset or --colormap");
  render->add_option("--level", r.level,
                     "the preset's or colour map's level (the value at its centre), with --preset or --colormap");
  render->add_option("--colormap", r.colormap,
                     "grey | bone | hot | viridis | inferno | cool-warm: the colours over the value range (or "
                     "--window/--level), the opacity the transfer function's; labels: each integer label but 0 a "
                     "categorical colour, opaque");
  render->add_option("--light", r.light,
                     "headlight: one directional light along the view; none: no lights; replaces the scene's lights");
  add_look_options(*render, r);
  add_movie_options(*render, r);
  render->add_flag("--half", r.half, "write half-float EXR channels instead of 32-bit float");
  render->add_flag("--no-estimate", r.no_estimate,
                   "no error estimate (volcast:error_estimate in the EXR header and the summary line; it renders 256 "
                   "sampled pixels with the oracle, docs/model.md \"Error estimate\")");
  render->add_flag("--error-channel", r.error_channel,
                   "add the per-pixel error estimate to the EXR as the channel `error` (a second frame at half the "
                   "step, docs/model.md \"Error estimate\")");
  render->add_flag("-q,--quiet", r.quiet, "no progress bar and no summary line");
  return render;
}
