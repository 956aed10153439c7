#pragma once
// The pair histories of a DEM system (dem/contact.hpp ContactHistory, one per pair that has touched
// or come within interaction range) keyed by the pair (i < j), the bonds they hold, and their
// checkpoint records. The map's elements keep their address while others are inserted or erased,
// so the candidate list (dem/candidates.hpp) holds pointers into it.
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "dem/contact.hpp"
#include "dem/neighbor.hpp"

namespace agglo::dem {

// One pair history as plain data for checkpoints.
struct PairHistoryRecord {
  std::uint32_t i = 0, j = 0;  // i < j
  ContactHistory history;
};
bool same_history(const ContactHistory& a, const ContactHistory& b);  // field-by-field, exact

class PairHistories {
 public:
  static std::uint64_t key(std::size_t i, std::size_t j) { return (static_cast<std::uint64_t>(i) << 32) | j; }

  // The history of the pair i < j, nullptr if none.
  ContactHistory* find(std::size_t i, std::size_t j);
  const ContactHistory* find(std::size_t i, std::size_t j) const;
  // Stores `history` for the pair i < j (replacing any) and returns the stored entry.
  ContactHistory& assign(std::size_t i, std::size_t j, const ContactHistory& history);
  void erase(std::size_t i, std::size_t j) { map_.erase(key(i, j)); }
  void clear() { map_.clear(); }

  std::size_t contact_count() const;  // pairs in contact (bonds)
  std::vector<NeighborPair> bonds() const;  // the pairs in contact, sorted
  // Every history, sorted by (i, j): the checkpoint records, and the order of deterministic sums.
  std::vector<PairHistoryRecord> records() const;
  void restore(const std::vector<PairHistoryRecord>& records);

 private:
  std::unordered_map<std::uint64_t, ContactHistory> map_;
};

}  // namespace agglo::dem
