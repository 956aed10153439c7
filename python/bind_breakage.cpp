// Fragment laws b(k|i), the transfer function psi(v_n), impact-velocity PDFs P_C(v_n), the
// breakage fraction Psi = int P_C psi dv_n, the sticking probability p_S(Ad_n) and the calibration.
#include <pybind11/stl.h>

#include "model/breakage_fraction.hpp"
#include "model/calibration.hpp"
#include "model/fragment.hpp"
#include "model/impact_velocity.hpp"
#include "model/sticking.hpp"
#include "model/transfer_function.hpp"
#include "python/bindings.hpp"

namespace agglo::python {

namespace {
namespace model = agglo::model;

void bind_fragments(py::module_& m) {
  py::class_<model::FragmentDistribution, std::shared_ptr<model::FragmentDistribution>>(
      m, "FragmentDistribution", "b(k|i): expected number of k-fragments when an i-agglomerate breaks (model/fragment.hpp)")
      .def_property_readonly("name", [](const model::FragmentDistribution& f) { return std::string(f.name()); })
      .def("fragments", &model::FragmentDistribution::fragments, py::arg("k"), py::arg("i"), "b(k|i)")
      .def("fragment_count", &model::FragmentDistribution::fragment_count, py::arg("i"), "sum_k b(k|i)")
      .def(
          "breakage_gain",
          [](const model::FragmentDistribution& f, const Array& rate) {
            std::vector<double> r = to_vector(rate), gain(r.size());
            if (r.size() < 2) throw py::value_error("rate must have max_size+1 >= 2 entries (index = size)");
            f.breakage_gain(r, gain);
            return to_array(gain);
          },
          py::arg("rate"), "G_k = sum_{i>k} b(k|i) r_i for the breakage rates r_i = f_br(i) n_i (index = size)");
  m.def("fragment_keywords", &model::fragment_keywords);
  m.def(
      "make_fragment_distribution",
      [](const std::string& keyword) {
        return std::const_pointer_cast<model::FragmentDistribution>(model::make_fragment_distribution(keyword));
      },
      py::arg("keyword"), "uniform | halves | erosion | monomers");
}

void bind_transfer_function(py::module_& m) {
  py::class_<model::TransferFunction>(m, "TransferFunction",
                                      "psi(v_n): 0 below v_C1, (v_n - v_C1)/(v_C2 - v_C1) on the ramp, 1 above v_C2 "
                                      "(eq_psi_fitting; velocities in U0)")
      .def(py::init<double, double>(), py::arg("vc1"), py::arg("slope"), "slope = 1/(v_C2 - v_C1)")
      .def_static(
          "from_laws",
          [](double adhesion, const std::optional<model::Calibration>& calibration) {
            const model::Calibration c = calibration.value_or(model::Calibration::paper());
            return model::TransferFunction::from_laws(adhesion, c.slope, c.onset);
          },
          py::arg("adhesion"), py::arg("calibration") = py::none(),
          "psi at adhesion number Ad from (v_C2 - v_C1)^-1 = -2.1 ln(Ad/13), v_C1 = 7.4e-4 Ad^2 (or the calibration's laws)")
      .def("__call__", [](const model::TransferFunction& psi, const Array& v) {
        return py::vectorize([&psi](double x) { return psi(x); })(v);
      })
      .def_property_readonly("vc1", &model::TransferFunction::vc1)
      .def_property_readonly("vc2", &model::TransferFunction::vc2)
      .def_property_readonly("slope", &model::TransferFunction::slope);
}

void bind_impact_velocity(py::module_& m) {
  py::class_<model::ImpactVelocityDistribution, std::shared_ptr<model::ImpactVelocityDistribution>>(
      m, "ImpactVelocityDistribution", "P_C(v_n) on v_n >= 0 (model/impact_velocity.hpp)")
      .def("pdf", [](const model::ImpactVelocityDistribution& p, const Array& v) {
        return py::vectorize([&p](double x) { return p.pdf(x); })(v);
      })
      .def("survival", [](const model::ImpactVelocityDistribution& p, const Array& v) {
        return py::vectorize([&p](double x) { return p.survival(x); })(v);
      })
      .def_property_readonly("rms", &model::ImpactVelocityDistribution::rms)
      .def_property_readonly("name", &model::ImpactVelocityDistribution::name);
  m.def("impact_velocity_models", &model::impact_velocity_models);
  m.def(
      "make_impact_velocity_distribution",
      [](const std::string& keyword, double rms) {
        return std::shared_ptr<model::ImpactVelocityDistribution>(model::make_impact_velocity_distribution(keyword, rms));
      },
      py::arg("model"), py::arg("rms"), "rayleigh | gamma2 | exponential with root-mean-square vbar_n = rms");
  m.def(
      "tabulated_impact_velocity",
      [](const Array& edges, const Array& weights) {
        return std::shared_ptr<model::ImpactVelocityDistribution>(
            std::make_shared<model::TabulatedImpactVelocity>(to_vector(edges), to_vector(weights)));
      },
      py::arg("edges"), py::arg("weights"), "a histogram: bin edges and densities or counts (normalised)");
  m.def(
      "read_impact_velocity_csv",
      [](const std::string& path, const std::string& collision_class) {
        return std::shared_ptr<model::ImpactVelocityDistribution>(
            std::make_shared<model::TabulatedImpactVelocity>(model::TabulatedImpactVelocity::read_csv(path, collision_class)));
      },
      py::arg("path"), py::arg("collision_class") = "", "a P_C histogram CSV (v_lo, v_hi, pdf or count[, class])");
  m.def(
      "breakage_fraction",
      [](const std::shared_ptr<model::ImpactVelocityDistribution>& pc, const model::TransferFunction& psi, double rel_tolerance) {
        if (const auto* table = dynamic_cast<const model::TabulatedImpactVelocity*>(pc.get()))
          return model::breakage_fraction(*table, psi);
        return model::breakage_fraction(*pc, psi, rel_tolerance).value;
      },
      py::arg("impact_velocity"), py::arg("psi"), py::arg("rel_tolerance") = 1e-10,
      "Psi = int_0^inf P_C(v) psi(v) dv (eq_Psi): GSL QAGS, exact bin by bin for histograms");
}

void bind_calibration(py::module_& m) {
  py::class_<model::Calibration>(m, "Calibration", "the model's constants: the paper's, or a calibration.json")
      .def_static("paper", &model::Calibration::paper)
      .def_static("read", &model::Calibration::read, py::arg("path"), "read a calibration.json written by `agglo calibrate`")
      .def_static("campaign", &model::Calibration::campaign,
                  "agglo's fit to its DNS-DEM campaign runs (validation/campaign/calibration.json)")
      .def_static("select", &model::Calibration::select, py::arg("choice"),
                  "'paper', 'campaign' or the path of a calibration.json (as agglo predict --calibration)")
      .def_readonly("name", &model::Calibration::name)
      .def_readonly("left_to_paper", &model::Calibration::left_to_paper)
      .def_readonly("runs", &model::Calibration::runs)
      .def("to_dict", [](const model::Calibration& c) { return to_python(c.to_json()); })
      .def_readonly("source", &model::Calibration::source)
      .def_readonly("defaulted", &model::Calibration::defaulted)
      .def("sticking_probability", [](const model::Calibration& c, const Array& ad_n) {
        return py::vectorize([&c](double x) { return c.sticking(x); })(ad_n);
      }, py::arg("impact_adhesion"), "p_S(Ad_n)")
      .def("kernel_ratio", [](const model::Calibration& c, const Array& st) {
        return py::vectorize([&c](double x) { return c.kernel_ratio(x); })(st);
      }, py::arg("stokes"), "Gamma(1,1)/Gamma_0 at St")
      .def("mean_impact_velocity", [](const model::Calibration& c, const Array& st) {
        return py::vectorize([&c](double x) { return c.mean_impact_velocity(x); })(st);
      }, py::arg("stokes"), "vbar_n/u' at St")
      .def("transfer_function", [](const model::Calibration& c, double adhesion) {
        return model::TransferFunction::from_laws(adhesion, c.slope, c.onset);
      }, py::arg("adhesion"), "psi at Ad from the calibration's laws");
  m.def(
      "sticking_probability",
      [](const Array& ad_n) {
        const auto law = model::StickingProbability::paper_default();
        return py::vectorize([&law](double x) { return law(x); })(ad_n);
      },
      py::arg("impact_adhesion"), "p_S(Ad_n) of the paper (anchors p_S(1.5) = 0.05, p_S(7.3) = 0.4, p_S(35) = 0.95)");
}

}  // namespace

void bind_breakage(py::module_& m) {
  bind_fragments(m);
  bind_transfer_function(m);
  bind_impact_velocity(m);
  bind_calibration(m);
}

}  // namespace agglo::python
