// Batches of frames from Python (volcast/frames.h): volcast.FrameBatch, and volcast.frames /
// volcast.orbit, which render a batch's frames one by one with one renderer, each frame the
// CLI's `--frames SPEC` frame bit for bit.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "volcast/volcast.h"
#include "volcast_python_support.h"

namespace volcast::python {

namespace {

// The frames of a batch as a Python iterator of (i, image): the scene copied once, frame i
// applied to the copy, rendered by one renderer (the volume uploaded once)
struct FrameIterator {
  Scene scene;
  std::shared_ptr<const FrameBatch> batch;
  std::shared_ptr<PyRenderer> renderer;
  int next = 0;

  py::tuple advance() {
    if (next >= batch->count()) throw py::stop_iteration();
    const int i = next++;
    std::vector<std::string> warnings;
    batch->apply(scene, i, &warnings);
    if (!warnings.empty()) {
      py::module_ warn = py::module_::import("warnings");
      for (const std::string& w : warnings) warn.attr("warn")(w);
    }
    return py::make_tuple(i, renderer->render(scene, py::none(), false, py::none(), py::none()));
  }
};

std::shared_ptr<PyRenderer> renderer_or_new(const py::object& renderer) {
  if (renderer.is_none()) return std::shared_ptr<PyRenderer>(make_py_renderer("auto", ""));
  return renderer.cast<std::shared_ptr<PyRenderer>>();
}

FrameIterator frames_of(const Scene& scene, const std::string& spec, const py::object& renderer) {
  return FrameIterator{scene, std::make_shared<FrameBatch>(spec, scene, "frames"), renderer_or_new(renderer), 0};
}

}  // namespace

void bind_frames(py::module_& m) {
  py::class_<FrameBatch, std::shared_ptr<FrameBatch>>(m, "FrameBatch",
      "FrameBatch(spec, scene): the frames of `volcast render --frames SPEC` (orbit:N[:DEGREES], KEY:A:B:N, "
      "shift:A:B:N, time), each a function of the scene and its index only")
      .def(py::init([](const std::string& spec, const Scene& scene) { return FrameBatch(spec, scene, "frames"); }),
           py::arg("spec"), py::arg("scene"))
      .def_property_readonly("count", &FrameBatch::count)
      .def_property_readonly("spec", &FrameBatch::spec)
      .def("__len__", &FrameBatch::count)
      .def("describe", &FrameBatch::describe, py::arg("i"), "What frame i shows ('orbit 90 degrees', ...)")
      .def("apply", [](const FrameBatch& b, Scene& scene, int i) {
             if (i < 0 || i >= b.count())
               throw InputError("frame " + std::to_string(i) + " is not in the batch's 0 to " +
                                std::to_string(b.count() - 1));
             b.apply(scene, i);
           }, py::arg("scene"), py::arg("i"), "Sets frame i's camera, lights, setting, transfer or time step in scene")
      .def("__repr__", [](const FrameBatch& b) {
        return "volcast.FrameBatch('" + b.spec() + "', " + std::to_string(b.count()) + " frames)";
      });

  py::class_<FrameIterator>(m, "FrameIterator", "The (i, image) of a batch's frames, rendered one at a time")
      .def("__iter__", [](FrameIterator& it) -> FrameIterator& { return it; }, py::return_value_policy::reference_internal)
      .def("__next__", &FrameIterator::advance)
      .def("__len__", [](const FrameIterator& it) { return it.batch->count() - it.next; });

  m.def("frames", &frames_of, py::arg("scene"), py::arg("spec"), py::arg("renderer") = py::none(),
        "Iterates (i, image) over the frames of `--frames SPEC` for a copy of scene (the scene itself unchanged), "
        "rendered by `renderer` (a new one by default): the CLI's frames bit for bit on the same backend");
  m.def("orbit", [](const Scene& scene, int frames, double degrees, const py::object& renderer) {
        if (frames < 1) throw InputError("orbit: frames must be at least 1, got " + std::to_string(frames));
        char spec[64];
        std::snprintf(spec, sizeof spec, "orbit:%d:%.17g", frames, degrees);
        return frames_of(scene, spec, renderer);
      }, py::arg("scene"), py::arg("frames") = 36, py::arg("degrees") = 360.0, py::arg("renderer") = py::none(),
      "A turntable: volcast.frames(scene, 'orbit:FRAMES:DEGREES', renderer)");
}

}  // namespace volcast::python
