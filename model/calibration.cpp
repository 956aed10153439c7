#include "model/calibration.hpp"

#include <fstream>
#include <stdexcept>

namespace agglo::model {

Calibration Calibration::paper() { return Calibration{}; }

namespace {
double number(const nlohmann::json& block, const char* key, double fallback, const std::string& where) {
  if (!block.contains(key)) return fallback;
  const auto& v = block.at(key);
  if (!v.is_number()) throw std::invalid_argument(where + "." + key + " must be a number");
  return v.get<double>();
}

std::vector<double> numbers(const nlohmann::json& block, const char* key, const std::string& where) {
  if (!block.contains(key) || !block.at(key).is_array())
    throw std::invalid_argument(where + "." + key + " must be an array of numbers");
  std::vector<double> out;
  for (const auto& v : block.at(key)) {
    if (!v.is_number()) throw std::invalid_argument(where + "." + key + " must be an array of numbers");
    out.push_back(v.get<double>());
  }
  return out;
}
}  // namespace

Calibration Calibration::from_json(const nlohmann::json& j, const std::string& origin) {
  if (!j.is_object() || !j.contains("format") || !j.at("format").is_string() || j.at("format").get<std::string>() != "agglo-calibration")
    throw std::invalid_argument(origin + ": not an agglo calibration (expected \"format\": \"agglo-calibration\")");
  if (!j.contains("format_version") || !j.at("format_version").is_number_integer() || j.at("format_version").get<int>() != 1)
    throw std::invalid_argument(origin + ": format_version must be the integer 1 (the version this agglo reads)");
  if (j.contains("source") && !j.at("source").is_string()) throw std::invalid_argument(origin + ": source must be a string");
  Calibration c;
  c.source = origin + (j.contains("source") ? " (" + j.at("source").get<std::string>() + ")" : "");
  try {
    if (j.contains("transfer_function")) {
      const auto& b = j.at("transfer_function");
      const std::string w = origin + ": transfer_function";
      c.slope.coefficient = number(b, "slope_coefficient", c.slope.coefficient, w);
      c.slope.reference_adhesion = number(b, "slope_reference_adhesion", c.slope.reference_adhesion, w);
      c.onset.prefactor = number(b, "onset_prefactor", c.onset.prefactor, w);
      c.onset.exponent = number(b, "onset_exponent", c.onset.exponent, w);
      if (!(c.slope.coefficient > 0.0) || !(c.slope.reference_adhesion > 0.0) || !(c.onset.prefactor >= 0.0))
        throw std::invalid_argument(w + ": slope_coefficient and slope_reference_adhesion must be > 0, onset_prefactor >= 0");
    } else {
      c.defaulted.push_back("transfer_function");
    }
    if (j.contains("doublet_breakage")) {
      const auto& b = j.at("doublet_breakage");
      const std::string w = origin + ": doublet_breakage";
      c.doublet_breakage.prefactor = number(b, "prefactor", c.doublet_breakage.prefactor, w);
      c.doublet_breakage.exponent = number(b, "exponent", c.doublet_breakage.exponent, w);
      if (!(c.doublet_breakage.prefactor > 0.0) || !(c.doublet_breakage.exponent >= 0.0))
        throw std::invalid_argument(w + ": prefactor must be > 0 and exponent >= 0");
    } else {
      c.defaulted.push_back("doublet_breakage");
    }
    if (j.contains("size_breakage")) {
      const auto& b = j.at("size_breakage");
      const std::string w = origin + ": size_breakage";
      c.size_breakage.zeta_prefactor = number(b, "zeta_prefactor", c.size_breakage.zeta_prefactor, w);
      c.size_breakage.zeta_exponent = number(b, "zeta_exponent", c.size_breakage.zeta_exponent, w);
      c.size_breakage.intercept = number(b, "intercept", c.size_breakage.intercept, w);
      if (!(c.size_breakage.zeta_prefactor > 0.0)) throw std::invalid_argument(w + ": zeta_prefactor must be > 0");
    } else {
      c.defaulted.push_back("size_breakage");
    }
    if (j.contains("sticking_probability")) {
      std::vector<std::pair<double, double>> anchors;
      for (const auto& a : j.at("sticking_probability").at("anchors")) {
        if (!a.is_array() || a.size() != 2 || !a.at(0).is_number() || !a.at(1).is_number())
          throw std::invalid_argument(origin + ": sticking_probability.anchors must be [[Ad_n, p_S], ...] pairs of numbers");
        anchors.emplace_back(a.at(0).get<double>(), a.at(1).get<double>());
      }
      c.sticking = StickingProbability(anchors);
    } else {
      c.defaulted.push_back("sticking_probability");
    }
    if (j.contains("collision_kernel")) {
      const auto& b = j.at("collision_kernel");
      const std::string w = origin + ": collision_kernel";
      c.kernel_ratio = StokesTable(numbers(b, "stokes", w), numbers(b, "gamma11_over_gamma0", w), number(b, "value_at_zero", 1.0, w));
    } else {
      c.defaulted.push_back("collision_kernel");
    }
    if (j.contains("mean_impact_velocity")) {
      const auto& b = j.at("mean_impact_velocity");
      const std::string w = origin + ": mean_impact_velocity";
      const auto st = numbers(b, "stokes", w);
      const auto v = numbers(b, "vbar_over_urms", w);
      if (v.empty()) throw std::invalid_argument(w + ".vbar_over_urms must not be empty");
      c.mean_impact_velocity = StokesTable(st, v, number(b, "value_at_zero", v.front(), w));
    } else {
      c.defaulted.push_back("mean_impact_velocity");
    }
    if (j.contains("uncertainty")) c.uncertainty = j.at("uncertainty");
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(origin + ": malformed calibration (" + e.what() + ")");
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    throw std::invalid_argument(what.rfind(origin, 0) == 0 ? what : origin + ": " + what);
  }
  return c;
}

Calibration Calibration::read(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("--calibration = " + path + ": no such file or it cannot be read");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument("--calibration = " + path + ": not valid JSON (" + e.what() + ")");
  }
  return from_json(j, path);
}

nlohmann::json Calibration::to_json() const {
  nlohmann::json anchors = nlohmann::json::array();
  for (const auto& [a, p] : sticking.anchors()) anchors.push_back({a, p});
  return {
      {"format", "agglo-calibration"},
      {"format_version", 1},
      {"source", source},
      {"transfer_function",
       {{"slope_coefficient", slope.coefficient},
        {"slope_reference_adhesion", slope.reference_adhesion},
        {"onset_prefactor", onset.prefactor},
        {"onset_exponent", onset.exponent}}},
      {"doublet_breakage", {{"prefactor", doublet_breakage.prefactor}, {"exponent", doublet_breakage.exponent}}},
      {"size_breakage",
       {{"zeta_prefactor", size_breakage.zeta_prefactor},
        {"zeta_exponent", size_breakage.zeta_exponent},
        {"intercept", size_breakage.intercept}}},
      {"sticking_probability", {{"anchors", anchors}}},
      {"collision_kernel",
       {{"stokes", kernel_ratio.stokes()}, {"gamma11_over_gamma0", kernel_ratio.values()}, {"value_at_zero", kernel_ratio.value_at_zero()}}},
      {"mean_impact_velocity",
       {{"stokes", mean_impact_velocity.stokes()},
        {"vbar_over_urms", mean_impact_velocity.values()},
        {"value_at_zero", mean_impact_velocity.value_at_zero()}}},
      {"uncertainty", uncertainty},
  };
}

}  // namespace agglo::model
