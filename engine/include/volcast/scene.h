// A scene: volume, transfer function, camera and render settings, from JSON or built-in.
//
// The JSON format and every key's default are documented in README.md ("Scene files").
// Relative file paths are relative to the scene file's directory.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "volcast/camera.h"
#include "volcast/generators.h"
#include "volcast/levels.h"
#include "volcast/lighting.h"
#include "volcast/settings.h"
#include "volcast/transfer_function.h"
#include "volcast/volume.h"

namespace volcast {

// A raw volume file: dims x bytes-per-voxel bytes after `offset` header bytes.
struct RawFileSpec {
  std::string path;
  DataType type = DataType::uint8;
  Grid grid;
  Endian endian = Endian::little;
  std::uint64_t offset = 0;
};

// Reads a raw file. Throws InputError (naming `where`) when the file is missing or its
// size differs from offset + dims x bytes per voxel (both numbers are given), and checks
// memory before allocating. Non-finite float voxels are replaced (Volume::replace_non_finite)
// and reported in `warnings` with their count and the first byte offset.
Volume load_raw(const RawFileSpec& spec, const std::string& where, std::vector<std::string>* warnings = nullptr);
// The box [first, first + dims) of a raw file's voxels alone, read row by row from their byte
// offsets (a brick of a data-parallel frame, docs/scaling.md), on the file's spacing with its
// first voxel's position as origin. The file is checked as by load_raw; a non-finite float
// voxel is an InputError naming its byte offset (the whole volume's range would replace it).
Volume load_raw_box(const RawFileSpec& spec, const Dims& first, const Dims& dims, const std::string& where);

// Opaque geometry a host application drew, for one frame (docs/model.md section 10): per
// pixel of camera.width x camera.height, row 0 at the top, the depth of its nearest surface
// (t along the primary ray of Camera::ray, +inf where it drew nothing) and optionally its
// premultiplied RGBA (4 floats a pixel; empty: the volume alone, for the host to composite
// over its own colour). Rays stop at the depth; the volume composites over the colour.
struct HostLayer {
  std::vector<float> depth;
  std::vector<float> rgba;
  // Throws InputError (prefixed by `where`) for a size other than the image's, a NaN or
  // negative depth, a non-finite colour or an alpha outside [0, 1], naming the pixel.
  void validate(int width, int height, const std::string& where = "host layer") const;
};

// Reads a host layer from an EXR (the CLI's --depth-in): its Z channel as the depth and, when
// it has R, G and B channels, its RGBA (A missing: 1) as the colour; volcast's own EXRs read
// back so. Throws InputError naming the file when it cannot be read, has no Z channel, is not
// width x height pixels, or holds a value HostLayer::validate refuses.
HostLayer read_host_layer(const std::string& path, int width, int height);

// Volumes over time on one grid (README, "time series"; docs/model.md section 13): a scene's
// volume.files (a list of files or a numbered pattern) or a 4D NIfTI. A step is read when it
// is asked for; every step must have step 0's dims, spacing, origin and voxel type.
struct TimeSeries {
  std::vector<std::string> steps;  // what each step is read from: a path, or "path (time step t)"
  // Reads step t (0 <= t < steps.size()); InputErrors name the scene file and key path
  std::function<Volume(int t, std::vector<std::string>* warnings)> read;
};

// Transfer functions by label (docs/model.md section 5(g); README, "label_volume"): each sample
// classified by the function of the label volume's nearest voxel. A label not listed takes
// label 0's function when there is one, else it is transparent.
// One more volume of a scene of several (docs/model.md section 14): its own grid, box and
// control-point transfer function, composited with the others where their boxes overlap
struct SceneVolume {
  std::shared_ptr<const Volume> volume;
  TransferFunction transfer;
  std::string source;  // the generator's name or the file's path
};
inline constexpr std::size_t kMaxVolumes = 4;  // volumes a scene may hold ("volumes")

inline constexpr std::size_t kMaxLabelFunctions = 255;  // labels transfer.by_label may list (slots fit a byte)

struct LabelTransfer {
  std::shared_ptr<const Volume> labels;                // integer voxels on the volume's grid
  std::map<std::int64_t, TransferFunction> functions;  // label -> its control points, 2D boxes or label map (one unit)
  std::string source;                                  // the label volume's generator or file
};

// A data-parallel frame's brick (docs/model.md section 15, docs/scaling.md): a scene whose
// `volume` holds only the voxels [first, first + volume dims) of a larger volume, this grid,
// with that volume's value range (and the range of what is sampled)
struct BrickOf {
  Grid whole;
  Dims first{0, 0, 0};
  std::pair<double, double> value_range{0, 0}, sample_range{0, 0};
};

// A volume file larger than the memory budget, kept as its file (docs/model.md section 15.1):
// the scene's `volume` is then a stand-in of 2 x 2 x 2 voxels over the same box with the same
// value range, and the OpenCL renderer reads the bricks it marches from the file. Made by
// parse_scene in one streaming pass over the file, box by box.
struct StreamedVolume {
  std::string path;                            // the volume file
  Grid grid;                                   // the whole volume's
  DataType type = DataType::uint8;             // as read (the kept type)
  std::uint64_t bytes = 0;                     // what the voxels would take in memory
  std::uint64_t source_bytes_per_voxel = 0;    // the file's bytes a voxel (a read's buffer)
  std::uint64_t budget = 0;                    // the memory budget they exceed
  std::pair<double, double> value_range{0, 0};
  // The value range of every block of `block` voxels a side (x fastest), over its voxels
  std::uint64_t block = 16;
  std::array<std::uint64_t, 3> blocks{0, 0, 0};
  std::vector<float> lo, hi;
  // The box [first, first + dims) of the voxels, read from the file (on the whole grid's positions)
  std::function<Volume(const Dims& first, const Dims& dims)> read;
  // The value range of the voxels [first, first + dims): the blocks it overlaps
  std::pair<double, double> range_of(const Dims& first, const Dims& dims) const;
};

struct Scene {
  std::shared_ptr<const Volume> volume;
  TransferFunction transfer;
  Camera camera;
  RenderSettings render;
  std::vector<Light> lights;
  Vec3d ambient{1, 1, 1};
  Material material;
  std::string source = "built-in paper scene";  // where the scene came from
  std::string volume_source;                    // generator name or volume file path
  std::vector<std::string> warnings;            // what loading changed (e.g. non-finite voxels)
  std::vector<std::string> notes;               // what volcast chose for the scene (the default transfer function)
  // The preset `transfer` was made from (a scene's "preset", the CLI's --preset, the default
  // one) and what it made; transfer_preset_name() gives the name while `transfer` is still that
  struct PresetOrigin {
    std::string name;
    TransferFunction made;
  };
  std::optional<PresetOrigin> transfer_preset;
  // The preset's name while the transfer function is the one it made, else ""
  std::string transfer_preset_name() const {
    return transfer_preset && transfer_preset->made == transfer ? transfer_preset->name : std::string();
  }
  std::vector<std::string> inputs;              // the files read: the scene, volume and data files
  std::vector<std::string> defaulted;           // keys the scene left out and volcast derived ("camera", "render.step")
  // Render keys the scene file, an update (update_scene: the CLI's flags, Python's keywords) or
  // a quality preset gave ("render.step"): a tolerance keeps them (docs/model.md 18.1)
  std::vector<std::string> given;
  std::shared_ptr<const HostLayer> host;        // the host's opaque geometry (not a scene-file key); null: none
  std::shared_ptr<const TimeSeries> series;     // the volume's time steps; null: one volume
  // Transfer functions by label (null: `transfer` for every sample); when set, `transfer` is
  // control points: label 0's, or transparent (label 0's 2D boxes or label map are by_label's alone)
  std::shared_ptr<const LabelTransfer> by_label;
  // Several volumes (model section 14): `volume` and `transfer` are the first, these the others
  // (empty: one volume)
  std::vector<SceneVolume> more_volumes;
  int time = 0;                                 // the step `volume` holds
  // Set where `volume` is one brick of a larger volume: only data-parallel frames render it
  std::shared_ptr<const BrickOf> brick_of;
  // Set where the volume file is larger than the memory budget: `volume` is a stand-in, the
  // voxels stay in the file and only the OpenCL renderer renders it, brick by brick (model 15.1)
  std::shared_ptr<const StreamedVolume> streamed;
  // The levels of the volume and the one `volume` is (volcast/levels.h, model 15.2): a store's
  // pyramid, else one level (VolumeLevels::fixed says why no other can be read: the host's
  // volume, several volumes, ...); every scene the parser makes has them
  std::shared_ptr<const VolumeLevels> levels;

  int time_steps() const { return series ? int(series->steps.size()) : 1; }

  // Validates camera, settings, lights and material (e.g. after command-line overrides).
  void validate() const;

  // Resolved settings (docs/model.md sections 7-8)
  bool shading_enabled() const { return render.shading.value_or(!lights.empty()); }
  double shadow_step() const { return render.shadow_step.value_or(render.step); }
  // gradient_threshold, or 0.01 (max - min) / min(spacing) of the volume (1 if constant)
  double gradient_threshold() const;
  // The grid rays are placed by (docs/model.md sections 1 and 2): the volume's, or the whole
  // volume's where `volume` is a brick of it
  Grid geometry() const { return brick_of ? brick_of->whole : streamed ? streamed->grid : volume->grid(); }
};

// The largest scene file read (16 MiB): scenes are text; volumes belong in volume files.
inline constexpr std::uint64_t kMaxSceneBytes = std::uint64_t(16) << 20;

// Reads and validates a scene file ("-": standard input; a volume file: the scene of
// defaults around it). Only regular files are opened. Every problem is an InputError that names the file
// and the JSON key path ("scene.json: camera.fov_y: ...").
Scene load_scene(const std::string& path);
// The same from text; `name` is used in messages and `base_dir` resolves relative paths.
Scene parse_scene(const std::string& json_text, const std::string& name, const std::string& base_dir);

// The scene of a volume the host made (Volume::wrap, Volume::copy, read_volume), with the
// scene file's other keys from `json_text` ("transfer", "camera", "render", "lights",
// "ambient", "material"; not "volume"), each defaulting as in a scene file: an opacity ramp
// over the value range, default_camera, step = the finest spacing. Errors are InputErrors
// named "`name`: key.path: ...". Relative paths in the text are relative to the working
// directory.
Scene make_scene(std::shared_ptr<const Volume> volume, const std::string& json_text = "{}",
                 const std::string& name = "scene");

// Changes `scene` by the scene file's keys in `json_text` ("render" keys, "transfer" as a
// scene file's, "lights", "ambient", "material"): only the keys given change, and the result is checked as a scene
// file would be. Throws InputError naming "`name`: key.path: ..." and leaves `scene` as it was.
void update_scene(Scene& scene, const std::string& json_text, const std::string& name = "scene");

// The scene's state as the sections of a scene file, JSON text: "camera" (every key),
// "transfer" (points, labels or boxes, and the opacity unit; absent for functions by label),
// "render" (every key, as `volcast settings` names them), "lights", "ambient" and "material".
// The volume sections are not written: with the scene's own "volume" (or "volumes",
// "label_volume") beside them, parse_scene gives the same scene and the same image (numbers
// are written to round-trip). What a viewer saves (`volcast view`, "Save scene").
std::string scene_state_json(const Scene& scene);

// Makes `volume` time step `t` of the scene's series (0 <= t < time_steps(); without a series
// only 0). The transfer function, camera and settings stay as they are: they were derived
// from the step the scene was loaded with, so every step looks the same way. Throws
// InputError naming the step and its file when it cannot be read, or when its dims, spacing,
// origin or voxel type differ from the scene's volume; `scene` is then unchanged. What reading
// changed (non-finite voxels) goes to `warnings`.
void set_time(Scene& scene, int t, std::vector<std::string>* warnings = nullptr);
// The same with step t already read (TimeSeries::read(t)): its grid checked as set_time checks it
void set_time(Scene& scene, int t, std::shared_ptr<const Volume> step);

// Classifies the scene by label (docs/model.md section 5(g)): `labels` integer voxels (uint8,
// uint16, int16) on the volume's grid, `functions` label -> control points, 2D boxes or a label
// map, all with one opacity unit distance (at most kMaxLabelFunctions). Sets `by_label` and
// makes `transfer` the function of the labels not listed (label 0's control points, or
// transparent; label 0's 2D boxes or label map stay in by_label). Throws InputError naming what
// is wrong.
void set_label_transfer(Scene& scene, std::shared_ptr<const Volume> labels,
                        std::map<std::int64_t, TransferFunction> functions, const std::string& source = "host memory");

// Makes the scene's volume a time series of volumes the host holds (docs/model.md section 13):
// `steps` on one grid and voxel type (else InputError naming the step), the scene showing step
// `time`, its volume replaced by that step. The transfer function, camera and settings stay.
void set_time_series(Scene& scene, std::vector<std::shared_ptr<const Volume>> steps, int time = 0);

// Adds a volume to the scene (docs/model.md section 14): its own grid and box, classified by
// `transfer` (control points), composited with the scene's volume and the others where their
// boxes overlap. At most kMaxVolumes in all; InputError otherwise or for another kind of
// transfer function. The camera and step are left as they are.
void add_volume(Scene& scene, std::shared_ptr<const Volume> volume, TransferFunction transfer,
                const std::string& source = "host memory");
// render.gradient_threshold, or 0.01 (max - min) / min(spacing) of `volume` (1 if constant):
// Scene::gradient_threshold of one of several volumes (model 14)
double volume_gradient_threshold(const Scene& scene, const Volume& volume);
// The default gradient threshold of values over [range] on a grid of `spacing`:
// 0.01 (max - min) / min(spacing), 1 for a constant volume (docs/model.md section 7)
double default_gradient_threshold(std::pair<double, double> range, const Vec3d& spacing);

// One brick of a scene file's volume for a data-parallel frame (docs/scaling.md): where the
// volume is one raw file and the transfer function is given as points, labels or boxes, the
// scene with only the voxels `choose(whole grid)` = {first, dims} read (Scene::brick_of set,
// its ranges this brick's own: the caller agrees the whole volume's); otherwise nullopt, with
// the reason in *why_not (the volume is then read whole). The scene's defaults that depend on
// the grid (camera, step) are the whole volume's.
std::optional<Scene> load_scene_brick(const std::string& path,
                                      const std::function<std::pair<Dims, Dims>(const Grid& whole)>& choose,
                                      std::string* why_not);

// The built-in default: the paper scene at 256^3, 512x512, an oblique perspective view
// that shows the cube, the sphere and the core.
Scene default_scene();

// The camera the scene format uses when `camera` omits eye/center: looking at the box
// centre from the direction (1, 0.75, 0.6) (z up), far enough for a 30 degree perspective
// view to frame the box's bounding sphere.
Camera default_camera(const Volume& volume);

}  // namespace volcast
