// PairHistories (dem/pair_history.hpp): the bonds are the pairs in contact, the checkpoint records
// come out sorted by (i, j) whatever the insertion order, and restore() gives the same histories.
#include "dem/pair_history.hpp"

#include <gtest/gtest.h>

namespace agglo::dem {
namespace {

ContactHistory history(bool in_contact, double overlap) {
  ContactHistory h;
  h.in_contact = in_contact;
  h.overlap = overlap;
  return h;
}

TEST(PairHistories, BondsAndRecordsAreSortedAndRestoreRoundTrips) {
  PairHistories histories;
  histories.assign(7, 9, history(true, 1e-6));
  histories.assign(0, 5, history(false, -1e-6));  // within range, not in contact
  histories.assign(2, 3, history(true, 2e-6));
  histories.assign(0, 1, history(true, 3e-6));
  EXPECT_EQ(histories.contact_count(), 3u);
  const std::vector<NeighborPair> expected_bonds{{0, 1}, {2, 3}, {7, 9}};
  EXPECT_EQ(histories.bonds(), expected_bonds);
  const std::vector<PairHistoryRecord> records = histories.records();
  ASSERT_EQ(records.size(), 4u);
  const std::uint32_t order[][2] = {{0, 1}, {0, 5}, {2, 3}, {7, 9}};
  for (std::size_t k = 0; k < records.size(); ++k) {
    EXPECT_EQ(records[k].i, order[k][0]);
    EXPECT_EQ(records[k].j, order[k][1]);
  }
  // assign() replaces; the entry returned is the stored one.
  ContactHistory& stored = histories.assign(2, 3, history(false, -2e-6));
  EXPECT_EQ(&stored, histories.find(2, 3));
  EXPECT_EQ(histories.contact_count(), 2u);
  histories.erase(0, 5);
  EXPECT_EQ(histories.find(0, 5), nullptr);

  PairHistories restored;
  restored.restore(histories.records());
  const auto a = histories.records(), b = restored.records();
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].i, b[k].i);
    EXPECT_EQ(a[k].j, b[k].j);
    EXPECT_TRUE(same_history(a[k].history, b[k].history));
  }
}

}  // namespace
}  // namespace agglo::dem
