#pragma once
// Intersection analysis, second half: the red/green coloring of thesis
// section 3.1 (its coloring, not Baraff-Witkin-Kass's or Wicke's).
//
// The thesis: "if an intersection path divides the mesh into two separate
// regions, we classify the vertices in the smaller region as red". Here all
// the paths divide the mesh together: every mesh edge that a path crosses
// (any number of times) is cut, every loop vertex is taken out and is red,
// each mesh component falls into pieces, and every piece but the largest (by
// vertex count; a tie goes to the piece holding the smallest vertex id) is
// red. BLI paths take no part (thesis 3.2: the majority rule does not hold
// there, the BLI-Resolver handles them), so a BLI alone makes no vertex red
// even where its path cuts a corner off.
//  - red edge: a red end, or the edge crosses a triangle;
//  - red triangle: a red vertex, or it intersects another triangle;
//  - out-most red vertex: red, with a green neighbour (a mesh edge);
//  - red* triangle: three green vertices and exactly one red edge.
// A BIBI alone cuts nothing off, so it gives no red vertices, only red*
// triangles.
//
// Why all the paths together, any crossing, and red loop vertices: so that
// the coloring of the next step can only turn green vertices red by a
// crossing, which m-CCH defends (the theorem's first part, thesis 4.4). The
// green piece is joined by uncrossed edges between green vertices; such an
// edge cannot start to cross anything without a vertex-face or edge-edge
// event of a green vertex or a green edge, and m-CCH defends every one of
// those, and the fan rule of dch/m_cch_policy.hpp keeps a green vertex from
// becoming a loop vertex. So the green piece stays joined, stays the largest
// while it holds more than half of its component, and no green vertex turns
// red. The conditions: collision handling stops every pair it defends (it
// reports the ones it could not, CollisionReport::unresolved_pairs), the
// green piece holds more than half of its component, and the component has
// no BLI (an edge only a BLI path crosses is not cut but is red, so m-CCH
// lets it cross on; the theorem leaves BLI out).
// A loop vertex is a red piece of its own, so MCchPolicy's rule for pairs
// inside one red piece never joins it with the piece next to it. A coloring per intersection, or by crossing parity, or with green
// loop vertices, does not have this property: a path that splits or merges,
// an edge crossed a second time, or a loop vertex whose path slides off it
// recolors vertices that nothing crossed (docs/benchmarks.md table 12 counts
// them).
//
// Corridors (ColoringOptions::ll_corridors). An LL's path runs between two
// loop vertices (so may a path of a CROSS), and its ends can only move along
// mesh edges: when a loop vertex stops being one, the path then starts at a
// vertex of the triangles at its first points, a neighbour, which becomes a
// loop vertex. So for the path to vanish its two ends must meet, and every
// vertex they pass on the way becomes a loop vertex, that is red. When the
// loop vertices are not neighbours and the vertices between them are green
// (the fold lies over green cloth: the exploded seeds' and the tangle
// family's LL stalls), every way out turns a green vertex red, which m-CCH's
// fan rule forbids, and the untangling stalls however the pulls go
// (docs/benchmarks.md, "LL corridors"). The corridor keeps that way red: the
// shortest chain of mesh edges from one loop vertex to the other through the
// vertices within one edge of the triangles the path lies on, each vertex of
// it taken out as a loop vertex is (a red piece of its own). No green vertex
// turns red by it: given the coloring before (ColoringOptions::was_red), the
// chain may only pass vertices that were red there, and taking out vertices
// that were not in the green piece before leaves the green piece joined as
// it was. A path whose way has turned green has no corridor and waits, as
// before. Neighbouring loop vertices need none.
//
// The pieces are found by flood fills that start on both sides of every cut
// and advance in turn, one vertex each; a component is finished as soon as
// one fill is left and it has outgrown every finished piece. So the work is
// bounded by about (pieces) x (the second largest piece): the big side of a
// garment is not walked for a small tangle.
#include "dch/intersection_paths.hpp"
#include "geometry/topology.hpp"

#include <cstdint>
#include <span>
#include <vector>

namespace finesse {

struct Coloring {
    std::vector<uint8_t> red_vertices;      ///< per vertex, 1 if red
    /// Per vertex, the red piece it belongs to, or -1 if green: the pieces
    /// of the flood fills by component and fill, then each loop vertex a
    /// piece of its own.
    std::vector<int32_t> red_piece;
    std::vector<uint8_t> red_edges;         ///< per Topology edge
    std::vector<uint8_t> red_triangles;     ///< per triangle
    std::vector<int32_t> out_most_red_vertices; ///< increasing
    std::vector<int32_t> red_star_triangles;    ///< increasing
    /// The corridors' vertices (above), increasing; each is red.
    std::vector<int32_t> corridor_vertices;
    /// Vertices the flood fills visited (the cost the bound above limits; a
    /// full fill would visit every vertex of every cut component).
    int64_t flood_fill_visits = 0;
};

/// The edges some path of `intersection` crosses an odd number of times
/// (parity per path), sorted: the cut of one intersection's region, as GIA
/// (dch/gia.hpp) floods it. The coloring cuts more (see above).
std::vector<int32_t> cut_edges(const IntersectionPaths& paths, const Intersection& intersection);

struct ColoringOptions {
    /// Color corridors (above); ESEF's coloring does.
    bool ll_corridors = false;
    /// Per vertex, 1 if it was red in the coloring before (the last
    /// analysis's); a corridor passes only such vertices. Empty: there is no
    /// coloring before (the first analysis), and a corridor may pass any
    /// vertex of its path's triangles.
    std::span<const uint8_t> was_red;
};

/// The coloring of `paths` (from trace_intersection_paths on this mesh).
Coloring color_intersections(const Mesh& mesh, const Topology& topology, const IntersectionPaths& paths,
                             const ColoringOptions& options = {});

} // namespace finesse
