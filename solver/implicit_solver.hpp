#pragma once
// Implicit time integration of one cloth: backward Euler (Baraff and Witkin
// 1998) and BDF2 (Choi and Ko 2002), both written as the minimisation of an
// incremental potential so that one linearised Newton step is the classic
// scheme and k Newton iterations with a line search are its nonlinear
// solution.

#include "geometry/mesh.hpp"
#include "geometry/topology.hpp"
#include "solver/element_energy.hpp"
#include "solver/linear_solver.hpp"
#include "solver/material.hpp"
#include "solver/rest_state.hpp"

#include <Eigen/SparseCore>

#include <atomic>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace finesse {

enum class Integrator {
    BACKWARD_EULER,  ///< first order, Baraff and Witkin 1998 (linearised implicit step)
    BDF2,            ///< second order, Choi and Ko 2002 (first step: backward Euler)
};
const char* to_string(Integrator integrator);
Integrator parse_integrator(const std::string& name);  ///< "backward-euler" | "bdf2"

struct IntegratorOptions {
    Integrator integrator = Integrator::BACKWARD_EULER;
    /// 1 = the linearised step (one Newton step from x_n); k > 1 = up to k
    /// Newton iterations, each with a backtracking line search on the
    /// incremental potential.
    int32_t newton_iterations = 1;
    /// Newton stops early when no vertex moves more than this in an
    /// iteration, metres.
    double newton_tolerance = 1e-9;
    /// How each Newton iteration's linear system is solved: the
    /// factorization reuse policy (scene key integrator.linear_solve).
    LinearSolveOptions linear_solve;
    /// The element Hessians' PSD treatment (element_energy.hpp). REDUCED is
    /// the engine's; EIGEN (the earlier per-element eigen-decomposition) and
    /// PER_TERM are kept to measure against (not a scene setting).
    HessianProjection projection = HessianProjection::REDUCED;
};

/// Positions and velocities of one cloth, with the previous step's for BDF2.
struct ClothState {
    std::vector<Vec3> x, v;
    std::vector<Vec3> x_previous, v_previous;  ///< empty until one step was taken
};

/// A plane a cloth vertex is not to cross in the coming step: a contact
/// with an obstacle found at the step's start, n . x >= offset.
struct ContactPlane {
    int32_t vertex = 0;
    Vec3 normal = Vec3::UnitZ();  ///< unit, pointing away from the obstacle
    double offset = 0;            ///< metres
};

/// Energies of a state, joules.
struct EnergyReport {
    double membrane = 0, bending = 0, gravity = 0, kinetic = 0;
    double total() const { return membrane + bending + gravity + kinetic; }
};

/// One cloth's implicit solver. Pinned vertices are removed from the system
/// (their rows and columns never exist), not held by springs.
///
/// A step is three phases, each a node of the engine's step graph:
/// assemble() (elements in parallel, then gathered into the matrix in
/// parallel, each entry summing its elements in element order), solve() (the
/// linear solve under the factorization reuse policy, plus any further
/// Newton iterations) and commit() (new x and v). The matrix pattern is built
/// once, at construction; every step writes the values in place.
class ImplicitSolver {
public:
    ImplicitSolver(const Mesh& mesh, std::vector<int32_t> pinned, const Material& material,
                   const IntegratorOptions& options);
    ~ImplicitSolver();
    ImplicitSolver(ImplicitSolver&&) noexcept;

    const Topology& topology() const { return topo_; }
    const RestState& rest() const { return rest_; }
    const std::vector<uint8_t>& is_pinned() const { return pinned_mask_; }

    /// After an edit of mesh.uv_current on `touched` triangles: refresh only
    /// their rest data (and the hinges and masses they touch).
    RestRefresh refresh_rest(const Mesh& mesh, std::span<const int32_t> touched);

    /// Contact planes for the next assemble() and solve(): each adds
    /// 1/2 stiffness m_v (offset - n . x)^2 to the incremental potential
    /// where its vertex is behind it, and stiffness m_v n n^T to the
    /// vertex's block of the system matrix whether or not it is, a penalty
    /// `stiffness` times the vertex's inertia on the normal motion. The
    /// solve thus moves the cloth around vertices an obstacle holds (the
    /// contact constraints of Baraff and Witkin 1998, section 5, as a stiff
    /// normal spring), instead of collision handling stopping them after a
    /// solve that ignored the obstacle while their neighbours keep the
    /// motion solved together with theirs.
    void set_contact_planes(std::vector<ContactPlane> planes, double stiffness);

    void assemble(const ClothState& state, double dt, const Vec3& gravity);
    /// Where pinned vertices are to be at the end of the next assembled step
    /// (a drag): (vertex, position) pairs, pinned vertices only; the others
    /// stay where they are. assemble() puts them there and commit() gives
    /// them the velocity of the move. Kept until set again. Throws
    /// finesse::Error for a vertex that is not pinned or a position that is
    /// not finite.
    void set_pin_targets(std::vector<std::pair<int32_t, Vec3>> targets);
    void solve();
    void commit(ClothState& state);
    /// The end-of-step positions solve() found, before commit(): collision
    /// handling moves them (only free vertices may move).
    std::vector<Vec3>& proposed_positions() { return x_; }

    EnergyReport energy(const ClothState& state, const Vec3& gravity) const;
    /// The energy of the state commit() would make of end positions `x`
    /// (the velocities it would give them) from the step's start `start`.
    EnergyReport committed_energy(std::span<const Vec3> x, const ClothState& start, const Vec3& gravity) const;

    /// One more Newton step of the step's incremental potential, from the
    /// proposed positions, in which a vertex with a non-zero (unit) direction
    /// `held[v]` keeps its position along it and moves only across it (the
    /// constraint filter of Baraff and Witkin 1998, section 5.3;
    /// constraint_filter.hpp), with a backtracking line search. Collision
    /// handling calls it on the positions its response made, the directions
    /// being those of its corrections, so the cloth settles around the
    /// contacts the response imposed (engine/simulation.cpp). The potential
    /// never rises: a step that does not lower it is not taken. Needs
    /// assemble() and solve() of this step first.
    struct Relaxation {
        double step = 0;               ///< line-search step length taken (0: none lowered the potential)
        double potential_before = 0;   ///< the incremental potential at the proposed positions
        double potential_after = 0;    ///< and after the relaxation
    };
    Relaxation relax(std::span<const Vec3> held);

    /// The incremental potential of the step that assemble() prepared, at
    /// positions `x`, and its gradient over the free DOFs (3 per free vertex,
    /// in vertex order). For checks: incremental_gradient() re-evaluates the
    /// elements at `x`, so call it between assemble() and solve() only if the
    /// step is to be re-assembled afterwards.
    double incremental_potential(const std::vector<Vec3>& x) const { return potential(x); }
    Eigen::VectorXd incremental_gradient(const std::vector<Vec3>& x);

    /// The system matrix M + h^2 K + h alpha K0 of the last linear solve (free
    /// DOFs, both triangles stored); its pattern is fixed at construction.
    const Eigen::SparseMatrix<double>& system_matrix() const { return matrix_; }

    /// From the next step on, the hinges `hinges` (indices into
    /// rest().hinges) bend with `factor` times the material's stiffness and
    /// every other hinge with the material's own; factor >= 1. An empty list
    /// restores every hinge. The engine boosts the hinges at the loop
    /// vertices of a tangle (dch.loop_bending, docs/scene-format.md#dch).
    /// Throws finesse::Error for a factor below 1 or not finite, or a hinge
    /// out of range.
    void set_bending_boost(std::span<const int32_t> hinges, double factor);
    /// The hinges bending with a boosted stiffness now.
    int64_t boosted_hinges() const { return boosted_hinges_; }

    int32_t symbolic_analyses() const { return linear_.symbolic_analyses(); }
    int32_t newton_iterations_last_step() const { return iterations_; }
    /// What the last step's linear solves did: numeric factorizations, PCG
    /// iterations, and their wall times (part of solve()): factorization_ms
    /// for the CHOLMOD factorizations, solve_ms for the rest (triangular
    /// solves and PCG iterations).
    const LinearSolveCounters& linear_solve_last_step() const { return linear_.counters(); }
    double factorization_ms_last_step() const { return linear_.counters().factorization_ms; }
    double substitution_ms_last_step() const { return linear_.counters().solve_ms; }

private:
    struct Target;  // x_hat, x_ref, h_eff of the step being taken
    double potential(const std::vector<Vec3>& x) const;
    /// Hinge h's bending stiffness: the material's, times its boost.
    double hinge_bending(std::size_t h) const
    {
        return bending_boost_.empty() ? material_.bending : material_.bending * bending_boost_[h];
    }
    /// Backtracking from the Newton iterate along dx (Armijo, from phi0 with
    /// the directional derivative `slope`): the first step 2^-k (k up to
    /// MAX_LINE_SEARCH_HALVINGS) with sufficient decrease, and the potential there.
    struct Backtracked {
        double step, potential;
    };
    std::optional<Backtracked> backtrack(const Eigen::VectorXd& dx, double phi0, double slope) const;
    double plane_depth(const ContactPlane& p, const std::vector<Vec3>& x) const;  ///< metres behind it, >= 0
    Eigen::VectorXd potential_gradient(const std::vector<Vec3>& x) const;  ///< needs gradient_ at x
    void evaluate(const std::vector<Vec3>& x, bool hessian);
    void evaluate_elements(const std::vector<Vec3>& x, bool hessian);
    void gather(bool hessian);
    void gather_hessian(std::atomic<bool>& non_finite);
    /// Throws finesse::Error naming the first element (triangles, then
    /// hinges) whose last gradient (or Hessian) has a non-finite entry, or
    /// the vertex whose sum of finite terms overflowed.
    [[noreturn]] void check_elements(bool hessian) const;
    /// "vertex V (y, mass M kg; its stiffest element: ..., K N/m; the
    /// cloth's: ..., K N/m)" for column `column` of the system matrix (K: an
    /// element's largest diagonal stiffness at a free vertex, over the three
    /// axes; the cloth's stiffest is named when it is another element).
    std::string describe_column(int64_t column) const;
    int32_t vertex_of_free(int32_t i) const;  ///< the vertex of free vertex i (a search: for error messages)
    void build_pattern();
    void build_gather();
    /// matrix_'s values = M + h^2 K + h alpha K0 from stiffness_ and damping_stiffness_.
    void write_system(double h2, double h_alpha);

    const Mesh& mesh_;
    Topology topo_;
    Material material_;
    IntegratorOptions options_;
    RestState rest_;
    std::vector<uint8_t> pinned_mask_;
    std::vector<std::pair<int32_t, Vec3>> pin_targets_;  ///< set_pin_targets
    std::vector<int32_t> dof_of_vertex_;  ///< free vertex index or -1
    int32_t free_vertices_ = 0;

    // Per-element gradients and Hessians of the last evaluation, flat, in
    // element order: triangle t's Hessian is the column-major 9x9 at
    // 81 t, hinge h's the 12x12 at 144 h.
    std::vector<double> triangle_gradients_, triangle_hessians_;
    std::vector<double> hinge_gradients_, hinge_hessians_;
    std::vector<double> bending_boost_;  ///< per hinge (empty: none boosted); set_bending_boost
    int64_t boosted_hinges_ = 0;

    // The pattern over free DOFs (3x3 blocks, both triangles), fixed at
    // construction. Its blocks are numbered column by column (block column
    // = free vertex j, blocks in row order); block b's entry (r, d) is value
    // outer[3 j + d] + 3 p + r, p its position in the column.
    Eigen::SparseMatrix<double> matrix_;             ///< the system M + h^2 K + h alpha K0
    Eigen::SparseMatrix<double> damping_stiffness_;  ///< K at x_n (same pattern), for the damping term
    Eigen::VectorXd stiffness_;                      ///< K's values at the last evaluation (matrix_'s order)
    std::vector<int32_t> block_column_start_;        ///< per free vertex, its first block; then the block count
    // The gather (each list in element order, which makes every entry's sum
    // the one a serial scatter in element order gives): block b's triangle
    // contributions are triangle_block_[triangle_block_start_[b] ...], the
    // offset of the 3x3 block's first entry in triangle_hessians_; likewise
    // for hinges. A vertex's gradient sums its corners' gradient offsets.
    std::vector<int32_t> triangle_block_start_, triangle_block_;
    std::vector<int32_t> hinge_block_start_, hinge_block_;
    std::vector<int32_t> triangle_corner_start_, triangle_corner_;
    std::vector<int32_t> hinge_corner_start_, hinge_corner_;
    std::vector<std::array<int32_t, 3>> diagonal_slots_;  ///< per free vertex, entries (3i + r, 3i + r)
    LinearSolver linear_;
    // relax(): the filtered system (matrix_'s pattern) and its own
    // factorization, so that the policy's held one stays the step's.
    Eigen::SparseMatrix<double> filtered_;
    SplitCholesky filtered_solver_;
    std::vector<ContactPlane> planes_;  ///< of the step being taken; free vertices only
    double plane_stiffness_ = 0;

    std::unique_ptr<Target> target_;
    std::vector<Vec3> x_;  ///< current Newton iterate
    std::vector<Vec3> guess_;  ///< PCG's start for the first Newton step: dt v_n
    Eigen::VectorXd gradient_;
    int32_t iterations_ = 0;
};

} // namespace finesse
