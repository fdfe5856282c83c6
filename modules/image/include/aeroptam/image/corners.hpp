#pragma once
// Corner lists of one pyramid level with a row index for radius queries (PTAM's Level::vCorners
// and vCornerRowLUT) and, per row, an index of 16-pixel column blocks.
//
// Responsible for: storing integer corner positions of one level sorted by row, and answering
// "which corners lie within r pixels of a point" touching only the rows in range and, in each,
// only the corners from the block holding the circle's left edge on (a search at level 0 of a
// real 640x480 image otherwise scans some 20 corners per row for one or two in range). Not
// responsible for: detection (fast_detector.hpp) or scoring.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include "aeroptam/core/types.hpp"

namespace aeroptam::image {

/// An integer pixel position on one pyramid level (centre-of-pixel convention).
struct Corner {
  int x = 0;
  int y = 0;
  friend bool operator==(const Corner&, const Corner&) = default;
};

/// The corners LevelCorners::for_each_in_circle visits: rows ceil(cy - r) .. floor(cy + r),
/// columns ceil(cx - r) .. floor(cx + r), and (x - cx)^2 + (y - cy)^2 <= r^2 in doubles. Set up
/// once for the many corners of a search (no rounding call per corner).
class SearchCircle {
 public:
  /// A negative radius contains nothing.
  SearchCircle(const Vec2& centre, double radius)
      : cx_(centre.x()), cy_(centre.y()), r2_(radius * radius), empty_(radius < 0.0) {
    if (empty_) return;
    y0_ = static_cast<int>(std::ceil(cy_ - radius));
    y1_ = static_cast<int>(std::floor(cy_ + radius));
    x0_ = static_cast<int>(std::ceil(cx_ - radius));
    x1_ = static_cast<int>(std::floor(cx_ + radius));
  }
  bool empty() const { return empty_; }
  int y0() const { return y0_; }
  int y1() const { return y1_; }
  int x0() const { return x0_; }
  int x1() const { return x1_; }
  /// The circle test of a corner in row y (dy2 = row_dy2(y)) and column range.
  double row_dy2(int y) const {
    const double dy = y - cy_;
    return dy * dy;
  }
  bool in_row(int x, double dy2) const {
    const double dx = x - cx_;
    return dx * dx + dy2 <= r2_;
  }
  bool contains(const Corner& c) const {
    return !empty_ && c.y >= y0_ && c.y <= y1_ && c.x >= x0_ && c.x <= x1_ && in_row(c.x, row_dy2(c.y));
  }

 private:
  double cx_, cy_, r2_;
  bool empty_;
  int y0_ = 0, y1_ = -1, x0_ = 0, x1_ = -1;
};

/// Corners of one pyramid level, sorted by (y, x), with the index of the first corner of every
/// row: corners of row y are corners()[row_begin(y) .. row_begin(y+1)). Value type; not
/// synchronised (build on one thread, then share const).
class LevelCorners {
 public:
  LevelCorners() = default;

  /// Replaces the contents with `corners` (any order; sorted here) for an image of `height` rows.
  /// Every corner must have 0 <= y < height (checked).
  void assign(std::vector<Corner> corners, int height);

  /// Clears the corners and resets the row index for an image of `height` rows, keeping capacity.
  void reset(int height);
  /// Appends a corner; corners must be appended in non-decreasing (y, x) order (checked).
  /// Call finish_rows() when done.
  void push_back(Corner c);
  /// Builds the row index after a sequence of push_back() calls.
  void finish_rows();
  /// Replaces the contents with the corners fill(std::vector<Corner>&) appends to the (cleared)
  /// storage, for an image of `height` rows: as assign() (any order, sorted here; rows checked)
  /// without a second vector or a check per corner.
  template <class Fill>
  void fill(int height, Fill&& fill) {
    reset(height);
    fill(corners_);
    finish_filled();
  }

  std::span<const Corner> corners() const { return corners_; }
  std::size_t size() const { return corners_.size(); }
  bool empty() const { return corners_.empty(); }
  int height() const { return height_; }

  /// Index into corners() of the first corner with y >= `row`; row is clamped to [0, height].
  int row_begin(int row) const;

  /// Corners with y0 <= y <= y1 (rows clamped to the image), in (y, x) order.
  std::span<const Corner> rows(int y0, int y1) const;

  /// Calls f(const Corner&) for every corner with |corner - centre|^2 <= radius^2, centre and
  /// radius in this level's pixels, in (y, x) order; visits only rows within
  /// [centre.y - radius, centre.y + radius] and, in each, only the corners within
  /// [centre.x - radius, centre.x + radius]: the row's block index gives the first corner of the
  /// kBlockWidth-pixel column block holding ceil(centre.x - radius) (PTAM scans the whole row; a
  /// binary search per row cost more than the patch comparisons on real images).
  template <class F>
  void for_each_in_circle(const Vec2& centre, double radius, F&& f) const {
    const SearchCircle circle(centre, radius);
    if (circle.empty() || corners_.empty()) return;
    const int y0 = std::max(circle.y0(), 0);
    const int y1 = std::min(circle.y1(), height_ - 1);
    const int x0 = circle.x0();
    const int x1 = circle.x1();
    // Corners of a row in blocks before `block` have x < block * kBlockWidth <= x0.
    const int block = x0 > 0 ? std::min(x0 / kBlockWidth, blocks_) : 0;
    const Corner* data = corners_.data();
    for (int y = y0; y <= y1; ++y) {
      const auto row = static_cast<std::size_t>(y);
      const double dy2 = circle.row_dy2(y);
      const Corner* end = data + row_begin_[row + 1];
      const Corner* c = data + row_begin_[row] + block_begin_[row * static_cast<std::size_t>(blocks_ + 1) + block];
      while (c != end && c->x < x0) ++c;
      for (; c != end && c->x <= x1; ++c) {
        if (circle.in_row(c->x, dy2)) f(*c);
      }
    }
  }

  /// Writes the corners within `radius` of `centre` into `out` (cleared first; its capacity is
  /// reused so a caller-kept vector makes this allocation-free).
  void in_circle(const Vec2& centre, double radius, std::vector<Corner>& out) const;

 private:
  static constexpr int kBlockWidth = 16;

  void finish_filled();

  std::vector<Corner> corners_;
  std::vector<int> row_begin_;  // size height_ + 1
  // Per row, per column block b = 0..blocks_ (x in [b, b + 1) * kBlockWidth; block blocks_ is the
  // row's end): the offset from row_begin_ of the row's first corner with x >= b * kBlockWidth.
  std::vector<std::uint16_t> block_begin_;
  int blocks_ = 0;  // column blocks holding corners: max x / kBlockWidth + 1
  int height_ = 0;
};

}  // namespace aeroptam::image
