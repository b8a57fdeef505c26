#pragma once
// Connectivity derived from a Mesh: edges, adjacency, boundary loops, panels,
// seams, darts and ordered uv fans. Build it once per mesh topology; uv edits
// (which move uv positions, not ids) leave it valid.

#include "geometry/mesh.hpp"

#include <span>
#include <string>
#include <utility>
#include <vector>

namespace finesse {

/// Compressed rows: row i is `ids[offsets[i] .. offsets[i+1])`.
struct Adjacency {
    std::vector<int32_t> offsets{0};
    std::vector<int32_t> ids;

    int32_t rows() const { return static_cast<int32_t>(offsets.size()) - 1; }
    std::span<const int32_t> operator[](int32_t i) const
    {
        return {ids.data() + offsets[i], static_cast<std::size_t>(offsets[i + 1] - offsets[i])};
    }
};

/// Rows of `pairs` (row, id), each row's ids increasing (duplicates kept);
/// every row in [0, rows).
Adjacency make_adjacency(int32_t rows, std::vector<std::pair<int32_t, int32_t>> pairs);

/// A dart: two (or more) uv vertices of one panel on one world vertex.
struct Dart {
    int32_t vertex = 0;               ///< world vertex
    int32_t panel = 0;
    std::vector<int32_t> uv_vertices; ///< sorted
};

/// Connectivity of a mesh whose indices are in range (check with validate()
/// first; build() throws finesse::Error on an out-of-range index).
struct Topology {
    // ---- world mesh
    std::vector<EdgeKey> edges;                  ///< unique edges, sorted by (a, b)
    /// Per world vertex a and one past: the edges (a, b), b > a, are
    /// edges[first_edge[a] .. first_edge[a + 1]) (find_edge's index).
    std::vector<int32_t> first_edge;
    std::vector<std::array<int32_t, 3>> triangle_edges; ///< edge k joins corners k and k+1
    Adjacency edge_triangles;                    ///< per edge, triangles in increasing order
    Adjacency vertex_triangles;                  ///< per world vertex, triangles in increasing order
    std::vector<int32_t> boundary_edges;         ///< edges with exactly one triangle, increasing
    /// Boundary loops as world vertex cycles, each following its triangles'
    /// winding and starting at its smallest vertex; loops sorted by that vertex.
    std::vector<std::vector<int32_t>> boundary_loops;
    std::vector<int32_t> non_manifold_edges;     ///< edges with more than two triangles
    std::vector<double> edge_rest_angle;         ///< per edge, radians (Mesh::creases, else 0)

    // ---- uv mesh and panels
    std::vector<int32_t> uv_vertex_world;        ///< world vertex of each uv vertex
    Adjacency world_uv_vertices;                 ///< per world vertex, its uv vertices, increasing
    int32_t panel_count = 0;
    std::vector<int32_t> panel_of_triangle;      ///< panels numbered by their smallest triangle
    std::vector<int32_t> panel_of_uv_vertex;
    std::vector<std::string> panel_labels;       ///< group of the panel's first triangle, "" if none
    Adjacency panel_triangles;                   ///< per panel, its triangles, increasing

    /// Ordered uv fan of each uv vertex: its uv neighbours (itself excluded)
    /// counter-clockwise in the triangles' winding. A closed fan (interior
    /// vertex) starts at its smallest neighbour; an open fan runs from one
    /// boundary neighbour to the other. A vertex whose triangles form several
    /// fans (a bow tie) lists each fan in turn and is marked not simple.
    Adjacency uv_fans;
    std::vector<uint8_t> uv_fan_closed;          ///< 1 if the fan is one closed cycle
    std::vector<uint8_t> uv_fan_simple;          ///< 1 if the fan is one cycle or one chain

    // ---- seams
    std::vector<int32_t> seam_vertices;          ///< world vertices with more than one uv vertex
    /// Edges whose two triangles use different uv vertices on it; boundary
    /// edges of the uv mesh that are interior in the world mesh.
    std::vector<int32_t> seam_edges;
    std::vector<Dart> darts;

    int32_t edge_count() const { return static_cast<int32_t>(edges.size()); }
    /// Id of edge (a, b), or -1 if there is none.
    int32_t find_edge(int32_t a, int32_t b) const;
    /// V - E + F of the world mesh, counting only vertices some triangle uses.
    int64_t euler_characteristic() const;
    /// Connected components of the world mesh (through shared vertices).
    int32_t component_count() const;

    /// Builds the connectivity of `mesh`. Throws finesse::Error if an index
    /// is out of range or a crease names a pair of vertices that is no edge.
    static Topology build(const Mesh& mesh);
};

/// Marks (marked[v] = 1) every world vertex within `rings` mesh edges of
/// `front`, the vertices of `front` included; `marked` has one entry per
/// world vertex, and vertices already marked are not walked through again.
/// The work is that of the vertices reached, not the mesh's.
void mark_rings(const Topology& topology, std::vector<int32_t> front, int32_t rings, std::vector<uint8_t>& marked);

} // namespace finesse
