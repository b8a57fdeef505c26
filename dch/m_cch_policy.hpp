#pragma once
// m-CCH (thesis 4.2.2): the pair policy ESEF gives collision handling.
// Red-red vertex-face and edge-edge pairs may cross (that is how a red
// vertex or edge leaves the tangle); green-green pairs are defended exactly
// as the conventional simulator defends them ("the proposed DCH method does
// not tamper with CCH in a safe region", thesis 2.4); red-green pairs are
// kept eps_RG apart (4.2.3), so green never turns red. A vertex or triangle
// is red as in dch/coloring.hpp; an edge is red if it is a red edge there.
#include "dch/coloring.hpp"
#include "solver/pair_policy.hpp"

namespace finesse {

class MCchPolicy : public PairPolicy {
public:
    /// `topology` is the analyzed mesh's (ids are the collision system's
    /// cloth ids); `green_separation` the conventional thickness, metres;
    /// `red_green_separation` eps_RG, metres.
    MCchPolicy(const Topology& topology, double green_separation, double red_green_separation);

    /// The coloring in force from now on (copied).
    void set_coloring(const Coloring& coloring);

    PairDecision vertex_face(int32_t vertex, int32_t triangle) const override;
    PairDecision edge_edge(int32_t a0, int32_t a1, int32_t b0, int32_t b1) const override;

private:
    PairDecision decide(bool red_a, bool red_b) const;
    bool red_edge(int32_t a, int32_t b) const;

    const Topology& topology_;
    double green_separation_, red_green_separation_;
    std::vector<uint8_t> red_vertices_, red_edges_, red_triangles_;
};

} // namespace finesse
