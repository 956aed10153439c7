// libFuzzer target: the `agglo predict --impact-pdf-file` reader (model/impact_velocity.hpp
// TabulatedImpactVelocity::read_csv) on arbitrary bytes, with and without a class filter. Bad input
// must end in std::invalid_argument; an accepted histogram must be a normalised density with a
// finite rms (anything else is a finding, as are crashes and undefined behaviour).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>

#include "model/impact_velocity.hpp"

namespace {
void read(const std::string& text, const std::string& collision_class) {
  std::istringstream in(text);
  try {
    const auto h = agglo::model::TabulatedImpactVelocity::read_csv(in, "fuzz.csv", collision_class);
    if (!(h.rms() >= 0.0) || !std::isfinite(h.rms())) __builtin_trap();
    for (double v : {0.0, 0.5 * h.rms(), h.rms(), 2.0 * h.rms()}) {
      const double p = h.pdf(v), s = h.survival(v);
      if (!(p >= 0.0) || !std::isfinite(p) || !(s >= 0.0 && s <= 1.0)) __builtin_trap();
    }
  } catch (const std::invalid_argument&) {
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  read(text, "");
  read(text, "singlet-doublet");
  return 0;
}
