#include "arkiosk/core/transform.hpp"

#include <cmath>
#include <string>

#include <Eigen/SVD>

namespace arkiosk {

Transform make_transform(const Quat& rotation, const Vec3& translation) {
  Transform t = Transform::Identity();
  t.linear() = rotation.normalized().toRotationMatrix();
  t.translation() = translation;
  return t;
}

Transform make_transform(const Mat3& rotation, const Vec3& translation) {
  Transform t = Transform::Identity();
  t.linear() = rotation;
  t.translation() = translation;
  return t;
}

Result<Quat> normalized_quat(double w, double x, double y, double z) {
  const double n = std::sqrt(w * w + x * x + y * y + z * z);
  if (!std::isfinite(n) || n < 1e-12) {
    return fail(Errc::invalid_argument,
                "quaternion (" + std::to_string(w) + ", " + std::to_string(x) + ", " +
                    std::to_string(y) + ", " + std::to_string(z) +
                    ") has zero or non-finite length; a rotation needs a non-zero quaternion");
  }
  return Quat(w / n, x / n, y / n, z / n);
}

Mat3 rotation_from_rotvec(const Vec3& rotvec) {
  const double angle = rotvec.norm();
  if (angle < 1e-300) return Mat3::Identity();
  return Eigen::AngleAxisd(angle, rotvec / angle).toRotationMatrix();
}

Vec3 rotvec_from_rotation(const Mat3& rotation) {
  const Eigen::AngleAxisd aa(rotation);
  return aa.axis() * aa.angle();
}

double angle_between(const Quat& a, const Quat& b) {
  // From the relative rotation's vector and scalar parts: atan2 stays exact for small
  // angles, where acos(dot) loses half the digits. |w| folds q and -q together.
  const Quat r = a.normalized().conjugate() * b.normalized();
  return 2.0 * std::atan2(r.vec().norm(), std::abs(r.w()));
}

Mat3 nearest_rotation(const Mat3& m) {
  const Eigen::JacobiSVD<Mat3> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 d = Mat3::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

bool is_rotation(const Mat3& r, double tolerance) {
  return (r * r.transpose() - Mat3::Identity()).cwiseAbs().maxCoeff() <= tolerance &&
         std::abs(r.determinant() - 1.0) <= tolerance;
}

Transform interpolate(const Transform& a, const Transform& b, double s) {
  const Quat qa(a.linear());
  const Quat qb(b.linear());
  return make_transform(qa.slerp(s, qb),
                        (1.0 - s) * a.translation() + s * b.translation());
}

}  // namespace arkiosk
