#pragma once
// Is a point inside a closed triangle surface? Ray parity with exact
// predicates: a ray that meets an edge or a vertex of the surface, or lies in
// a triangle's plane, is recognised exactly and replaced by another ray.

#include "geometry/types.hpp"

#include <span>
#include <vector>

namespace finesse {

/// Where a point lies with respect to a closed surface.
enum class PointSide { OUTSIDE, INSIDE, ON_SURFACE };

/// True when every edge of `triangles` belongs to an even number of them
/// (counted by vertex ids). Such a surface is the boundary of a region
/// (modulo 2), so the number of times a ray from a point crosses it has a
/// parity that does not depend on the ray: odd inside, even outside. A
/// watertight manifold mesh is closed; a mesh with a boundary edge is not.
/// Orientation is not needed. An empty list is closed (it bounds nothing).
bool is_closed_surface(std::span<const Tri> triangles);

/// Classifies each of `points` against the surface (`x`, `triangles`), which
/// must be closed (is_closed_surface; otherwise std::invalid_argument: the
/// inside of an open surface is undefined). A point on a closed triangle of
/// the surface is ON_SURFACE. Otherwise the crossings of a ray are counted:
/// first along +x for every point (candidates from the broad phase), then,
/// for a point whose ray met an edge, a vertex or a triangle's plane
/// exactly, along -x, +y, -y, +z, -z and then seeded pseudo-random
/// directions (the degenerate directions of a point off the surface are a
/// set of measure zero). Every decision is an orient3d sign, so the answer
/// is exact for finite input. Where the surface intersects itself (a body's
/// lips), parity counts the region covered an odd number of times.
/// Degenerate triangles are allowed (they are never crossed in their
/// interior; a ray through one is degenerate and retried).
std::vector<PointSide> point_sides(std::span<const Vec3> points, std::span<const Vec3> x,
                                   std::span<const Tri> triangles);

/// The same answer for one point, testing every triangle (the oracle for
/// tests; point_sides's slow path).
PointSide point_side_brute_force(const Vec3& point, std::span<const Vec3> x, std::span<const Tri> triangles);

} // namespace finesse
