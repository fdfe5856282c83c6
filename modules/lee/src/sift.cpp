#include "aeroptam/lee/sift.hpp"

#include <cmath>

#include <opencv2/features2d.hpp>
#include <opencv2/flann.hpp>

namespace aeroptam::lee {

Status SiftConfig::validate() const {
  auto bad = [](const char* f, const char* w) { return make_error("", std::string("lee.sift.") + f, w); };
  if (nfeatures < 0) return bad("nfeatures", "expected >= 0 (0 = all)");
  if (n_octave_layers < 1) return bad("n_octave_layers", "expected >= 1");
  if (!(contrast_threshold > 0.0 && std::isfinite(contrast_threshold))) return bad("contrast_threshold", "expected > 0");
  if (!(edge_threshold > 0.0 && std::isfinite(edge_threshold))) return bad("edge_threshold", "expected > 0");
  if (!(sigma > 0.0 && std::isfinite(sigma))) return bad("sigma", "expected > 0");
  if (!(ratio > 0.0 && ratio <= 1.0)) return bad("ratio", "expected in (0, 1]");
  if (flann_trees < 1) return bad("flann_trees", "expected >= 1");
  if (flann_checks < 1) return bad("flann_checks", "expected >= 1");
  return {};
}

SiftFeatures detect_sift(const cv::Mat& grey, const SiftConfig& config) {
  AEROPTAM_CHECK(grey.type() == CV_8UC1, "SIFT needs an 8-bit grey image");
  SiftFeatures out;
  cv::Ptr<cv::SIFT> sift = cv::SIFT::create(config.nfeatures, config.n_octave_layers, config.contrast_threshold,
                                            config.edge_threshold, config.sigma);
  sift->detectAndCompute(grey, cv::noArray(), out.keypoints, out.descriptors);
  if (out.descriptors.empty()) out.descriptors = cv::Mat(0, 128, CV_32F);
  return out;
}

std::vector<cv::DMatch> match_sift(const SiftFeatures& query, const SiftFeatures& train, const SiftConfig& config) {
  std::vector<cv::DMatch> out;
  if (query.descriptors.rows < 1 || train.descriptors.rows < 2) return out;
  // FLANN's randomised trees use this thread's cv::theRNG(): seed it for the call, restore after.
  const cv::RNG saved = cv::theRNG();
  cv::theRNG() = cv::RNG(config.flann_seed);
  cv::FlannBasedMatcher matcher(cv::makePtr<cv::flann::KDTreeIndexParams>(config.flann_trees),
                                cv::makePtr<cv::flann::SearchParams>(config.flann_checks));
  std::vector<std::vector<cv::DMatch>> knn;
  matcher.knnMatch(query.descriptors, train.descriptors, knn, 2);
  cv::theRNG() = saved;
  for (const auto& m : knn) {
    if (m.size() < 2) continue;
    if (m[0].distance < config.ratio * m[1].distance) out.push_back(m[0]);
  }
  return out;
}

}  // namespace aeroptam::lee
