// libFuzzer target: calibration.json as `agglo predict --calibration` reads it (model/calibration.hpp
// Calibration::from_json), then used by the prediction set-up (model/prediction.hpp) at the paper's
// defaults. Bad input must end in std::invalid_argument (or, from the set-up, std::domain_error for
// an input outside the calibrated range); a set-up that is accepted must give finite probabilities
// in [0, 1] and a finite positive kernel (anything else is a finding, as are crashes and undefined
// behaviour).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "model/calibration.hpp"
#include "model/prediction.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const nlohmann::json j = nlohmann::json::parse(data, data + size, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return 0;  // not JSON: Calibration::read reports the parse error itself
  namespace m = agglo::model;
  try {
    m::PredictionInputs in;
    in.calibration = m::Calibration::from_json(j, "fuzz.json");
    (void)in.calibration.to_json().dump();
    in.max_size = 16;
    in.primary_number_density = 161.3;
    const m::PredictionSetup s = m::build_prediction(in);
    auto probability = [](double p) { return p >= 0.0 && p <= 1.0; };
    if (!probability(s.sticking_probability) || !probability(s.breakage_fraction) || !(s.kernel_ratio > 0.0) ||
        !std::isfinite(s.kernel_ratio) || !std::isfinite(s.singlet_kernel))
      __builtin_trap();
  } catch (const std::invalid_argument&) {
  } catch (const std::domain_error&) {
  }
  return 0;
}
