#pragma once
// A placement of a mesh in the world: scale, then rotation, then translation
// (a scene's "transform", docs/scene-format.md).

#include "geometry/types.hpp"

namespace finesse {

/// The rotation about x, then about y, then about z (angles in degrees,
/// right-handed, about the origin): R = Rz * Ry * Rx. The convention of a
/// scene's obstacle keyframes and of its transforms.
Eigen::Matrix3d rotation_xyz_degrees(const Vec3& degrees);

/// p -> R (S p) + t: per-axis scale S (each factor > 0; the caller checks),
/// rotation R = rotation_xyz_degrees(rotation), translation t (metres).
/// The default is the identity.
struct Transform {
    Vec3 scale = Vec3::Ones();        ///< factors along x, y, z of the mesh's own axes
    Vec3 rotation = Vec3::Zero();     ///< degrees about x, then y, then z
    Vec3 translation = Vec3::Zero();  ///< metres

    /// The transformed point.
    Vec3 apply(const Vec3& p) const;
    /// Exactly the identity (every field its default), so apply() would
    /// change nothing.
    bool is_identity() const;
};

} // namespace finesse
