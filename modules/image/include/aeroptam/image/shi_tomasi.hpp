#pragma once
// Shi-Tomasi corner score as PTAM computes it (ShiTomasi.cc, FindShiTomasiScoreAtPoint).
//
// Over the (2h+1)x(2h+1) box centred on the pixel (PTAM: h = 3, a 7x7 box) with
//   dx = I(x+1,y) - I(x-1,y),  dy = I(x,y+1) - I(x,y-1)    (central differences WITHOUT the 1/2)
//   Sxx = sum dx^2 / (2N),  Syy = sum dy^2 / (2N),  Sxy = sum dx dy / (2N),   N = (2h+1)^2
// the score is the smaller eigenvalue of [[Sxx, Sxy], [Sxy, Syy]]:
//   0.5 * (Sxx + Syy - sqrt((Sxx + Syy)^2 - 4 (Sxx Syy - Sxy^2))).
// Because dx is twice the true gradient g, Sxx = 2 * mean(gx^2): the score is twice the smaller
// eigenvalue of the mean structure tensor of the true gradient, in grey-level^2 per pixel^2.
// PTAM keeps mapper candidates with score > 70 (MapMaker.CandidateMinShiTomasiScore).
#include <opencv2/core.hpp>

namespace aeroptam::image {

/// PTAM's box half-size (7x7 box).
inline constexpr int kShiTomasiHalfBox = 3;

/// Score at integer pixel (x, y) of a CV_8UC1 image. Needs half_box + 1 pixels of margin on every
/// side (checked: a position too near the border is a bug in the caller).
double shi_tomasi_score(const cv::Mat& grey, int x, int y, int half_box = kShiTomasiHalfBox);

}  // namespace aeroptam::image
