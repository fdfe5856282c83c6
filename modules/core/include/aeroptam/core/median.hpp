#pragma once
// The upper median of a sample, by partial sort (std::nth_element): the element at index n / 2
// of the sorted sample, so no averaging for even n. Reorders `v`.
#include <algorithm>
#include <cstddef>
#include <vector>

namespace aeroptam {

/// Upper median of `v` (reordered); 0 for an empty sample.
inline double upper_median(std::vector<double>& v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

}  // namespace aeroptam
