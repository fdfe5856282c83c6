#include "aeroptam/relocalisation/relocaliser.hpp"

#include <algorithm>
#include <cmath>

#include "aeroptam/image/sbi_rotation.hpp"

namespace aeroptam::relocalisation {

Status RelocaliserConfig::validate() const {
  if (max_candidates < 1) return make_error("", "relocaliser.max_candidates", "expected at least 1");
  if (align_iterations < 1) return make_error("", "relocaliser.align_iterations", "expected at least 1");
  if (!(max_score_ratio >= 1)) return make_error("", "relocaliser.max_score_ratio", "expected >= 1");
  return {};
}

Relocaliser::Relocaliser(const Camera& camera, RelocaliserConfig config) : camera_(camera), config_(config) {
  AEROPTAM_CHECK(config_.validate().ok(), config_.validate().error().message);
}

std::vector<Candidate> Relocaliser::candidates(const map::FrameFeatures& frame, const map::MapSnapshot& snap) const {
  std::vector<std::pair<double, size_t>> scored;
  const auto& cur = frame.sbi;
  if (cur.empty()) return {};
  for (size_t k = 0; k < snap.keyframes.size(); ++k) {
    const auto& kf_sbi = snap.keyframes[k].features->sbi;
    if (kf_sbi.empty() || kf_sbi.size() != cur.size()) continue;
    scored.emplace_back(cur.zmssd(kf_sbi), k);
  }
  std::sort(scored.begin(), scored.end());
  std::vector<Candidate> out;
  if (scored.empty()) return out;
  for (const auto& [score, k] : scored) {
    if (static_cast<int>(out.size()) >= config_.max_candidates) break;
    if (score > config_.max_score_ratio * std::max(scored.front().first, 1e-9)) break;
    const auto& kf = snap.keyframes[k];
    // current.align_to(keyframe): a keyframe thumbnail point x is seen at W(x) in the current one.
    const auto al = cur.align_to(kf.features->sbi, config_.align_iterations);
    const SO3 R_cur_kf = image::rotation_from_alignment(camera_, al, cur.size(), frame.pyramid.size(0).width);
    Candidate c;
    c.T_c_w = SE3(R_cur_kf, Vec3::Zero()) * kf.T_c_w;
    c.keyframe = kf.id;
    c.score = al.pixels > 0 ? al.score / al.pixels : score;
    out.push_back(c);
  }
  return out;
}

}  // namespace aeroptam::relocalisation
