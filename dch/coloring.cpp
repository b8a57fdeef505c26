#include "dch/coloring.hpp"

#include "geometry/disjoint_sets.hpp"

#include <algorithm>
#include <map>
#include <utility>

namespace finesse {

namespace {

/// Per vertex, its mesh neighbours and the edges leading to them.
struct Neighbours {
    std::vector<int32_t> offsets;
    std::vector<std::pair<int32_t, int32_t>> entries; ///< (neighbour, edge)

    std::span<const std::pair<int32_t, int32_t>> operator[](int32_t v) const
    {
        return {entries.data() + offsets[v], static_cast<std::size_t>(offsets[v + 1] - offsets[v])};
    }
};

Neighbours build_neighbours(std::size_t vertex_count, const Topology& topology)
{
    Neighbours n;
    n.offsets.assign(vertex_count + 1, 0);
    for (const EdgeKey& e : topology.edges)
        ++n.offsets[e[0] + 1], ++n.offsets[e[1] + 1];
    for (std::size_t v = 0; v < vertex_count; ++v)
        n.offsets[v + 1] += n.offsets[v];
    n.entries.resize(n.offsets.back());
    std::vector<int32_t> fill(n.offsets.begin(), n.offsets.end() - 1);
    for (int32_t e = 0; e < topology.edge_count(); ++e) {
        const EdgeKey& key = topology.edges[e];
        n.entries[fill[key[0]]++] = {key[1], e};
        n.entries[fill[key[1]]++] = {key[0], e};
    }
    return n;
}

/// The fills' scratch space: who reached each vertex, the cut.
struct Scratch {
    std::vector<int32_t> owner;   ///< per vertex, the fill that reached it, or -1
    std::vector<uint8_t> cut;     ///< per edge
    std::vector<uint8_t> removed; ///< per vertex (loop vertices)
};

/// One flood fill: the vertices it has reached, those still to expand.
struct Fill {
    std::vector<int32_t> members;
    std::vector<int32_t> pending;
    std::size_t next = 0;  ///< pending[next..] are still to expand
    int32_t smallest = 0;  ///< smallest member id (tie-break)
    int32_t parent = -1;   ///< merged into (union-find over fills), -1 if a root
    bool finished = false;
};

class PieceFinder {
public:
    PieceFinder(const Neighbours& neighbours, Scratch& scratch) : neighbours_(neighbours), scratch_(scratch) {}

    /// Colors the pieces of one component cut by scratch.cut/removed,
    /// starting from `seeds` (vertices on the sides of every cut); appends
    /// each red piece's vertices to `red` and returns the vertices visited.
    int64_t color_component(std::span<const int32_t> seeds, std::vector<std::vector<int32_t>>& red)
    {
        fills_.clear();
        for (const int32_t s : seeds)
            if (scratch_.owner[s] < 0) {
                scratch_.owner[s] = static_cast<int32_t>(fills_.size());
                fills_.push_back({{s}, {s}, 0, s, -1, false});
            }
        int64_t visits = static_cast<int64_t>(fills_.size());
        std::size_t active = fills_.size();
        std::size_t largest_finished = 0;
        // The one fill still running once all others finished or merged
        // (found once: after that nothing merges any more).
        int32_t last = -1;
        const auto done = [&] {
            if (active == 0)
                return true;
            if (active > 1)
                return false;
            if (last < 0)
                for (std::size_t f = 0; f < fills_.size() && last < 0; ++f)
                    if (fills_[f].parent < 0 && !fills_[f].finished)
                        last = static_cast<int32_t>(f);
            return fills_[last].finished || fills_[last].members.size() > largest_finished;
        };
        while (!done()) {
            for (std::size_t f = 0; f < fills_.size() && !done(); ++f) {
                if (fills_[f].parent >= 0 || fills_[f].finished)
                    continue;
                if (fills_[f].next == fills_[f].pending.size()) {
                    fills_[f].finished = true;
                    largest_finished = std::max(largest_finished, fills_[f].members.size());
                    --active;
                    continue;
                }
                const int32_t v = fills_[f].pending[fills_[f].next++];
                int32_t self = static_cast<int32_t>(f);
                for (const auto& [w, e] : neighbours_[v]) {
                    if (scratch_.cut[e] || scratch_.removed[w])
                        continue;
                    if (scratch_.owner[w] < 0) {
                        scratch_.owner[w] = self;
                        fills_[self].members.push_back(w);
                        fills_[self].pending.push_back(w);
                        fills_[self].smallest = std::min(fills_[self].smallest, w);
                        ++visits;
                    } else if (const int32_t other = root(scratch_.owner[w]); other != self) {
                        self = merge(self, other);
                        --active;
                    }
                }
            }
        }
        // The largest piece: the one fill still running, or among finished
        // pieces the biggest, ties to the smallest vertex id.
        int32_t green = -1;
        for (std::size_t f = 0; f < fills_.size(); ++f) {
            const Fill& fill = fills_[f];
            if (fill.parent >= 0)
                continue;
            if (!fill.finished) {
                green = static_cast<int32_t>(f);
                break;
            }
            if (green < 0 || fill.members.size() > fills_[green].members.size() ||
                (fill.members.size() == fills_[green].members.size() && fill.smallest < fills_[green].smallest))
                green = static_cast<int32_t>(f);
        }
        for (std::size_t f = 0; f < fills_.size(); ++f) {
            Fill& fill = fills_[f];
            if (fill.parent < 0 && static_cast<int32_t>(f) != green)
                red.push_back(fill.members);
            for (const int32_t v : fill.members)
                scratch_.owner[v] = -1;
        }
        return visits;
    }

private:
    int32_t root(int32_t f)
    {
        while (fills_[f].parent >= 0)
            f = fills_[f].parent;
        return f;
    }

    /// Merges two running fills that met (the smaller into the larger);
    /// returns the survivor.
    int32_t merge(int32_t a, int32_t b)
    {
        if (fills_[a].members.size() < fills_[b].members.size())
            std::swap(a, b);
        Fill &into = fills_[a], &from = fills_[b];
        into.members.insert(into.members.end(), from.members.begin(), from.members.end());
        into.pending.insert(into.pending.end(), from.pending.begin() + static_cast<std::ptrdiff_t>(from.next),
                            from.pending.end());
        into.smallest = std::min(into.smallest, from.smallest);
        from.parent = a;
        from.members.clear();
        from.pending.clear();
        from.next = 0;
        return a;
    }

    const Neighbours& neighbours_;
    Scratch& scratch_;
    std::vector<Fill> fills_;
};

/// The corridor of `path` (dch/coloring.hpp): when it runs between two
/// different loop vertices, the shortest chain of mesh edges between them
/// through the vertices within one edge of the triangles the path lies on
/// (and, with `was_red`, only those that were red), without its ends; empty
/// when the path has no such ends, they are neighbours, or no such chain
/// exists. Breadth first in neighbour order, so the same mesh gives the
/// same chain.
std::vector<int32_t> loop_corridor(const Mesh& mesh, const Neighbours& neighbours, const IntersectionPaths& paths,
                                   const IntersectionPath& path, std::span<const uint8_t> was_red)
{
    if (path.closed || path.nodes.front().kind != PathNode::Kind::LOOP_VERTEX ||
        path.nodes.back().kind != PathNode::Kind::LOOP_VERTEX || path.nodes.front().id == path.nodes.back().id)
        return {};
    const int32_t from = path.nodes.front().id, to = path.nodes.back().id;
    std::vector<int32_t> way; // vertices a chain may pass
    for (const int32_t segment : path.segments)
        for (const int32_t t : {paths.pairs[segment].first, paths.pairs[segment].second})
            for (const int32_t v : mesh.triangles[t])
                for (const auto& [w, edge] : neighbours[v])
                    if (w != from && w != to && (was_red.empty() || was_red[w]))
                        way.push_back(w);
    std::sort(way.begin(), way.end());
    way.erase(std::unique(way.begin(), way.end()), way.end());

    std::map<int32_t, int32_t> reached_from{{from, -1}};
    std::vector<int32_t> frontier{from};
    for (std::size_t next = 0; next < frontier.size(); ++next) {
        const int32_t v = frontier[next];
        for (const auto& [w, edge] : neighbours[v]) {
            if (w == to) {
                std::vector<int32_t> chain;
                for (int32_t u = v; u != from; u = reached_from[u])
                    chain.push_back(u);
                return chain;
            }
            if (std::binary_search(way.begin(), way.end(), w) && reached_from.emplace(w, v).second)
                frontier.push_back(w);
        }
    }
    return {};
}

} // namespace

std::vector<int32_t> cut_edges(const IntersectionPaths& paths, const Intersection& intersection)
{
    // Each path is one curve, and an edge it crosses oddly has its ends on
    // its two sides. (Parity over all the paths together would let two
    // layers cancel: a vertex poked through both sheets of a fold is crossed
    // by two paths and is as tangled as if poked through one.)
    std::vector<int32_t> cut;
    for (const int32_t p : intersection.paths) {
        std::vector<int32_t> crossed;
        for (const PathNode& node : paths.paths[p].nodes)
            if (node.kind == PathNode::Kind::CROSSING)
                crossed.push_back(paths.points[node.id].edge);
        std::sort(crossed.begin(), crossed.end());
        for (std::size_t k = 0; k < crossed.size();) {
            std::size_t end = k;
            while (end < crossed.size() && crossed[end] == crossed[k])
                ++end;
            if ((end - k) % 2 == 1)
                cut.push_back(crossed[k]);
            k = end;
        }
    }
    std::sort(cut.begin(), cut.end());
    cut.erase(std::unique(cut.begin(), cut.end()), cut.end());
    return cut;
}

Coloring color_intersections(const Mesh& mesh, const Topology& topology, const IntersectionPaths& paths,
                             const ColoringOptions& options)
{
    const std::size_t vertex_count = mesh.x.size();
    const Neighbours neighbours = build_neighbours(vertex_count, topology);
    // Component of each vertex (the fills color each one apart).
    std::vector<int32_t> component(vertex_count);
    {
        DisjointSets sets(vertex_count);
        for (const EdgeKey& e : topology.edges)
            sets.unite(e[0], e[1]);
        for (std::size_t v = 0; v < vertex_count; ++v)
            component[v] = sets.find(static_cast<int32_t>(v));
    }

    // One cut for all the intersections together (BLI excepted): every edge
    // one of their paths crosses, however often, and every loop vertex.
    Scratch scratch{std::vector<int32_t>(vertex_count, -1), std::vector<uint8_t>(topology.edges.size(), 0),
                    std::vector<uint8_t>(vertex_count, 0)};
    Coloring coloring;
    std::vector<int32_t> cut, loop_vertices;
    for (const Intersection& intersection : paths.intersections) {
        // A BLI is where the majority rule does not hold (thesis 3.2): it
        // makes no vertex red, even where its loop vertex lies on the
        // boundary and its path cuts a corner off.
        if (intersection.type == IntersectionType::BLI)
            continue;
        for (const int32_t p : intersection.paths)
            for (const PathNode& node : paths.paths[p].nodes)
                if (node.kind == PathNode::Kind::CROSSING)
                    cut.push_back(paths.points[node.id].edge);
        loop_vertices.insert(loop_vertices.end(), intersection.loop_vertices.begin(),
                             intersection.loop_vertices.end());
        if (options.ll_corridors)
            for (const int32_t p : intersection.paths) {
                const std::vector<int32_t> corridor = loop_corridor(mesh, neighbours, paths, paths.paths[p], options.was_red);
                coloring.corridor_vertices.insert(coloring.corridor_vertices.end(), corridor.begin(), corridor.end());
            }
    }
    for (auto* list : {&cut, &loop_vertices, &coloring.corridor_vertices}) {
        std::sort(list->begin(), list->end());
        list->erase(std::unique(list->begin(), list->end()), list->end());
    }
    // A corridor's vertices are taken out as loop vertices are (one that is
    // a loop vertex of another path is counted as that).
    std::erase_if(coloring.corridor_vertices, [&](int32_t v) {
        return std::binary_search(loop_vertices.begin(), loop_vertices.end(), v);
    });
    loop_vertices.insert(loop_vertices.end(), coloring.corridor_vertices.begin(), coloring.corridor_vertices.end());
    std::sort(loop_vertices.begin(), loop_vertices.end());
    for (const int32_t e : cut)
        scratch.cut[e] = 1;
    for (const int32_t v : loop_vertices)
        scratch.removed[v] = 1;

    // Seeds on every side of every cut, by component.
    std::map<int32_t, std::vector<int32_t>> seeds;
    const auto seed = [&](int32_t v) {
        if (!scratch.removed[v])
            seeds[component[v]].push_back(v);
    };
    for (const int32_t e : cut)
        seed(topology.edges[e][0]), seed(topology.edges[e][1]);
    for (const int32_t v : loop_vertices)
        for (const auto& [w, edge] : neighbours[v])
            seed(w);

    std::vector<std::vector<int32_t>> red_pieces;
    PieceFinder finder(neighbours, scratch);
    for (const auto& [root, component_seeds] : seeds)
        coloring.flood_fill_visits += finder.color_component(component_seeds, red_pieces);
    for (const int32_t v : loop_vertices)
        red_pieces.push_back({v});

    coloring.red_vertices.assign(vertex_count, 0);
    coloring.red_piece.assign(vertex_count, -1);
    for (std::size_t piece = 0; piece < red_pieces.size(); ++piece)
        for (const int32_t v : red_pieces[piece]) {
            coloring.red_vertices[v] = 1;
            coloring.red_piece[v] = static_cast<int32_t>(piece);
        }

    coloring.red_edges.assign(topology.edges.size(), 0);
    for (int32_t e = 0; e < topology.edge_count(); ++e)
        coloring.red_edges[e] = coloring.red_vertices[topology.edges[e][0]] | coloring.red_vertices[topology.edges[e][1]];
    for (const IntersectionPoint& p : paths.points)
        coloring.red_edges[p.edge] = 1;

    coloring.red_triangles.assign(mesh.triangles.size(), 0);
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
        for (const int32_t v : mesh.triangles[t])
            coloring.red_triangles[t] |= coloring.red_vertices[v];
    for (const IndexPair& pair : paths.pairs)
        coloring.red_triangles[pair.first] = coloring.red_triangles[pair.second] = 1;

    for (std::size_t v = 0; v < vertex_count; ++v) {
        if (!coloring.red_vertices[v])
            continue;
        for (const auto& [w, edge] : neighbours[static_cast<int32_t>(v)])
            if (!coloring.red_vertices[w]) {
                coloring.out_most_red_vertices.push_back(static_cast<int32_t>(v));
                break;
            }
    }
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
        const auto& tri = mesh.triangles[t];
        if (coloring.red_vertices[tri[0]] || coloring.red_vertices[tri[1]] || coloring.red_vertices[tri[2]])
            continue;
        int red_edges = 0;
        for (const int32_t e : topology.triangle_edges[t])
            red_edges += coloring.red_edges[e];
        if (red_edges == 1)
            coloring.red_star_triangles.push_back(static_cast<int32_t>(t));
    }
    return coloring;
}

} // namespace finesse
