#include "geometry/transform.hpp"

#include <numbers>

namespace finesse {

Eigen::Matrix3d rotation_xyz_degrees(const Vec3& degrees)
{
    const double to_radians = std::numbers::pi / 180.0;
    return (Eigen::AngleAxisd(degrees.z() * to_radians, Vec3::UnitZ()) *
            Eigen::AngleAxisd(degrees.y() * to_radians, Vec3::UnitY()) *
            Eigen::AngleAxisd(degrees.x() * to_radians, Vec3::UnitX()))
        .toRotationMatrix();
}

Vec3 Transform::apply(const Vec3& p) const
{
    return rotation_xyz_degrees(rotation) * scale.cwiseProduct(p) + translation;
}

bool Transform::is_identity() const
{
    return scale == Vec3::Ones() && rotation == Vec3::Zero() && translation == Vec3::Zero();
}

} // namespace finesse
