#pragma once
// Matching the point ids of two map snapshots (the K-means warm start and the noise filter both
// carry per-point state from one snapshot to the next).
#include <cstdint>
#include <span>
#include <vector>

namespace aeroptam::perception {

/// For every id of new_ids, its index in old_ids, or -1 when it is not there. Ids in creation order
/// (both sorted, the usual map snapshot) take a linear merge; otherwise a hash map. With repeated
/// ids the first occurrence in old_ids wins.
std::vector<int32_t> index_in_old(std::span<const uint64_t> old_ids, std::span<const uint64_t> new_ids);

}  // namespace aeroptam::perception
