#pragma once
// Checks shared by the intersection-analysis tests: the invariants every
// set of paths must satisfy, and an unbounded flood-fill coloring to hold
// the bounded one against.

#include "dch/intersection_analysis.hpp"
#include "geometry/disjoint_sets.hpp"
#include "geometry/generate.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <map>
#include <set>
#include <vector>

namespace finesse::test {

/// A mesh with its topology and analysis.
struct Analyzed {
    Mesh mesh;
    Topology topology;
    IntersectionAnalysis analysis;
};

inline Analyzed analyze(Mesh mesh)
{
    Analyzed a{std::move(mesh), {}, {}};
    a.topology = Topology::build(a.mesh);
    a.analysis = analyze_intersections(a.mesh, a.topology);
    return a;
}

/// A made-up analysis of `mesh`, for tests of what ESEF does with a
/// coloring: nothing intersects, no edge or triangle is red, the vertices
/// `red` are red (one piece) and `out_most` (a subset) are out-most.
inline IntersectionAnalysis colored(const Mesh& mesh, const Topology& topology, std::initializer_list<int32_t> red,
                                    std::vector<int32_t> out_most)
{
    IntersectionAnalysis a;
    a.coloring.red_vertices.assign(mesh.x.size(), 0);
    a.coloring.red_piece.assign(mesh.x.size(), -1);
    for (const int32_t v : red) {
        a.coloring.red_vertices[v] = 1;
        a.coloring.red_piece[v] = 0;
    }
    a.coloring.red_edges.assign(topology.edges.size(), 0);
    a.coloring.red_triangles.assign(mesh.triangles.size(), 0);
    a.coloring.out_most_red_vertices = std::move(out_most);
    return a;
}

/// generate_tangle of `kind` with n cells.
inline Mesh tangle(TangleKind kind, int32_t n)
{
    TangleOptions o;
    o.kind = kind;
    o.n = n;
    return generate_tangle(o);
}

/// Every path is unbroken and every point is used once: interior nodes are
/// crossings of interior edges, ends are boundary crossings (B) or loop
/// vertices (L); consecutive segments meet at their common node; each pair
/// is one segment of one path; side A is one of the segment's triangles and
/// changes exactly as the crossing rule says.
inline void check_paths(const Mesh& mesh, const Topology& topology, const IntersectionPaths& paths)
{
    const auto edge_triangles = [&](int32_t point) {
        return topology.edge_triangles[paths.points[point].edge].size();
    };
    std::vector<int> pair_uses(paths.pairs.size(), 0), point_uses(paths.points.size(), 0);
    for (std::size_t p = 0; p < paths.paths.size(); ++p) {
        CAPTURE(p);
        const IntersectionPath& path = paths.paths[p];
        REQUIRE(!path.nodes.empty());
        REQUIRE(path.segments.size() == path.side_a.size());
        CHECK(path.segments.size() == (path.closed ? path.nodes.size() : path.nodes.size() - 1));
        for (std::size_t k = 0; k < path.nodes.size(); ++k) {
            CAPTURE(k);
            const PathNode& node = path.nodes[k];
            const bool end = !path.closed && (k == 0 || k + 1 == path.nodes.size());
            if (node.kind == PathNode::Kind::CROSSING) {
                ++point_uses[node.id];
                CHECK(edge_triangles(node.id) == (end ? 1u : 2u));
                // The point's edge and triangle share no vertex (it crosses).
                const auto& e = topology.edges[paths.points[node.id].edge];
                const auto& t = mesh.triangles[paths.points[node.id].triangle];
                for (const int32_t v : t)
                    CHECK((v != e[0] && v != e[1]));
            } else {
                CHECK(end);
            }
        }
        for (std::size_t s = 0; s < path.segments.size(); ++s) {
            CAPTURE(s);
            ++pair_uses[path.segments[s]];
            const IndexPair& pair = paths.pairs[path.segments[s]];
            CHECK((path.side_a[s] == pair.first || path.side_a[s] == pair.second));
            // The node between segment s and s + 1 is a point (e, t) on both
            // pairs: t on both, and e's two triangles one on each.
            if (s + 1 < path.segments.size() || path.closed) {
                const std::size_t next = (s + 1) % path.segments.size();
                const PathNode& node = path.nodes[(s + 1) % path.nodes.size()];
                REQUIRE(node.kind == PathNode::Kind::CROSSING);
                const IntersectionPoint& point = paths.points[node.id];
                const IndexPair& after = paths.pairs[path.segments[next]];
                const auto holds = [](const IndexPair& q, int32_t t) { return q.first == t || q.second == t; };
                CHECK(holds(pair, point.triangle));
                CHECK(holds(after, point.triangle));
                // t keeps its side; the edge's side moves to e's other triangle.
                if (path.side_a[s] == point.triangle)
                    CHECK(path.side_a[next] == point.triangle);
                else
                    CHECK(path.side_a[next] != point.triangle);
            }
        }
    }
    for (std::size_t k = 0; k < pair_uses.size(); ++k) {
        CAPTURE(k);
        CHECK(pair_uses[k] == 1);
    }
    for (std::size_t k = 0; k < point_uses.size(); ++k) {
        CAPTURE(k);
        CHECK(point_uses[k] == 1);
    }
    // Intersections partition the paths, and agree with each path's field.
    std::vector<int> in_intersection(paths.paths.size(), 0);
    for (std::size_t i = 0; i < paths.intersections.size(); ++i)
        for (const int32_t p : paths.intersections[i].paths) {
            ++in_intersection[p];
            CHECK(paths.paths[p].intersection == static_cast<int32_t>(i));
            CHECK(paths.paths[p].type == paths.intersections[i].type);
        }
    for (const int n : in_intersection)
        CHECK(n == 1);
}

/// The coloring's red vertices by one plain, unbounded flood fill: cut every
/// edge a path crosses and take out every loop vertex (BLI paths excepted),
/// find every piece, and make the loop vertices and all but the largest
/// piece of each component red (ties to the smallest vertex id).
inline std::vector<uint8_t> unbounded_red_vertices(const Mesh& mesh, const Topology& topology,
                                                   const IntersectionPaths& paths)
{
    const std::size_t n = mesh.x.size();
    std::vector<uint8_t> red(n, 0);
    DisjointSets whole(n);
    for (const auto& e : topology.edges)
        whole.unite(e[0], e[1]);
    std::set<int32_t> cut_edges, removed;
    for (const Intersection& intersection : paths.intersections) {
        if (intersection.type == IntersectionType::BLI)
            continue;
        for (const int32_t p : intersection.paths)
            for (const PathNode& node : paths.paths[p].nodes)
                if (node.kind == PathNode::Kind::CROSSING)
                    cut_edges.insert(paths.points[node.id].edge);
        removed.insert(intersection.loop_vertices.begin(), intersection.loop_vertices.end());
    }
    DisjointSets pieces(n);
    for (int32_t e = 0; e < topology.edge_count(); ++e) {
        const auto& key = topology.edges[e];
        if (!cut_edges.count(e) && !removed.count(key[0]) && !removed.count(key[1]))
            pieces.unite(key[0], key[1]);
    }
    // Per component, piece sizes and smallest members.
    std::map<int32_t, std::map<int32_t, std::pair<int64_t, int32_t>>> by_component;
    for (int32_t v = 0; v < static_cast<int32_t>(n); ++v) {
        if (removed.count(v))
            continue;
        auto& piece = by_component[whole.find(v)][pieces.find(v)];
        if (piece.first == 0)
            piece.second = v;
        ++piece.first;
    }
    for (auto& [component, component_pieces] : by_component) {
        int32_t green = -1;
        for (const auto& [root, piece] : component_pieces)
            if (green < 0 || piece.first > component_pieces[green].first ||
                (piece.first == component_pieces[green].first && piece.second < component_pieces[green].second))
                green = root;
        for (int32_t v = 0; v < static_cast<int32_t>(n); ++v)
            if (!removed.count(v) && whole.find(v) == component && pieces.find(v) != green)
                red[v] = 1;
    }
    for (const int32_t v : removed)
        red[v] = 1;
    return red;
}

/// The coloring's other fields, recomputed from their definitions.
inline void check_coloring_definitions(const Mesh& mesh, const Topology& topology, const IntersectionPaths& paths,
                                       const Coloring& coloring)
{
    std::set<int32_t> crossing_edges, paired;
    for (const IntersectionPoint& p : paths.points)
        crossing_edges.insert(p.edge);
    for (const IndexPair& p : paths.pairs)
        paired.insert(p.first), paired.insert(p.second);
    const auto& red = coloring.red_vertices;
    for (int32_t e = 0; e < topology.edge_count(); ++e) {
        const bool expected = red[topology.edges[e][0]] || red[topology.edges[e][1]] || crossing_edges.count(e);
        CHECK(static_cast<bool>(coloring.red_edges[e]) == expected);
    }
    std::vector<int32_t> red_star;
    for (int32_t t = 0; t < mesh.triangle_count(); ++t) {
        const auto& tri = mesh.triangles[t];
        const bool any_red = red[tri[0]] || red[tri[1]] || red[tri[2]];
        CHECK(static_cast<bool>(coloring.red_triangles[t]) == (any_red || paired.count(t) > 0));
        int red_edges = 0;
        for (const int32_t e : topology.triangle_edges[t])
            red_edges += coloring.red_edges[e];
        if (!any_red && red_edges == 1)
            red_star.push_back(t);
    }
    CHECK(coloring.red_star_triangles == red_star);
    std::vector<int32_t> out_most;
    for (int32_t v = 0; v < mesh.vertex_count(); ++v) {
        if (!red[v])
            continue;
        bool green_neighbour = false;
        for (const auto& e : topology.edges)
            if ((e[0] == v && !red[e[1]]) || (e[1] == v && !red[e[0]]))
                green_neighbour = true;
        if (green_neighbour)
            out_most.push_back(v);
    }
    CHECK(coloring.out_most_red_vertices == out_most);
}

} // namespace finesse::test
