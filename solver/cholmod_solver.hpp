#pragma once
// Sparse symmetric positive definite solve: CHOLMOD's supernodal Cholesky
// (through Eigen::CholmodSupernodalLLT) behind a small RAII wrapper. The
// CHOLMOD and Eigen/CholmodSupport headers stay in the .cpp.

#include "geometry/error.hpp"

#include <Eigen/SparseCore>

#include <Eigen/Dense>

#include <cstdint>
#include <initializer_list>
#include <memory>
#include <string>

namespace finesse {

/// Thrown when CHOLMOD finds the matrix not (numerically) positive definite:
/// a pivot of the Cholesky factorization is zero or negative.
class NotPositiveDefinite : public Error {
public:
    /// `column`: where the factorization failed, in the matrix's own
    /// numbering (0-based), or -1 when CHOLMOD did not say.
    explicit NotPositiveDefinite(const std::string& message, int64_t column = -1) : Error(message), column_(column) {}
    int64_t column() const { return column_; }

private:
    int64_t column_;
};

/// The fill-reducing ordering of CHOLMOD's symbolic analysis (CHOLMOD user
/// guide, cholmod_analyze and Common->method). docs/benchmarks.md, "Fill-reducing
/// orderings", measures them on cloth matrices: METIS gives the fastest
/// numeric factorization there, hence the default.
enum class Ordering {
    CHOLMOD_DEFAULT,  ///< CHOLMOD's own choice: AMD, and METIS as well when AMD's fill looks poor; the better is kept
    AMD,              ///< approximate minimum degree (Amestoy, Davis and Duff 1996)
    METIS,            ///< METIS_NodeND nested dissection (Karypis and Kumar 1998)
    NESDIS,           ///< CHOLMOD's own nested dissection (METIS bisections, CCOLAMD on the separators)
    NATURAL,          ///< the matrix's own order, not postordered: for a caller that ordered it (SplitCholesky)
};
const char* to_string(Ordering ordering);
/// "cholmod-default" | "amd" | "metis" | "nesdis" | "natural"; throws finesse::Error naming the known ones.
Ordering parse_ordering(const std::string& name);

/// What the last symbolic analysis found (zeros before the first).
struct CholmodAnalysis {
    std::string ordering;        ///< the ordering CHOLMOD used (for CHOLMOD_DEFAULT: the one it picked)
    double factor_nonzeros = 0;  ///< entries of L
    double flops = 0;            ///< floating-point operations of one numeric factorization
    double ms = 0;               ///< wall time of the analysis, milliseconds
};

/// Solves A x = b for a sparse symmetric positive definite A with CHOLMOD's
/// supernodal LL^T (Eigen::CholmodSupernodalLLT) under the fill-reducing
/// ordering given at construction.
///
/// The symbolic analysis runs once per sparsity pattern, the numeric
/// factorization once per factorize() call: the solver remembers the pattern
/// it analyzed (outer and inner index arrays) and re-analyzes, and counts it,
/// only when a factorize() call brings a different one.
///
/// CHOLMOD's own printing is switched off; problems reach the caller only as
/// exceptions. One solver is not safe to use from two threads at once, not
/// even for two concurrent solve() calls (CHOLMOD keeps its workspace in the
/// solver). Different solvers may be used from different threads at once.
/// Their symbolic analyses take turns behind one process-wide lock, and so
/// do their numeric factorizations and solves unless the process's BLAS is
/// an OpenBLAS built for threads (pthreads or OpenMP), which is safe to call
/// concurrently; the serial OpenBLAS is not (docs/benchmarks.md, table 19,
/// measures the Debian BLAS builds). CHOLMOD's OpenMP loops, and an OpenMP
/// BLAS, run on the calling thread during its calls. Non-copyable;
/// movable (a moved-from solver is like a new one with the same ordering).
class CholmodSolver {
public:
    /// Whether factorize() checks its matrix (finite, symmetric). OFF is for
    /// a caller that checked the matrix it was built from (SplitCholesky).
    enum class InputChecks { ON, OFF };

    /// factorize() accepts A as symmetric when |A(i,j) - A(j,i)| <=
    /// SYMMETRY_TOLERANCE * max|A| for every entry; relative to the largest
    /// magnitude in A, so the test does not depend on the matrix's units. Only
    /// the lower triangle is passed to CHOLMOD.
    static constexpr double SYMMETRY_TOLERANCE = 1e-12;

    explicit CholmodSolver(Ordering ordering = Ordering::METIS, InputChecks checks = InputChecks::ON);
    ~CholmodSolver();
    CholmodSolver(const CholmodSolver&) = delete;
    CholmodSolver& operator=(const CholmodSolver&) = delete;
    CholmodSolver(CholmodSolver&&) noexcept;
    CholmodSolver& operator=(CholmodSolver&&) noexcept;

    /// Factorizes A: square n x n, n >= 1, both triangles stored, compressed or
    /// not. Before calling CHOLMOD it checks, and throws finesse::Error naming
    /// the first offending entry (row, column, value) if, A is not square, has
    /// a non-finite entry, or is not symmetric to SYMMETRY_TOLERANCE. Throws
    /// NotPositiveDefinite if CHOLMOD finds a non-positive pivot; the message
    /// and column() name the column of A (original numbering) where the
    /// factorization failed. Throws finesse::Error if CHOLMOD itself fails (e.g. out of
    /// memory). After any throw no factorization is held (solve() throws) but
    /// the solver is usable: the next factorize() starts afresh, re-using the
    /// analysis if the pattern is the analyzed one.
    void factorize(const Eigen::SparseMatrix<double>& A);

    /// Solves A x = b with the matrix of the last successful factorize().
    /// b has n entries. Throws finesse::Error if there is no factorization, if
    /// b has the wrong size or a non-finite entry, or if x is not finite.
    Eigen::VectorXd solve(const Eigen::VectorXd& b) const;

    /// The two halves of solve(), for a caller that works between them: with
    /// the factorization P A P^T = L L^T, solve_lower returns L^-1 P b and
    /// solve_upper P^T L^-T y. solve_upper(solve_lower(b)) is solve(b) to
    /// rounding. The same checks and errors as solve().
    Eigen::VectorXd solve_lower(const Eigen::VectorXd& b) const;
    Eigen::VectorXd solve_upper(const Eigen::VectorXd& y) const;

    /// The last k rows and columns of L (in the factor's order: with
    /// Ordering::NATURAL, the matrix's last k), dense, lower triangular.
    /// Throws finesse::Error without a factorization or for k outside [0, n].
    Eigen::MatrixXd trailing_factor(Eigen::Index k) const;

    /// Whether a factorization is held (the last factorize() succeeded).
    bool factorized() const;

    Ordering ordering() const;
    /// How many symbolic analyses (orderings) have run: one per new pattern.
    int symbolic_analyses() const;
    /// How many numeric factorizations have run, including those that found
    /// the matrix not positive definite.
    int numeric_factorizations() const;
    /// The last symbolic analysis.
    CholmodAnalysis analysis() const;

private:
    Eigen::VectorXd apply(const char* who, std::initializer_list<int> systems, const Eigen::VectorXd& b) const;

    struct Impl;
    Ordering ordering_;
    InputChecks checks_;
    std::unique_ptr<Impl> impl_;
};

} // namespace finesse
