#include "dch/m_cch_policy.hpp"

namespace finesse {

MCchPolicy::MCchPolicy(const Topology& topology, double green_separation, double red_green_separation)
    : topology_(topology), green_separation_(green_separation), red_green_separation_(red_green_separation)
{
}

void MCchPolicy::set_coloring(const Coloring& coloring)
{
    red_vertices_ = coloring.red_vertices;
    red_edges_ = coloring.red_edges;
    red_triangles_ = coloring.red_triangles;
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

bool MCchPolicy::red_edge(int32_t a, int32_t b) const
{
    if (red_edges_.empty())
        return false;
    const int32_t e = topology_.find_edge(a, b);
    return e >= 0 && red_edges_[e];
}

PairDecision MCchPolicy::vertex_face(int32_t vertex, int32_t triangle) const
{
    if (red_vertices_.empty())
        return {true, green_separation_};
    return decide(red_vertices_[vertex], red_triangles_[triangle]);
}

PairDecision MCchPolicy::edge_edge(int32_t a0, int32_t a1, int32_t b0, int32_t b1) const
{
    return decide(red_edge(a0, a1), red_edge(b0, b1));
}

} // namespace finesse
