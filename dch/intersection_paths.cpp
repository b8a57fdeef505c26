#include "dch/intersection_paths.hpp"

#include "geometry/disjoint_sets.hpp"
#include "geometry/error.hpp"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>

namespace finesse {

std::string_view to_string(IntersectionType type)
{
    switch (type) {
    case IntersectionType::CLOSED: return "CLOSED";
    case IntersectionType::CROSS: return "CROSS";
    case IntersectionType::EIGHT: return "EIGHT";
    case IntersectionType::LL: return "LL";
    case IntersectionType::BIBI: return "BIBI";
    case IntersectionType::BBII: return "BBII";
    case IntersectionType::BLI: return "BLI";
    }
    return "?";
}

BoxTree triangle_tree(const Mesh& mesh)
{
    std::vector<Aabb> boxes(mesh.triangles.size());
    tbb::parallel_for(std::size_t{0}, boxes.size(), [&](std::size_t t) {
        const auto& tri = mesh.triangles[t];
        const std::array<Vec3, 3> corners{mesh.x[tri[0]], mesh.x[tri[1]], mesh.x[tri[2]]};
        boxes[t] = bounding_box(corners);
    });
    return BoxTree(std::move(boxes));
}

PairIntersections intersect_overlapping_triangles(const Mesh& mesh, const Topology& topology, const BoxTree& tree,
                                                  int64_t& candidates)
{
    const auto neighbours = [&](const IndexPair& p) {
        const auto& a = topology.triangle_edges[p.first];
        const auto& b = topology.triangle_edges[p.second];
        for (const int32_t e : a)
            if (e == b[0] || e == b[1] || e == b[2])
                return true;
        return false;
    };
    struct Found {
        int64_t tested = 0;
        std::vector<std::pair<IndexPair, std::array<SegmentEnd, 2>>> pairs;
    };
    tbb::enumerable_thread_specific<Found> per_thread;
    visit_overlapping_pairs(tree, [&](std::span<const IndexPair> batch) {
        Found& local = per_thread.local();
        for (const IndexPair& p : batch) {
            if (neighbours(p))
                continue;
            ++local.tested;
            if (const auto ends = triangle_intersection_segment(mesh.x, mesh.triangles[p.first], mesh.triangles[p.second]))
                local.pairs.emplace_back(p, *ends);
        }
    });
    candidates = 0;
    std::vector<std::pair<IndexPair, std::array<SegmentEnd, 2>>> all;
    for (const Found& local : per_thread) {
        candidates += local.tested;
        all.insert(all.end(), local.pairs.begin(), local.pairs.end());
    }
    std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    all.erase(std::unique(all.begin(), all.end(), [](const auto& a, const auto& b) { return a.first == b.first; }),
              all.end());
    PairIntersections found;
    found.pairs.reserve(all.size());
    found.ends.reserve(all.size());
    for (const auto& [pair, ends] : all) {
        found.pairs.push_back(pair);
        found.ends.push_back(ends);
    }
    return found;
}

PairIntersections intersect_triangle_pairs(const Mesh& mesh, std::span<const IndexPair> candidates)
{
    std::vector<std::optional<std::array<SegmentEnd, 2>>> results(candidates.size());
    tbb::parallel_for(std::size_t{0}, candidates.size(), [&](std::size_t k) {
        const auto [i, j] = candidates[k];
        results[k] = triangle_intersection_segment(mesh.x, mesh.triangles[i], mesh.triangles[j]);
    });
    PairIntersections found;
    for (std::size_t k = 0; k < candidates.size(); ++k)
        if (results[k]) {
            found.pairs.push_back(candidates[k]);
            found.ends.push_back(*results[k]);
        }
    return found;
}

namespace {

/// The graph the paths run through: nodes are the points (0 .. P-1) and
/// then one node per loop-vertex end; each intersecting pair is an arc
/// between its two end nodes.
struct PathGraph {
    std::vector<std::array<int32_t, 2>> pair_nodes;  ///< per pair, its two end nodes
    std::vector<int32_t> loop_vertex;                ///< per loop node (node - P), the vertex
    Adjacency node_pairs;                            ///< per node, its pairs, increasing
    int32_t point_count = 0;
};

bool is_end(const PathGraph& graph, int32_t node) { return graph.node_pairs[node].size() == 1; }

int32_t other_node(const PathGraph& graph, int32_t pair, int32_t node)
{
    const auto& ends = graph.pair_nodes[pair];
    return ends[0] == node ? ends[1] : ends[0];
}

int32_t other_triangle(const IndexPair& pair, int32_t triangle) { return pair.first == triangle ? pair.second : pair.first; }

/// The side of the plane of triangle `plane` that a segment end lies on,
/// exactly (ZERO when on it).
Sign end_side(const Mesh& mesh, const IndexPair& pair, const SegmentEnd& end, int32_t plane)
{
    const auto& s = mesh.triangles[plane];
    if (end.kind == SegmentEnd::Kind::LOOP_VERTEX) {
        if (end.a == s[0] || end.a == s[1] || end.a == s[2])
            return Sign::ZERO;
        return orient3d(mesh.x[s[0]], mesh.x[s[1]], mesh.x[s[2]], mesh.x[end.a]);
    }
    const int32_t crossed = end.crossed == 0 ? pair.first : pair.second;
    return crossing_side_of_plane(mesh.x, end.a, end.b, mesh.triangles[crossed], s);
}

bool strictly_opposite(Sign a, Sign b) { return static_cast<int>(a) * static_cast<int>(b) < 0; }

/// Do the side-A and side-B preimages of a closed path cross? They cross
/// inside a triangle T where a segment T n T1 of one side crosses a segment
/// T n T2 of the other: both lie in T's plane, and each crosses the plane of
/// the other's partner, at the triple point T n T1 n T2. Triple points
/// exactly on an edge or vertex count as not crossing (docs).
bool preimages_cross(const Mesh& mesh, const PairIntersections& found, const IntersectionPath& path)
{
    // Per triangle, the path's segments in it, split by the triangle's side.
    std::map<int32_t, std::array<std::vector<int32_t>, 2>> by_triangle;
    for (std::size_t s = 0; s < path.segments.size(); ++s) {
        const IndexPair& pair = found.pairs[path.segments[s]];
        by_triangle[pair.first][pair.first == path.side_a[s] ? 0 : 1].push_back(path.segments[s]);
        by_triangle[pair.second][pair.second == path.side_a[s] ? 0 : 1].push_back(path.segments[s]);
    }
    for (const auto& [triangle, sides] : by_triangle)
        for (const int32_t s1 : sides[0])
            for (const int32_t s2 : sides[1]) {
                const IndexPair &p1 = found.pairs[s1], &p2 = found.pairs[s2];
                const int32_t o1 = other_triangle(p1, triangle), o2 = other_triangle(p2, triangle);
                if (o1 == o2)
                    continue;
                if (strictly_opposite(end_side(mesh, p1, found.ends[s1][0], o2), end_side(mesh, p1, found.ends[s1][1], o2)) &&
                    strictly_opposite(end_side(mesh, p2, found.ends[s2][0], o1), end_side(mesh, p2, found.ends[s2][1], o1)))
                    return true;
            }
    return false;
}

} // namespace

IntersectionPaths trace_intersection_paths(const Mesh& mesh, const Topology& topology, PairIntersections found)
{
    if (!topology.non_manifold_edges.empty()) {
        const EdgeKey& e = topology.edges[topology.non_manifold_edges.front()];
        throw Error("intersection analysis: edge (" + std::to_string(e[0]) + ", " + std::to_string(e[1]) +
                    ") has more than two triangles; the analysis needs a manifold mesh");
    }
    IntersectionPaths result;
    const std::size_t pair_count = found.pairs.size();

    // ---- points: every distinct (edge, crossed triangle)
    const auto point_of = [&](std::size_t k, const SegmentEnd& end) {
        const int32_t edge = topology.find_edge(end.a, end.b);
        if (edge < 0)
            throw std::logic_error("intersection analysis: a crossing edge is not an edge of the mesh");
        return IntersectionPoint{edge, end.crossed == 0 ? found.pairs[k].first : found.pairs[k].second};
    };
    for (std::size_t k = 0; k < pair_count; ++k)
        for (const SegmentEnd& end : found.ends[k])
            if (end.kind == SegmentEnd::Kind::EDGE_CROSSING)
                result.points.push_back(point_of(k, end));
    std::sort(result.points.begin(), result.points.end());
    result.points.erase(std::unique(result.points.begin(), result.points.end()), result.points.end());

    PathGraph graph;
    graph.point_count = static_cast<int32_t>(result.points.size());
    graph.pair_nodes.resize(pair_count);
    for (std::size_t k = 0; k < pair_count; ++k)
        for (int i = 0; i < 2; ++i) {
            const SegmentEnd& end = found.ends[k][i];
            if (end.kind == SegmentEnd::Kind::EDGE_CROSSING) {
                const IntersectionPoint p = point_of(k, end);
                graph.pair_nodes[k][i] = static_cast<int32_t>(
                    std::lower_bound(result.points.begin(), result.points.end(), p) - result.points.begin());
            } else {
                graph.pair_nodes[k][i] = graph.point_count + static_cast<int32_t>(graph.loop_vertex.size());
                graph.loop_vertex.push_back(end.a);
            }
        }
    const int32_t node_count = graph.point_count + static_cast<int32_t>(graph.loop_vertex.size());
    {
        std::vector<int32_t> degree(node_count, 0);
        for (const auto& nodes : graph.pair_nodes)
            ++degree[nodes[0]], ++degree[nodes[1]];
        graph.node_pairs.offsets.assign(node_count + 1, 0);
        for (int32_t n = 0; n < node_count; ++n)
            graph.node_pairs.offsets[n + 1] = graph.node_pairs.offsets[n] + degree[n];
        graph.node_pairs.ids.resize(graph.node_pairs.offsets.back());
        std::vector<int32_t> fill(graph.node_pairs.offsets.begin(), graph.node_pairs.offsets.end() - 1);
        for (std::size_t k = 0; k < pair_count; ++k)
            for (const int32_t n : graph.pair_nodes[k])
                graph.node_pairs.ids[fill[n]++] = static_cast<int32_t>(k);
    }
    // A point (e, t) is on one pair per triangle of e: two, or one on a
    // boundary edge. Anything else means a pair test was missed.
    for (int32_t n = 0; n < graph.point_count; ++n) {
        const auto degree = graph.node_pairs[n].size();
        if (degree != topology.edge_triangles[result.points[n].edge].size())
            throw std::logic_error("intersection analysis: point on edge " + std::to_string(result.points[n].edge) +
                                   " x triangle " + std::to_string(result.points[n].triangle) + " has " +
                                   std::to_string(degree) + " segments; a candidate pair is missing");
    }

    // ---- tracing
    std::vector<uint8_t> pair_used(pair_count, 0);
    const auto trace = [&](int32_t start) {
        IntersectionPath path;
        path.nodes.push_back({start < graph.point_count ? PathNode::Kind::CROSSING : PathNode::Kind::LOOP_VERTEX,
                              start < graph.point_count ? start : graph.loop_vertex[start - graph.point_count]});
        int32_t node = start;
        int32_t pair = graph.node_pairs[start][0];
        // Side A of the first segment: the edge's side at a point, the
        // smaller triangle at a loop vertex.
        int32_t side = start < graph.point_count ? other_triangle(found.pairs[pair], result.points[start].triangle)
                                                 : found.pairs[pair].first;
        for (;;) {
            pair_used[pair] = 1;
            path.segments.push_back(pair);
            path.side_a.push_back(side);
            const int32_t next = other_node(graph, pair, node);
            if (next == start) {
                path.closed = true;
                break;
            }
            path.nodes.push_back({next < graph.point_count ? PathNode::Kind::CROSSING : PathNode::Kind::LOOP_VERTEX,
                                  next < graph.point_count ? next : graph.loop_vertex[next - graph.point_count]});
            if (is_end(graph, next))
                break;
            const auto incident = graph.node_pairs[next];
            const int32_t next_pair = incident[0] == pair ? incident[1] : incident[0];
            // Crossing the point (e, t): t keeps its side, e's side moves
            // across e to the other triangle of e.
            const int32_t t = result.points[next].triangle;
            side = side == t ? t : other_triangle(found.pairs[next_pair], t);
            pair = next_pair;
            node = next;
        }
        return path;
    };
    for (int32_t n = 0; n < node_count; ++n) // open paths, from their first end
        if (is_end(graph, n) && !pair_used[graph.node_pairs[n][0]])
            result.paths.push_back(trace(n));
    for (int32_t n = 0; n < graph.point_count; ++n) // closed paths, from their smallest point
        if (!pair_used[graph.node_pairs[n][0]])
            result.paths.push_back(trace(n));

    // ---- types of single paths
    const auto is_boundary_point = [&](const PathNode& node) { return node.kind == PathNode::Kind::CROSSING; };
    for (IntersectionPath& path : result.paths) {
        if (path.closed) {
            const bool swapped = path.side_a.back() == result.points[path.nodes.front().id].triangle;
            path.type = swapped ? IntersectionType::EIGHT
                                : (preimages_cross(mesh, found, path) ? IntersectionType::CROSS : IntersectionType::CLOSED);
            continue;
        }
        const PathNode &first = path.nodes.front(), &last = path.nodes.back();
        if (is_boundary_point(first) && is_boundary_point(last)) {
            // The first boundary edge is on side A; is the last one too?
            const bool last_edge_on_a = path.side_a.back() != result.points[last.id].triangle;
            path.type = last_edge_on_a ? IntersectionType::BBII : IntersectionType::BIBI;
        } else if (!is_boundary_point(first) && !is_boundary_point(last)) {
            path.type = first.id == last.id ? IntersectionType::EIGHT : IntersectionType::LL;
        } else {
            path.type = IntersectionType::BLI;
        }
    }

    // ---- intersections: paths joined at loop vertices
    DisjointSets groups(result.paths.size());
    std::map<int32_t, int32_t> path_at_vertex;
    for (std::size_t p = 0; p < result.paths.size(); ++p)
        for (const PathNode& node : result.paths[p].nodes)
            if (node.kind == PathNode::Kind::LOOP_VERTEX) {
                const auto [it, inserted] = path_at_vertex.emplace(node.id, static_cast<int32_t>(p));
                if (!inserted)
                    groups.unite(it->second, static_cast<int32_t>(p));
            }
    std::map<int32_t, int32_t> intersection_of_root;
    for (std::size_t p = 0; p < result.paths.size(); ++p) {
        const int32_t root = groups.find(static_cast<int32_t>(p));
        const auto [it, inserted] = intersection_of_root.emplace(root, static_cast<int32_t>(result.intersections.size()));
        if (inserted)
            result.intersections.emplace_back();
        Intersection& intersection = result.intersections[it->second];
        intersection.paths.push_back(static_cast<int32_t>(p));
        for (const PathNode& node : result.paths[p].nodes)
            if (node.kind == PathNode::Kind::LOOP_VERTEX)
                intersection.loop_vertices.push_back(node.id);
        result.paths[p].intersection = it->second;
    }
    for (Intersection& intersection : result.intersections) {
        std::sort(intersection.loop_vertices.begin(), intersection.loop_vertices.end());
        intersection.loop_vertices.erase(std::unique(intersection.loop_vertices.begin(), intersection.loop_vertices.end()),
                                         intersection.loop_vertices.end());
        // Two or more paths through one loop vertex: their preimages cross
        // there (an X in uv).
        intersection.type = intersection.paths.size() > 1 ? IntersectionType::CROSS : result.paths[intersection.paths[0]].type;
        for (const int32_t p : intersection.paths)
            result.paths[p].type = intersection.type;
    }

    result.pairs = std::move(found.pairs);
    return result;
}

} // namespace finesse
