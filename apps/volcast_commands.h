// The CLI's commands beside render (apps/volcast_commands.cpp), and what they share with
// render (apps/volcast_main.cpp parses the flags and calls them).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

// Fails before rendering when an output's directory does not exist; `flag` names the option
void check_output_dir(const std::string& path, const std::string& flag);

int run_presets();                                                 // volcast presets
int run_settings(bool markdown);                                   // volcast settings [--markdown]
int run_compatibility(bool markdown);                              // volcast compatibility [--markdown]
// volcast convert IN OUT; `chunk` (0: the default, 64) and `raw_chunks` for an OME-Zarr output only
int run_convert(const std::string& in, const std::string& out, std::uint64_t chunk = 0, bool raw_chunks = false);
// volcast info FILE [--estimate [--estimate-rays N]]: `estimate_rays` -1 for no estimate, 0 for
// the estimate's default pixels
int run_info(const std::string& path, int estimate_rays = -1);
// volcast diff A B [--max-abs E] [--out DIFF.exr]
int run_diff(const std::string& a, const std::string& b, std::optional<double> max_abs, const std::string& out);
int run_devices();                                                 // volcast devices
int run_check(const std::string& device, const std::string& failures, bool verbose);     // volcast check
int run_view(int argc, char** argv);                               // volcast view ARGS... (execs the viewer)
