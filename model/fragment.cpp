#include "model/fragment.hpp"

#include <map>
#include <stdexcept>
#include <string>

namespace agglo::model {

void FragmentDistribution::breakage_gain(std::span<const double> r, std::span<double> gain) const {
  const std::size_t max_size = r.size() - 1;
  double running = 0.0;
  for (std::size_t k = max_size; k >= 1; --k) gain[k] = sweep_gain(k, r, running);
  gain[0] = 0.0;
}

// Uniform binary: G_k = sum_{i>k} 2 r_i/(i-1); running holds sum_{i>k} 2 r_i/(i-1).
double UniformBinaryFragments::fragments(std::size_t k, std::size_t i) const {
  return (k >= 1 && k < i) ? 2.0 / static_cast<double>(i - 1) : 0.0;
}
double UniformBinaryFragments::fragment_count(std::size_t i) const { return i >= 2 ? 2.0 : 0.0; }
double UniformBinaryFragments::sweep_gain(std::size_t k, std::span<const double> r, double& running) const {
  const std::size_t i = k + 1;
  if (i < r.size()) running += 2.0 * r[i] / static_cast<double>(i - 1);
  return running;
}

// Equal halves: size k comes from i = 2k-1 (as the larger half), 2k (twice), 2k+1 (as the smaller).
double EqualHalvesFragments::fragments(std::size_t k, std::size_t i) const {
  if (i < 2 || k < 1 || k >= i) return 0.0;
  const std::size_t small = i / 2, large = i - small;
  return (k == small ? 1.0 : 0.0) + (k == large ? 1.0 : 0.0);
}
double EqualHalvesFragments::fragment_count(std::size_t i) const { return i >= 2 ? 2.0 : 0.0; }
double EqualHalvesFragments::sweep_gain(std::size_t k, std::span<const double> r, double&) const {
  const std::size_t n = r.size();
  double g = 0.0;
  if (k >= 2 && 2 * k - 1 < n) g += r[2 * k - 1];
  if (2 * k < n) g += 2.0 * r[2 * k];
  if (2 * k + 1 < n) g += r[2 * k + 1];
  return g;
}

// Erosion: i -> (i-1) + 1. Size k >= 2 comes only from k+1; monomers from every i >= 2, twice from 2.
double ErosionFragments::fragments(std::size_t k, std::size_t i) const {
  if (i < 2 || k < 1 || k >= i) return 0.0;
  if (i == 2) return k == 1 ? 2.0 : 0.0;
  return (k == 1 || k == i - 1) ? 1.0 : 0.0;
}
double ErosionFragments::fragment_count(std::size_t i) const { return i >= 2 ? 2.0 : 0.0; }
double ErosionFragments::sweep_gain(std::size_t k, std::span<const double> r, double& running) const {
  // running = sum_{i>=3, i>k} r_i: the monomers chipped off every parent larger than a doublet.
  const std::size_t i = k + 1;
  if (i >= 3 && i < r.size()) running += r[i];
  if (k >= 2) return i < r.size() ? r[i] : 0.0;
  return running + (r.size() > 2 ? 2.0 * r[2] : 0.0);
}

// Monomers: i -> i x 1. Only size 1 gains, sum_{i>=2} i r_i.
double MonomerFragments::fragments(std::size_t k, std::size_t i) const {
  return (i >= 2 && k == 1) ? static_cast<double>(i) : 0.0;
}
double MonomerFragments::fragment_count(std::size_t i) const { return i >= 2 ? static_cast<double>(i) : 0.0; }
double MonomerFragments::sweep_gain(std::size_t k, std::span<const double> r, double& running) const {
  const std::size_t i = k + 1;
  if (i < r.size()) running += static_cast<double>(i) * r[i];
  return k == 1 ? running : 0.0;
}

namespace {
using FragmentFactory = std::shared_ptr<const FragmentDistribution> (*)();
const std::map<std::string, FragmentFactory, std::less<>>& fragment_registry() {
  static const std::map<std::string, FragmentFactory, std::less<>> registry = {
      {"uniform", []() -> std::shared_ptr<const FragmentDistribution> { return std::make_shared<UniformBinaryFragments>(); }},
      {"halves", []() -> std::shared_ptr<const FragmentDistribution> { return std::make_shared<EqualHalvesFragments>(); }},
      {"erosion", []() -> std::shared_ptr<const FragmentDistribution> { return std::make_shared<ErosionFragments>(); }},
      {"monomers", []() -> std::shared_ptr<const FragmentDistribution> { return std::make_shared<MonomerFragments>(); }},
  };
  return registry;
}
}  // namespace

std::shared_ptr<const FragmentDistribution> make_fragment_distribution(std::string_view keyword) {
  const auto& registry = fragment_registry();
  const auto it = registry.find(keyword);
  if (it == registry.end()) {
    throw std::invalid_argument("fragment distribution '" + std::string(keyword) +
                                "' is not known: allowed are uniform, halves, erosion, monomers");
  }
  return it->second();
}

std::vector<std::string> fragment_keywords() {
  std::vector<std::string> names;
  for (const auto& entry : fragment_registry()) names.push_back(entry.first);
  return names;
}

}  // namespace agglo::model
