#pragma once
// m-CCH (thesis 4.2.2): the pair policy ESEF gives collision handling.
// Red-red vertex-face and edge-edge pairs may cross (that is how a red
// vertex or edge leaves the tangle); green-green pairs are defended exactly
// as the conventional simulator defends them ("the proposed DCH method does
// not tamper with CCH in a safe region", thesis 2.4); red-green pairs are
// kept eps_RG apart (4.2.3), so green never turns red. A vertex or triangle
// is red as in dch/coloring.hpp; an edge is red if it is a red edge there.
//
// One refinement of the thesis's rule: a red-red pair inside one red piece
// (a vertex of each in the same piece) may cross only at the intersection,
// where the finesses of 4.2.3 happen: a vertex and a triangle that a
// triangle of the vertex intersects (the VT finesse: an edge of the vertex
// pierces it; or, at a loop vertex, a triangle of the vertex meets it along
// a segment from their shared vertex), or two edges with intersecting
// triangles (the EE finesse: an edge and an edge of the triangle it
// pierces). Any other crossing inside a piece takes no primitive across the
// intersection path, it only folds the piece through itself (a red strip
// that buckles while it is pulled back), and so makes new intersections;
// such pairs are defended as green-green pairs are.
//
// A second refinement, the fan rule: a red-red pair whose two primitives
// both lie in the fan of one green vertex (a neighbour of the vertex and a
// triangle of it; two edges of its triangles) is defended. Such a crossing
// makes two triangles of the fan intersect along a segment from the vertex,
// which makes the vertex a loop vertex, and so red (dch/coloring.hpp): the
// thesis's rule lets a green vertex turn red this way without crossing
// anything. The finesses rarely need such a crossing (a subject leaves
// through the other layer, not through its target's fan); a tangle that can
// only be undone inside a green vertex's fan stalls instead (exploded seeds
// 15, 40 and 44: an LL whose loop vertex lies folded over a triangle of its
// neighbour, in a green vertex's fan; docs/benchmarks.md, "The LL stall").
// Exempting such finesse pairs untangles them but turns green vertices red
// (measured there). The rule cannot tell the crossings that would make a
// loop vertex from those that would undo one without the geometry after the
// crossing. FanRule::PREDICTED looks at that geometry as the step's solve
// proposes it: a finesse pair (the crossing takes away an intersection it
// is at) may cross unless, at the solve's end positions, a triangle of the
// green vertex holding the one side meets a triangle of the same vertex
// holding the other beyond the vertex (exactly, mesh_triangles_intersect),
// which is what makes the vertex a loop vertex. The prediction can be
// wrong (the response changes the end positions), so it is meant to run
// with the green guard at VERTICES, which redoes a step whose outcome turns
// a green vertex red with those pairs defended.
//
// The guard, a safety net: where the conditions of dch/coloring.hpp's
// argument fail (a BLI in the component, a green piece of at most half of
// it, a pair collision handling could not stop), a green vertex can still
// turn red; the engine checks each step's outcome and, with a green guard
// set, redoes the step's collision handling with the red-red pairs around
// such vertices defended as green-green ones (guard()).
#include "dch/coloring.hpp"
#include "dch/settings.hpp"
#include "solver/pair_policy.hpp"

#include <algorithm>
#include <array>
#include <initializer_list>
#include <span>
#include <utility>
#include <vector>

namespace finesse {

class MCchPolicy : public PairPolicy {
public:
    /// `topology` is the analyzed mesh's (ids are the collision system's
    /// cloth ids); `green_separation` the conventional thickness, metres;
    /// `red_green_separation` eps_RG, metres.
    /// `fan_rule`: see the header comment.
    MCchPolicy(const Topology& topology, double green_separation, double red_green_separation,
               FanRule fan_rule = FanRule::STRICT);

    /// The coloring in force from now on, and the intersecting triangle
    /// pairs of the analysis it came from (both copied; without the pairs,
    /// no red-red pair inside one piece may cross).
    void set_coloring(const Coloring& coloring, std::span<const IndexPair> intersecting = {});

    /// Until the next set_coloring: every red-red pair with a vertex within
    /// `rings` mesh edges of one of `vertices` is defended as green-green
    /// pairs are; `rings` < 0 guards every vertex. Guards accumulate.
    /// Returns the number of vertices guarded now.
    int64_t guard(std::span<const int32_t> vertices, int rings);

    PairDecision vertex_face(int32_t vertex, int32_t triangle) const override;
    PairDecision edge_edge(int32_t a0, int32_t a1, int32_t b0, int32_t b1) const override;
    double max_separation() const override { return std::max(green_separation_, red_green_separation_); }

    /// No vertex is red: every pair is defended at the green separation, as
    /// the conventional policy defends it.
    bool all_green() const;

    /// The end positions the step's solve proposes (positions in the
    /// topology's numbering, more after them ignored), which the predicted
    /// fan rule looks at. Copied (kept only by that rule); in force until the
    /// next call.
    void set_end_positions(std::span<const Vec3> x1);

private:
    PairDecision decide(bool red_a, bool red_b) const;
    /// Is edge `e` (an id of the topology's, -1 for none) red?
    bool red_edge(int32_t e) const;
    /// The fan rule: is there a green vertex with `vertex` among its
    /// neighbours and `triangle` among its triangles?
    bool in_green_fan(int32_t vertex, int32_t triangle) const;
    /// The fan rule: is there a green vertex whose triangles hold both
    /// edges (ids of the topology's)?
    bool edges_in_green_fan(int32_t edge_a, int32_t edge_b) const;
    /// The predicted fan rule's exemption of a red-red pair inside a green
    /// vertex's fan: the pair is a finesse pair (a triangle of one side
    /// intersects a triangle of the other; for a vertex, one of its own
    /// triangles against `triangle`), and at the end positions no two
    /// triangles of one green vertex, one holding each side, meet beyond
    /// that vertex (the crossing would not make it a loop vertex).
    bool finesse_may_cross(std::span<const int32_t> triangles_a, std::span<const int32_t> triangles_b) const;
    /// The three corners of `triangle`.
    std::array<int32_t, 3> corners(int32_t triangle) const;
    /// Do triangles `a` and `b` intersect?
    bool intersect(int32_t a, int32_t b) const;
    /// Does a triangle of `a` intersect one of `b`?
    bool any_intersect(std::span<const int32_t> a, std::span<const int32_t> b) const;
    /// Does a vertex of `a` lie in the same red piece as a vertex of `b`?
    bool same_piece(std::initializer_list<int32_t> a, std::initializer_list<int32_t> b) const;
    /// Is any of `vertices` guarded?
    bool guarded(std::initializer_list<int32_t> vertices) const;

    const Topology& topology_;
    double green_separation_, red_green_separation_;
    std::vector<uint8_t> red_vertices_, red_edges_, red_triangles_;
    std::vector<int32_t> red_piece_;
    std::vector<uint8_t> guarded_;  ///< per vertex; empty: none guarded
    bool guard_all_ = false;
    std::vector<IndexPair> intersecting_;  ///< intersecting triangle pairs, both orders, sorted
    FanRule fan_rule_;
    std::vector<Vec3> end_positions_;      ///< set_end_positions
};

} // namespace finesse
