// The volcast Python module's conversions (volcast_python_support.h): NumPy arrays to
// volumes and images, Python values to vectors and scene JSON, stats to dicts.
#include "volcast_python_support.h"

#include <algorithm>
#include <cstring>
#include <iterator>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace volcast::python {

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

}  // namespace volcast::python
