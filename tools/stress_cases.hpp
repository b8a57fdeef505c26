#pragma once
// The stability suite of issue 17 ("Stress"): small scenes pushed to the
// edges of the engine's settings (time steps from 0.005 to 0.1 s, stretch
// and bending stiffness up to 100x the defaults, sliver and near-zero-area
// rest triangles, pinned vertices moved far in one step, fast obstacles),
// each run step by step with what a stable run must show recorded after
// every step: finite positions and velocities, the total energy against a
// bound argued from the physics of the case, and, with collision handling
// on, no intersecting triangle pairs. tests/engine/stress.cpp asserts on
// these runs; `finesse-bench --stress` prints them as docs/benchmarks.md's
// table 20. The energy bounds are derived in docs/benchmarks.md ("Stability
// under stress") and in stress_cases.cpp.

#include "engine/scene.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace finesse::stress {

/// The integrator's allowance above a case's physical energy bound, as a
/// fraction of the energy the case has to trade (StressCase::energy_scale):
/// the linearised implicit step of a non-convex energy (membrane under
/// compression, bending) is not guaranteed to dissipate, so a stable run may
/// overshoot by a part of what it has; an unstable one grows geometrically
/// per step and crosses any fixed fraction within a few steps.
inline constexpr double ENERGY_SLACK = 0.1;

/// Newton iterations of the suite's nonlinear runs (each with its line
/// search on the incremental potential), next to the default linearised
/// step (1). Chosen by measurement (docs/benchmarks.md table 20): the
/// smallest count with which every case but the stated findings stays within
/// its bound; with 2 the 20 m/s sphere reaches 6,361 J against 31 J.
inline constexpr int32_t NEWTON_ITERATIONS = 3;

/// How a case's energy may legitimately grow.
enum class EnergyBoundKind {
    /// Pins fixed, obstacles (if any) static: nothing does work on the cloth,
    /// so E(t) <= E(0) physically; asserted E(t) <= E(0) + ENERGY_SLACK x scale.
    PASSIVE,
    /// Pins moved at `pin_jump_step` (a teleport: the work done is the jump of
    /// the energy it causes, E after minus E before, measured), passive
    /// before and after: E(t) <= E(last teleport, after) + ENERGY_SLACK x scale.
    PIN_JUMP,
    /// Zero gravity, a cloth at rest and unstretched, no pins, one obstacle
    /// at constant velocity V. In the obstacle's frame (Galilean: the same
    /// physics) nothing does work, so U + K' <= B' = U(0) + m V^2 / 2 there;
    /// back in the world frame K <= (sqrt(K') + sqrt(m / 2) V)^2, so
    /// E = U + K <= (sqrt(B') + sqrt(m / 2) V)^2 (= 2 m V^2 for U(0) = 0:
    /// the whole cloth bounced off the obstacle elastically at 2 V). Asserted
    /// with B' raised by ENERGY_SLACK.
    MOVING_OBSTACLE,
};

struct StressCase {
    std::string name;      ///< short, for the table, e.g. "dt 0.1 s"
    std::string settings;  ///< one line: dt, stiffness factors, mesh, steps, what is special
    LoadedScene scene;     ///< built in memory (no files)
    int32_t steps = 0;
    /// Stepped by ImplicitSolver directly (no collision handling) instead of
    /// a Simulation: Simulation has no call that moves a pin, and a pin
    /// teleport needs one. Otherwise a Simulation with the scene's settings.
    bool solver_only = false;
    int32_t pin_jump_step = -1;             ///< solver_only: before this step the pinned vertices move by pin_jump
    Vec3 pin_jump = Vec3::Zero();           ///< metres
    EnergyBoundKind bound = EnergyBoundKind::PASSIVE;
    double obstacle_speed = 0;              ///< MOVING_OBSTACLE: |V|, m/s
};

/// The cases of docs/benchmarks.md table 20, in its order. `quick`: fewer
/// steps (the test suite's smoke run of the bench).
std::vector<StressCase> stress_cases(bool quick = false);

/// What a run showed, after every step.
struct StressRun {
    int32_t steps_run = 0;
    bool finite = true;                ///< every position and velocity finite after every step run
    int32_t first_non_finite_step = -1;
    std::string error;                 ///< what a step threw (the run stops there), "" if none
    double initial_energy = 0;         ///< J, before the first step
    double max_energy = 0;             ///< J, the largest total energy after any step
    double energy_bound = 0;           ///< J, the case's bound (EnergyBoundKind, with ENERGY_SLACK)
    int32_t max_energy_step = 0;
    /// The energy the case has to trade, J (what ENERGY_SLACK is a fraction
    /// of): PASSIVE and PIN_JUMP: m |g| D (the cloth's weight dropped by its
    /// rest diagonal D) plus the elastic and kinetic energy at the start (for
    /// PIN_JUMP: right after the last jump); MOVING_OBSTACLE: B'.
    double energy_scale = 0;
    double max_speed = 0;              ///< m/s, largest vertex speed after any step
    double mass = 0;                   ///< kg, the cloth's
    /// Largest number, after any checked step (every step at dt >= 0.02 s,
    /// every 0.02 s of simulated time below, and the last), of the cloth's
    /// intersecting triangle pairs with itself (self_intersecting_triangle_pairs)
    /// and with the obstacles (intersecting_triangle_pairs); -1 when not
    /// checked (collision handling off).
    int64_t max_self_pairs = -1, max_obstacle_pairs = -1;
    int64_t unresolved_pairs = 0, administrative_quits = 0;  ///< summed over the steps
    double ms_per_step = 0;            ///< wall time of step() (or assemble + solve + commit), mean
    std::vector<double> energies;      ///< total energy after each step, J
};

/// Runs `c` for its steps (stopping at the first step that throws or leaves
/// something non-finite) with `newton_iterations` (1: the default
/// linearised step) and `threads` worker threads (0: all).
StressRun run_stress_case(const StressCase& c, int32_t newton_iterations = 1, int threads = 0);

/// Markdown table (docs/benchmarks.md table 20): per case, its run with the
/// linearised step (`linearised`) and with NEWTON_ITERATIONS (`newton`).
std::string stress_table(const std::vector<StressCase>& cases, const std::vector<StressRun>& linearised,
                         const std::vector<StressRun>& newton);

} // namespace finesse::stress
