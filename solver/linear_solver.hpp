#pragma once
// The linear solve of an implicit step with a factorization reuse policy:
// a fresh CHOLMOD factorization for every system, or conjugate gradients
// preconditioned by the factorization of an earlier system, refactorizing
// only when they do not converge.

#include "solver/cholmod_solver.hpp"
#include "solver/split_cholesky.hpp"

#include <Eigen/SparseCore>

#include <cstdint>
#include <string>

namespace finesse {

/// When a linear solve factorizes its matrix.
enum class FactorizationReuse {
    NEVER,  ///< every solve factorizes its matrix (CHOLMOD) and solves directly
    PCG,    ///< conjugate gradients preconditioned by the held factorization; a fresh one when they fail
};
const char* to_string(FactorizationReuse reuse);
/// "never" | "pcg"; throws finesse::Error naming the known ones.
FactorizationReuse parse_factorization_reuse(const std::string& name);

struct LinearSolveOptions {
    /// docs/benchmarks.md ("Reusing the factorization") measures both on the
    /// benchmark scenes: PCG's trajectories differ from the fresh ones by far
    /// less than the integrator's own error, at a fraction of the cost.
    FactorizationReuse reuse = FactorizationReuse::PCG;
    /// PCG converged when |b - A x| <= pcg_tolerance |b| (2-norms over all
    /// free coordinates; dimensionless). docs/benchmarks.md gives the
    /// trajectory error it leaves.
    double pcg_tolerance = 1e-3;
    /// PCG iterations allowed with the held factorization; when they end
    /// unconverged (or CG breaks down) the matrix is factorized afresh and
    /// solved directly, and that factorization is held from then on.
    int32_t pcg_max_iterations = 20;
    /// A PCG solve that took more than this many iterations makes the next
    /// solve factorize afresh first: the held factorization has aged past
    /// the point where iterating is cheaper than refactorizing (one CHOLMOD
    /// factorization costs about 14 PCG iterations on a T-shirt, see
    /// docs/benchmarks.md). Deterministic: decided by counts, not by clocks.
    int32_t pcg_refactor_iterations = 5;
    /// A system of at least this many rows (three per free vertex) is
    /// factorized in two halves side by side and their separator
    /// (SplitCholesky); a smaller one whole, by one CHOLMOD factorization
    /// (METIS's order, docs/benchmarks.md, "Fill-reducing orderings"). 0
    /// splits every system, a huge value none. Decided by the size, so the
    /// same bits with any thread count.
    int64_t split_rows = 3000;
};

/// What the solves did since reset_counters().
struct LinearSolveCounters {
    int32_t solves = 0;
    int32_t factorizations = 0;     ///< numeric factorizations (the first one included)
    int32_t pcg_iterations = 0;     ///< over all solves, those that ended in a refactorization included
    double factorization_ms = 0;    ///< wall time of the numeric factorizations
    double solve_ms = 0;            ///< wall time of the rest: triangular solves and PCG iterations
    double last_relative_residual = 0;  ///< |b - A x| / |b| of the last PCG solve (0 after a direct one)
};

/// y = A x for a symmetric A with both triangles stored (column j is row j),
/// in parallel over columns; the same bits for any thread count.
Eigen::VectorXd multiply_symmetric(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& x);

/// Solves symmetric positive definite systems A x = b of one sparsity
/// pattern after another under a FactorizationReuse policy. Deterministic:
/// the same bits whatever the thread count (reductions in a fixed order).
/// Not safe to use from two threads at once (CholmodSolver's rule).
class LinearSolver {
public:
    /// Throws finesse::Error for pcg_tolerance outside (0, 1),
    /// pcg_max_iterations < 1, pcg_refactor_iterations < 0 or split_rows < 0.
    explicit LinearSolver(const LinearSolveOptions& options = {});

    /// Solves A x = b (A: square, symmetric, both triangles stored; b: A's
    /// size). With PCG and a held factorization of a matrix of A's size, runs
    /// PCG from x = 0; otherwise, or when PCG does not converge, factorizes A
    /// and solves directly. Errors of the factorization (NotPositiveDefinite,
    /// a non-symmetric or non-finite A) propagate as CholmodSolver throws them.
    Eigen::VectorXd solve(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& b);
    /// The same with PCG started from `guess` (A's size) instead of 0; a
    /// direct solve ignores it.
    Eigen::VectorXd solve(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& b, const Eigen::VectorXd& guess);

    const LinearSolveOptions& options() const { return options_; }
    const LinearSolveCounters& counters() const { return counters_; }
    void reset_counters() { counters_ = {}; }
    int symbolic_analyses() const { return cholesky_.symbolic_analyses(); }
    const SplitCholesky& factorization() const { return cholesky_; }

private:
    /// PCG with the held factorization; false when it did not converge.
    bool pcg(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& b, Eigen::VectorXd& x);
    Eigen::VectorXd solve_from(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& b,
                               const Eigen::VectorXd* guess);

    LinearSolveOptions options_;
    SplitCholesky cholesky_;
    bool stale_ = false;  ///< the next solve factorizes first (pcg_refactor_iterations)
    Eigen::Index factor_size_ = -1;  ///< rows of the held factorization's matrix
    LinearSolveCounters counters_;
};

} // namespace finesse
