#pragma once
// Convexification (thesis Appendix C): when an out-most red vertex's fan
// is not TIT-passable and waiting cannot help (nothing else is under an
// operation, so nothing will change its fan), the fan vertices that make
// the fan concave move outward until it is convex; a convex fan lets the
// centre be pulled onto any of its vertices.
//
// A fan vertex makes the fan concave where the ring of the fan turns
// against the fan's winding there (its angle inside the ring is over 180
// degrees). It moves away from the centre along the ray through it to
// CONVEX_MARGIN beyond the line through its two ring neighbours, the
// position where it stops making the concavity; moving it can make its
// neighbours concave in turn, so the passes repeat until none is (each
// move is outward, so the ring only grows). As the thesis says, such a
// move can invert a triangle outside the fan; Esef tests the moved
// vertices' triangles and does not convexify if one inverts.
#include "dch/seam_pull.hpp"
#include "geometry/mesh.hpp"
#include "geometry/topology.hpp"

#include <cstdint>
#include <optional>
#include <vector>

namespace finesse {

/// How far beyond the line through its ring neighbours a moved fan vertex
/// goes, as a share of its distance from the centre to that line.
inline constexpr double CONVEX_MARGIN = 0.05;

/// The moves (whole, from the design uv) that make uv vertex `centre`'s
/// closed fan convex in the design uv; empty if it is convex already;
/// std::nullopt for an open or bow-tie fan, or a degenerate one.
std::optional<std::vector<CompanionMove>> convexify_fan(const Mesh& mesh, const Topology& topology, int32_t centre);

} // namespace finesse
