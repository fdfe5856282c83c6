#include "aeroptam/image/corners.hpp"

#include <algorithm>
#include <string>

#include "aeroptam/core/result.hpp"

namespace aeroptam::image {

namespace {
bool corner_less(const Corner& a, const Corner& b) { return a.y != b.y ? a.y < b.y : a.x < b.x; }
}  // namespace

void LevelCorners::assign(std::vector<Corner> corners, int height) {
  AEROPTAM_CHECK(height >= 0, "LevelCorners height must be >= 0");
  corners_ = std::move(corners);
  height_ = height;
  finish_filled();
}

void LevelCorners::finish_filled() {
  if (!std::is_sorted(corners_.begin(), corners_.end(), corner_less)) {
    std::sort(corners_.begin(), corners_.end(), corner_less);
  }
  if (!corners_.empty()) {
    AEROPTAM_CHECK(corners_.front().y >= 0 && corners_.back().y < height_,
                   "corner row outside [0, " + std::to_string(height_) + ")");
  }
  finish_rows();
}

void LevelCorners::reset(int height) {
  AEROPTAM_CHECK(height >= 0, "LevelCorners height must be >= 0");
  corners_.clear();
  height_ = height;
  row_begin_.assign(static_cast<std::size_t>(height) + 1, 0);
}

void LevelCorners::push_back(Corner c) {
  AEROPTAM_CHECK(c.y >= 0 && c.y < height_, "corner row outside the image");
  AEROPTAM_CHECK(corners_.empty() || !corner_less(c, corners_.back()), "corners must be pushed in (y, x) order");
  corners_.push_back(c);
}

void LevelCorners::finish_rows() {
  row_begin_.resize(static_cast<std::size_t>(height_) + 1);
  std::size_t v = 0;
  for (int y = 0; y <= height_; ++y) {
    while (v < corners_.size() && corners_[v].y < y) ++v;
    row_begin_[static_cast<std::size_t>(y)] = static_cast<int>(v);
  }
  // Column blocks of every row (see for_each_in_circle): count the corners of each (row, block),
  // then a prefix sum per row turns the counts into offsets (no data-dependent branches).
  int max_x = -1;
  for (const Corner& c : corners_) max_x = std::max(max_x, c.x);
  blocks_ = max_x < 0 ? 0 : max_x / kBlockWidth + 1;
  const auto stride = static_cast<std::size_t>(blocks_ + 1);
  block_begin_.assign(static_cast<std::size_t>(height_) * stride, 0);
  for (const Corner& c : corners_) {
    // Corners with x < 0 count in block 0 (it starts at the row's start).
    const int blk = std::max(c.x, 0) / kBlockWidth;
    ++block_begin_[static_cast<std::size_t>(c.y) * stride + static_cast<std::size_t>(blk) + 1];
  }
  for (int y = 0; y < height_; ++y) {
    AEROPTAM_CHECK(row_begin_[static_cast<std::size_t>(y) + 1] - row_begin_[static_cast<std::size_t>(y)] <= UINT16_MAX,
                   "more corners in a row than a LevelCorners block index holds");
    std::uint16_t* out = block_begin_.data() + static_cast<std::size_t>(y) * stride;
    for (std::size_t k = 1; k < stride; ++k) out[k] = static_cast<std::uint16_t>(out[k] + out[k - 1]);
  }
}

int LevelCorners::row_begin(int row) const {
  if (row_begin_.empty()) return 0;
  row = std::clamp(row, 0, height_);
  return row_begin_[static_cast<std::size_t>(row)];
}

std::span<const Corner> LevelCorners::rows(int y0, int y1) const {
  y0 = std::max(y0, 0);
  y1 = std::min(y1, height_ - 1);
  if (y1 < y0) return {};
  const int b = row_begin(y0);
  const int e = row_begin(y1 + 1);
  return std::span<const Corner>(corners_).subspan(static_cast<std::size_t>(b), static_cast<std::size_t>(e - b));
}

void LevelCorners::in_circle(const Vec2& centre, double radius, std::vector<Corner>& out) const {
  out.clear();
  for_each_in_circle(centre, radius, [&out](const Corner& c) { out.push_back(c); });
}

}  // namespace aeroptam::image
