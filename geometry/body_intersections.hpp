#pragma once
// How a cloth starts against a body: the cloth vertices inside the closed
// body and the cloth-body triangle pairs that intersect; and the
// intersecting triangle pairs of a cloth with itself or with another cloth
// (what `finesse check` reports about a scene's initial state).

#include "geometry/broad_phase.hpp"
#include "geometry/types.hpp"

#include <span>
#include <vector>

namespace finesse {

/// A triangle mesh's world part: positions (metres) and triangles.
struct TriangleSoup {
    std::span<const Vec3> x;
    std::span<const Tri> triangles;
};

/// Every pair (i, j), triangle i of `a` and triangle j of `b`, whose closed
/// triangles share a point (triangles_meet: exact, touching counts), sorted.
/// The two meshes share no vertices. Candidates come from the broad phase on
/// the triangles' boxes.
std::vector<IndexPair> intersecting_triangle_pairs(const TriangleSoup& a, const TriangleSoup& b);

/// Every pair (i, j), i < j, of triangles of one mesh that intersect by the
/// mesh-level rule (mesh_triangles_intersect: triangles that share a vertex
/// or an edge count only where they meet beyond it), sorted.
std::vector<IndexPair> self_intersecting_triangle_pairs(const TriangleSoup& mesh);

/// A cloth against a body at one instant.
struct ClothBodyIntersections {
    /// The body is closed (is_closed_surface), so the inside test ran. For a
    /// body that is not closed "inside" is undefined: `inside_vertices` is
    /// then empty and only the triangle pairs are reported.
    bool body_closed = false;
    /// Cloth vertices inside the body or on its surface (point_sides), sorted.
    std::vector<int32_t> inside_vertices;
    /// (cloth triangle, body triangle) pairs that intersect, sorted.
    std::vector<IndexPair> intersecting_pairs;
};

/// The cloth's vertices inside `body` and its triangles meeting the body's.
/// A cloth wholly inside a closed body has inside vertices and no pairs.
ClothBodyIntersections cloth_body_intersections(const TriangleSoup& cloth, const TriangleSoup& body);

} // namespace finesse
