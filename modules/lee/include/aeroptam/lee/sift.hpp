#pragma once
// SIFT features (OpenCV's cv::SIFT, Lowe 2004) and FLANN matching (Muja and Lowe 2009) for the
// Lee et al. baseline.
//
// Responsible for: detecting and describing SIFT keypoints with configurable OpenCV parameters,
// and matching them with cv::FlannBasedMatcher (randomised k-d trees, 2-NN) and Lowe's ratio test.
// Not responsible for: MOPS (mops.hpp) or geometry (two_view.hpp).
//
// Determinism: OpenCV's SIFT sorts and de-duplicates its keypoints, so its output does not depend
// on its internal threads. FLANN's randomised trees draw from cv::theRNG(), which is per thread;
// match_sift seeds it with SiftConfig::flann_seed for the call and restores the caller's state
// after, so the matches are the same run to run and whatever else the thread did before.
// Thread: pure functions; safe to call from several threads at once.
#include <cstdint>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

#include "aeroptam/core/result.hpp"

namespace aeroptam::lee {

/// cv::SIFT::create parameters (OpenCV's defaults) and matching settings.
struct SiftConfig {
  int nfeatures = 0;                 ///< 0 = all (OpenCV default)
  int n_octave_layers = 3;           ///< OpenCV default
  double contrast_threshold = 0.04;  ///< OpenCV default
  double edge_threshold = 10.0;      ///< OpenCV default
  double sigma = 1.6;                ///< OpenCV default
  /// Lowe's ratio test on L2 distances: keep the 1-NN when d1 < ratio d2 (Lowe: 0.8; 0.75 is the
  /// usual OpenCV tutorial value and our default).
  double ratio = 0.75;
  /// FLANN k-d tree index: number of randomised trees (OpenCV default 4) and leaves checked per
  /// query (cv::flann::SearchParams default 32).
  int flann_trees = 4;
  int flann_checks = 32;
  uint64_t flann_seed = 0x5eed;
  /// Error naming the first bad field ("lee.sift.<field>: expected ..."), or success.
  Status validate() const;
};

struct SiftFeatures {
  std::vector<cv::KeyPoint> keypoints;  ///< pixels, OpenCV convention (centre of top-left pixel (0, 0))
  cv::Mat descriptors;                  ///< N x 128, CV_32FC1
};

/// SIFT keypoints and descriptors of an 8-bit grey image (config must be valid).
SiftFeatures detect_sift(const cv::Mat& grey, const SiftConfig& config = {});

/// 2-NN FLANN matching with Lowe's ratio test; DMatch::distance is the L2 distance. Ordered by
/// query index. Empty when either side has fewer than 2 descriptors.
std::vector<cv::DMatch> match_sift(const SiftFeatures& query, const SiftFeatures& train, const SiftConfig& config = {});

}  // namespace aeroptam::lee
