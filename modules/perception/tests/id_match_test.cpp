// Matching point ids between two snapshots: the merge (sorted ids) and the hash path agree.
#include "aeroptam/perception/id_match.hpp"

#include <gtest/gtest.h>

namespace aeroptam::perception {
namespace {

TEST(IdMatch, SortedIdsMergeToTheirOldIndices) {
  const std::vector<uint64_t> old_ids{2, 5, 7, 9, 12};
  const std::vector<uint64_t> new_ids{1, 5, 9, 10, 12, 20};
  EXPECT_EQ(index_in_old(old_ids, new_ids), (std::vector<int32_t>{-1, 1, 3, -1, 4, -1}));
}

TEST(IdMatch, UnsortedIdsGiveTheSameAnswer) {
  const std::vector<uint64_t> old_ids{9, 2, 12, 5, 7};
  const std::vector<uint64_t> new_ids{12, 1, 5, 9};
  EXPECT_EQ(index_in_old(old_ids, new_ids), (std::vector<int32_t>{2, -1, 3, 0}));
  EXPECT_TRUE(index_in_old({}, {}).empty());
  EXPECT_EQ(index_in_old({}, new_ids), (std::vector<int32_t>(4, -1)));
}

TEST(IdMatch, ARepeatedOldIdMapsToItsFirstOccurrence) {
  const std::vector<uint64_t> old_ids{4, 3, 4};
  const std::vector<uint64_t> new_ids{4};
  EXPECT_EQ(index_in_old(old_ids, new_ids), (std::vector<int32_t>{0}));
}

}  // namespace
}  // namespace aeroptam::perception
