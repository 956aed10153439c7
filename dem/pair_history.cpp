#include "dem/pair_history.hpp"

#include <algorithm>

namespace agglo::dem {

bool same_history(const ContactHistory& a, const ContactHistory& b) {
  return a.in_contact == b.in_contact && a.formed_at == b.formed_at &&
         a.impact_normal_velocity == b.impact_normal_velocity && a.max_overlap == b.max_overlap &&
         a.overlap == b.overlap && a.gap == b.gap && a.radius_ratio == b.radius_ratio &&
         a.sliding_spring == b.sliding_spring && a.rolling_spring == b.rolling_spring &&
         a.twisting_spring == b.twisting_spring && a.sliding == b.sliding && a.rolling == b.rolling &&
         a.twisting == b.twisting;
}

ContactHistory* PairHistories::find(std::size_t i, std::size_t j) {
  const auto it = map_.find(key(i, j));
  return it == map_.end() ? nullptr : &it->second;
}

const ContactHistory* PairHistories::find(std::size_t i, std::size_t j) const {
  const auto it = map_.find(key(i, j));
  return it == map_.end() ? nullptr : &it->second;
}

ContactHistory& PairHistories::assign(std::size_t i, std::size_t j, const ContactHistory& history) {
  ContactHistory& stored = map_[key(i, j)];
  stored = history;
  return stored;
}

std::size_t PairHistories::contact_count() const {
  std::size_t c = 0;
  for (const auto& [k, h] : map_) c += h.in_contact;
  return c;
}

std::vector<NeighborPair> PairHistories::bonds() const {
  std::vector<NeighborPair> b;
  for (const auto& [k, h] : map_) {
    if (h.in_contact) b.push_back(NeighborPair{static_cast<std::uint32_t>(k >> 32), static_cast<std::uint32_t>(k & 0xffffffffu)});
  }
  std::sort(b.begin(), b.end());
  return b;
}

std::vector<PairHistoryRecord> PairHistories::records() const {
  std::vector<PairHistoryRecord> records;
  records.reserve(map_.size());
  for (const auto& [k, h] : map_) {
    records.push_back(PairHistoryRecord{static_cast<std::uint32_t>(k >> 32), static_cast<std::uint32_t>(k & 0xffffffffu), h});
  }
  std::sort(records.begin(), records.end(), [](const PairHistoryRecord& a, const PairHistoryRecord& b) {
    return a.i != b.i ? a.i < b.i : a.j < b.j;
  });
  return records;
}

void PairHistories::restore(const std::vector<PairHistoryRecord>& records) {
  map_.clear();
  for (const auto& r : records) map_[key(r.i, r.j)] = r.history;
}

}  // namespace agglo::dem
