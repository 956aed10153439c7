#pragma once
// The shared flow option group: the DNS parameters that `agglo flow` and `agglo dnsdem` both take,
// with one name, one help text and one unit each (docs/options.md). Each command binds them to its
// own configuration (flow/option_spec.hpp rows) and may add checks of its own; the spellings in
// `formerly` are the deprecated ones, accepted with a message on stderr for one release.
#include <cstdint>
#include <string>
#include <vector>

#include "flow/option_spec.hpp"

namespace agglo::flow {

struct SharedOption {
  std::string name;
  std::string help;
  std::vector<std::string> formerly;
};

namespace flow_option {
inline const SharedOption grid{"grid", "grid points per direction N of the [0, 2pi)^3 box (even)", {}};
inline const SharedOption viscosity{"viscosity", "kinematic viscosity nu [L0 U0]", {}};
inline const SharedOption dealias{"dealias", "2/3-rule truncation: cubic (|k_i| < N/3) or spherical (|k| < N/3)",
                                  {"dealiasing"}};
inline const SharedOption forcing_wavenumber{"forcing-wavenumber", "k_f: modes 0 < |k| <= k_f are forced [1/L0]",
                                             {"forcing-band"}};
inline const SharedOption forcing_energy{"forcing-energy", "E* of constant-energy forcing [U0^2] (0.1176: u' = 0.28)",
                                         {"target-energy"}};
inline const SharedOption forcing_power{"forcing-power", "P of constant-power forcing [U0^3/L0]", {}};
inline const SharedOption forcing_relaxation_time{
    "forcing-relaxation-time", "tau_r of constant-energy forcing: deviations of E relax on this time [T0]",
    {"forcing-relaxation"}};
inline const SharedOption initial_energy{"initial-energy",
                                         "kinetic energy E0 = 3/2 u'^2 of the random initial field [U0^2]", {}};
inline const SharedOption initial_peak{
    "initial-peak", "peak wavenumber k_p of the random field's spectrum E ~ k^4 exp(-2 k^2/k_p^2) [1/L0]",
    {"peak-wavenumber"}};
inline const SharedOption flow_seed{"flow-seed", "seed of the random initial field", {}};
}  // namespace flow_option

// Rows of the shared group bound to a member of `Config` (flow/option_spec.hpp makers).
template <class Config>
OptionSpec<Config> shared_real(const SharedOption& o, std::string group, double Config::*member,
                               ValueCheck<double> check = {}) {
  return real_option<Config>(o.name, std::move(group), o.help, member, std::move(check)).formerly(o.formerly);
}
template <class Config>
OptionSpec<Config> shared_int(const SharedOption& o, std::string group, int Config::*member, ValueCheck<int> check = {}) {
  return int_option<Config>(o.name, std::move(group), o.help, member, std::move(check)).formerly(o.formerly);
}
template <class Config>
OptionSpec<Config> shared_count(const SharedOption& o, std::string group, std::uint64_t Config::*member) {
  return count_option<Config>(o.name, std::move(group), o.help, member).formerly(o.formerly);
}
template <class Config>
OptionSpec<Config> shared_choice(const SharedOption& o, std::string group, std::string Config::*member,
                                 std::vector<std::string> choices) {
  return choice_option<Config>(o.name, std::move(group), o.help, member, std::move(choices)).formerly(o.formerly);
}

}  // namespace agglo::flow
