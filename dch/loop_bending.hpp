#pragma once
// The loop bending (scene keys dch.loop_bending and dch.loop_bending_rings,
// ESEF only): where a tangle's loop vertices are, the hinges around them
// bend stiffer, which opens the folds that hold an LL between neighbouring
// loop vertices shut (docs/benchmarks.md, "The loop bending"). After the
// thesis's bending boost in the triangle rings around a BLI's loop vertex
// (5.3, footnote 1); BLIs themselves are left to the BLI-Resolver. This file
// finds the hinges; ImplicitSolver::set_bending_boost applies the factor.

#include "dch/intersection_paths.hpp"
#include "geometry/topology.hpp"
#include "solver/rest_state.hpp"

#include <cstdint>
#include <span>
#include <vector>

namespace finesse {

/// Per vertex of the analyzed mesh, 1 if a triangle with it as a corner is
/// within `rings` triangle rings of a loop vertex of an intersection other
/// than a BLI: the loop vertices themselves for rings = 1, and each further
/// ring adds the vertices one mesh edge further out. Empty when there is no
/// such loop vertex. Throws finesse::Error for rings < 1.
std::vector<uint8_t> loop_bending_core(const IntersectionPaths& paths, const Topology& topology, int32_t rings);

/// The loop bending's factor over a run: `base` while the untangling makes
/// progress, growing while it stalls. Progress is a step whose analysis
/// finds fewer intersecting pairs than every step before it did; after each
/// `patience` steps without one the factor is multiplied by `growth`, at
/// most `max`, and the next new fewest count brings it back to `base`.
/// Decided by counts only, so a scene gives the same bytes on any machine.
class LoopBendingSchedule {
public:
    /// Throws finesse::Error unless 1 <= base <= max (finite), growth >= 1
    /// (finite) and patience >= 1.
    LoopBendingSchedule(double base, double growth, int32_t patience, double max);
    /// The factor for the step whose analysis found `pairs` intersecting
    /// pairs (0 or more); call once per step, in step order.
    double next(int64_t pairs);
    /// Steps since the last new fewest count (0 on the step that set it).
    int32_t stalled_steps() const { return stalled_; }

private:
    double base_, growth_, max_;
    int32_t patience_;
    int64_t fewest_ = -1;  ///< -1 before the first step
    int32_t stalled_ = 0;
};

/// The hinges (indices into `hinges`) of a cloth whose vertices start at
/// `offset` in the analyzed mesh that have a triangle with a corner in
/// `core` (loop_bending_core; empty: none).
std::vector<int32_t> loop_bending_hinges(std::span<const Hinge> hinges, std::span<const uint8_t> core,
                                         int32_t offset);

} // namespace finesse
