#include "aeroptam/perception/id_match.hpp"

#include <algorithm>
#include <unordered_map>

namespace aeroptam::perception {

std::vector<int32_t> index_in_old(std::span<const uint64_t> old_ids, std::span<const uint64_t> new_ids) {
  std::vector<int32_t> out(new_ids.size(), -1);
  if (std::is_sorted(old_ids.begin(), old_ids.end()) && std::is_sorted(new_ids.begin(), new_ids.end())) {
    size_t a = 0;
    for (size_t b = 0; b < new_ids.size(); ++b) {
      while (a < old_ids.size() && old_ids[a] < new_ids[b]) ++a;
      if (a < old_ids.size() && old_ids[a] == new_ids[b]) out[b] = static_cast<int32_t>(a);
    }
    return out;
  }
  std::unordered_map<uint64_t, int32_t> index;
  index.reserve(old_ids.size());
  for (size_t i = 0; i < old_ids.size(); ++i) index.emplace(old_ids[i], static_cast<int32_t>(i));
  for (size_t b = 0; b < new_ids.size(); ++b)
    if (auto it = index.find(new_ids[b]); it != index.end()) out[b] = it->second;
  return out;
}

}  // namespace aeroptam::perception
