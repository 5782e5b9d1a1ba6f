// The views and colour maps of the CLI's --view, --colormap, --window and --level, for the
// browser viewer (engine/python/volcast_view_session.py) and other hosts: the anatomical views
// and patient frame of volcast/views.h, the colour maps' transfer functions of
// volcast/colormaps.h. The same engine functions apps/volcast_render_look.cpp calls.
#include "volcast_python_support.h"

namespace volcast::python {

void bind_looks(py::module_& m) {
  m.def("patient_frame", [](const Scene& s) { return volume_file_frame(s.volume_source).axes; }, py::arg("scene"),
        "The patient frame of the scene's volume file ('RAS', 'LPS', ...) as the CLI's --view reads it, or '' "
        "where the file gives none (the grid's axes are then taken as RAS)");
  m.def("anatomical_direction", [](const std::string& frame, const std::string& direction) {
    if (direction.size() != 1) throw InputError("direction: expected one of R, L, A, P, S, I, got '" + direction + "'");
    const Vec3d d = anatomical_direction(PatientFrame{frame}, direction[0]);
    return std::vector<double>{d.x, d.y, d.z};
  }, py::arg("frame"), py::arg("direction"),
        "The world's unit vector toward R, L, A, P, S or I in the patient frame `frame` ('' : the grid's axes as RAS)");
  m.def("anatomical_view", [](const Camera& camera, const std::string& name, const std::string& frame) {
    return anatomical_view(camera, PatientFrame{frame}, name);
  }, py::arg("camera"), py::arg("name"), py::arg("frame") = "",
        "The camera of the CLI's --view NAME (anterior, posterior, left, right, superior, inferior): the eye on "
        "that side of the centre at its distance, up toward S (A for superior and inferior)");
  m.def("colormap_transfer", [](const std::string& name, double lo, double hi, const TransferFunction& opacity) {
    return colormap_transfer(find_colormap(name), lo, hi, opacity);
  }, py::arg("name"), py::arg("lo"), py::arg("hi"), py::arg("opacity"),
        "The colour map `name`'s colours over [lo, hi] with the opacity of the control points `opacity`, as the "
        "CLI's --colormap NAME (with --window hi - lo --level (lo + hi) / 2)");
}

}  // namespace volcast::python
