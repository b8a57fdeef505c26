#include "dch/m_cch_policy.hpp"

#include "geometry/triangle_intersection.hpp"

#include <algorithm>
#include <string>
#include <stdexcept>

namespace finesse {

MCchPolicy::MCchPolicy(const Topology& topology, double green_separation, double red_green_separation,
                       FanRule fan_rule)
    : topology_(topology), green_separation_(green_separation), red_green_separation_(red_green_separation),
      fan_rule_(fan_rule)
{
}

void MCchPolicy::set_end_positions(std::span<const Vec3> x1)
{
    const auto n = static_cast<std::size_t>(topology_.vertex_triangles.rows());
    if (x1.size() < n)
        throw std::logic_error("m-CCH: end positions of " + std::to_string(x1.size()) + " vertices, the mesh has " +
                               std::to_string(n));
    if (fan_rule_ == FanRule::STRICT) return;  // nothing reads them
    end_positions_.assign(x1.begin(), x1.begin() + static_cast<std::ptrdiff_t>(n));
}

bool MCchPolicy::finesse_may_cross(std::span<const int32_t> triangles_a, std::span<const int32_t> triangles_b) const
{
    if (fan_rule_ != FanRule::PREDICTED || end_positions_.empty() || !any_intersect(triangles_a, triangles_b))
        return false;
    const auto at_end = [&](const std::array<int32_t, 3>& c) {
        return std::array<Vec3, 3>{end_positions_[c[0]], end_positions_[c[1]], end_positions_[c[2]]};
    };
    for (const int32_t s : triangles_a)
        for (const int32_t t : triangles_b) {
            const std::array<int32_t, 3> cs = corners(s), ct = corners(t);
            const bool green_shared = std::any_of(cs.begin(), cs.end(), [&](int32_t g) {
                return !red_vertices_[g] && std::find(ct.begin(), ct.end(), g) != ct.end();
            });
            if (green_shared && mesh_triangles_intersect(cs, at_end(cs), ct, at_end(ct))) return false;
        }
    return true;
}

void MCchPolicy::set_coloring(const Coloring& coloring, std::span<const IndexPair> intersecting)
{
    red_vertices_ = coloring.red_vertices;
    red_edges_ = coloring.red_edges;
    red_triangles_ = coloring.red_triangles;
    red_piece_ = coloring.red_piece;
    guarded_.clear();
    guard_all_ = false;
    intersecting_.clear();
    for (const IndexPair& p : intersecting) {
        intersecting_.push_back(p);
        intersecting_.emplace_back(p.second, p.first);
    }
    std::sort(intersecting_.begin(), intersecting_.end());
}

int64_t MCchPolicy::guard(std::span<const int32_t> vertices, int rings)
{
    if (rings < 0) guard_all_ = true;
    if (guard_all_) return topology_.vertex_triangles.rows();
    guarded_.resize(topology_.vertex_triangles.rows(), 0);
    mark_rings(topology_, std::vector<int32_t>(vertices.begin(), vertices.end()), rings, guarded_);
    return std::count(guarded_.begin(), guarded_.end(), 1);
}

bool MCchPolicy::guarded(std::initializer_list<int32_t> vertices) const
{
    if (guard_all_) return true;
    if (guarded_.empty()) return false;
    return std::any_of(vertices.begin(), vertices.end(), [&](int32_t v) { return guarded_[v] != 0; });
}

bool MCchPolicy::intersect(int32_t a, int32_t b) const
{
    return std::binary_search(intersecting_.begin(), intersecting_.end(), IndexPair(a, b));
}

bool MCchPolicy::any_intersect(std::span<const int32_t> a, std::span<const int32_t> b) const
{
    return std::any_of(a.begin(), a.end(),
                       [&](int32_t s) { return std::any_of(b.begin(), b.end(), [&](int32_t t) { return intersect(s, t); }); });
}

bool MCchPolicy::all_green() const
{
    return std::none_of(red_vertices_.begin(), red_vertices_.end(), [](uint8_t r) { return r != 0; });
}

PairDecision MCchPolicy::decide(bool red_a, bool red_b) const
{
    if (red_a && red_b)
        return {false, 0.0};
    if (!red_a && !red_b)
        return {true, green_separation_};
    // eps_RG is the separation the impulses restore; the barrier a step may
    // not cross stays the conventional one.
    return {true, red_green_separation_, green_separation_};
}

bool MCchPolicy::red_edge(int32_t e) const
{
    return !red_edges_.empty() && e >= 0 && red_edges_[e];
}

bool MCchPolicy::same_piece(std::initializer_list<int32_t> a, std::initializer_list<int32_t> b) const
{
    if (red_piece_.empty())
        return false;
    for (const int32_t u : a)
        for (const int32_t w : b)
            if (red_piece_[u] >= 0 && red_piece_[u] == red_piece_[w])
                return true;
    return false;
}

std::array<int32_t, 3> MCchPolicy::corners(int32_t triangle) const
{
    // Edge k joins corners k and k + 1.
    const EdgeKey& e0 = topology_.edges[topology_.triangle_edges[triangle][0]];
    const EdgeKey& e1 = topology_.edges[topology_.triangle_edges[triangle][1]];
    const int32_t shared = (e0[0] == e1[0] || e0[0] == e1[1]) ? e0[0] : e0[1];
    return {shared == e0[0] ? e0[1] : e0[0], shared, shared == e1[0] ? e1[1] : e1[0]};
}

bool MCchPolicy::in_green_fan(int32_t vertex, int32_t triangle) const
{
    for (const int32_t l : corners(triangle))
        if (!red_vertices_[l] && topology_.find_edge(l, vertex) >= 0)
            return true;
    return false;
}

bool MCchPolicy::edges_in_green_fan(int32_t edge_a, int32_t edge_b) const
{
    // The vertices whose fans hold an edge are the corners of its triangles:
    // is a green corner of edge a's triangles a corner of edge b's?
    const auto triangles_b = topology_.edge_triangles[edge_b];
    for (const int32_t t : topology_.edge_triangles[edge_a])
        for (const int32_t l : corners(t)) {
            if (red_vertices_[l]) continue;
            for (const int32_t u : triangles_b) {
                const auto c = corners(u);
                if (std::find(c.begin(), c.end(), l) != c.end()) return true;
            }
        }
    return false;
}

PairDecision MCchPolicy::vertex_face(int32_t vertex, int32_t triangle) const
{
    if (red_vertices_.empty())
        return {true, green_separation_};
    const bool red_a = red_vertices_[vertex], red_b = red_triangles_[triangle];
    if (red_a && red_b && in_green_fan(vertex, triangle) &&
        !finesse_may_cross(topology_.vertex_triangles[vertex], std::span<const int32_t>(&triangle, 1)))
        return {true, green_separation_};
    if (red_a && red_b) {
        const EdgeKey& e0 = topology_.edges[topology_.triangle_edges[triangle][0]];
        const EdgeKey& e1 = topology_.edges[topology_.triangle_edges[triangle][1]];
        if (guarded({vertex, e0[0], e0[1], e1[0], e1[1]})) return {true, green_separation_};
        if (same_piece({vertex}, {e0[0], e0[1], e1[0], e1[1]}) &&
            !any_intersect(topology_.vertex_triangles[vertex], std::span<const int32_t>(&triangle, 1)))
            return {true, green_separation_};
    }
    return decide(red_a, red_b);
}

PairDecision MCchPolicy::edge_edge(int32_t a0, int32_t a1, int32_t b0, int32_t b1) const
{
    if (red_edges_.empty())
        return decide(false, false);
    const int32_t edge_a = topology_.find_edge(a0, a1), edge_b = topology_.find_edge(b0, b1);
    const bool red_a = red_edge(edge_a), red_b = red_edge(edge_b);
    if (red_a && red_b &&
        (guarded({a0, a1, b0, b1}) ||
         (edges_in_green_fan(edge_a, edge_b) &&
          !finesse_may_cross(topology_.edge_triangles[edge_a], topology_.edge_triangles[edge_b]))))
        return {true, green_separation_};
    if (red_a && red_b && same_piece({a0, a1}, {b0, b1}) &&
        !any_intersect(topology_.edge_triangles[edge_a], topology_.edge_triangles[edge_b]))
        return {true, green_separation_};
    return decide(red_a, red_b);
}

} // namespace finesse
