#pragma once
// Exact intersection tests of closed segments and closed triangles, and the
// mesh-level rule that decides whether two triangles of a mesh intersect
// (the intersection analysis of untangling). Every decision comes from
// orient3d / orient2d signs and coordinate comparisons (geometry/
// predicates.hpp), so the answers are exact for all finite doubles.
//
// Degenerate input is allowed everywhere: a triangle whose vertices are
// collinear or coincide is the segment or point they span, a segment whose
// ends coincide is a point.

#include "geometry/types.hpp"

#include <array>
#include <cstdint>
#include <span>

namespace finesse {

/// Does the closed segment [p, q] meet the closed triangle (a, b, c)?
/// Segment crossing the plane: the crossing point is tested against the
/// three edges by orient3d(p, q, edge). Segment in the plane: an exact 2D
/// test in the axis projection that is one-to-one on the plane. Degenerate
/// triangle: the segment against each of its three edges.
bool segment_meets_triangle(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c);

/// Do the closed segments [p, q] and [r, s] share a point? Exact, including
/// collinear overlap and zero-length segments.
bool segments_meet(const Vec3& p, const Vec3& q, const Vec3& r, const Vec3& s);

/// Do the closed triangles (a0, a1, a2) and (b0, b1, b2) share a point?
/// Exact, including coplanar overlap, touching at a point or along an edge,
/// and degenerate triangles. Two closed triangles meet iff an edge of one
/// meets the other (an extreme point of their intersection lies on an edge
/// of one of them), which is how this is decided after a plane-side
/// rejection.
bool triangles_meet(const Vec3& a0, const Vec3& a1, const Vec3& a2, const Vec3& b0, const Vec3& b1, const Vec3& b2);

/// The mesh-level rule: do two mesh triangles, given with their vertex ids
/// and positions, intersect? Ids shared by the two triangles are taken to be
/// the same point (each triangle's own copy of the position is used; callers
/// pass the same positions). Let S be the shared part: the shared vertex or
/// the shared edge.
///  - no shared id: iff the closed triangles meet (triangles_meet);
///  - one shared vertex s: iff they meet at a point other than s;
///  - one shared edge E: iff they meet at a point outside E (coplanar and
///    folded onto the same side of E, or degenerate and overlapping beyond
///    its ends);
///  - the same three ids: false (the same triangle).
/// Decided exactly: if the intersection is larger than S it has an extreme
/// point y outside S, and y lies on an edge of one triangle, inside the
/// other. So the rule tests each edge e of either triangle against the other
/// triangle, away from S: an edge not touching S by segment_meets_triangle;
/// an edge leaving S at a shared vertex s by asking whether its direction
/// from s lies in the other triangle's corner (the cone spanned by its two
/// edges at s), which is an orient3d coplanarity test plus orient2d and
/// coordinate-sign tests in the three axis projections.
bool mesh_triangles_intersect(const std::array<int32_t, 3>& ia, const std::array<Vec3, 3>& a,
                              const std::array<int32_t, 3>& ib, const std::array<Vec3, 3>& b);

/// A certificate that two triangles of one plane stay apart under every
/// small enough perturbation of their points (in 3D), decided in 2D:
///  - no shared id: an edge line of a triangle of nonzero area has the
///    other triangle strictly on its far side (the closed triangles are
///    disjoint, so at a positive distance);
///  - one shared vertex s: both triangles have nonzero area and neither
///    has an edge direction at s inside the other's corner at s. Two convex
///    2D corners of less than 180 degrees that overlap beyond the apex have
///    a boundary ray of one inside the other, so the corners, and the
///    triangles they contain, meet only at s; the corners' directions are
///    disjoint compact sets that move continuously with the points.
/// False means "not proven" (overlap, touching, a shared edge, degenerate
/// triangles), never "they intersect". Precondition: a's vertices lie
/// exactly on the plane of b, or b has no area (then false).
bool coplanar_triangles_apart(std::span<const Vec3> x, const std::array<int32_t, 3>& a,
                              const std::array<int32_t, 3>& b);

} // namespace finesse
