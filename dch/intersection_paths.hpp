#pragma once
// Intersection analysis, first half (thesis Algorithm 1 line 1, chapter 3;
// Wicke, Lanker and Gross, "Untangling Cloth With Boundaries", VMV 2006):
// which triangle pairs intersect, the elementary intersection points (an
// edge crossing a triangle), the intersection paths traced through them,
// and each path's type.
//
// Every geometric decision is geometry/perturbation.hpp's: exact, with
// touching contacts resolved by a symbolic perturbation, so "does edge e
// cross triangle t" has one answer for every pair that uses it and every
// path is unbroken. The types are defined in docs/intersection-types.md.
#include "geometry/broad_phase.hpp"
#include "geometry/mesh.hpp"
#include "geometry/perturbation.hpp"
#include "geometry/topology.hpp"

#include <array>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

namespace finesse {

/// Wicke et al.'s seven types, as settled in docs/intersection-types.md.
enum class IntersectionType : uint8_t { CLOSED, CROSS, EIGHT, LL, BIBI, BBII, BLI };

/// "CLOSED", "CROSS", "EIGHT", "LL", "BIBI", "BBII" or "BLI".
std::string_view to_string(IntersectionType type);

/// The intersecting pairs among candidate triangle pairs, with the two ends
/// of each pair's intersection segment.
struct PairIntersections {
    std::vector<IndexPair> pairs;                  ///< (i, j), i < j, sorted
    std::vector<std::array<SegmentEnd, 2>> ends;   ///< per pair; `crossed` 0 is pairs[k].first
};

/// The broad phase's tree: one closed bounding box per triangle, in
/// triangle order (geometry/broad_phase.hpp).
BoxTree triangle_tree(const Mesh& mesh);

/// The intersecting pairs among the candidate pairs: triangles whose boxes
/// in `tree` (triangle_tree(mesh)) overlap, less those that share an edge
/// (they never intersect under the perturbation). Each candidate is tested
/// with triangle_intersection_segment as the tree's collision reports it,
/// on whichever thread reports it, so the candidates are never stored or
/// sorted; only the intersecting pairs are, and the result does not depend
/// on the threads. `candidates` receives the number of pairs tested (a self
/// query reports each overlapping pair once: tests/geometry/broad_phase.cpp).
PairIntersections intersect_overlapping_triangles(const Mesh& mesh, const Topology& topology, const BoxTree& tree,
                                                  int64_t& candidates);

/// Every candidate pair tested with triangle_intersection_segment, in
/// parallel; the result is in candidate order, so it does not depend on the
/// threads. `candidates` must be sorted with i < j.
PairIntersections intersect_triangle_pairs(const Mesh& mesh, std::span<const IndexPair> candidates);

/// An elementary intersection point: mesh edge `edge` (a Topology edge id)
/// crossing triangle `triangle`.
struct IntersectionPoint {
    int32_t edge = -1, triangle = -1;
    auto operator<=>(const IntersectionPoint&) const = default;
};

/// A node of a path: an elementary point, or a loop vertex (a vertex two
/// intersecting triangles share, where their segment begins).
struct PathNode {
    enum class Kind : uint8_t { CROSSING, LOOP_VERTEX };
    Kind kind = Kind::CROSSING;
    int32_t id = -1; ///< CROSSING: index into IntersectionPaths::points; LOOP_VERTEX: the vertex
};

struct IntersectionPath {
    /// Nodes in path order. An open path runs from one end to the other, an
    /// end being a crossing of a boundary edge (B) or a loop vertex (L); a
    /// closed path starts at its smallest point and does not repeat it.
    std::vector<PathNode> nodes;
    /// Segment k joins node k and node k + 1 (a closed path's last segment
    /// joins its last node to its first): the index of its pair in
    /// IntersectionPaths::pairs, and its side-A triangle (one of the pair).
    std::vector<int32_t> segments;
    std::vector<int32_t> side_a;
    bool closed = false;
    IntersectionType type = IntersectionType::CLOSED;
    int32_t intersection = -1; ///< index into IntersectionPaths::intersections
};

/// Paths that meet at a loop vertex form one intersection (in the uv
/// preimage they are one connected curve network); every other path is an
/// intersection of its own. The type belongs to the intersection, and each
/// of its paths carries it.
struct Intersection {
    IntersectionType type = IntersectionType::CLOSED;
    std::vector<int32_t> paths;         ///< increasing
    std::vector<int32_t> loop_vertices; ///< increasing, unique
};

struct IntersectionPaths {
    std::vector<IndexPair> pairs;              ///< intersecting triangle pairs, i < j, sorted
    std::vector<IntersectionPoint> points;     ///< sorted by (edge, triangle)
    std::vector<IntersectionPath> paths;       ///< open paths first, each group by its first end
    std::vector<Intersection> intersections;   ///< in order of their first path
};

/// Traces the paths through `found` (from intersect_triangle_pairs on the
/// same mesh) and types them. Requires a manifold mesh (no edge with more
/// than two triangles; throws finesse::Error naming the first such edge).
IntersectionPaths trace_intersection_paths(const Mesh& mesh, const Topology& topology, PairIntersections found);

} // namespace finesse
