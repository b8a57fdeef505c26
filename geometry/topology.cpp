#include "geometry/topology.hpp"

#include "geometry/disjoint_sets.hpp"
#include "geometry/error.hpp"

#include <algorithm>
#include <map>
#include <numeric>

namespace finesse {

Adjacency make_adjacency(int32_t rows, std::vector<std::pair<int32_t, int32_t>> pairs)
{
    std::sort(pairs.begin(), pairs.end());
    Adjacency adj;
    adj.offsets.assign(static_cast<std::size_t>(rows) + 1, 0);
    adj.ids.reserve(pairs.size());
    for (const auto& [row, id] : pairs) {
        ++adj.offsets[row + 1];
        adj.ids.push_back(id);
    }
    std::partial_sum(adj.offsets.begin(), adj.offsets.end(), adj.offsets.begin());
    return adj;
}

namespace {

void check_indices(const Mesh& mesh)
{
    if (mesh.uv_triangles.size() != mesh.triangles.size())
        throw Error("mesh: " + std::to_string(mesh.triangles.size()) + " triangles but " +
                    std::to_string(mesh.uv_triangles.size()) + " uv triangles");
    for (int32_t t = 0; t < mesh.triangle_count(); ++t)
        for (int k = 0; k < 3; ++k) {
            if (mesh.triangles[t][k] < 0 || mesh.triangles[t][k] >= mesh.vertex_count())
                throw Error("mesh: triangle " + std::to_string(t) + ": vertex index " +
                            std::to_string(mesh.triangles[t][k]) + " out of range (" +
                            std::to_string(mesh.vertex_count()) + " vertices)");
            if (mesh.uv_triangles[t][k] < 0 || mesh.uv_triangles[t][k] >= mesh.uv_vertex_count())
                throw Error("mesh: triangle " + std::to_string(t) + ": uv vertex index " +
                            std::to_string(mesh.uv_triangles[t][k]) + " out of range (" +
                            std::to_string(mesh.uv_vertex_count()) + " uv vertices)");
        }
}

void build_edges(const Mesh& mesh, Topology& topo)
{
    struct Corner {
        EdgeKey key;
        int32_t triangle;
        int32_t k;
    };
    std::vector<Corner> corners;
    corners.reserve(mesh.triangles.size() * 3);
    for (int32_t t = 0; t < mesh.triangle_count(); ++t)
        for (int32_t k = 0; k < 3; ++k)
            corners.push_back({edge_key(mesh.triangles[t][k], mesh.triangles[t][(k + 1) % 3]), t, k});
    std::sort(corners.begin(), corners.end(), [](const Corner& a, const Corner& b) {
        return a.key != b.key ? a.key < b.key : a.triangle != b.triangle ? a.triangle < b.triangle : a.k < b.k;
    });

    topo.triangle_edges.assign(mesh.triangles.size(), {-1, -1, -1});
    std::vector<std::pair<int32_t, int32_t>> edge_tri;
    edge_tri.reserve(corners.size());
    for (const Corner& c : corners) {
        if (topo.edges.empty() || topo.edges.back() != c.key) topo.edges.push_back(c.key);
        const int32_t e = topo.edge_count() - 1;
        topo.triangle_edges[c.triangle][c.k] = e;
        // A triangle is listed once per edge even if degenerate.
        if (edge_tri.empty() || edge_tri.back() != std::pair{e, c.triangle}) edge_tri.emplace_back(e, c.triangle);
    }
    topo.edge_triangles = make_adjacency(topo.edge_count(), std::move(edge_tri));
    topo.first_edge.assign(static_cast<std::size_t>(mesh.vertex_count()) + 1, 0);
    for (const EdgeKey& e : topo.edges) ++topo.first_edge[e[0] + 1];
    for (std::size_t v = 1; v < topo.first_edge.size(); ++v) topo.first_edge[v] += topo.first_edge[v - 1];

    for (int32_t e = 0; e < topo.edge_count(); ++e) {
        const auto n = topo.edge_triangles[e].size();
        if (n == 1) topo.boundary_edges.push_back(e);
        if (n > 2) topo.non_manifold_edges.push_back(e);
    }

    std::vector<std::pair<int32_t, int32_t>> vertex_tri;
    vertex_tri.reserve(corners.size());
    for (int32_t t = 0; t < mesh.triangle_count(); ++t) {
        Tri c = mesh.triangles[t];
        std::sort(c.begin(), c.end());
        for (int k = 0; k < 3; ++k)
            if (k == 0 || c[k] != c[k - 1]) vertex_tri.emplace_back(c[k], t);
    }
    topo.vertex_triangles = make_adjacency(mesh.vertex_count(), std::move(vertex_tri));

    topo.edge_rest_angle.assign(topo.edges.size(), 0.0);
    for (const Crease& crease : mesh.creases) {
        const int32_t e = topo.find_edge(crease.a, crease.b);
        if (e < 0)
            throw Error("mesh: crease (" + std::to_string(crease.a) + ", " + std::to_string(crease.b) +
                        ") is not an edge of the mesh");
        topo.edge_rest_angle[e] = crease.rest_angle;
    }
}

void build_boundary_loops(const Mesh& mesh, Topology& topo)
{
    // Boundary half-edges in their triangle's winding, keyed by start vertex.
    std::multimap<int32_t, int32_t> from;  // start vertex -> end vertex
    for (int32_t e : topo.boundary_edges) {
        const int32_t t = topo.edge_triangles[e][0];
        for (int k = 0; k < 3; ++k)
            if (topo.triangle_edges[t][k] == e) from.emplace(mesh.triangles[t][k], mesh.triangles[t][(k + 1) % 3]);
    }
    while (!from.empty()) {
        // The smallest remaining start vertex begins a loop; among several
        // half-edges leaving one vertex (a pinch) the smallest end is taken.
        auto it = from.begin();
        const int32_t start = it->first;
        std::vector<int32_t> loop{start};
        int32_t next = it->second;
        from.erase(it);
        while (next != start) {
            loop.push_back(next);
            auto range = from.equal_range(next);
            if (range.first == range.second) break;  // open chain: a non-manifold boundary
            auto best = std::min_element(range.first, range.second,
                                         [](const auto& a, const auto& b) { return a.second < b.second; });
            next = best->second;
            from.erase(best);
        }
        topo.boundary_loops.push_back(std::move(loop));
    }
    std::sort(topo.boundary_loops.begin(), topo.boundary_loops.end());
}

void build_panels(const Mesh& mesh, Topology& topo)
{
    const int32_t nuv = mesh.uv_vertex_count();
    topo.uv_vertex_world.assign(nuv, -1);
    for (int32_t t = 0; t < mesh.triangle_count(); ++t)
        for (int k = 0; k < 3; ++k) {
            const int32_t u = mesh.uv_triangles[t][k], w = mesh.triangles[t][k];
            if (topo.uv_vertex_world[u] >= 0 && topo.uv_vertex_world[u] != w)
                throw Error("mesh: uv vertex " + std::to_string(u) + " is used by world vertices " +
                            std::to_string(topo.uv_vertex_world[u]) + " and " + std::to_string(w));
            topo.uv_vertex_world[u] = w;
        }
    std::vector<std::pair<int32_t, int32_t>> world_uv;
    for (int32_t u = 0; u < nuv; ++u)
        if (topo.uv_vertex_world[u] >= 0) world_uv.emplace_back(topo.uv_vertex_world[u], u);
    topo.world_uv_vertices = make_adjacency(mesh.vertex_count(), std::move(world_uv));

    DisjointSets sets(static_cast<std::size_t>(nuv));
    for (const Tri& t : mesh.uv_triangles) {
        sets.unite(t[0], t[1]);
        sets.unite(t[1], t[2]);
    }
    std::vector<int32_t> panel_of_root(nuv, -1);
    topo.panel_of_triangle.resize(mesh.triangles.size());
    std::vector<std::pair<int32_t, int32_t>> panel_tri;
    for (int32_t t = 0; t < mesh.triangle_count(); ++t) {
        int32_t& p = panel_of_root[sets.find(mesh.uv_triangles[t][0])];
        if (p < 0) {
            p = topo.panel_count++;
            const int32_t g = t < static_cast<int32_t>(mesh.triangle_group.size()) ? mesh.triangle_group[t] : -1;
            topo.panel_labels.push_back(g >= 0 ? mesh.groups.at(g) : std::string());
        }
        topo.panel_of_triangle[t] = p;
        panel_tri.emplace_back(p, t);
    }
    topo.panel_triangles = make_adjacency(topo.panel_count, std::move(panel_tri));
    topo.panel_of_uv_vertex.assign(nuv, -1);
    for (int32_t u = 0; u < nuv; ++u)
        if (topo.uv_vertex_world[u] >= 0) topo.panel_of_uv_vertex[u] = panel_of_root[sets.find(u)];
}

void build_uv_fans(const Mesh& mesh, Topology& topo)
{
    const int32_t nuv = mesh.uv_vertex_count();
    // Wedges (a -> b) around each uv vertex: in triangle (u, a, b) a precedes b.
    std::vector<std::pair<int32_t, std::pair<int32_t, int32_t>>> wedges;
    wedges.reserve(mesh.uv_triangles.size() * 3);
    for (const Tri& t : mesh.uv_triangles)
        for (int k = 0; k < 3; ++k) wedges.push_back({t[k], {t[(k + 1) % 3], t[(k + 2) % 3]}});
    std::sort(wedges.begin(), wedges.end());

    topo.uv_fans.offsets.assign(static_cast<std::size_t>(nuv) + 1, 0);
    topo.uv_fan_closed.assign(nuv, 0);
    topo.uv_fan_simple.assign(nuv, 0);
    std::size_t w0 = 0;
    for (int32_t u = 0; u < nuv; ++u) {
        std::size_t w1 = w0;
        while (w1 < wedges.size() && wedges[w1].first == u) ++w1;
        std::vector<std::pair<int32_t, int32_t>> around;
        for (std::size_t w = w0; w < w1; ++w) around.push_back(wedges[w].second);  // sorted by a
        w0 = w1;

        std::vector<uint8_t> used(around.size(), 0);
        int chains = 0;
        bool closed = false;
        for (std::size_t left = around.size(); left > 0;) {
            // Start an open chain where possible: at a wedge whose `a` ends no
            // unused wedge; otherwise (only cycles remain) at the smallest a.
            std::size_t start = around.size();
            for (std::size_t i = 0; i < around.size() && start == around.size(); ++i) {
                if (used[i]) continue;
                bool ends_other = false;
                for (std::size_t j = 0; j < around.size(); ++j)
                    if (!used[j] && j != i && around[j].second == around[i].first) ends_other = true;
                if (!ends_other) start = i;
            }
            if (start == around.size())
                for (std::size_t i = 0; i < around.size(); ++i)
                    if (!used[i]) {
                        start = i;
                        break;
                    }
            ++chains;
            const int32_t first = around[start].first;
            std::size_t cur = start;
            while (true) {
                used[cur] = 1;
                --left;
                topo.uv_fans.ids.push_back(around[cur].first);
                const int32_t b = around[cur].second;
                if (b == first) {
                    closed = true;
                    break;
                }
                std::size_t next = around.size();
                for (std::size_t j = 0; j < around.size(); ++j)
                    if (!used[j] && around[j].first == b) {
                        next = j;
                        break;
                    }
                if (next == around.size()) {
                    topo.uv_fans.ids.push_back(b);
                    break;
                }
                cur = next;
            }
        }
        topo.uv_fans.offsets[u + 1] = static_cast<int32_t>(topo.uv_fans.ids.size());
        topo.uv_fan_simple[u] = chains == 1;
        topo.uv_fan_closed[u] = chains == 1 && closed;
    }
}

void build_seams(const Mesh& mesh, Topology& topo)
{
    for (int32_t w = 0; w < mesh.vertex_count(); ++w) {
        const auto uvs = topo.world_uv_vertices[w];
        if (uvs.size() < 2) continue;
        topo.seam_vertices.push_back(w);
        std::map<int32_t, std::vector<int32_t>> by_panel;
        for (int32_t u : uvs) by_panel[topo.panel_of_uv_vertex[u]].push_back(u);
        for (auto& [panel, list] : by_panel)
            if (list.size() > 1) topo.darts.push_back({w, panel, list});
    }
    // uv vertex at world vertex w in triangle t.
    auto uv_at = [&](int32_t t, int32_t w) {
        for (int k = 0; k < 3; ++k)
            if (mesh.triangles[t][k] == w) return mesh.uv_triangles[t][k];
        return int32_t{-1};
    };
    for (int32_t e = 0; e < topo.edge_count(); ++e) {
        const auto tris = topo.edge_triangles[e];
        if (tris.size() != 2) continue;
        const auto [a, b] = topo.edges[e];
        if (uv_at(tris[0], a) != uv_at(tris[1], a) || uv_at(tris[0], b) != uv_at(tris[1], b))
            topo.seam_edges.push_back(e);
    }
}

} // namespace

int32_t Topology::find_edge(int32_t a, int32_t b) const
{
    const auto [lo, hi] = std::minmax(a, b);
    if (lo < 0 || static_cast<std::size_t>(lo) + 1 >= first_edge.size()) return -1;
    for (int32_t e = first_edge[lo]; e < first_edge[lo + 1]; ++e)
        if (edges[e][1] == hi) return e;
    return -1;
}

int64_t Topology::euler_characteristic() const
{
    int64_t used = 0;
    for (int32_t v = 0; v < vertex_triangles.rows(); ++v) used += !vertex_triangles[v].empty();
    return used - static_cast<int64_t>(edges.size()) + static_cast<int64_t>(triangle_edges.size());
}

int32_t Topology::component_count() const
{
    DisjointSets sets(static_cast<std::size_t>(vertex_triangles.rows()));
    for (const EdgeKey& e : edges) sets.unite(e[0], e[1]);
    int32_t count = 0;
    for (int32_t v = 0; v < vertex_triangles.rows(); ++v)
        count += !vertex_triangles[v].empty() && sets.find(v) == v;
    return count;
}

Topology Topology::build(const Mesh& mesh)
{
    check_indices(mesh);
    Topology topo;
    build_edges(mesh, topo);
    build_boundary_loops(mesh, topo);
    build_panels(mesh, topo);
    build_uv_fans(mesh, topo);
    build_seams(mesh, topo);
    return topo;
}

void mark_rings(const Topology& topology, std::vector<int32_t> front, int32_t rings, std::vector<uint8_t>& marked)
{
    for (const int32_t v : front) marked[v] = 1;
    std::vector<int32_t> next;
    for (int32_t ring = 0; ring < rings && !front.empty(); ++ring) {
        next.clear();
        // A vertex's neighbours are the corners of its triangles.
        for (const int32_t v : front)
            for (const int32_t t : topology.vertex_triangles[v])
                for (const int32_t e : topology.triangle_edges[t])
                    for (const int32_t w : topology.edges[e])
                        if (!marked[w]) {
                            marked[w] = 1;
                            next.push_back(w);
                        }
        front.swap(next);
    }
}

} // namespace finesse
