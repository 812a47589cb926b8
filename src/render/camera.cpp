#include <furrow/render/camera.h>

#include <furrow/core/error.h>

#include <cmath>
#include <numbers>
#include <string>

namespace furrow {

Eigen::Matrix3d Camera::intrinsics() const {
  Eigen::Matrix3d k;
  k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

Eigen::Matrix4d Camera::world_to_camera() const {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = rotation;
  m.topRightCorner<3, 1>() = translation;
  return m;
}

Eigen::Vector3d Camera::center() const { return -rotation.transpose() * translation; }

Eigen::Vector3d Camera::project(const Eigen::Vector3d& world) const {
  const Eigen::Vector3d p = to_camera(world);
  return {fx * p.x() / p.z() + cx, fy * p.y() / p.z() + cy, p.z()};
}

Eigen::Vector3d Camera::ray_direction(double u, double v) const {
  const Eigen::Vector3d d_cam((u - cx) / fx, (v - cy) / fy, 1.0);
  return (rotation.transpose() * d_cam).normalized();
}

void validate(const Camera& camera) {
  require(camera.width > 0 && camera.height > 0 && camera.width <= 16384 && camera.height <= 16384,
          "camera: size must be 1..16384 pixels on each side, got " + std::to_string(camera.width) + " x " +
              std::to_string(camera.height));
  require(std::isfinite(camera.fx) && std::isfinite(camera.fy) && camera.fx > 0 && camera.fy > 0,
          "camera: focal lengths fx, fy must be finite and positive");
  require(std::isfinite(camera.cx) && std::isfinite(camera.cy), "camera: principal point must be finite");
  require(camera.rotation.allFinite() && camera.translation.allFinite(),
          "camera: world-to-camera must be finite");
  const double orth = (camera.rotation * camera.rotation.transpose() - Eigen::Matrix3d::Identity()).norm();
  require(orth < 1e-6 && camera.rotation.determinant() > 0,
          "camera: R must be a rotation (orthonormal, det +1)");
}

Camera look_at_camera(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up,
                      Index width, Index height, double fov_x_deg) {
  require(eye.allFinite() && target.allFinite() && up.allFinite(), "camera: eye, target and up must be finite");
  require(std::isfinite(fov_x_deg) && fov_x_deg > 0.1 && fov_x_deg < 179,
          "camera: field of view must be in (0.1, 179) degrees, got " + std::to_string(fov_x_deg));
  const Eigen::Vector3d forward = target - eye;
  require(forward.norm() > 0, "camera: eye and target are the same point");
  const Eigen::Vector3d z = forward.normalized();
  const Eigen::Vector3d x_raw = z.cross(up);  // x = y x z with image y (down) = -up
  require(x_raw.norm() > 1e-9 * up.norm() && up.norm() > 0, "camera: up is parallel to the viewing direction");
  const Eigen::Vector3d x = x_raw.normalized();
  const Eigen::Vector3d y = z.cross(x);
  Camera c;
  c.width = width;
  c.height = height;
  c.rotation.row(0) = x;
  c.rotation.row(1) = y;
  c.rotation.row(2) = z;
  c.translation = -c.rotation * eye;
  c.fx = c.fy = 0.5 * width / std::tan(0.5 * fov_x_deg * std::numbers::pi / 180.0);
  c.cx = 0.5 * width;
  c.cy = 0.5 * height;
  validate(c);
  return c;
}

}  // namespace furrow
