// The volcast CLI: parse arguments, call the engine, report. Exit 1 for bad input, 2 for
// device or runtime failures. `render` is apps/volcast_render.cpp's, the other commands
// apps/volcast_commands.cpp's.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <iostream>
#include <new>
#include <optional>
#include <string>
#include <vector>
#include <sys/stat.h>

#include "volcast/error.h"
#include "volcast/version.h"
#include "volcast_commands.h"
#include "volcast_render.h"

using namespace volcast;

void check_output_dir(const std::string& path, const std::string& flag) {
  const std::size_t slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
  struct stat st {};
  if (stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
    throw InputError(flag + ": the directory '" + dir + "' of '" + path + "' does not exist");
}

namespace {

// Edits from a to b: insertions, deletions, substitutions and swaps of two neighbours
// (the optimal string alignment distance)
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i)
    for (std::size_t j = 1; j <= b.size(); ++j) {
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[a.size()][b.size()];
}

// What other tools call a flag volcast has (ParaView's sample distance, VTK's and Slicer's
// words), for the hint: the name typed, the flag it means
const std::pair<const char*, const char*> kFlagSynonyms[] = {
    {"--sample-distance", "--step"}, {"--sampling-distance", "--step"}, {"--step-size", "--step"},
    {"--spacing", "--step"},         {"--resolution", "--size"},        {"--width", "--size"},
    {"--height", "--size"},          {"--image-size", "--size"},        {"--colour-map", "--colormap"},
    {"--cmap", "--colormap"},        {"--lookup-table", "--lut"},       {"--color-table", "--lut"},
    {"--out", "--output"},           {"--camera", "--view"},
};

// For each --flag of the command line its subcommand does not have, the nearest one it has
// ("did you mean --preset?"): another tool's name for it, a flag it starts with
// (--step-size: --step), or one a few edits away
std::string flag_hints(CLI::App& app, int argc, char** argv) {
  std::vector<CLI::App*> used = app.get_subcommands();
  CLI::App* sub = used.empty() ? &app : used.front();
  std::vector<std::string> known;
  for (const CLI::Option* o : sub->get_options())
    for (const std::string& n : o->get_lnames()) known.push_back("--" + n);
  std::string hints;
  for (int i = 1; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg.rfind("--", 0) != 0 || arg.size() < 3) continue;
    arg = arg.substr(0, arg.find('='));
    if (std::find(known.begin(), known.end(), arg) != known.end()) continue;
    std::string best;
    std::size_t best_d = std::max<std::size_t>(2, arg.size() / 3) + 1;
    for (const std::string& k : known)
      if (const std::size_t d = edit_distance(arg, k); d < best_d) best = k, best_d = d;
    for (const std::string& k : known)  // (the longest flag the argument starts with, and a dash)
      if (best.empty() && arg.size() > k.size() + 1 && arg.compare(0, k.size(), k) == 0 && arg[k.size()] == '-')
        best = k;
    for (const auto& [typed, meant] : kFlagSynonyms)
      if (arg == typed && std::find(known.begin(), known.end(), meant) != known.end()) best = meant;
    if (!best.empty()) hints += "volcast: " + arg + " is not a flag of volcast " + sub->get_name() + "; did you mean " + best + "?\n";
  }
  return hints;
}

}  // namespace

int main(int argc, char** argv) {
  // The viewer's arguments are its own (python3 -m volcast_view): passed on whole
  if (argc >= 2 && std::string(argv[1]) == "view") return run_view(argc, argv);
  CLI::App app{"volcast: volume ray casting to OpenEXR"};
  app.set_version_flag("--version", std::string("volcast ") + VOLCAST_VERSION);
  app.require_subcommand(1);
  RenderArgs r;
  CLI::App* render = add_render_command(app, r);
  std::string info_path;
  auto* info = app.add_subcommand("info", "print what a scene resolves to, without rendering");
  info->add_option("scene", info_path, "scene JSON file ('-': standard input), or a volume file (.nrrd, .nhdr, .mha, .mhd, .nii, .nii.gz, an OME-Zarr store, or a DICOM directory or .dcm slice)")
      ->required();
  bool info_estimate = false;
  int info_rays = 0;
  info->add_flag("--estimate", info_estimate,
                 "also estimate the image's error against the converged integral, per source (docs/model.md \"Error "
                 "estimate\"), from sampled pixels, without rendering the image");
  info->add_option("--estimate-rays", info_rays, "pixels the estimate samples (16 to 65536; default 256, 4096 for isosurfaces)")
      ->check(CLI::Range(16, 65536));
  std::string diff_a, diff_b;
  std::string convert_in, convert_out;
  auto* convert = app.add_subcommand("convert", "write a volume (a volume file or a scene's) as .raw with a JSON "
                                                "sidecar scene, .nrrd, .mha, .nii, .nii.gz or an OME-Zarr store (.ome.zarr)");
  convert->add_option("input", convert_in, "volume file (.nrrd, .nhdr, .mha, .mhd, .nii, .nii.gz, an OME-Zarr store, or a DICOM directory or .dcm slice) or scene JSON")
      ->required();
  convert->add_option("output", convert_out, "OUT.raw (+ OUT.raw.json), OUT.nrrd, OUT.mha, OUT.nii, OUT.nii.gz or OUT.ome.zarr (a pyramid)")->required();
  std::uint64_t convert_chunk = 64;
  bool convert_raw_chunks = false;
  convert->add_option("--chunk", convert_chunk, "OME-Zarr output: voxels a chunk has along each axis (default 64)")
      ->check(CLI::Range(std::uint64_t(1), std::uint64_t(4096)));
  convert->add_flag("--raw-chunks", convert_raw_chunks, "OME-Zarr output: chunks uncompressed (default zlib)");
  auto* diff = app.add_subcommand("diff", "compare two EXR images: max abs, RMSE, PSNR; --out writes their difference");
  diff->add_option("a", diff_a, "first EXR")->required();
  diff->add_option("b", diff_b, "second EXR")->required();
  std::optional<double> diff_max_abs;
  diff->add_option("--max-abs", diff_max_abs, "exit 3 when the largest difference exceeds this")
      ->check(CLI::NonNegativeNumber);
  std::string diff_out;
  diff->add_option("--out", diff_out, "write the per-pixel absolute difference |A - B| (R, G, B, A, Z) to this EXR");

  app.add_subcommand("view", "explore a scene or volume in the browser, rendered by volcast (volcast view --help)");
  app.add_subcommand("devices", "list the OpenCL devices found");
  app.add_subcommand("presets", "list the named transfer functions (\"transfer\": {\"preset\": NAME})");
  bool settings_markdown = false;
  auto* settings = app.add_subcommand("settings", "list every render setting: its scene key, its flag, its default");
  settings->add_flag("--markdown", settings_markdown, "print the README's reference of the render keys");
  bool compatibility_markdown = false;
  auto* compatibility = app.add_subcommand("compatibility", "list the combinations of features volcast does not render, "
                                                            "and why (docs/compatibility.md)");
  compatibility->add_flag("--markdown", compatibility_markdown, "print docs/compatibility.md's table and matrix");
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
    std::cerr << "volcast: error: " << e.what() << "\n" << flag_hints(app, argc, argv) << "run 'volcast --help' for usage\n";
    return 1;
  }
  try {
    if (*render) return run_render(r);
    if (*info) {
      if (info->count("--estimate-rays") && !info_estimate)
        throw InputError("--estimate-rays " + std::to_string(info_rays) + ": the pixels of --estimate; give --estimate too");
      return run_info(info_path, info_estimate ? info_rays : -1);
    }
    if (*convert) return run_convert(convert_in, convert_out, convert->count("--chunk") ? convert_chunk : 0, convert_raw_chunks);
    if (*diff) return run_diff(diff_a, diff_b, diff_max_abs, diff_out);
    if (app.got_subcommand("devices")) return run_devices();
    if (app.got_subcommand("presets")) return run_presets();
    if (*settings) return run_settings(settings_markdown);
    if (*compatibility) return run_compatibility(compatibility_markdown);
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
