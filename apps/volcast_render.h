// volcast render: its flags (RenderArgs, add_render_command) and the render itself, one frame,
// a time series or a batch of frames, on one process or as a data-parallel frame over MPI
// (apps/volcast_render.cpp).
#pragma once

#include <CLI/CLI.hpp>
#include <map>
#include <optional>
#include <string>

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
  std::string preset;    // a named transfer function (volcast presets), moved by window and level
  std::optional<double> window, level;
  std::string light;     // headlight | none: the scene's lights replaced
  std::string colormap;  // a named colour map (volcast/colormaps.h) over the range or the window
  std::string lut;       // a colour table file (mricron .lut, ITK-SNAP, 3D Slicer) as a label map
  std::string view;      // anterior | posterior | left | right | superior | inferior (volcast/views.h)
  std::optional<double> azimuth, elevation, zoom;
  bool fit = false;      // the camera framing the box of what the transfer function shows
  int fps = 24;          // a movie's frames a second (-o OUT.mp4 | .webm | .gif with --frames)
  // One flag per render setting (settings_table.h): key -> the flag's text, when given
  std::map<std::string, std::string> settings;
  std::map<std::string, CLI::Option*> setting_options;
  CLI::Option* output_option = nullptr;  // -o, to tell whether it was given
  bool half = false;
  bool no_estimate = false;  // no error estimate in the EXR header and summary line
  bool error_channel = false;  // the per-pixel estimate as the EXR's `error` channel
  bool quiet = false;
};

CLI::App* add_render_command(CLI::App& app, RenderArgs& r);

// Renders as `a` asks; 0 on success (errors are thrown: InputError for bad input)
int run_render(const RenderArgs& a);
