// The `volcast` Python module (pybind11): the C++ API over NumPy arrays (docs/api.md,
// "Python").
//
// Arrays are (z, y, x) in C order, so x varies fastest as in volcast's memory order; world
// vectors (spacing, origin, eye ...) are (x, y, z). A volume made from an array wraps it
// without a copy and keeps a reference to it. The GIL is released while rendering.
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <iterator>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

#include "volcast/compatibility.h"
#include "volcast/tolerance.h"
#include "volcast/volcast.h"
#include "volcast_python_support.h"

namespace py = pybind11;
using namespace volcast;

namespace {

using namespace volcast::python;

// The module in five parts, each binding one header's types (volcast/*.h)

// Exceptions: the C++ hierarchy, with InputError also a ValueError and RuntimeError also
// Python's RuntimeError
void bind_errors(py::module_& m) {
  static py::exception<Error> error(m, "Error");
  static py::object input_error = py::reinterpret_steal<py::object>(
      PyErr_NewException("volcast.InputError", py::make_tuple(error, py::handle(PyExc_ValueError)).ptr(), nullptr));
  static py::object runtime_error = py::reinterpret_steal<py::object>(
      PyErr_NewException("volcast.RuntimeError", py::make_tuple(error, py::handle(PyExc_RuntimeError)).ptr(), nullptr));
  static py::object cancelled = py::reinterpret_steal<py::object>(
      PyErr_NewException("volcast.Cancelled", py::make_tuple(error).ptr(), nullptr));
  // A missing file is an InputError and Python's FileNotFoundError (errno, message, path)
  static py::object file_not_found = py::reinterpret_steal<py::object>(PyErr_NewException(
      "volcast.FileNotFoundError", py::make_tuple(py::handle(PyExc_FileNotFoundError), input_error).ptr(), nullptr));
  m.attr("InputError") = input_error;
  m.attr("FileNotFoundError") = file_not_found;
  m.attr("RuntimeError") = runtime_error;
  m.attr("Cancelled") = cancelled;
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const FileNotFound& e) {
      PyErr_SetObject(file_not_found.ptr(), py::make_tuple(ENOENT, e.what(), e.path()).ptr());
    } catch (const InputError& e) {
      PyErr_SetString(input_error.ptr(), e.what());
    } catch (const RuntimeError& e) {
      PyErr_SetString(runtime_error.ptr(), e.what());
    } catch (const Cancelled& e) {
      PyErr_SetString(cancelled.ptr(), e.what());
    } catch (const Error& e) {
      PyErr_SetString(error.ptr(), e.what());
    }
  });

}

void bind_volume(py::module_& m) {
  py::class_<Volume, std::shared_ptr<Volume>>(m, "Volume",
      "A 3-D scalar grid. Volume(array, spacing=(1, 1, 1), origin=(0, 0, 0)) wraps a C-contiguous (z, y, x) "
      "array of uint8, uint16, int16 or float32 without copying it; call touch() after changing the array.")
      .def(py::init([](const py::object& a, const py::object& spacing, const py::object& origin) {
             if (!py::isinstance<py::array>(a))
               throw InputError("volume: expected a numpy.ndarray, got " +
                                std::string(py::str(a.get_type().attr("__name__"))) + " (use numpy.asarray)");
             return volume_from_array(a.cast<py::array>(), spacing, origin);
           }),
           py::arg("array"), py::arg("spacing") = py::none(), py::arg("origin") = py::none())
      .def_property_readonly("dims", [](const Volume& v) { return py::make_tuple(v.dims()[0], v.dims()[1], v.dims()[2]); },
                             "(nx, ny, nz)")
      .def_property_readonly("dtype", [](const Volume& v) { return std::string(to_string(v.type())); })
      .def_property_readonly("spacing", [](const Volume& v) { return from_vec3(v.spacing()); })
      .def_property_readonly("origin", [](const Volume& v) { return from_vec3(v.origin()); })
      .def("range", &Volume::range, "(min, max) of the voxels")
      .def("touch", &Volume::touch, "Marks the voxels changed: renderers upload them again")
      .def_property_readonly("generation", &Volume::generation)
      .def("to_numpy", [](const py::object& self) { return volume_array(self.cast<std::shared_ptr<Volume>>(), self); },
           "A read-only (z, y, x) view of the voxels (no copy)")
      .def("__repr__", [](const Volume& v) {
        std::ostringstream o;
        o << "volcast.Volume(dims=(" << v.dims()[0] << ", " << v.dims()[1] << ", " << v.dims()[2]
          << "), dtype=" << to_string(v.type()) << ")";
        return o.str();
      });
  m.def("read_volume", [](const std::string& path) {
        std::vector<std::string> warnings;
        auto v = std::make_shared<Volume>(read_volume(path, &warnings));
        if (!warnings.empty()) {
          py::module_ warn = py::module_::import("warnings");
          for (const std::string& w : warnings) warn.attr("warn")(w);
        }
        return v;
      }, py::arg("path"), "Reads a volume file (NRRD, MetaImage, NIfTI-1, a DICOM series directory or slice); conversions are reported as warnings");
  m.def("write_volume", &write_volume, py::arg("volume"), py::arg("path"),
        "Writes .raw (with a JSON sidecar scene), .nrrd, .mha, .nii, .nii.gz or .ome.zarr (an OME-Zarr store with its pyramid); returns the paths written");

}

void bind_transfer_and_camera(py::module_& m) {
  py::class_<TransferFunction>(m, "TransferFunction", "Value to colour and opacity (docs/model.md section 5)")
      .def_static("points", [](const std::vector<std::array<double, 5>>& pts, double unit) {
            std::vector<ControlPoint> points;
            for (const auto& p : pts) points.push_back({p[0], {p[1], p[2], p[3], p[4]}});
            return TransferFunction::from_points(std::move(points), unit);
          }, py::arg("points"), py::arg("opacity_unit_distance") = 1.0, "[(value, r, g, b, a), ...]")
      .def_static("labels", [](const std::map<std::int64_t, std::array<double, 4>>& labels, double unit) {
            std::map<std::int64_t, Rgba> l;
            for (const auto& [k, c] : labels) l[k] = {c[0], c[1], c[2], c[3]};
            return TransferFunction::from_labels(std::move(l), unit);
          }, py::arg("labels"), py::arg("opacity_unit_distance") = 1.0, "{label: (r, g, b, a), ...}")
      .def_static("boxes", [](const std::vector<py::dict>& boxes, double unit) {
            std::vector<TransferBox> out;
            for (const py::dict& d : boxes) {
              TransferBox b;
              const auto value = d["value"].cast<std::array<double, 2>>();
              b.value_lo = value[0], b.value_hi = value[1];
              if (d.contains("gradient")) {
                const auto g = d["gradient"].cast<std::array<double, 2>>();
                b.gradient_lo = g[0], b.gradient_hi = g[1];
              }
              const auto c = d["rgba"].cast<std::array<double, 4>>();
              b.rgba = {c[0], c[1], c[2], c[3]};
              out.push_back(b);
            }
            return TransferFunction::from_boxes(std::move(out), unit);
          }, py::arg("boxes"), py::arg("opacity_unit_distance") = 1.0,
          "[{'value': (lo, hi), 'gradient': (lo, hi), 'rgba': (r, g, b, a)}, ...]: a 2D transfer function")
      .def("__repr__", &transfer_repr)
      .def("lookup", [](const TransferFunction& t, double v, const py::object& gradient) {
            const Rgba c = gradient.is_none() ? t.lookup(v) : t.lookup(v, gradient.cast<double>());
            return py::make_tuple(c.r, c.g, c.b, c.a);
          }, py::arg("value"), py::arg("gradient") = py::none(),
          "(r, g, b, a) of a value (2D: and a gradient magnitude; without one, at any gradient)")
      .def_property_readonly("opacity_unit_distance", &TransferFunction::opacity_unit_distance)
      .def_property_readonly("kind", [](const TransferFunction& t) {
            return std::string(t.kind() == TransferFunction::Kind::points ? "points"
                               : t.kind() == TransferFunction::Kind::labels ? "labels" : "boxes");
          }, "'points', 'labels' or 'boxes'")
      .def_property_readonly("control_points", [](const TransferFunction& t) {
            std::vector<std::array<double, 5>> out;
            for (const ControlPoint& p : t.points()) out.push_back({p.value, p.rgba.r, p.rgba.g, p.rgba.b, p.rgba.a});
            return out;
          }, "[(value, r, g, b, a), ...] of a function of control points (empty for the other kinds)");
  m.def("transfer_presets", [] {
        py::list out;
        for (const TransferPreset& p : transfer_presets())
          out.append(py::dict(py::arg("name") = p.name, py::arg("description") = p.description,
                              py::arg("hounsfield") = p.hounsfield));
        return out;
      }, "The transfer-function presets (`volcast presets`): [{'name', 'description', 'hounsfield'}, ...]");
  m.def("preset_transfer", [](const std::string& name, const Volume& volume, double unit) {
        const TransferPreset& p = find_preset(name);
        const auto [lo, hi] = volume.range();
        const auto [level, window] = preset_level_window(p, lo, hi);
        return preset_transfer(p, level, window, unit);
      }, py::arg("name"), py::arg("volume"), py::arg("opacity_unit_distance") = 1.0,
      "The preset's control points for `volume`, as a scene file's {'preset': name} places them: Hounsfield presets "
      "at their own level and window, the others over the volume's value range");

  py::class_<Camera>(m, "Camera", "The look-at camera (docs/model.md section 2); vectors are (x, y, z)")
      .def(py::init([](const py::object& eye, const py::object& center, const py::object& up,
                       const std::string& projection, double fov_y, double view_height, int width, int height) {
             Camera c;
             c.eye = to_vec3(eye, "eye");
             c.center = to_vec3(center, "center");
             c.up = to_vec3(up, "up");
             c.projection = parse_projection(projection);
             c.fov_y = fov_y;
             c.view_height = view_height;
             c.width = width;
             c.height = height;
             c.validate("camera");
             return c;
           }),
           py::arg("eye"), py::arg("center"), py::arg("up") = py::make_tuple(0, 1, 0),
           py::arg("projection") = "perspective", py::arg("fov_y") = 30.0, py::arg("view_height") = 1.0,
           py::arg("width") = 512, py::arg("height") = 512)
      .def_property("eye", [](const Camera& c) { return from_vec3(c.eye); },
                    [](Camera& c, const py::object& v) { c.eye = to_vec3(v, "eye"); })
      .def_property("center", [](const Camera& c) { return from_vec3(c.center); },
                    [](Camera& c, const py::object& v) { c.center = to_vec3(v, "center"); })
      .def_property("up", [](const Camera& c) { return from_vec3(c.up); },
                    [](Camera& c, const py::object& v) { c.up = to_vec3(v, "up"); })
      .def_property("projection", [](const Camera& c) { return std::string(to_string(c.projection)); },
                    [](Camera& c, const std::string& p) { c.projection = parse_projection(p); })
      .def_readwrite("fov_y", &Camera::fov_y)
      .def_readwrite("view_height", &Camera::view_height)
      .def_readwrite("width", &Camera::width)
      .def_readwrite("height", &Camera::height)
      .def("validate", [](const Camera& c) { c.validate("camera"); })
      .def("__repr__", &camera_repr);

}

// The colour maps cmap= takes (volcast/colormaps.h)
void bind_colormaps(py::module_& m) {
  m.def("colormaps", [] {
    py::list out;
    for (const Colormap& c : colormaps()) {
      py::dict d;
      d["name"] = c.name;
      d["description"] = c.description;
      d["categorical"] = c.categorical;
      out.append(d);
    }
    return out;
  }, "The colour maps cmap= takes (as the CLI's --colormap): name, description, categorical");
}

void bind_scene_functions(py::module_& m);

void bind_scene(py::module_& m) {
  py::class_<Scene>(m, "Scene",
      "Volume, transfer function, camera, settings and lights. Scene(volume, transfer=None, camera=None, "
      "**settings) takes the scene file's keys (README.md, 'Scene files'): transfer as [(value, r, g, b, a), ...], "
      "a dict or a TransferFunction; camera as a dict or a Camera; settings as the 'render' keys.")
      .def(py::init([](const py::object& volume, const py::object& transfer, const py::object& camera,
                       const py::object& spacing, const py::object& origin, const py::kwargs& settings) {
             return scene_from(as_volume(volume, spacing, origin), transfer, camera, settings, "volcast.Scene");
           }),
           py::arg("volume"), py::arg("transfer") = py::none(), py::arg("camera") = py::none(),
           py::arg("spacing") = py::none(), py::arg("origin") = py::none())
      .def_property("volume", [](const Scene& s) { return std::const_pointer_cast<Volume>(s.volume); },
                    [](Scene& s, const std::shared_ptr<Volume>& v) { s.volume = v; })
      .def_readwrite("camera", &Scene::camera)
      .def_readwrite("transfer", &Scene::transfer)
      .def_property_readonly("transfer_preset", [](const Scene& s) -> py::object {
             const std::string name = s.transfer_preset_name();
             return name.empty() ? py::object(py::none()) : py::object(py::str(name));
           }, "The preset the transfer function was made from (a scene's \"preset\", --preset, the default's) while "
              "it is still what that preset made, else None")
      .def("copy", [](const Scene& s) { return Scene(s); }, "A copy (the voxels shared) whose settings change apart")
      .def("__repr__", &scene_repr)
      .def("apply_quality", [](Scene& s, const std::string& quality) {
             const Vec3d sp = s.volume->spacing();
             s.render.apply_quality(parse_quality(quality), std::min({sp.x, sp.y, sp.z}));
           }, py::arg("quality"),
           "Sets step, interpolation, early termination and quadrature to a quality preset ('draft', 'interactive', "
           "'reference'; `volcast render --quality`) over the volume's finest spacing")
      .def("state_json", &scene_state_json,
           "The camera, transfer function, render settings, lights, ambient and material as a scene file's sections "
           "(JSON text; beside the scene's volume section, the same scene and image)")
      .def("refusal", [](const Scene& s) -> py::object {
             const std::string why = refusal(s);
             return why.empty() ? py::object(py::none()) : py::object(py::str(why));
           },
           "The compatibility table's refusal of a pair of the scene's options (docs/compatibility.md), or None")
      .def_readonly("source", &Scene::source)
      .def_property_readonly("level", [](const Scene& s) { return s.levels ? s.levels->level : 0; },
                             "The level of a multiscale volume the scene holds (docs/model.md 15.2; 0: full resolution)")
      .def_property_readonly("level_count", [](const Scene& s) { return s.levels ? int(s.levels->grids.size()) : 1; },
                             "The levels of the scene's volume (1 unless it is a multiscale store)")
      .def("describe_level", [](const Scene& s) { return describe_level(s); },
           "The level held, of how many, and for render.level auto its voxel's size on screen")
      .def("apply_level", [](Scene& s) { apply_level(s); },
           "Reads the level render.level asks for with the camera the scene has now (auto follows a camera moved)")
      .def_readonly("warnings", &Scene::warnings)
      .def_property("time", [](const Scene& s) { return s.time; },
                    [](Scene& s, int t) { set_time(s, t, &s.warnings); },
                    "The time step the volume is, of a series (volume.files or a 4D NIfTI); setting it reads that "
                    "step (same grid and type, or ValueError) and keeps the transfer function, camera and settings")
      .def("set_label_transfer", [](Scene& s, const py::object& labels, const py::dict& functions) {
             std::map<std::int64_t, TransferFunction> map;
             for (const auto& item : functions) map[item.first.cast<std::int64_t>()] = item.second.cast<TransferFunction>();
             // (an array lies on the scene volume's grid)
             const bool array = py::isinstance<py::array>(labels) && s.volume;
             set_label_transfer(s,
                                as_volume(labels, array ? py::object(from_vec3(s.volume->spacing())) : py::object(py::none()),
                                          array ? py::object(from_vec3(s.volume->origin())) : py::object(py::none())),
                                std::move(map));
           }, py::arg("labels"), py::arg("functions"),
           "Classifies each sample by its label (docs/model.md section 5(g)): labels an integer Volume or (z, y, x) "
           "array on the volume's grid, functions {label: TransferFunction.points(...), .boxes(...) or .labels(...)}; a "
           "label not listed takes label 0's function, or none")
      .def_property_readonly("label_volume", [](const Scene& s) -> py::object {
             if (!s.by_label) return py::none();
             return py::cast(std::const_pointer_cast<Volume>(s.by_label->labels));
           }, "The label volume of a scene classified by label, or None")
      .def("set_time_series", [](Scene& s, const py::list& steps, int time) {
             std::vector<std::shared_ptr<const Volume>> volumes;
             const bool keep = s.volume != nullptr;
             for (const auto& item : steps) {
               const py::object step = py::reinterpret_borrow<py::object>(item);
               const bool array = py::isinstance<py::array>(step) && keep;
               volumes.push_back(as_volume(step, array ? py::object(from_vec3(s.volume->spacing())) : py::object(py::none()),
                                           array ? py::object(from_vec3(s.volume->origin())) : py::object(py::none())));
             }
             set_time_series(s, std::move(volumes), time);
           }, py::arg("steps"), py::arg("time") = 0,
           "Makes the volume a time series of Volumes or (z, y, x) arrays (arrays on the scene volume's spacing and "
           "origin), all on one grid and type; `time` the step shown. Then scene.time moves between them")
      .def("add_volume", [](Scene& s, const py::object& volume, const TransferFunction& transfer, const py::object& spacing,
                            const py::object& origin) { add_volume(s, as_volume(volume, spacing, origin), transfer); },
           py::arg("volume"), py::arg("transfer"), py::arg("spacing") = py::none(), py::arg("origin") = py::none(),
           "Adds a volume (a Volume or a (z, y, x) array with its spacing and origin) with its control points "
           "(TransferFunction.points): several volumes, composited where their boxes overlap (docs/model.md section 14)")
      .def_property_readonly("volume_count", [](const Scene& s) { return int(s.more_volumes.size() + 1); },
                             "The volumes in the scene (volume and those add_volume added)")
      .def_property_readonly("time_steps", &Scene::time_steps, "The number of time steps (1 without a series)")
      .def_property_readonly("time_step_files", [](const Scene& s) {
             return s.series ? s.series->steps : std::vector<std::string>{s.volume_source};
           }, "What each time step is read from")
      .def("set", [](Scene& s, const py::kwargs& settings) {
             update_scene(s, json_dumps(scene_json(py::none(), py::none(), settings), "volcast.Scene.set"),
                          "volcast.Scene.set");
           }, "Changes the given settings (the scene file's 'render' keys, and lights, ambient, material); the others keep their values");
  bind_scene_functions(m);
}

// The module's functions that make scenes or say what they may hold
void bind_scene_functions(py::module_& m) {
  m.def("compatibility", [] {
    py::list rows;
    for (const Exclusion& e : exclusions())
      rows.append(py::dict(py::arg("option") = e.option, py::arg("with") = e.with,
                           py::arg("true_exclusion") = e.true_exclusion, py::arg("reason") = e.reason));
    return rows;
  }, "The compatibility table's rows (docs/compatibility.md): option, the options refused with it, whether that is a "
     "true exclusion (else not built yet), and why");
  m.def("load_scene", &load_scene, py::arg("path"), py::call_guard<py::gil_scoped_release>(),
        "Reads a scene file or a volume file (as the CLI does), without holding the GIL");
  m.def("parse_scene", [](const std::string& text, const std::string& name) { return parse_scene(text, name, ""); },
        py::arg("text"), py::arg("name") = "scene", "A scene from JSON text");
  m.def("default_scene", &default_scene, "The built-in paper scene");
}

void bind_rendering(py::module_& m) {
  py::class_<PyRenderer, std::shared_ptr<PyRenderer>>(m, "Renderer",
      "Renderer(backend='auto', device=''): one renderer for many frames; the volume stays on the device "
      "while only the camera, transfer function or lights change")
      .def(py::init(&make_py_renderer), py::arg("backend") = "auto", py::arg("device") = "")
      .def("render", &PyRenderer::render, py::arg("scene"), py::arg("progress") = py::none(), py::arg("depth") = false,
           py::arg("depth_in") = py::none(), py::arg("colour_in") = py::none(),
           "An (height, width, 4) float32 RGBA array, premultiplied (and the (height, width) depth with depth=True). "
           "depth_in: the (height, width) depth of a host's opaque surfaces (t along the primary rays, +inf where none), "
           "where the rays end; colour_in: their (height, width, 4) premultiplied RGBA, under the volume")
      .def("prefetch", [](PyRenderer& r, const Scene& next) {
             py::gil_scoped_release release;
             r.renderer->prefetch(next);
           }, py::arg("scene"),
           "Builds on the host what a frame of `scene` derives from its volume (OpenCL: the voxels as sampled, "
           "gradients, skipping ranges), so that its frame only uploads them; may run on another thread while "
           "render() runs (a player's next time step). Changes no image")
      .def("cancel", [](PyRenderer& r) { r.renderer->cancel(); })
      .def_property_readonly("name", [](const PyRenderer& r) { return r.renderer->name(); })
      .def_readonly("note", &PyRenderer::note, "Which backend was chosen and why")
      .def_readonly("last_stats", &PyRenderer::last_stats)
      .def_readonly("last_metadata", &PyRenderer::last_metadata,
                    "The last frame's metadata, as the CLI's EXR holds it (volcast:renderer, volcast:step, ...): "
                    "write_exr(..., metadata=renderer.last_metadata)");

  m.def("render", [](const py::object& volume, const py::object& spacing, const py::object& origin,
                     const py::object& transfer, const py::object& camera, const std::string& backend,
                     const std::string& device, const py::kwargs& settings) {
        Scene scene = scene_from(as_volume(volume, spacing, origin), transfer, camera, settings, "volcast.render");
        const std::unique_ptr<PyRenderer> renderer = make_py_renderer(backend, device);
        if (scene.render.tolerance > 0) {
          // tolerance=E: the settings volcast render would choose (docs/model.md 18.1), for this renderer
          ToleranceOptions o;
          o.float_arithmetic = !(renderer->renderer->name() == "scalar" && scene.render.precision == Precision::float64);
          py::gil_scoped_release release;
          scene = choose_settings_for_tolerance(scene, scene.render.tolerance, o).scene;
        }
        return renderer->render(scene, py::none(), false, py::none(), py::none());
      }, py::arg("volume"), py::arg("spacing") = py::none(), py::arg("origin") = py::none(),
      py::arg("transfer") = py::none(), py::arg("camera") = py::none(), py::arg("backend") = "auto",
      py::arg("device") = "",
      "Renders an array (z, y, x) or a Volume; returns (height, width, 4) float32 RGBA. Keyword settings are the "
      "scene file's 'render' keys (step=0.5, interpolation='bspline', ...); tolerance=E renders at the settings "
      "choose_settings_for_tolerance picks (those given kept), as volcast render --tolerance does.");

  m.def("devices", [] {
    py::list out;
    for (const DeviceInfo& d : list_devices()) {
      py::dict e;
      e["index"] = d.index;
      e["name"] = d.name;
      e["platform"] = d.platform;
      e["type"] = d.type;
      e["compute_units"] = d.compute_units;
      e["global_memory"] = d.global_memory;
      e["label"] = d.label();
      out.append(e);
    }
    return out;
  }, "The OpenCL devices found (empty without OpenCL)");

  m.def("write_exr", [](const py::array_t<float, py::array::c_style | py::array::forcecast>& rgba,
                        const std::string& path, const py::object& depth, bool half, const py::object& metadata) {
        Image image = image_from(rgba, depth);
        if (!metadata.is_none()) image.metadata = metadata_from(metadata);
        write_exr(image, path, half ? ExrPixelType::half : ExrPixelType::float32);
      }, py::arg("rgba"), py::arg("path"), py::arg("depth") = py::none(), py::arg("half") = false,
      py::arg("metadata") = py::none(),
      "Writes an (height, width, 4) array (and depth) as OpenEXR, atomically; metadata: {key: str or number}, "
      "stored as volcast:key attributes (Renderer.last_metadata is the CLI's)");
  m.def("to_srgb8", [](const py::array_t<float, py::array::c_style | py::array::forcecast>& rgba, const py::object& background) {
        const Image image = image_from(rgba, py::none(), "to_srgb8");
        const std::vector<std::uint8_t> bytes = srgb8(image, to_vec3(background, "background"));
        py::array_t<std::uint8_t> out({py::ssize_t(image.height()), py::ssize_t(image.width()), py::ssize_t(3)});
        std::memcpy(out.mutable_data(), bytes.data(), bytes.size());
        return out;
      }, py::arg("rgba"), py::arg("background") = py::make_tuple(0.02, 0.02, 0.03),
      "An (height, width, 3) uint8 sRGB image of a rendered (height, width, 4) premultiplied linear RGBA array, "
      "composited over `background` (linear RGB, by default the near-black 0.02, 0.02, 0.03): what save_png and the CLI's --png write");
  m.def("save_png", [](const py::array_t<float, py::array::c_style | py::array::forcecast>& rgba, const std::string& path,
                       const py::object& background) {
        write_png(image_from(rgba, py::none(), "save_png"), path, to_vec3(background, "background"));
      }, py::arg("rgba"), py::arg("path"), py::arg("background") = py::make_tuple(0.02, 0.02, 0.03),
      "Writes a rendered (height, width, 4) array as an 8-bit sRGB PNG over `background`, atomically");
  m.def("read_exr", [](const std::string& path, bool depth) -> py::object {
        const Image image = read_exr(path);
        py::array_t<float> rgba({py::ssize_t(image.height()), py::ssize_t(image.width()), py::ssize_t(4)});
        std::memcpy(rgba.mutable_data(), image.rgba().data(), image.rgba().size() * sizeof(float));
        if (!depth) return std::move(rgba);
        py::array_t<float> z({py::ssize_t(image.height()), py::ssize_t(image.width())});
        std::memcpy(z.mutable_data(), image.depth().data(), image.depth().size() * sizeof(float));
        return py::make_tuple(rgba, z);
      }, py::arg("path"), py::arg("depth") = false, "Reads an EXR as an (height, width, 4) float32 array");
  m.def("read_exr_metadata", [](const std::string& path) {
        const Image image = read_exr(path);
        py::dict out;
        for (const auto& [k, v] : image.metadata.strings) out[py::str(k)] = v;
        for (const auto& [k, v] : image.metadata.numbers) out[py::str(k)] = v;
        return out;
      }, py::arg("path"), "The volcast:* attributes of an EXR as {key: str or number} (the volcast: prefix dropped)");
}

}  // namespace

PYBIND11_MODULE(volcast, m) {
  m.doc() = "volcast: a volume ray caster (docs/api.md). Arrays are indexed (z, y, x); vectors are (x, y, z).";
  m.attr("__version__") = VOLCAST_VERSION;
  bind_errors(m);
  bind_volume(m);
  bind_transfer_and_camera(m);
  bind_colormaps(m);
  bind_scene(m);
  bind_rendering(m);
  bind_frames(m);
  bind_looks(m);
  bind_estimate(m);
}
