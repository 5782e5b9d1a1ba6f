// The CLI's commands beside render: presets, settings, convert, info, diff, devices, check
// and view (volcast_commands.h).
#include "volcast_commands.h"
#include "volcast_estimate.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <cmath>
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "volcast/compatibility.h"
#include "app_support.h"
#include "volcast/check.h"
#include "volcast/devices.h"
#include "volcast/error.h"
#include "volcast/renderer.h"
#include "volcast/scene.h"
#include "volcast/views.h"

using namespace volcast;

namespace {

std::string vec_str(const Vec3d& v) {
  std::ostringstream o;
  o << "(" << v.x << ", " << v.y << ", " << v.z << ")";
  return o.str();
}

// The named transfer functions (docs/model.md section 5), one a line: name, units, the
// window and level they come with, what they show

}  // namespace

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

// Every combination the renderers refuse (compatibility.h): one line a row, or with
// --markdown docs/compatibility.md's table and matrix
int run_compatibility(bool markdown) {
  if (markdown) {
    std::cout << compatibility_markdown();
    return 0;
  }
  for (const Exclusion& row : exclusions()) {
    std::string with;
    for (const std::string& b : row.with) with += (with.empty() ? "" : ", ") + b;
    std::cout << row.option << " with " << with << ": " << (row.true_exclusion ? "cannot be" : "not supported yet") << ": "
              << row.reason << "\n";
  }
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

int run_convert(const std::string& in, const std::string& out, std::uint64_t chunk, bool raw_chunks) {
  // (the outputs checked before the read as well, so a bad one fails before a long read)
  std::optional<io::OutputFiles> early;
  const bool zarr = io::format_of(out) == "zarr";
  if ((chunk || raw_chunks) && !zarr)
    throw InputError("convert: --chunk and --raw-chunks apply to an OME-Zarr output (OUT.ome.zarr), not '" + out + "'");
  if (zarr) io::check_zarr_output(out, {in});  // (a directory: io/zarr.h's rules)
  else early.emplace(std::vector<io::OutputSpec>{{out, "output"}}, std::vector<std::string>{in});
  const Scene s = load_scene(in);
  for (const std::string& w : s.warnings) std::cerr << "volcast: warning: " << w << "\n";
  io::ZarrWriteOptions options;
  if (chunk) options.chunk = chunk;
  options.raw = raw_chunks;
  for (const std::string& written : zarr ? io::write_zarr(*s.volume, out, s.inputs, options)
                                         : io::write_volume_file(*s.volume, out, s.inputs))
    std::cerr << "volcast: wrote " << written << "\n";
  return 0;
}

namespace {

// A multiscale volume's levels: each level's dims, and the one shown (docs/model.md 15.2)
void print_levels(const Scene& s) {
  std::cout << "  levels:     ";
  for (std::size_t l = 0; l < s.levels->grids.size(); ++l) {
    const Dims d = s.levels->grids[l].dims;
    std::cout << (l ? ", " : "") << l << ": " << d[0] << " x " << d[1] << " x " << d[2];
  }
  std::cout << " (OME-Zarr); " << describe_level(s) << " shown below (render.level or volume.level picks one)\n";
}

}  // namespace

int run_info(const std::string& path, int estimate_rays) {
  const Scene s = load_scene(path);
  for (const std::string& w : s.warnings) std::cerr << "volcast: warning: " << w << "\n";
  const Volume& v = *s.volume;
  const auto [lo, hi] = v.range();
  std::cout << "scene:        " << s.source << "\n"
            << "volume:       " << s.volume_source << "\n";
  if (s.series)
    std::cout << "  time steps: " << s.time_steps() << " (step " << s.time << " shown below; render --time picks one or all)\n";
  if (s.levels && s.levels->grids.size() > 1) print_levels(s);
  std::cout
            << "  dims:       " << v.dims()[0] << " x " << v.dims()[1] << " x " << v.dims()[2] << " ("
            << v.voxel_count() << " voxels, " << v.size_bytes() << " bytes)\n"
            << "  dtype:      " << to_string(v.type()) << "\n"
            << "  range:      [" << lo << ", " << hi << "]\n"
            << "  spacing:    " << vec_str(v.spacing()) << "\n"
            << "  origin:     " << vec_str(v.origin()) << "\n"
            << "  box:        " << vec_str(v.box_lo()) << " - " << vec_str(v.box_hi()) << "\n";
  const PatientFrame frame = volume_file_frame(s.volume_source);
  std::cout << "  frame:      "
            << (frame.known() ? frame.axes + " (the file's patient frame, render --view's directions; the default view "
                                             "from the anterior-left-superior)"
                              : std::string("none (render --view takes the grid's axes as RAS; the default view from "
                                            "(1, 0.75, 0.6), up +z)"))
            << "\n";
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
    std::cout << "transfer:     by label, " << s.by_label->functions.size() << " labels' functions (labels";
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
  const bool camera_default = std::find(s.defaulted.begin(), s.defaulted.end(), "camera") != s.defaulted.end();
  std::cout << "camera:       " << (camera_default ? "the default (see the notes), " : "the scene's, ")
            << to_string(c.projection) << ", "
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
  // What volcast chose where the scene says nothing (the notes render prints)
  for (const std::string& n : s.notes) std::cout << "default:      " << n << "\n";
  return estimate_rays >= 0 ? print_estimate(s, estimate_rays) : 0;
}

namespace {

// An image for diff: a PNG or JPEG named as what it is (read_exr would call it a file without
// OpenEXR's magic number)
Image read_diff_input(const std::string& path) {
  // (only a regular file is sniffed: opening a FIFO would block; read_exr names what it is)
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) return read_exr(path);
  std::ifstream in(path, std::ios::binary);
  unsigned char m[8] = {};
  if (in.read(reinterpret_cast<char*>(m), sizeof m)) {
    const bool png = std::memcmp(m, "\x89PNG\r\n\x1a\n", 8) == 0, jpeg = m[0] == 0xFF && m[1] == 0xD8 && m[2] == 0xFF;
    if (png || jpeg)
      throw InputError(path + ": a " + (png ? "PNG" : "JPEG") +
                       " image; volcast diff compares OpenEXR images (float, as volcast render -o OUT.exr writes them; "
                       "a PNG is an 8-bit preview)");
  }
  return read_exr(path);
}

// |a - b| channel by channel (R, G, B, A and Z; equal values, infinities included, give 0)
Image difference_image(const Image& a, const Image& b, const std::string& name_a, const std::string& name_b) {
  Image d(a.width(), a.height());
  auto absdiff = [](float x, float y) { return x == y ? 0.0f : std::abs(x - y); };
  for (std::size_t i = 0; i < d.rgba().size(); ++i) d.rgba()[i] = absdiff(a.rgba()[i], b.rgba()[i]);
  for (std::size_t i = 0; i < d.depth().size(); ++i) d.depth()[i] = absdiff(a.depth()[i], b.depth()[i]);
  d.metadata.strings["diff"] = "|a - b| of " + name_a + " and " + name_b;
  return d;
}

}  // namespace

// Exit 3 when --max-abs is given and exceeded (or a value is NaN); `out`: the difference image
int run_diff(const std::string& a, const std::string& b, std::optional<double> max_abs, const std::string& out) {
  std::optional<io::OutputFiles> files;
  if (!out.empty()) {
    std::string e = out.size() >= 4 ? out.substr(out.size() - 4) : "";
    for (char& c : e) c = char(std::tolower(static_cast<unsigned char>(c)));
    struct stat st {};
    const bool device = ::stat(out.c_str(), &st) == 0 && !S_ISREG(st.st_mode);
    if (!device && e != ".exr")
      throw InputError("--out '" + out + "': writes the difference as an OpenEXR image, named .exr");
    files.emplace(std::vector<io::OutputSpec>{{out, "--out"}}, std::vector<std::string>{a, b});
  }
  const Image image_a = read_diff_input(a);
  const Image image_b = read_diff_input(b);
  const ImageDiff d = diff_images(image_a, image_b);
  std::printf("max_abs %.9g\nrmse %.9g\npsnr %.3f dB\n", d.max_abs, d.rmse, d.psnr);
  if (d.non_finite > 0)
    std::printf("non-finite %llu channels are NaN or an infinity in one image only\n",
                static_cast<unsigned long long>(d.non_finite));
  if (files) {
    const Image diff = difference_image(image_a, image_b, a, b);
    files->write(0, [&](const std::string& temp) { io::write_exr_file(diff, out, temp, ExrPixelType::float32); });
    files->commit();
  }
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
              << "    float vectors:   native " << d.native_float_width << ", preferred " << d.preferred_float_width
              << "\n"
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
