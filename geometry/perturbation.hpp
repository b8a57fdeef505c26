#pragma once
// Symbolic perturbation of mesh vertices, and the intersection primitives of
// untangling built on it: does an edge cross a triangle, and where does the
// intersection segment of two triangles begin and end.
//
// Intersection analysis must decide "does edge e cross triangle t" once, so
// that every triangle pair using that crossing agrees and the intersection
// paths never break. Exact predicates make each decision reproducible; the
// perturbation makes the configuration generic, so that touching contacts
// (an edge through a vertex, a vertex on a triangle, coplanar overlap) are
// resolved the same way by every test that sees them.
//
// The rule is Simulation of Simplicity (Edelsbrunner and Muecke, "Simulation
// of Simplicity", ACM TOG 9(1), 1990, sections 4-5): coordinate j of vertex i
// moves by eps^(2^(3 i + j)) for an infinitesimal eps > 0, so a lower vertex
// id (and, within a vertex, x before y before z) is perturbed by more. An
// orientation that is exactly zero is decided by the sign of the first
// non-vanishing coefficient of the perturbed determinant, which is a lower
// order orientation, a coordinate difference or a constant. The perturbed
// determinant is never zero for four distinct vertices, and because it is
// the sign of a genuine (if infinitesimal) configuration, all decisions
// derived from it are mutually consistent. Every coefficient keeps the
// column of ones, so the rule is translation invariant.
//
// Consequences for triangle pairs (documented in docs/intersection-types.md):
// two triangles sharing an edge never intersect, and two triangles sharing a
// vertex intersect along a segment from that vertex, or not at all.
#include "geometry/predicates.hpp"
#include "geometry/types.hpp"

#include <array>
#include <cstdint>
#include <optional>
#include <span>

namespace finesse {

/// orient3d(x[a], x[b], x[c], x[d]) under the perturbation: the same sign
/// where that is nonzero, and never ZERO when a, b, c, d are distinct. An
/// odd permutation of the arguments flips the sign. Ids index `x`; two equal
/// ids give ZERO (the determinant of a repeated point is zero however the
/// point is perturbed).
Sign orient3d_perturbed(std::span<const Vec3> x, int32_t a, int32_t b, int32_t c, int32_t d);

/// Does the edge (p, q) cross the triangle t in the perturbed configuration?
/// An edge sharing a vertex with t never crosses it (it touches t there and
/// leaves to one side). Symmetric in p, q and in the order of t's corners.
bool edge_crosses_triangle(std::span<const Vec3> x, int32_t p, int32_t q, const std::array<int32_t, 3>& t);

/// One end of the intersection segment of two triangles: an elementary
/// intersection point (an edge of one triangle crossing the other), or the
/// vertex the two triangles share (a loop vertex).
struct SegmentEnd {
    enum class Kind : uint8_t { EDGE_CROSSING, LOOP_VERTEX };
    Kind kind = Kind::EDGE_CROSSING;
    /// EDGE_CROSSING: the crossing edge's vertex ids, a < b.
    /// LOOP_VERTEX: a is the shared vertex, b = -1.
    int32_t a = -1, b = -1;
    /// EDGE_CROSSING: which of the two triangles (0 or 1) the edge crosses;
    /// the edge belongs to the other one.
    uint8_t crossed = 0;

    auto operator<=>(const SegmentEnd&) const = default;
};

/// The intersection of two mesh triangles, given by vertex ids into `x`, in
/// the perturbed configuration: nothing, or a segment with two ends, sorted.
///  - no shared vertex: the ends are the two edges (of either triangle)
///    that cross the other triangle;
///  - one shared vertex s: the segment runs from s (a LOOP_VERTEX end) to
///    the one edge opposite s, in either triangle, that crosses the other;
///  - a shared edge, or the same triangle: never an intersection.
std::optional<std::array<SegmentEnd, 2>> triangle_intersection_segment(std::span<const Vec3> x,
                                                                        const std::array<int32_t, 3>& t0,
                                                                        const std::array<int32_t, 3>& t1);

/// triangle_intersection_segment without its shortcut for coplanar
/// triangles that are apart (coplanar_triangles_apart): every decision by
/// perturbed orientations. The same answer for every input; kept callable so
/// that tests can hold the shortcut to it.
std::optional<std::array<SegmentEnd, 2>> perturbed_intersection_segment(std::span<const Vec3> x,
                                                                         const std::array<int32_t, 3>& t0,
                                                                         const std::array<int32_t, 3>& t1);

/// Which side of the plane of triangle s the point where the line through
/// p and q meets the plane of triangle t lies on, exactly, in the
/// unperturbed input: the sign of orient3d(s, X) with X = p + lambda (q - p)
/// on t's plane (callers pass edges that cross t, so X lies on the edge).
/// ZERO when X lies on s's plane or when the line does not meet t's plane at
/// a single point (for example, lies in it). Used to find triple points.
Sign crossing_side_of_plane(std::span<const Vec3> x, int32_t p, int32_t q, const std::array<int32_t, 3>& t,
                            const std::array<int32_t, 3>& s);

} // namespace finesse
