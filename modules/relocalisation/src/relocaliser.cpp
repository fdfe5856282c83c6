#include "aeroptam/relocalisation/relocaliser.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/SVD>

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

SO3 rotation_from_se2(const Camera& camera, double angle, const Vec2& translation, const Vec2& thumb_centre,
                      double thumb_scale) {
  const double ca = std::cos(angle), sa = std::sin(angle);
  Mat3 M = Mat3::Zero();
  // A ring of thumbnail points around the centre (PTAM uses two; more points average better).
  const double r = 0.25 * thumb_centre.x();
  const Vec2 offsets[] = {{0, 0}, {r, 0}, {-r, 0}, {0, r}, {0, -r}, {r, r}, {-r, -r}, {r, -r}, {-r, r}};
  for (const Vec2& o : offsets) {
    const Vec2 x_kf = thumb_centre + o;
    const Vec2 x_cur = Vec2(ca * o.x() - sa * o.y(), sa * o.x() + ca * o.y()) + thumb_centre + translation;
    const Vec2 uv_kf = thumb_scale * (x_kf + Vec2(0.5, 0.5)) - Vec2(0.5, 0.5);
    const Vec2 uv_cur = thumb_scale * (x_cur + Vec2(0.5, 0.5)) - Vec2(0.5, 0.5);
    M += camera.unproject(uv_cur) * camera.unproject(uv_kf).transpose();
  }
  // Kabsch: the rotation maximising sum b_cur . R b_kf.
  Eigen::JacobiSVD<Mat3> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 D = Mat3::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) D(2, 2) = -1;
  return SO3::from_matrix(svd.matrixU() * D * svd.matrixV().transpose());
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
  const double thumb_scale = static_cast<double>(frame.pyramid.size(0).width) / cur.size().width;
  const Vec2 centre(0.5 * (cur.size().width - 1), 0.5 * (cur.size().height - 1));
  for (const auto& [score, k] : scored) {
    if (static_cast<int>(out.size()) >= config_.max_candidates) break;
    if (score > config_.max_score_ratio * std::max(scored.front().first, 1e-9)) break;
    const auto& kf = snap.keyframes[k];
    // current.align_to(keyframe): a keyframe thumbnail point x is seen at W(x) in the current one.
    const auto al = cur.align_to(kf.features->sbi, config_.align_iterations);
    const SO3 R_cur_kf = rotation_from_se2(camera_, al.angle, al.translation, centre, thumb_scale);
    Candidate c;
    c.T_c_w = SE3(R_cur_kf, Vec3::Zero()) * kf.T_c_w;
    c.keyframe = kf.id;
    c.score = al.pixels > 0 ? al.score / al.pixels : score;
    out.push_back(c);
  }
  return out;
}

}  // namespace aeroptam::relocalisation
