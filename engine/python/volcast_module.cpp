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
#include <cstring>
#include <iterator>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

#include "volcast/volcast.h"

namespace py = pybind11;
using namespace volcast;

namespace {

// ---- conversions ---------------------------------------------------------------------

Vec3d to_vec3(const py::handle& h, const char* what) {
  py::sequence s;
  try {
    s = py::reinterpret_borrow<py::sequence>(h);
    if (!py::isinstance<py::sequence>(h) || py::isinstance<py::str>(h) || s.size() != 3) throw py::type_error("");
    return {s[0].cast<double>(), s[1].cast<double>(), s[2].cast<double>()};
  } catch (const py::error_already_set&) {
  } catch (const py::cast_error&) {
  } catch (const py::type_error&) {
  }
  throw InputError(std::string(what) + ": expected 3 numbers (x, y, z), got " + std::string(py::repr(h)));
}

py::tuple from_vec3(const Vec3d& v) { return py::make_tuple(v.x, v.y, v.z); }

// JSON text of a Python object (dicts, lists, numbers, strings, booleans, None; NumPy
// scalars and arrays as their Python values). Throws InputError naming `what` for anything
// else, and for NaN or infinity.
std::string json_dumps(const py::object& o, const std::string& what) {
  const py::cpp_function as_python([](const py::handle& x) -> py::object {
    if (py::hasattr(x, "tolist")) return x.attr("tolist")();  // NumPy scalars and arrays
    throw py::type_error("a " + std::string(py::str(x.get_type().attr("__name__"))) + " is not a number, string, "
                         "list or dict");
  });
  try {
    return py::module_::import("json").attr("dumps")(o, py::arg("allow_nan") = false, py::arg("default") = as_python)
        .cast<std::string>();
  } catch (py::error_already_set& e) {
    const std::string reason = py::str(e.value());
    throw InputError(what + ": the arguments cannot be written as scene JSON (" + reason +
                     (reason.find("Out of range float") != std::string::npos ? "; NaN and infinity are not valid settings" : "") +
                     ")");
  }
}

DataType dtype_of(const py::array& a) {
  const py::dtype dt = a.dtype();
  if (dt.byteorder() == '>') throw InputError("volume: big-endian arrays are not supported; use array.astype(array.dtype.newbyteorder('='))");
  // By kind and size, so equivalent dtypes (with metadata, from ctypes ...) are accepted
  const char kind = dt.kind();
  const py::ssize_t size = dt.itemsize();
  if (kind == 'u' && size == 1) return DataType::uint8;
  if (kind == 'u' && size == 2) return DataType::uint16;
  if (kind == 'i' && size == 2) return DataType::int16;
  if (kind == 'f' && size == 4) return DataType::float32;
  throw InputError("volume: dtype " + std::string(py::str(static_cast<const py::handle&>(dt))) +
                   " is not supported: volcast keeps uint8, uint16, int16 and float32 voxels "
                   "(convert with array.astype(numpy.float32))");
}

// A Volume over the array's memory, holding a reference to the array
std::shared_ptr<Volume> volume_from_array(const py::array& a, const py::object& spacing, const py::object& origin) {
  if (a.ndim() != 3) {
    std::ostringstream shape;
    shape << "(";
    for (py::ssize_t i = 0; i < a.ndim(); ++i) shape << (i ? ", " : "") << a.shape(i);
    shape << (a.ndim() == 1 ? ",)" : ")");
    throw InputError("volume: expected a 3-D array indexed (z, y, x), got " + std::to_string(a.ndim()) +
                     " dimensions, shape " + shape.str());
  }
  const DataType type = dtype_of(a);
  if (!(a.flags() & py::array::c_style))
    throw InputError("volume: the array is not C-contiguous (a transposed or sliced view); pass "
                     "numpy.ascontiguousarray(array), which copies it");
  Grid grid;
  grid.dims = {std::uint64_t(a.shape(2)), std::uint64_t(a.shape(1)), std::uint64_t(a.shape(0))};
  if (!spacing.is_none()) grid.spacing = to_vec3(spacing, "spacing");
  if (!origin.is_none()) grid.origin = to_vec3(origin, "origin");
  // The owner holds a reference to the array; it may be released on any thread
  auto* ref = new py::object(a);
  std::shared_ptr<const void> owner(ref, [](const void* p) {
    if (!Py_IsInitialized()) return;  // the interpreter is gone: nothing left to release
    py::gil_scoped_acquire gil;
    delete static_cast<const py::object*>(p);
  });
  return std::make_shared<Volume>(Volume::wrap(type, grid, a.data(), std::move(owner)));
}

std::shared_ptr<Volume> as_volume(const py::object& v, const py::object& spacing, const py::object& origin) {
  if (py::isinstance<Volume>(v)) {
    if (!spacing.is_none() || !origin.is_none())
      throw InputError("spacing and origin are given by the Volume; pass them with an array only");
    return v.cast<std::shared_ptr<Volume>>();
  }
  if (py::isinstance<py::array>(v)) return volume_from_array(v.cast<py::array>(), spacing, origin);
  throw InputError("volume: expected a numpy.ndarray or a volcast.Volume, got " +
                   std::string(py::str(v.get_type().attr("__name__"))));
}

// The scene-file JSON of a transfer argument: [(value, r, g, b, a), ...] or a dict in the
// scene format ({"points": ...} or {"labels": ...})
py::object transfer_json(const py::object& t) {
  if (py::isinstance<py::dict>(t)) return t;
  py::dict d;
  d["points"] = t;
  return d;
}

// ---- a scene from Python arguments ---------------------------------------------------

// The keyword arguments that are top-level scene keys; every other one is a `render` key
constexpr const char* kSceneKeys[] = {"lights", "ambient", "material"};

// The scene-file JSON of Python arguments: transfer and camera (unless objects), the keyword
// arguments under "render" but for the top-level ones
py::dict scene_json(const py::object& transfer, const py::object& camera, const py::dict& kwargs) {
  py::dict root, settings;
  if (!transfer.is_none() && !py::isinstance<TransferFunction>(transfer)) root["transfer"] = transfer_json(transfer);
  if (!camera.is_none() && !py::isinstance<Camera>(camera)) root["camera"] = camera;
  for (const auto& [key, value] : kwargs) {
    const std::string k = py::str(key);
    const bool top = std::find_if(std::begin(kSceneKeys), std::end(kSceneKeys),
                                  [&](const char* t) { return k == t; }) != std::end(kSceneKeys);
    (top ? root : settings)[key] = value;
  }
  if (py::len(settings) > 0) root["render"] = settings;
  return root;
}

Scene scene_from(const std::shared_ptr<const Volume>& volume, const py::object& transfer, const py::object& camera,
                 const py::dict& kwargs, const std::string& name) {
  Scene scene = make_scene(volume, json_dumps(scene_json(transfer, camera, kwargs), name), name);
  if (py::isinstance<TransferFunction>(transfer)) scene.transfer = transfer.cast<TransferFunction>();
  if (py::isinstance<Camera>(camera)) {
    scene.camera = camera.cast<Camera>();
    scene.camera.validate(name + ": camera");
  }
  return scene;
}

// ---- rendering -----------------------------------------------------------------------

py::dict stats_dict(const RenderStats& s) {
  py::dict d;
  d["samples"] = s.samples;
  d["seconds"] = s.seconds;
  d["kernel_seconds"] = s.kernel_seconds;
  d["build_seconds"] = s.build_seconds;
  d["upload_bytes"] = s.upload_bytes;
  d["backend"] = s.backend;
  d["device"] = s.device;
  d["bricks"] = s.bricks;
  return d;
}

// The scene over the host's opaque geometry (docs/model.md section 10): depth_in an (H, W)
// array of t along the primary rays, colour_in an optional (H, W, 4) premultiplied RGBA
Scene with_host_layer(const Scene& scene, const py::object& depth_in, const py::object& colour_in) {
  if (depth_in.is_none()) {
    if (!colour_in.is_none()) throw InputError("render: colour_in needs depth_in (the depth of the host's surfaces)");
    return scene;
  }
  using Array = py::array_t<float, py::array::c_style | py::array::forcecast>;
  const int w = scene.camera.width, h = scene.camera.height;
  auto layer = std::make_shared<HostLayer>();
  const Array d = depth_in.cast<Array>();
  if (d.ndim() != 2 || d.shape(0) != h || d.shape(1) != w)
    throw InputError("render: depth_in must be a (" + std::to_string(h) + ", " + std::to_string(w) +
                     ") array (height, width of the camera), got " + std::to_string(d.ndim()) + " dimensions of size " +
                     std::to_string(d.size()));
  layer->depth.assign(d.data(), d.data() + d.size());
  if (!colour_in.is_none()) {
    const Array c = colour_in.cast<Array>();
    if (c.ndim() != 3 || c.shape(0) != h || c.shape(1) != w || c.shape(2) != 4)
      throw InputError("render: colour_in must be a (" + std::to_string(h) + ", " + std::to_string(w) +
                       ", 4) premultiplied RGBA array, got " + std::to_string(c.ndim()) + " dimensions of size " +
                       std::to_string(c.size()));
    layer->rgba.assign(c.data(), c.data() + c.size());
  }
  layer->validate(w, h, "render: depth_in/colour_in");
  Scene over = scene;
  over.host = std::move(layer);
  return over;
}

// A renderer and the stats of its last frame
struct PyRenderer {
  std::unique_ptr<Renderer> renderer;
  std::string note;
  py::dict last_stats;

  // Renders with the GIL released; a progress callback runs with it held, and an exception
  // it raises cancels the render and propagates
  py::object render(const Scene& given, const py::object& progress, bool depth, const py::object& depth_in,
                    const py::object& colour_in) {
    struct Stop {};  // thrown from the progress function: stops this render only
    const Scene scene = with_host_layer(given, depth_in, colour_in);
    scene.validate();
    const int w = scene.camera.width, h = scene.camera.height;
    py::array_t<float> rgba({py::ssize_t(h), py::ssize_t(w), py::ssize_t(4)});
    py::array_t<float> z({py::ssize_t(h), py::ssize_t(w)});
    float* rgba_out = rgba.mutable_data();
    float* z_out = depth ? z.mutable_data() : nullptr;
    std::mutex failure_mutex;
    std::unique_ptr<py::error_already_set> failure;
    // Runs the callback (or, without one, checks for Ctrl-C) with the GIL held; a Python
    // exception stops this render (not others on the renderer) and is raised from render()
    const ProgressFn fn = [&](double fraction) {
      py::gil_scoped_acquire gil;
      try {
        if (progress.is_none()) {
          if (PyErr_CheckSignals() != 0) throw py::error_already_set();
        } else {
          progress(fraction);
        }
      } catch (py::error_already_set& e) {
        std::lock_guard<std::mutex> lock(failure_mutex);
        if (!failure) failure = std::make_unique<py::error_already_set>(std::move(e));
        throw Stop{};
      }
    };
    RenderStats stats;
    try {
      py::gil_scoped_release released;
      stats = renderer->render_into(scene, rgba_out, 0, z_out, fn);
    } catch (const Stop&) {
      throw *failure;
    }
    last_stats = stats_dict(stats);
    if (depth) return py::make_tuple(rgba, z);
    return std::move(rgba);
  }
};

std::unique_ptr<PyRenderer> make_py_renderer(const std::string& backend, const std::string& device) {
  auto r = std::make_unique<PyRenderer>();
  OpenClOptions options;
  options.device = device;
  r->renderer = make_renderer(parse_backend(backend), &r->note, options);
  return r;
}

// An Image from an (H, W, 4) float32 array (and an optional (H, W) depth)
Image image_from(const py::array_t<float, py::array::c_style | py::array::forcecast>& rgba, const py::object& depth) {
  if (rgba.ndim() != 3 || rgba.shape(2) != 4)
    throw InputError("write_exr: expected an (height, width, 4) array, got " + std::to_string(rgba.ndim()) + " dimensions");
  const int h = int(rgba.shape(0)), w = int(rgba.shape(1));
  Image image(w, h);
  std::memcpy(image.rgba().data(), rgba.data(), image.rgba().size() * sizeof(float));
  if (!depth.is_none()) {
    const auto z = depth.cast<py::array_t<float, py::array::c_style | py::array::forcecast>>();
    if (z.ndim() != 2 || z.shape(0) != h || z.shape(1) != w)
      throw InputError("write_exr: depth must be (height, width) = (" + std::to_string(h) + ", " + std::to_string(w) + ")");
    std::memcpy(image.depth().data(), z.data(), image.depth().size() * sizeof(float));
  }
  return image;
}

py::array volume_array(const std::shared_ptr<Volume>& v, const py::object& self) {
  const Dims d = v->dims();
  const std::vector<py::ssize_t> shape{py::ssize_t(d[2]), py::ssize_t(d[1]), py::ssize_t(d[0])};
  py::dtype dt;
  switch (v->type()) {
    case DataType::uint8: dt = py::dtype::of<std::uint8_t>(); break;
    case DataType::uint16: dt = py::dtype::of<std::uint16_t>(); break;
    case DataType::int16: dt = py::dtype::of<std::int16_t>(); break;
    case DataType::float32: dt = py::dtype::of<float>(); break;
  }
  py::array a(dt, shape, {}, static_cast<const void*>(v->data()), self);  // a view that keeps the Volume alive
  a.attr("setflags")(py::arg("write") = false);
  return a;
}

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
  m.attr("InputError") = input_error;
  m.attr("RuntimeError") = runtime_error;
  m.attr("Cancelled") = cancelled;
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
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
        "Writes .raw (with a JSON sidecar scene), .nrrd, .mha, .nii or .nii.gz; returns the paths written");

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
      .def("validate", [](const Camera& c) { c.validate("camera"); });

}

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
      .def("copy", [](const Scene& s) { return Scene(s); }, "A copy (the voxels shared) whose settings change apart")
      .def("apply_quality", [](Scene& s, const std::string& quality) {
             const Vec3d sp = s.volume->spacing();
             s.render.apply_quality(parse_quality(quality), std::min({sp.x, sp.y, sp.z}));
           }, py::arg("quality"),
           "Sets step, interpolation, early termination and quadrature to a quality preset ('draft', 'interactive', "
           "'reference'; `volcast render --quality`) over the volume's finest spacing")
      .def("state_json", &scene_state_json,
           "The camera, transfer function, render settings, lights, ambient and material as a scene file's sections "
           "(JSON text; beside the scene's volume section, the same scene and image)")
      .def_readonly("source", &Scene::source)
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
           "array on the volume's grid, functions {label: TransferFunction.points(...)}; a label not listed takes "
           "label 0's function, or none")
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
  m.def("load_scene", &load_scene, py::arg("path"), "Reads a scene file or a volume file (as the CLI does)");
  m.def("parse_scene", [](const std::string& text, const std::string& name) { return parse_scene(text, name, ""); },
        py::arg("text"), py::arg("name") = "scene", "A scene from JSON text");
  m.def("default_scene", &default_scene, "The built-in paper scene");

}

void bind_rendering(py::module_& m) {
  py::class_<PyRenderer>(m, "Renderer",
      "Renderer(backend='auto', device=''): one renderer for many frames; the volume stays on the device "
      "while only the camera, transfer function or lights change")
      .def(py::init(&make_py_renderer), py::arg("backend") = "auto", py::arg("device") = "")
      .def("render", &PyRenderer::render, py::arg("scene"), py::arg("progress") = py::none(), py::arg("depth") = false,
           py::arg("depth_in") = py::none(), py::arg("colour_in") = py::none(),
           "An (height, width, 4) float32 RGBA array, premultiplied (and the (height, width) depth with depth=True). "
           "depth_in: the (height, width) depth of a host's opaque surfaces (t along the primary rays, +inf where none), "
           "where the rays end; colour_in: their (height, width, 4) premultiplied RGBA, under the volume")
      .def("cancel", [](PyRenderer& r) { r.renderer->cancel(); })
      .def_property_readonly("name", [](const PyRenderer& r) { return r.renderer->name(); })
      .def_readonly("note", &PyRenderer::note, "Which backend was chosen and why")
      .def_readonly("last_stats", &PyRenderer::last_stats);

  m.def("render", [](const py::object& volume, const py::object& spacing, const py::object& origin,
                     const py::object& transfer, const py::object& camera, const std::string& backend,
                     const std::string& device, const py::kwargs& settings) {
        const Scene scene = scene_from(as_volume(volume, spacing, origin), transfer, camera, settings, "volcast.render");
        return make_py_renderer(backend, device)->render(scene, py::none(), false, py::none(), py::none());
      }, py::arg("volume"), py::arg("spacing") = py::none(), py::arg("origin") = py::none(),
      py::arg("transfer") = py::none(), py::arg("camera") = py::none(), py::arg("backend") = "auto",
      py::arg("device") = "",
      "Renders an array (z, y, x) or a Volume; returns (height, width, 4) float32 RGBA. Keyword settings are the "
      "scene file's 'render' keys (step=0.5, interpolation='bspline', ...).");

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
                        const std::string& path, const py::object& depth, bool half) {
        write_exr(image_from(rgba, depth), path, half ? ExrPixelType::half : ExrPixelType::float32);
      }, py::arg("rgba"), py::arg("path"), py::arg("depth") = py::none(), py::arg("half") = false,
      "Writes an (height, width, 4) array (and depth) as OpenEXR, atomically");
  m.def("read_exr", [](const std::string& path, bool depth) -> py::object {
        const Image image = read_exr(path);
        py::array_t<float> rgba({py::ssize_t(image.height()), py::ssize_t(image.width()), py::ssize_t(4)});
        std::memcpy(rgba.mutable_data(), image.rgba().data(), image.rgba().size() * sizeof(float));
        if (!depth) return std::move(rgba);
        py::array_t<float> z({py::ssize_t(image.height()), py::ssize_t(image.width())});
        std::memcpy(z.mutable_data(), image.depth().data(), image.depth().size() * sizeof(float));
        return py::make_tuple(rgba, z);
      }, py::arg("path"), py::arg("depth") = false, "Reads an EXR as an (height, width, 4) float32 array");
}

}  // namespace

PYBIND11_MODULE(volcast, m) {
  m.doc() = "volcast: a volume ray caster (docs/api.md). Arrays are indexed (z, y, x); vectors are (x, y, z).";
  m.attr("__version__") = VOLCAST_VERSION;
  bind_errors(m);
  bind_volume(m);
  bind_transfer_and_camera(m);
  bind_scene(m);
  bind_rendering(m);
}
