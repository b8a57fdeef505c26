#pragma once
// A running scene: each time step is a TBB flow graph of nodes
// ([intersection analysis -> DCH schedule ->] rest refresh -> assembly ->
// solve -> collision -> commit), timed node by node. The bracketed nodes run
// when the scene's DCH method is not "none" (thesis Figure 2.2(b)): the
// schedule node is the method's update through the untangling seam
// (dch/untangler.hpp), and the rest refresh is then the fan re-mesh of its uv
// edits.

#include "dch/intersection_analysis.hpp"
#include "dch/untangler.hpp"
#include "engine/scene.hpp"
#include "solver/energy_guard.hpp"
#include "solver/implicit_solver.hpp"
#include "solver/obstacle_contacts.hpp"

#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace finesse {

struct SimulationOptions {
    /// Worker threads for the whole process (tbb::global_control); 0 = all cores.
    int32_t threads = 0;
};

/// The green check (the step graph's `green_check` node, for a method that
/// claims green stays green: ESEF): the coloring of the step's outcome
/// against the coloring at its start.
struct GreenCheckReport {
    bool ran = false;              ///< false: skipped (nothing intersected at the start, or the method claims nothing)
    int64_t redos = 0;             ///< collision handling redone with more pairs guarded
    int64_t guarded_vertices = 0;  ///< vertices whose red-red pairs the last redo guarded
    int64_t turned_red = 0;        ///< vertices green at the start and red in the accepted outcome
};

/// Where a step's intersection analysis came from.
enum class AnalysisSource {
    RAN,          ///< the analysis ran on the start-of-step positions
    GREEN_CHECK,  ///< the last step's green check had analyzed these very positions
    CLEAN_START,  ///< skipped: the start is proven intersection-free (dch.analysis_every)
};

/// "ran", "green_check", "clean_start".
const char* to_string(AnalysisSource source);

/// What untangling did in one step (present when the scene's DCH method is
/// not "none").
struct DchStepReport {
    bool enabled = false;
    int64_t intersecting_pairs = 0;
    int64_t paths = 0;
    std::map<std::string, int64_t> intersections_by_type;  ///< all seven types, zeros included
    int64_t red_vertices = 0;
    int64_t out_most_red_vertices = 0;
    int64_t red_star_triangles = 0;
    int64_t corridor_vertices = 0; ///< red as LL corridors (dch/coloring.hpp)
    int64_t boosted_hinges = 0;    ///< hinges bending with dch.loop_bending's boost this step
    double loop_bending_factor = 1; ///< the boost they bend with (LoopBendingSchedule); 1 when none is boosted
    AnalysisSource analysis_source = AnalysisSource::RAN;
    IntersectionAnalysisTimings analysis;  ///< the analysis node's stages (zero when skipped at a clean start)
    /// The method's own counters (ESEF's pulls, shrinks, ...; GIA's regions,
    /// ...), all zero when its update was skipped.
    UntanglerCounters counters;
    GreenCheckReport green_check;
};

/// What the relaxation after the response did on a tangled step (scene key
/// collision.relax_response).
struct RelaxationReport {
    bool ran = false;
    int64_t held_vertices = 0;      ///< vertices the response had moved, held along its corrections
    double potential_drop = 0;      ///< how much the relaxation lowered the cloths' incremental potentials, summed
    double first_response_ms = 0;   ///< wall time of the response before it (`collision` reports the one after)
    double solve_ms = 0;            ///< wall time of the relaxation's assembly, factorization, solve and line search
};

/// What one step did; one line of stats.jsonl (docs/stats.md).
struct StepStats {
    int64_t step = 0;       ///< steps taken so far (1 after the first)
    double time = 0;        ///< simulated time at the end of the step, s
    std::vector<std::pair<std::string, double>> node_ms;  ///< wall time per graph node, in graph order
    EnergyReport energy;    ///< at the end of the step, summed over cloths
    double max_velocity = 0;  ///< m/s, over all vertices
    RestRefresh refreshed;    ///< rest data recomputed after uv edits
    int32_t newton_iterations = 0;   ///< summed over cloths
    int32_t symbolic_analyses = 0;   ///< CHOLMOD symbolic analyses so far, summed over cloths
    int64_t contact_planes = 0;            ///< obstacle contact planes the solve saw, summed over cloths
    int32_t factorizations = 0;      ///< CHOLMOD numeric factorizations this step, summed over cloths
    int32_t pcg_iterations = 0;      ///< PCG iterations this step (factorization reuse), summed over cloths
    CollisionReport collision;             ///< what collision handling did (zero if disabled)
    RelaxationReport relaxation;           ///< on a tangled step with collision.relax_response
    EnergyGuardReport energy_guard;        ///< on a tangled step with collision.energy_guard
    double energy_guard_ms = 0;            ///< the guard's wall time (its energy evaluations)
    std::map<std::string, int64_t> skips;  ///< nodes that had nothing to do this step
    DchStepReport dch;
};

class Simulation {
public:
    explicit Simulation(LoadedScene scene, const SimulationOptions& options = {});
    ~Simulation();

    /// Runs one time step of scene.dt and returns its stats. A step that
    /// cannot be taken throws finesse::Error (NotPositiveDefinite when the
    /// system matrix is not positive definite) with one line naming the
    /// step, the cloth and the element: `step 12: /cloths/0: hinge 99
    /// (vertices 41, 58, 40, 59): bending gradient is not finite`. Nothing
    /// is committed then: the cloths' positions and velocities, the step
    /// count and the last stats are as before the step (a DCH method's uv
    /// edits of that step stay).
    const StepStats& step();

    int64_t steps_taken() const { return stats_.step; }
    /// True on the scene's first collision.self_collision_after steps (a
    /// tangle maker): cloth-cloth pairs pass through and DCH waits.
    bool making_tangles() const { return stats_.step <= scene_.scene.collision.self_collision_after; }
    double time() const { return stats_.time; }
    const Scene& scene() const { return scene_.scene; }
    int32_t cloth_count() const { return static_cast<int32_t>(cloths_.size()); }
    const Mesh& cloth_mesh(int32_t cloth) const { return scene_.cloths.at(cloth); }
    const ClothState& cloth_state(int32_t cloth) const { return cloths_.at(cloth).state; }
    const ImplicitSolver& cloth_solver(int32_t cloth) const { return *cloths_.at(cloth).solver; }

    /// Moves uv vertex `uv_vertex` of `cloth` to `uv` (uv_current; the design
    /// uv_original is kept). The rest data of its triangles are refreshed at
    /// the start of the next step, and only theirs.
    void set_uv(int32_t cloth, int32_t uv_vertex, const Vec2& uv);

    /// Replaces the collision pair policy (the default defends every pair at
    /// the cloth thickness). Cloth vertex and triangle ids in the policy's
    /// calls are in the cloths' concatenated numbering (cloth 0 first).
    /// Throws when the scene has a DCH method: the method owns the policy
    /// (m-CCH for ESEF).
    void set_pair_policy(std::unique_ptr<PairPolicy> policy);

    /// Positions of obstacle `obstacle`'s vertices at `time`.
    std::vector<Vec3> obstacle_positions(int32_t obstacle, double time) const;

    /// The intersection analysis of the last step's start-of-step positions
    /// (of all cloths together, in the concatenated numbering), or null when
    /// the DCH method is none. After a step that skipped it at a clean start
    /// (StepStats::dch.analysis_source), the last analysis that ran, which
    /// found no intersection.
    const IntersectionAnalysis* last_analysis() const;

    /// The scene's untangling method (its state after the last step), or
    /// null when the DCH method is none.
    const Untangler* untangler() const;

    /// The uv the DCH method works on (uv_current of all cloths, in the
    /// concatenated numbering of last_analysis()); empty when the DCH method
    /// is none. The method's edits and set_uv's both land here and in the
    /// cloths' meshes alike.
    std::span<const Vec2> untangling_uv() const;

private:
    /// Every obstacle's vertices at the step's start and end, concatenated.
    struct ObstacleMotion {
        int64_t step = -1;  ///< the step they are of
        std::vector<Vec3> x0, x1;
    };
    /// This step's, computed by the first node that asks (contact_planes,
    /// obstacle_trees and collision run one after the other, never at once).
    const ObstacleMotion& obstacle_motion();

    /// A drag's vertices and where they started (scene.hpp, PinDrag).
    struct Drag {
        const PinDrag* spec = nullptr;
        std::vector<Vec3> start;  ///< per spec->vertices
    };
    struct Cloth {
        std::unique_ptr<ImplicitSolver> solver;
        ClothState state;
        std::vector<Drag> drags;
        std::vector<int32_t> dirty_triangles;  ///< sorted, unique after refresh
        std::vector<std::vector<int32_t>> uv_vertex_triangles;
    };
    struct Graph;
    struct Dch;

    /// The cloth's drags' targets at the end of this step, to its solver.
    void move_drags(Cloth& cloth) const;
    void find_contact_planes();
    void handle_collisions();
    /// Collision handling of the motion x0 -> x1 (every cloth, then every
    /// obstacle); the result becomes the cloths' proposed positions.
    void resolve_collisions(const std::vector<Vec3>& x0, std::vector<Vec3> x1, const std::vector<double>& inverse_mass,
                            const PairPolicy& policy);
    /// The stages after the response on a tangled step (scene.hpp,
    /// CollisionSpec): x1 is the response's, `solved` the solve's.
    void relax_after_response(const std::vector<Vec3>& x0, const std::vector<Vec3>& solved, std::vector<Vec3>& x1,
                              const std::vector<double>& inverse_mass, const PairPolicy& policy);
    void guard_step_energy(const std::vector<Vec3>& x0, std::vector<Vec3>& x1, const std::vector<double>& inverse_mass);
    /// set_uv without marking the cloth edited from outside (the DCH
    /// method's own edits).
    void edit_uv(int32_t cloth, int32_t uv_vertex, const Vec2& uv);
    void analyze_intersections_node();
    void dch_schedule_node();
    /// dch.loop_bending: boosts the bending of the hinges around the loop
    /// vertices of the step's analysis (dch/loop_bending.hpp; BLIs left
    /// out) and restores every other hinge's.
    void boost_loop_bending();
    void green_check_node();

    LoadedScene scene_;
    std::vector<Cloth> cloths_;
    std::unique_ptr<CollisionHandler> collisions_;
    std::unique_ptr<ObstacleContacts> contacts_;  ///< null without obstacles, collisions or contact stiffness
    std::unique_ptr<PairPolicy> policy_;
    std::vector<int32_t> cloth_vertex_offset_;  ///< per cloth, then the total
    StepStats stats_;
    std::unique_ptr<Dch> dch_;
    std::unique_ptr<Graph> graph_;
    ObstacleMotion obstacle_motion_;  ///< see obstacle_motion()
};

} // namespace finesse
