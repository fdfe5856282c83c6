#include "aeroptam/image/sbi_rotation.hpp"

#include <cmath>

namespace aeroptam::image {

SO3 rotation_from_se2(const Camera& camera, double angle, const Vec2& translation, const Vec2& thumb_centre,
                      double thumb_scale) {
  const double ca = std::cos(angle), sa = std::sin(angle);
  Mat3 M = Mat3::Zero();
  // A ring of thumbnail points around the centre (PTAM uses two; more points average better).
  const double r = 0.25 * thumb_centre.x();
  const Vec2 offsets[] = {{0, 0}, {r, 0}, {-r, 0}, {0, r}, {0, -r}, {r, r}, {-r, -r}, {r, -r}, {-r, r}};
  for (const Vec2& o : offsets) {
    const Vec2 x_ref = thumb_centre + o;
    const Vec2 x_cur = Vec2(ca * o.x() - sa * o.y(), sa * o.x() + ca * o.y()) + thumb_centre + translation;
    const Vec2 uv_ref = thumb_scale * (x_ref + Vec2(0.5, 0.5)) - Vec2(0.5, 0.5);
    const Vec2 uv_cur = thumb_scale * (x_cur + Vec2(0.5, 0.5)) - Vec2(0.5, 0.5);
    M += camera.unproject(uv_cur) * camera.unproject(uv_ref).transpose();
  }
  // Kabsch: the rotation maximising sum b_cur . R b_ref is M's nearest rotation.
  return SO3::from_matrix(M);
}

SO3 rotation_from_alignment(const Camera& camera, const SbiAlignment& alignment, cv::Size thumb_size, int level0_width) {
  const double thumb_scale = static_cast<double>(level0_width) / thumb_size.width;
  const Vec2 centre(0.5 * (thumb_size.width - 1), 0.5 * (thumb_size.height - 1));
  return rotation_from_se2(camera, alignment.angle, alignment.translation, centre, thumb_scale);
}

}  // namespace aeroptam::image
