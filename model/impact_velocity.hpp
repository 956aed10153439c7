#pragma once
// Distributions P_C(v_n) of the normal impact velocity of colliding bodies (paper eq_pdfbrk,
// figure fig_pdf_vn). Each is normalised on v_n >= 0 and parametrised by its root-mean-square
// value vbar_n = sqrt(<v_n^2>) (eq_adn), in units of U0.
//
//  rayleigh     P = (v/s^2) exp(-v^2/(2 s^2)),  s = vbar/sqrt(2).
//               A Gaussian radial relative velocity w_r, weighted by the collision flux |w_r|
//               (kinematic collision formulation of Wang, Wexler & Zhou 2000, JFM 415; Gaussian
//               particle velocities as in Abrahamson 1975, Chem. Eng. Sci. 30).
//  gamma2       P = (v/b^2) exp(-v/b),           b = vbar/sqrt(6).
//               Flux-weighted exponential tails of the relative-velocity PDF reported for inertial
//               particles at contact (Bhatnagar, Gustavsson & Mitra 2018, PRE 97; Saw et al. 2014).
//  exponential  P = (1/b) exp(-v/b),             b = vbar/sqrt(2).  Verification model.
//  tabulated    a histogram (bin edges and densities), e.g. measured by `agglo dnsdem`.
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

namespace agglo::model {

class ImpactVelocityDistribution {
 public:
  virtual ~ImpactVelocityDistribution() = default;
  virtual double pdf(double v) const = 0;
  // Survival function S(v) = P(v_n > v).
  virtual double survival(double v) const = 0;
  virtual double rms() const = 0;  // sqrt(<v^2>)
  virtual std::string name() const = 0;
};

class RayleighImpactVelocity final : public ImpactVelocityDistribution {
 public:
  explicit RayleighImpactVelocity(double rms);
  double pdf(double v) const override;
  double survival(double v) const override;
  double rms() const override { return rms_; }
  std::string name() const override { return "rayleigh"; }

 private:
  double rms_, sigma_;
};

class Gamma2ImpactVelocity final : public ImpactVelocityDistribution {
 public:
  explicit Gamma2ImpactVelocity(double rms);
  double pdf(double v) const override;
  double survival(double v) const override;
  double rms() const override { return rms_; }
  std::string name() const override { return "gamma2"; }

 private:
  double rms_, scale_;
};

class ExponentialImpactVelocity final : public ImpactVelocityDistribution {
 public:
  explicit ExponentialImpactVelocity(double rms);
  double pdf(double v) const override;
  double survival(double v) const override;
  double rms() const override { return rms_; }
  std::string name() const override { return "exponential"; }
  double scale() const { return scale_; }

 private:
  double rms_, scale_;
};

// Piecewise-constant density on bins [edges[i], edges[i+1]); normalised on construction.
class TabulatedImpactVelocity final : public ImpactVelocityDistribution {
 public:
  TabulatedImpactVelocity(std::vector<double> edges, std::vector<double> weights);
  // Reads a CSV with a header naming v_lo, v_hi and one of pdf or count (other columns ignored;
  // if a column `class` exists only rows whose class equals `collision_class` are used, unless it
  // is empty). Throws std::invalid_argument naming the file and the problem.
  // Numbers must be finite decimal numbers filling their cell (model/csv.hpp).
  static TabulatedImpactVelocity read_csv(const std::string& path, const std::string& collision_class = "");
  // The same from a stream; `path` names it in the messages.
  static TabulatedImpactVelocity read_csv(std::istream& in, const std::string& path,
                                          const std::string& collision_class = "");

  double pdf(double v) const override;
  double survival(double v) const override;
  double rms() const override { return rms_; }
  std::string name() const override { return "tabulated"; }
  const std::vector<double>& edges() const { return edges_; }
  const std::vector<double>& densities() const { return density_; }

 private:
  std::vector<double> edges_, density_;
  double rms_ = 0.0;
};

// Registry: keyword (rayleigh|gamma2|exponential) -> distribution with the given rms.
std::unique_ptr<ImpactVelocityDistribution> make_impact_velocity_distribution(const std::string& keyword, double rms);
std::vector<std::string> impact_velocity_models();

}  // namespace agglo::model
