#include "validation/checks/pipeline_checks.hpp"

#include <string>
#include <vector>

#include "model/fitting_calibration.hpp"
#include "model/paper_constants.hpp"
#include "model/run_folder.hpp"
#include "validation/checks/synthetic_run.hpp"

namespace agglo::validation {

namespace m = agglo::model;
namespace paper = agglo::model::paper;

void check_calibration_pipeline(CheckTable& table, const std::filesystem::path& work_dir, bool full) {
  const char* group = "pipeline";
  std::vector<m::RunFolder> runs;
  // The sixth run is the first at r_p = 0.0075 (same St, Ad and N): Gamma(1,1) ∝ r_p^2.
  const double ad[] = {0.64, 1.3, 2.6, 6.4, 9.6, 0.64};
  const double st[] = {2.9, 5.8, 12.0, 5.8, 2.9, 2.9};
  const double rp[] = {0.01, 0.01, 0.01, 0.01, 0.01, 0.0075};
  for (int i = 0; i < 6; ++i) {
    SyntheticRunSpec spec;
    spec.adhesion = ad[i];
    spec.stokes = st[i];
    spec.radius = rp[i];
    spec.particle_count = 20000;
    spec.singlet_doublet_collisions = full ? 100000 : 20000;
    spec.seed = 1000 + static_cast<unsigned>(i);
    const auto dir = work_dir / ("synthetic_" + std::to_string(i));
    write_synthetic_run(dir, spec);
    runs.push_back(m::read_run_folder(dir.string()));
  }
  const auto rep = m::calibrate_runs(runs, {}, "validate");
  const std::string src = "synthetic run folders drawn from the paper's laws (validation/checks/synthetic_run.hpp); "
                          "tolerance = 3 sigma of the fit";
  auto check = [&](const std::string& name, const m::Estimate& e, double truth) {
    table.add(group, "calibration recovers " + name, e.value, truth, 3.0 * e.sigma, src);
  };
  if (rep.slope_law) {
    check("slope coefficient a (eq_slopad_fitting)", rep.slope_law->coefficient, paper::slope_coefficient);
    check("slope reference Ad_0 (eq_slopad_fitting)", rep.slope_law->reference, paper::slope_reference_adhesion);
  }
  if (rep.onset_law) check("onset prefactor b (v_C1 = b Ad^2)", rep.onset_law->coefficient, paper::onset_prefactor);
  if (rep.doublet_law) {
    check("f_br(2) prefactor C (eq_fbr_vs_adn)", rep.doublet_law->prefactor, paper::doublet_breakage_prefactor);
    check("f_br(2) exponent k (eq_fbr_vs_adn)", rep.doublet_law->rate, paper::doublet_breakage_exponent);
  }
  if (rep.zeta_law) {
    check("zeta prefactor (eq_fbr_vs_A)", rep.zeta_law->prefactor, paper::zeta_prefactor);
    check("zeta exponent (eq_fbr_vs_A)", rep.zeta_law->exponent, paper::zeta_exponent);
  }
  if (rep.kernel_radius_exponent)
    check("Gamma(1,1) radius exponent beta (fig_rpnpscaling)", *rep.kernel_radius_exponent, paper::kernel_radius_exponent);
  for (const auto& b : rep.defaulted) table.not_run(group, "calibration block " + b.substr(0, b.find(':')), b, src);
}

}  // namespace agglo::validation
