// The error estimate (volcast/error_estimate.h, docs/model.md section 18) for Python hosts:
// volcast.estimate_error(scene, rays=0 (the mode's default), seed=0, check_order=True, float_arithmetic=True), a dict
// of the total and each source's RMSE and max, as `volcast info --estimate` prints them;
// volcast.choose_settings_for_tolerance(scene, tolerance, rays=0, seed=0, float_arithmetic=True)
// (volcast/tolerance.h, docs/model.md 18.1), a dict of the scene with the chosen settings and the choice.
#include "volcast/error_estimate.h"
#include "volcast/tolerance.h"
#include "volcast_python_support.h"

namespace volcast::python {

void bind_estimate(py::module_& m) {
  m.def("estimate_error", [](const Scene& scene, int rays, std::uint32_t seed, bool check_order, bool float_arithmetic) {
        EstimateOptions o;
        o.rays = rays;
        o.seed = seed;
        o.check_order = check_order;
        o.float_arithmetic = float_arithmetic;
        ErrorEstimate e;
        {
          py::gil_scoped_release release;
          e = estimate_error(scene, o);
        }
        auto part = [](const ErrorPart& p) { return py::dict(py::arg("rmse") = p.rmse, py::arg("max") = p.max); };
        return py::dict(py::arg("rmse") = e.rmse, py::arg("max") = e.max, py::arg("step") = part(e.step),
                        py::arg("early_termination") = part(e.early_termination),
                        py::arg("transfer_table") = part(e.transfer_table), py::arg("storage") = part(e.storage),
                        py::arg("precision") = part(e.precision),
                        py::arg("early_termination_bound") = e.early_termination_bound, py::arg("order") = e.order,
                        py::arg("observed_order") = e.observed_order, py::arg("step_correlation") = e.step_correlation,
                        py::arg("step_factor") = e.step_factor, py::arg("rays") = e.rays, py::arg("samples") = e.samples,
                        py::arg("seconds") = e.seconds);
      }, py::arg("scene"), py::arg("rays") = 0, py::arg("seed") = 0, py::arg("check_order") = true,
      py::arg("float_arithmetic") = true,
      "The scene's error against the converged integral (docs/model.md section 18), from `rays` sampled pixels (0: 256, "
      "4096 for isosurfaces) rendered "
      "by the oracle, without rendering the image: a dict of rmse and max (RGBA, as volcast diff computes them), and "
      "each source's {rmse, max}: step, early_termination, transfer_table, storage, precision; float_arithmetic=False "
      "for a frame the scalar renderer computes in double");
  m.def("choose_settings_for_tolerance", [](const Scene& scene, double tolerance, int rays, std::uint32_t seed,
                                            bool float_arithmetic) {
        ToleranceOptions o;
        o.rays = rays;
        o.seed = seed;
        o.float_arithmetic = float_arithmetic;
        ToleranceChoice c;
        {
          py::gil_scoped_release release;
          c = choose_settings_for_tolerance(scene, tolerance, o);
        }
        return py::dict(py::arg("scene") = c.scene, py::arg("met") = c.met, py::arg("rounds") = c.rounds,
                        py::arg("kept") = c.kept, py::arg("choice") = c.describe(),
                        py::arg("rmse") = c.estimate.rmse, py::arg("max") = c.estimate.max);
      }, py::arg("scene"), py::arg("tolerance"), py::arg("rays") = 0, py::arg("seed") = 0,
      py::arg("float_arithmetic") = true,
      "The cheapest step, early termination and transfer table predicted to keep the image's RMSE against the "
      "converged integral under `tolerance` (docs/model.md section 18.1), the settings the scene gives kept: a dict "
      "of scene (a copy with the chosen settings, to render), met, rounds, kept, choice (what was chosen, as "
      "volcast render's header says it) and the estimate's rmse and max at the chosen settings");
}

}  // namespace volcast::python
