#include "aeroptam/image/pyramid.hpp"

#include <cstdint>
#include <string>


namespace aeroptam::image {

Status PyramidConfig::validate() const {
  if (num_levels < 1 || num_levels > kMaxLevels) {
    return make_error("", "pyramid.num_levels",
                      "expected 1.." + std::to_string(kMaxLevels) + ", got " + std::to_string(num_levels));
  }
  if (min_top_level_size < 8) {
    return make_error("", "pyramid.min_top_level_size",
                      "expected >= 8 pixels, got " + std::to_string(min_top_level_size));
  }
  return Status::success();
}

void half_sample(const cv::Mat& src, cv::Mat& dst) {
  AEROPTAM_CHECK(src.type() == CV_8UC1, "half_sample needs a CV_8UC1 image");
  const int w = src.cols / 2;
  const int h = src.rows / 2;
  AEROPTAM_CHECK(w > 0 && h > 0, "half_sample needs an image of at least 2x2 pixels");
  AEROPTAM_CHECK(dst.data != src.data, "half_sample cannot work in place");
  dst.create(h, w, CV_8UC1);
  // cv::resize(INTER_AREA) does the same for even sizes, but its rounding for odd sizes differs
  // (fractional areas); this loop is exact and the compiler vectorises it.
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* r0 = src.ptr<std::uint8_t>(2 * y);
    const std::uint8_t* r1 = src.ptr<std::uint8_t>(2 * y + 1);
    std::uint8_t* out = dst.ptr<std::uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      const unsigned sum = static_cast<unsigned>(r0[2 * x]) + r0[2 * x + 1] + r1[2 * x] + r1[2 * x + 1];
      out[x] = static_cast<std::uint8_t>((sum + 2U) >> 2U);
    }
  }
}

Result<ImagePyramid> ImagePyramid::build(const cv::Mat& grey, const PyramidConfig& config) {
  ImagePyramid p;
  if (Status s = p.assign(grey, config); !s.ok()) return s.error();
  return p;
}

Status ImagePyramid::assign(const cv::Mat& grey, const PyramidConfig& config) {
  num_levels_ = 0;
  if (Status s = config.validate(); !s.ok()) return s;
  if (grey.empty()) return make_error("", "image", "expected a non-empty grey image");
  if (grey.type() != CV_8UC1) {
    return make_error("", "image", "expected an 8-bit single-channel (CV_8UC1) grey image, got type " +
                                       std::to_string(grey.type()));
  }
  const int top_scale = level_scale(config.num_levels - 1);
  const int top_w = grey.cols / top_scale;
  const int top_h = grey.rows / top_scale;
  if (top_w < config.min_top_level_size || top_h < config.min_top_level_size) {
    return make_error("", "image",
                      "expected an image whose level " + std::to_string(config.num_levels - 1) + " is at least " +
                          std::to_string(config.min_top_level_size) + " px on each side, got " +
                          std::to_string(grey.cols) + "x" + std::to_string(grey.rows));
  }
  // Level 0 is a copy (copyTo reuses the buffer when the size and type match; the result is
  // continuous). Our own buffer must not alias the input.
  if (levels_[0].data == grey.data) levels_[0] = cv::Mat();
  grey.copyTo(levels_[0]);
  for (int l = 1; l < config.num_levels; ++l) half_sample(levels_[l - 1], levels_[l]);
  for (int l = config.num_levels; l < kMaxLevels; ++l) levels_[l].release();
  num_levels_ = config.num_levels;
  return Status::success();
}

const cv::Mat& ImagePyramid::level(int level) const {
  AEROPTAM_CHECK(level >= 0 && level < num_levels_,
                 "pyramid level " + std::to_string(level) + " out of range [0, " + std::to_string(num_levels_) + ")");
  return levels_[static_cast<std::size_t>(level)];
}

}  // namespace aeroptam::image
