// The volcast Python module's conversions (volcast_python_support.h): NumPy arrays to
// volumes and images, Python values to vectors and scene JSON, stats to dicts.
#include "volcast_python_support.h"

#include "volcast/defaults.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <cstdio>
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

namespace {

// The type volcast keeps for a NumPy kind and size it stores as is, if any
std::optional<DataType> native_type(char kind, py::ssize_t size) {
  if (kind == 'u' && size == 1) return DataType::uint8;
  if (kind == 'u' && size == 2) return DataType::uint16;
  if (kind == 'i' && size == 2) return DataType::int16;
  if (kind == 'f' && size == 4) return DataType::float32;
  return std::nullopt;
}

// The NumPy type name an array of a type volcast converts is kept as, as the CLI keeps a
// file's voxels (docs/input-errors.md): int8 as int16, wider integers, float16 and float64
// as float32, bool as uint8; empty for a type it refuses (complex, strings, objects)
std::string converted_type(char kind, py::ssize_t size) {
  if (kind == 'b') return "uint8";
  if (kind == 'i' && size == 1) return "int16";
  if ((kind == 'i' || kind == 'u') && size >= 4) return "float32";
  if (kind == 'f' && (size == 2 || size == 8)) return "float32";
  return "";
}

std::string dtype_name(const py::dtype& dt) { return py::str(static_cast<const py::handle&>(dt)); }

// As the engine's messages print numbers: the shortest round-trippable form
std::string format_number(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.9g", v);
  return buffer;
}

}  // namespace

DataType dtype_of(const py::array& a) {
  const py::dtype dt = a.dtype();
  if (dt.byteorder() == '>') throw InputError("volume: big-endian arrays are not supported; use array.astype(array.dtype.newbyteorder('='))");
  // By kind and size, so equivalent dtypes (with metadata, from ctypes ...) are accepted
  if (const auto t = native_type(dt.kind(), dt.itemsize())) return *t;
  throw InputError("volume: dtype " + dtype_name(dt) +
                   " is not supported: volcast keeps uint8, uint16, int16 and float32 voxels "
                   "(convert with array.astype(numpy.float32))");
}

py::array kept_array(const py::array& a) {
  const py::dtype dt = a.dtype();
  const bool big = dt.byteorder() == '>';
  const bool native = native_type(dt.kind(), dt.itemsize()).has_value();
  if (native && !big) return a;
  const std::string kept = native ? std::string(to_string(*native_type(dt.kind(), dt.itemsize())))
                                  : converted_type(dt.kind(), dt.itemsize());
  if (kept.empty())
    throw InputError("volume: dtype " + dtype_name(dt) +
                     " is not supported: volcast keeps uint8, uint16, int16 and float32 voxels and converts "
                     "bool, int8, (u)int32, (u)int64, float16 and float64 (convert with array.astype(numpy.float32))");
  py::module_ np = py::module_::import("numpy");
  std::ostringstream w;
  w << "volume: " << dtype_name(dt) << (big ? " (big-endian)" : "") << " voxels";
  if (a.size() > 0) {
    const double lo = np.attr("nanmin")(a).cast<double>(), hi = np.attr("nanmax")(a).cast<double>();
    if (dt.kind() == 'f' && std::isfinite(lo) && std::isfinite(hi) &&
        std::max(std::abs(lo), std::abs(hi)) > double(std::numeric_limits<float>::max()))
      throw InputError("volume: " + dtype_name(dt) + " values in [" + format_number(lo) + ", " + format_number(hi) +
                       "] exceed float32, the type the renderers keep");
    w << " (values " << format_number(lo) << " to " << format_number(hi) << ")";
    if (kept == "float32" && dt.kind() != 'f' && std::max(std::abs(lo), std::abs(hi)) > 16777216.0)
      w << " (integers beyond 2^24 round to float's precision)";
  }
  w << " are kept as " << kept << " (a copy)";
  py::module_::import("warnings").attr("warn")(w.str(), py::module_::import("builtins").attr("UserWarning"), 3);
  return np.attr("ascontiguousarray")(a, py::arg("dtype") = np.attr("dtype")(kept));
}

// A Volume over the array's memory, holding a reference to the array
std::shared_ptr<Volume> volume_from_array(const py::array& given, const py::object& spacing, const py::object& origin) {
  if (given.ndim() != 3) {
    std::ostringstream shape;
    shape << "(";
    for (py::ssize_t i = 0; i < given.ndim(); ++i) shape << (i ? ", " : "") << given.shape(i);
    shape << (given.ndim() == 1 ? ",)" : ")");
    throw InputError("volume: expected a 3-D array indexed (z, y, x), got " + std::to_string(given.ndim()) +
                     " dimensions, shape " + shape.str());
  }
  const py::array a = kept_array(given);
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

namespace {

// The (lo, hi) of a clim= argument, or the volume's range where none is given
std::pair<double, double> clim_of(const py::object& clim, const Volume& volume, const std::string& name) {
  if (clim.is_none()) return volume.range();
  const std::string expected = name + ": clim: expected (lo, hi), two finite numbers with lo < hi";
  if (!py::isinstance<py::sequence>(clim) || py::isinstance<py::str>(clim) || py::len(clim) != 2) throw InputError(expected);
  double lohi[2];
  for (int i = 0; i < 2; ++i) {
    const py::object v = clim.cast<py::sequence>()[std::size_t(i)];
    if (py::isinstance<py::bool_>(v) || !(py::isinstance<py::int_>(v) || py::isinstance<py::float_>(v) ||
                                          py::hasattr(v, "__float__")))
      throw InputError(expected + ", got " + std::string(py::repr(clim)));
    lohi[i] = v.cast<double>();
  }
  if (!std::isfinite(lohi[0]) || !std::isfinite(lohi[1]) || !(lohi[0] < lohi[1]))
    throw InputError(expected + ", got " + std::string(py::repr(clim)));
  return {lohi[0], lohi[1]};
}

// cmap= (a colour map's name, volcast.colormaps()) and clim=: the scene's transfer function's
// colours replaced by the map's over clim (the volume's range by default), its opacity kept, as
// the CLI's --colormap and --window/--level; a categorical map colours each integer label
void apply_cmap(Scene& scene, const py::object& cmap, const py::object& clim, const std::string& name) {
  if (cmap.is_none() && clim.is_none()) return;
  if (!cmap.is_none() && !py::isinstance<py::str>(cmap))
    throw InputError(name + ": cmap: expected a colour map's name (volcast.colormaps()), got " + std::string(py::repr(cmap)));
  const Colormap& map = find_colormap(cmap.is_none() ? std::string("grey") : cmap.cast<std::string>());
  const Volume& volume = *scene.volume;
  if (map.categorical) {
    if (volume.type() == DataType::float32)
      throw InputError(name + ": cmap: '" + map.name + "' colours integer labels; the volume is float32");
    if (!clim.is_none()) throw InputError(name + ": clim: a categorical colour map ('" + map.name + "') takes no clim");
    scene.transfer = label_palette(map, volume_labels(volume), 1.0, scene.transfer.opacity_unit_distance());
    return;
  }
  const auto [lo, hi] = clim_of(clim, volume, name);
  if (!(lo < hi)) throw InputError(name + ": cmap: the volume is constant (" + format_number(lo) + "): give clim=(lo, hi)");
  scene.transfer = colormap_transfer(map, lo, hi, scene.transfer);
}

}  // namespace

Scene scene_from(const std::shared_ptr<const Volume>& volume, const py::object& transfer, const py::object& camera,
                 const py::dict& kwargs, const std::string& name) {
  py::dict settings;
  py::object cmap = py::none(), clim = py::none();
  for (const auto& [k, v] : kwargs) {
    const std::string key = py::str(k);
    if (key == "cmap") cmap = py::reinterpret_borrow<py::object>(v);
    else if (key == "clim") clim = py::reinterpret_borrow<py::object>(v);
    else settings[k] = v;
  }
  Scene scene = make_scene(volume, json_dumps(scene_json(transfer, camera, settings), name), name);
  if (py::isinstance<TransferFunction>(transfer)) scene.transfer = transfer.cast<TransferFunction>();
  if (py::isinstance<Camera>(camera)) {
    scene.camera = camera.cast<Camera>();
    scene.camera.validate(name + ": camera");
  }
  apply_cmap(scene, cmap, clim, name);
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
  // (a volume streamed from its file, docs/model.md 15.1)
  d["bricks_read"] = s.bricks_read;
  d["bricks_skipped"] = s.bricks_skipped;
  d["bytes_read"] = s.bytes_read;
  d["cache_peak_bytes"] = s.cache_peak_bytes;
  d["cache_bytes"] = s.cache_bytes;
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
  {
    // (the OpenCL platform's start-up, without the GIL: the viewer imports its server meanwhile)
    py::gil_scoped_release release;
    r->renderer = make_renderer(parse_backend(backend), &r->note, options);
  }
  return r;
}

// An Image from an (H, W, 4) float32 array (and an optional (H, W) depth)
Image image_from(const py::array_t<float, py::array::c_style | py::array::forcecast>& rgba, const py::object& depth,
                 const std::string& what) {
  if (rgba.ndim() != 3 || rgba.shape(2) != 4) {
    std::string shape;
    for (py::ssize_t i = 0; i < rgba.ndim(); ++i) shape += (i ? ", " : "") + std::to_string(rgba.shape(i));
    throw InputError(what + ": expected an (height, width, 4) array, got shape (" + shape + ")");
  }
  const int h = int(rgba.shape(0)), w = int(rgba.shape(1));
  Image image(w, h);
  std::memcpy(image.rgba().data(), rgba.data(), image.rgba().size() * sizeof(float));
  if (!depth.is_none()) {
    const auto z = depth.cast<py::array_t<float, py::array::c_style | py::array::forcecast>>();
    if (z.ndim() != 2 || z.shape(0) != h || z.shape(1) != w)
      throw InputError(what + ": depth must be (height, width) = (" + std::to_string(h) + ", " + std::to_string(w) + ")");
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

namespace {

std::string vec_repr(const Vec3d& v) {
  return "(" + format_number(v.x) + ", " + format_number(v.y) + ", " + format_number(v.z) + ")";
}

}  // namespace

std::string camera_repr(const Camera& c) {
  std::ostringstream o;
  o << "volcast.Camera(eye=" << vec_repr(c.eye) << ", center=" << vec_repr(c.center) << ", up=" << vec_repr(c.up)
    << ", projection='" << to_string(c.projection) << "', "
    << (c.projection == Projection::perspective ? "fov_y=" + format_number(c.fov_y)
                                                 : "view_height=" + format_number(c.view_height))
    << ", width=" << c.width << ", height=" << c.height << ")";
  return o.str();
}

std::string transfer_repr(const TransferFunction& t) {
  std::ostringstream o;
  o << "volcast.TransferFunction(";
  switch (t.kind()) {
    case TransferFunction::Kind::points: o << t.points().size() << " control points"; break;
    case TransferFunction::Kind::labels: o << t.labels().size() << " labels"; break;
    case TransferFunction::Kind::boxes: o << t.boxes().size() << " 2D boxes"; break;
  }
  o << ", opacity_unit_distance=" << format_number(t.opacity_unit_distance()) << ")";
  return o.str();
}

std::string scene_repr(const Scene& s) {
  std::ostringstream o;
  o << "volcast.Scene(volume=";
  if (s.volume)
    o << "(" << s.volume->dims()[0] << ", " << s.volume->dims()[1] << ", " << s.volume->dims()[2] << ") "
      << to_string(s.volume->type());
  else
    o << "None";
  if (!s.more_volumes.empty()) o << " and " << s.more_volumes.size() << " more";
  if (s.series) o << ", time " << s.time << " of " << s.time_steps();
  o << ", transfer=" << transfer_repr(s.transfer) << (s.by_label ? " by label" : "")
    << ", mode='" << to_string(s.render.mode) << "', lights=" << s.lights.size() << ", camera=" << camera_repr(s.camera)
    << ")";
  return o.str();
}

ImageMetadata metadata_from(const py::object& o) {
  if (!py::isinstance<py::dict>(o)) throw InputError("metadata: expected a dict of {key: str or number}");
  ImageMetadata m;
  for (const auto& [k, v] : o.cast<py::dict>()) {
    const std::string key = py::str(k);
    if (key.empty() || key.find_first_of(" \t\n\r") != std::string::npos)
      throw InputError("metadata: key " + std::string(py::repr(k)) + " is not a name (no spaces)");
    if (py::isinstance<py::str>(v)) {
      m.strings[key] = v.cast<std::string>();
    } else if ((py::isinstance<py::int_>(v) || py::isinstance<py::float_>(v)) && !py::isinstance<py::bool_>(v)) {
      m.numbers[key] = v.cast<double>();
    } else {
      throw InputError("metadata." + key + ": expected a string or a number, got " +
                       std::string(py::str(v.get_type().attr("__name__"))));
    }
  }
  return m;
}

}  // namespace volcast::python
