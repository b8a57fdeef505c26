#pragma once
// Basic value types shared by every layer.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>

namespace finesse {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;

/// Vertex (or uv vertex) ids of one triangle, counter-clockwise in uv.
using Tri = std::array<int32_t, 3>;

/// An undirected edge as its two vertex ids, smaller first.
using EdgeKey = std::array<int32_t, 2>;

inline EdgeKey edge_key(int32_t a, int32_t b) { return a < b ? EdgeKey{a, b} : EdgeKey{b, a}; }

/// a.x b.y - a.y b.x: twice the signed area of the triangle (0, a, b) (not
/// exact; geometry/predicates.hpp has the exact sign).
inline double cross2d(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

} // namespace finesse
