#pragma once
// The energy guard of a tangled step's collision handling.
//
// The step is an operator splitting: the solve lowers the step's
// incremental potential ignoring contact, then the collision response
// changes the end positions, pair by pair, until the motion x0 -> x1 is
// certified (no defended pair comes closer than its minimum separation).
// Nothing bounds the energy that projection leaves. While a tangle is being
// undone (the rest shape ESEF shrank pulling the cloth through contacts it
// cannot leave) it can leave more than the step started with, and that
// compounds from step to step until the system matrix is no longer
// positive definite (docs/benchmarks.md, "The run-away").
//
// The certificate is for the straight motion x0 -> x1 as a whole, so when
// every vertex the response may not move (pinned, obstacle) stays where it
// is over the step, every point x0 + s (x1 - x0), s in [0, 1], is as safe
// as x1: a pair that keeps its distance along the whole segment keeps it
// along any part of it. The guard takes the largest s = 2^-k (k = 0 ..
// MAX_HALVINGS), or else s = 0, whose energy does not exceed the step's
// start, so that no step of collision handling creates energy.

#include "geometry/types.hpp"

#include <cstdint>
#include <functional>
#include <span>

namespace finesse {

struct EnergyGuardReport {
    bool ran = false;
    double scale = 1;          ///< s: the step's motion kept (1: all of it)
    double start_energy = 0;   ///< J, the bound
    double response_energy = 0;  ///< J, at the response's x1
    double end_energy = 0;     ///< J, at x0 + s (x1 - x0)
};

inline constexpr int ENERGY_GUARD_MAX_HALVINGS = 10;

/// Moves x1 to x0 + s (x1 - x0) (entries of x0 and x1 beyond
/// `energy`'s reach included) for the largest s as above; `energy(x)` is
/// the energy of the state that ending the step at x makes, J.
/// Precondition (a broken one throws): x0 and x1 have one size.
EnergyGuardReport guard_energy(std::span<const Vec3> x0, std::span<Vec3> x1, double start_energy,
                               const std::function<double(std::span<const Vec3>)>& energy);

} // namespace finesse
