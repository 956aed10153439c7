#pragma once
// Fragment distributions b(k|i) of the discrete population balance (docs/design.md §4): the expected
// number of fragments of size k produced when one agglomerate of i primary particles breaks
// (k < i, i >= 2). Every distribution conserves primary particles exactly, sum_k k b(k|i) = i.
//
// * uniform binary:  b(k|i) = 2/(i-1), k = 1..i-1 (a uniformly chosen bond of a chain breaks;
//                    random scission, Ziff & McGrady 1985 J. Phys. A 18 3027);
// * equal halves:    i -> floor(i/2) + ceil(i/2);
// * erosion:         i -> (i-1) + 1 (one primary particle chipped off);
// * monomers:        i -> i x 1 (complete shattering).
//
// The breakage gain G_k = sum_{i>k} b(k|i) r_i (r_i = f_br(i) n_i) is evaluated in O(N) for all k
// by a downward sweep k = N, N-1, ..., 1 with one running sum (suffix sum); the same sweep solves
// the upper-triangular implicit breakage systems of the time integrator by back substitution.
#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace agglo::model {

class FragmentDistribution {
 public:
  virtual ~FragmentDistribution() = default;
  virtual std::string_view name() const = 0;

  // b(k|i) for 1 <= k < i; 0 otherwise.
  virtual double fragments(std::size_t k, std::size_t i) const = 0;
  // sum_k b(k|i): the number of fragments one breakage of size i produces (i >= 2).
  virtual double fragment_count(std::size_t i) const = 0;

  // Downward sweep. Call with k = N, N-1, ..., 1 in that order and the same `running` (start 0):
  // returns sum_{i>k} b(k|i) r[i], using only r[i] for i > k (which must be final by then).
  // O(1) per call. r has N+1 entries.
  virtual double sweep_gain(std::size_t k, std::span<const double> r, double& running) const = 0;

  // gain[k] = sum_{i>k} b(k|i) r[i] for k = 1..N (gain[0] = 0). O(N).
  void breakage_gain(std::span<const double> r, std::span<double> gain) const;
};

class UniformBinaryFragments final : public FragmentDistribution {
 public:
  std::string_view name() const override { return "uniform"; }
  double fragments(std::size_t k, std::size_t i) const override;
  double fragment_count(std::size_t i) const override;
  double sweep_gain(std::size_t k, std::span<const double> r, double& running) const override;
};

class EqualHalvesFragments final : public FragmentDistribution {
 public:
  std::string_view name() const override { return "halves"; }
  double fragments(std::size_t k, std::size_t i) const override;
  double fragment_count(std::size_t i) const override;
  double sweep_gain(std::size_t k, std::span<const double> r, double& running) const override;
};

class ErosionFragments final : public FragmentDistribution {
 public:
  std::string_view name() const override { return "erosion"; }
  double fragments(std::size_t k, std::size_t i) const override;
  double fragment_count(std::size_t i) const override;
  double sweep_gain(std::size_t k, std::span<const double> r, double& running) const override;
};

class MonomerFragments final : public FragmentDistribution {
 public:
  std::string_view name() const override { return "monomers"; }
  double fragments(std::size_t k, std::size_t i) const override;
  double fragment_count(std::size_t i) const override;
  double sweep_gain(std::size_t k, std::span<const double> r, double& running) const override;
};

// Registry (docs/design.md §5 `--fragments uniform|halves|erosion|monomers`).
std::shared_ptr<const FragmentDistribution> make_fragment_distribution(std::string_view keyword);
std::vector<std::string> fragment_keywords();

}  // namespace agglo::model
