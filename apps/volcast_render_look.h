// volcast render's flags for how the image looks (apps/volcast_render_look.cpp): --colormap,
// the camera's --view, --azimuth, --elevation, --zoom and --fit, and --passes (jittered passes
// averaged, as volcast view converges).
#pragma once

#include <CLI/CLI.hpp>

#include "volcast/renderer.h"
#include "volcast/scene.h"
#include "volcast_render.h"

// --lut, --view, --azimuth, --elevation, --zoom, --fit and --passes, filling `r`
void add_look_options(CLI::App& render, RenderArgs& r);
// --colormap NAME: the scene's transfer function's colours replaced by the map's over the
// value range (or --window/--level), its opacity kept; labels: a categorical label map
void apply_colormap_flag(const RenderArgs& a, volcast::Scene& scene);
// --lut FILE: the scene's transfer function a label map read from a colour table
void apply_lut_flag(const RenderArgs& a, volcast::Scene& scene);
// --view, --azimuth, --elevation, --fit, --zoom, in that order, about the scene's camera;
// `note` says which frame the view was taken in
void apply_camera_flags(const RenderArgs& a, volcast::Scene& scene, std::string* note);
