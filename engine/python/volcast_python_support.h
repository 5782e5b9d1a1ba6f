// What the volcast Python module's bindings share (volcast_python_support.cpp): conversions
// between Python objects and volcast's types, and the renderer object Python holds.
#pragma once

#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <memory>
#include <mutex>
#include <string>

#include "volcast/volcast.h"

namespace volcast::python {

namespace py = pybind11;

// (x, y, z) as a Python tuple
py::tuple from_vec3(const Vec3d& v);

// A sequence of 3 numbers as (x, y, z); throws InputError naming `what` for anything else
Vec3d to_vec3(const py::handle& h, const char* what);

// JSON text of a Python object (dicts, lists, numbers, strings, booleans, None; NumPy
// scalars and arrays as their Python values). Throws InputError naming `what` for anything
// else, and for NaN or infinity.
std::string json_dumps(const py::object& o, const std::string& what);

// The voxel type of a NumPy array (uint8, uint16, int16, float32); throws for others
DataType dtype_of(const py::array& a);

// The array as volcast keeps it: itself where its dtype is one volcast stores (native byte
// order), else a converted C-contiguous copy, with a UserWarning saying so (as the CLI warns of
// a file's converted voxels); throws InputError for a dtype it cannot convert, and for float
// values beyond float32
py::array kept_array(const py::array& a);

// A Volume over the array's memory (kept_array's), holding a reference to the array
std::shared_ptr<Volume> volume_from_array(const py::array& a, const py::object& spacing, const py::object& origin);

// A Volume as given, or one over an array (volume_from_array)
std::shared_ptr<Volume> as_volume(const py::object& v, const py::object& spacing, const py::object& origin);

// The scene-file JSON of a transfer argument: [(value, r, g, b, a), ...] or a dict in the
// scene format ({"points": ...} or {"labels": ...})
py::object transfer_json(const py::object& t);

// The scene-file JSON of Python arguments: transfer and camera (unless objects), the keyword
// arguments under "render" but for the top-level ones
py::dict scene_json(const py::object& transfer, const py::object& camera, const py::dict& kwargs);

py::dict stats_dict(const RenderStats& s);

// The scene over the host's opaque geometry (docs/model.md section 10): depth_in an (H, W)
// array of t along the primary rays, colour_in an optional (H, W, 4) premultiplied RGBA
Scene with_host_layer(const Scene& scene, const py::object& depth_in, const py::object& colour_in);


// An Image from an (H, W, 4) float32 array (and an optional (H, W) depth)
Image image_from(const py::array_t<float, py::array::c_style | py::array::forcecast>& rgba, const py::object& depth,
                 const std::string& what = "write_exr");

// EXR metadata from {key: str or number}; throws InputError naming the key for anything else
ImageMetadata metadata_from(const py::object& o);

py::array volume_array(const std::shared_ptr<Volume>& v, const py::object& self);

// A scene over `volume` from the keyword arguments of Scene(...) and render(...): the
// transfer function and camera (objects or dicts) and the render settings (`name` in messages)
Scene scene_from(const std::shared_ptr<const Volume>& volume, const py::object& transfer, const py::object& camera,
                 const py::dict& kwargs, const std::string& name);

// A renderer and the stats of its last frame
struct PyRenderer {
  std::unique_ptr<Renderer> renderer;
  std::string note;
  py::dict last_stats;
  py::dict last_metadata;  // the last frame's EXR metadata (write_exr's metadata=)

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
    ImageMetadata metadata;
    try {
      py::gil_scoped_release released;
      if (scene.render.passes > 0) {  // (the frame and its jittered passes averaged: render.passes)
        RenderResult r = render_passes(*renderer, scene, fn);
        std::copy(r.image.rgba().begin(), r.image.rgba().end(), rgba_out);
        if (z_out) std::copy(r.image.depth().begin(), r.image.depth().end(), z_out);
        stats = r.stats;
        metadata = std::move(r.image.metadata);
      } else {
        stats = renderer->render_into(scene, rgba_out, 0, z_out, fn, &metadata);
      }
    } catch (const Stop&) {
      throw *failure;
    }
    last_stats = stats_dict(stats);
    last_metadata = py::dict();
    for (const auto& [k, v] : metadata.strings) last_metadata[py::str(k)] = v;
    for (const auto& [k, v] : metadata.numbers) last_metadata[py::str(k)] = v;
    if (depth) return py::make_tuple(rgba, z);
    return std::move(rgba);
  }
};

// The reprs: what a person at the prompt needs to tell one object from another
std::string camera_repr(const Camera& c);
std::string transfer_repr(const TransferFunction& t);
std::string scene_repr(const Scene& s);

// volcast.FrameBatch, volcast.frames and volcast.orbit (volcast_frames.cpp)
void bind_frames(py::module_& m);

// volcast.patient_frame, anatomical_direction, anatomical_view, colormap_transfer (volcast_looks.cpp)
void bind_looks(py::module_& m);
// volcast.estimate_error (volcast_estimate.cpp)
void bind_estimate(py::module_& m);

std::unique_ptr<PyRenderer> make_py_renderer(const std::string& backend, const std::string& device);

}  // namespace volcast::python
