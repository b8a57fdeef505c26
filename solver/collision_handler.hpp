#pragma once
// Continuous collision handling after the solve, after Bridson, Fedkiw and
// Anderson 2002 ("Robust treatment of collisions, contact and friction for
// cloth animation"): proximity impulses, then iterated collision impulses
// found by CCD, then rigid impact zones (section 7.4), and as the last
// resort vertices held at their start of step. A step that starts with every
// defended pair at least `min_separation` apart ends so.

#include "geometry/broad_phase.hpp"
#include "geometry/types.hpp"
#include "solver/collision_candidates.hpp"
#include "solver/pair_policy.hpp"

#include <memory>
#include <span>
#include <vector>

namespace finesse {

struct CollisionOptions {
    double thickness = 2e-3;              ///< cloth-cloth separation the response aims at, metres
    /// Defended pairs are kept at least this fraction of their separation
    /// apart (the CCD's minimum separation): the response aims at the full
    /// separation so that the next step starts above the minimum.
    double min_separation_fraction = 0.5;
    double friction = 0.3;                ///< Coulomb coefficient, cloth-cloth and cloth-body
    /// Gauss-Seidel passes of proximity impulses over the pairs closer than
    /// their separation (a stack of layers needs several: pushing one layer
    /// off the one below pushes it toward the one above); stops early once
    /// a pass applies none.
    int32_t proximity_iterations = 5;
    int32_t impulse_iterations = 5;       ///< Gauss-Seidel passes of collision impulses
    /// Inelastic impact-zone passes (Harmon et al. 2008; inelastic_projection.hpp)
    /// before the rigid zones: each finds the pairs still colliding, adds
    /// them to their zones' constraints and projects every zone.
    int32_t inelastic_iterations = 10;
    int32_t zone_iterations = 20;         ///< impact-zone passes before the administrative quit
    /// How far a free cloth vertex's broad-phase box reaches beyond its
    /// motion at the start of a step, in cloth inflations (at least
    /// CollisionCandidates::BASE_REACH_ALLOWANCE): more candidates against
    /// fewer box updates. Only the broad phase's work depends on it: the
    /// response takes part pairs by their base boxes and works through them
    /// in pair order, so the result is the same bytes (tested).
    double reach_allowance = CollisionCandidates::BASE_REACH_ALLOWANCE;
};

/// What one call of resolve() did (also part of the step stats).
struct CollisionReport {
    /// The step's candidate pairs (found once; the response's growing boxes add some later).
    int64_t vertex_face_candidates = 0, edge_edge_candidates = 0;
    CandidateReport broad_phase;
    /// Narrow phase, summed over the passes: candidates (re)tested (every
    /// candidate in the first pass, then only those with a vertex whose end
    /// position the previous pass changed), and of those the ones the
    /// conservative filters proved apart without a CCD (collision_filters.hpp)
    /// and the ones that went to the CCD.
    int64_t tests = 0, apart_by_motion = 0, apart_by_plane = 0, ccd_queries = 0;
    /// Parameter boxes the CCD queries examined, and queries that ran out of
    /// their box budget (reported as hits, conservatively).
    int64_t ccd_boxes = 0, ccd_budget_exhausted = 0;
    /// Candidates whose last result was kept because none of their vertices moved.
    int64_t results_kept = 0;
    int32_t proximity_passes = 0;
    int32_t proximity_impulses = 0;
    int32_t collision_impulses = 0;
    int32_t impulse_passes = 0;
    int32_t inelastic_passes = 0;      ///< passes of inelastic impact zones
    int32_t inelastic_zones = 0;       ///< inelastic zones in the last such pass
    int64_t inelastic_sweeps = 0;      ///< Gauss-Seidel sweeps of their projections, summed
    int32_t inelastic_unconverged = 0; ///< projections that ran out of sweeps, summed over the passes
    int32_t zone_passes = 0;
    int32_t zones = 0;              ///< impact zones at the end
    int32_t zone_vertices = 0;      ///< vertices in those zones
    int32_t frozen_vertices = 0;    ///< held at their start of step (last resort)
    int32_t carried_vertices = 0;   ///< carried rigidly with an obstacle (last resort)
    /// The iteration budget ran out and vertices had to be held back: a
    /// frame-rate budget forced the answer (thesis chapter 1).
    bool administrative_quit = false;
    /// Pairs the last resort could not stop: they were already closer than
    /// their minimum separation when the step started (the premise broken),
    /// or the cloth is caught between bodies moving differently.
    int32_t unresolved_pairs = 0;
    /// Candidates that began the step closer than their CCD separation and
    /// were defended at half their start distance instead.
    int64_t close_start_pairs = 0;
    /// Wall time of resolve(), milliseconds, split into the broad phase
    /// (the step's candidates, and those grown boxes add), the narrow phase
    /// (filters and CCD of the candidates, every pass) and the response
    /// (everything else: impulses, impact zones, the hold).
    double broad_phase_ms = 0, narrow_phase_ms = 0, response_ms = 0;
};

/// A rigid motion over one step, x1 = rotation x0 + translation: how a
/// keyframed obstacle moves (identity for a static one).
struct RigidMotion {
    Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
    Vec3 translation = Vec3::Zero();
    Vec3 operator()(const Vec3& p) const { return rotation * p + translation; }
};

/// The rigid motion of an impact zone over a step (Bridson, Fedkiw and
/// Anderson 2002, 7.4): replaces the velocities `v` of the zone's vertices
/// by the rigid motion with their linear and angular momentum about the
/// zone's centre of mass, the centre translating and the zone turning by
/// |omega| dt (a true rotation, so x0 + dt v keeps every distance in the
/// zone). A zone holding a vertex of zero inverse mass (pinned, obstacle)
/// has infinite mass: it moves by `anchor` (an obstacle's motion; the
/// identity, not at all, for a pinned vertex).
void move_rigidly(std::span<const int32_t> zone, const std::vector<Vec3>& x0, const std::vector<double>& inverse_mass,
                  double dt, std::vector<Vec3>& v, const RigidMotion& anchor = {});

class CollisionHandler {
public:
    /// Vertices [0, cloth_vertices) are cloth, the rest obstacle vertices;
    /// `triangles` holds the cloth's triangles first (ids [0, cloth_triangles)),
    /// then the obstacles', all in the combined vertex numbering.
    /// `obstacle_thickness` is the cloth-body separation.
    /// `obstacle_vertex_counts`: how many vertices each rigid obstacle has,
    /// in order after the cloth's (empty: every vertex after the cloth's
    /// belongs to one obstacle). Each obstacle's motion over a step is fitted
    /// to its x0 -> x1 (Kabsch), so the hold can carry cloth with it.
    CollisionHandler(std::vector<Tri> triangles, int32_t cloth_triangles, int32_t cloth_vertices,
                     double obstacle_thickness, const CollisionOptions& options,
                     std::vector<int32_t> obstacle_vertex_counts = {});
    ~CollisionHandler();
    CollisionHandler(CollisionHandler&&) noexcept;
    CollisionHandler& operator=(CollisionHandler&&) noexcept;

    /// Moves the end positions `x1` (and so the step's velocities (x1 - x0) /
    /// dt) until no defended pair comes closer than its minimum separation
    /// during the step x0 -> x1. `inverse_mass` is 0 for pinned cloth vertices
    /// and for obstacle vertices (whose x1 is never changed; an obstacle's
    /// x0 -> x1 must be rigid).
    ///
    /// The last resort, when the budget is spent, stops the cloth vertices of
    /// the pairs still colliding: a vertex whose pair involves an obstacle,
    /// or a vertex already carried by one, is carried rigidly with that
    /// obstacle; any other is held at x0. Carried and held vertices keep
    /// their distances to what carries or holds them, so this ends with no
    /// pair colliding unless the cloth is caught between two bodies that
    /// move differently (two obstacles, or an obstacle and a pinned vertex):
    /// those pairs are left and counted as `unresolved_pairs`.
    ///
    /// Not const: it keeps the broad phase's trees of static obstacles from
    /// call to call.
    CollisionReport resolve(const std::vector<Vec3>& x0, std::vector<Vec3>& x1, const std::vector<double>& inverse_mass,
                            const PairPolicy& policy, double dt);

    /// Builds the broad phase's obstacle trees for the obstacles' motion
    /// x0 -> x1 over the coming step (obstacle vertices only, in order), or
    /// keeps them if they are of that motion already; resolve() does it
    /// itself otherwise (CollisionCandidates::prepare_obstacles). Touches
    /// nothing the cloth's assembly and solve use, so it can run beside them.
    void prepare_obstacles(std::span<const Vec3> x0, std::span<const Vec3> x1);

    /// Candidate vertex-face and edge-edge pairs whose swept boxes (over
    /// x0 -> x1, the cloth's grown by the largest separation) overlap,
    /// in the broad phase's order (CollisionCandidates::candidates()); exposed
    /// for tests.
    using Candidate = CollisionCandidate;
    std::vector<Candidate> candidates(const std::vector<Vec3>& x0, const std::vector<Vec3>& x1,
                                      const std::vector<double>& inverse_mass, const PairPolicy& policy) const;

    const CollisionOptions& options() const { return options_; }

private:
    class Resolution;
    struct Workspace;

    std::vector<Tri> triangles_;
    int32_t cloth_triangles_, cloth_vertices_;
    double obstacle_thickness_;
    CollisionOptions options_;
    std::vector<int32_t> obstacle_start_;  ///< first vertex of each obstacle, then the end (empty: one obstacle)
    CollisionCandidates broad_phase_;
    std::unique_ptr<Workspace> workspace_;  ///< the resolutions' per-candidate and per-vertex arrays, kept from step to step
};

} // namespace finesse
