#pragma once
// A sparse symmetric positive definite solve whose Cholesky factorization is
// split in two halves that factorize side by side: the top level of nested
// dissection (George 1973), each half a CholmodSolver, the separator's Schur
// complement dense (LAPACK).

#include "solver/cholmod_solver.hpp"
#include "solver/matrix_checks.hpp"

#include <Eigen/Dense>
#include <Eigen/SparseCore>

#include <array>
#include <cstdint>
#include <vector>

namespace finesse {

/// Solves A x = b for a sparse symmetric positive definite A, like
/// CholmodSolver, with a factorization that two threads share.
///
/// A's rows, in groups of three when their count allows (a vertex's
/// coordinates), are bisected by a vertex separator (METIS through CHOLMOD's
/// cholmod_bisect) into two halves H1 and H2 that share no entry, and the
/// separator S. In the order [H1 H2 S]
///
///     A = [A11  0   A1s]
///         [ 0  A22  A2s]
///         [As1 As2  Ass].
///
/// Each half with the separator, Mk = [Akk Aks; Ask Ass], is factorized by a
/// CholmodSolver of its own in the order [Hk by METIS, S], so that the last
/// |S| columns of its factor are the Cholesky factor Lk of Ass - Ask Akk^-1
/// Aks. The two run side by side, each on one TBB thread, when CHOLMOD's
/// numeric work may run concurrently (a threaded OpenBLAS; in turn
/// otherwise, with the same results). The separator's Schur complement
///
///     C = Ass - As1 A11^-1 A1s - As2 A22^-1 A2s = L1 L1^T + L2 L2^T - Ass
///
/// is dense and factorized by LAPACK. A solve is a forward solve in each half
/// (side by side), the separator's dense solve, and a backward solve in each
/// half (side by side): the block elimination of A by its separator, exact
/// to rounding, so it solves what CholmodSolver solves (with another order
/// of elimination, so to another rounding).
///
/// Deterministic: the same bits for any thread count. A matrix with fewer
/// rows than `min_rows`, or one whose bisection leaves a half empty, is
/// factorized whole by one CholmodSolver (METIS). Errors as CholmodSolver's:
/// finesse::Error naming the entry for a matrix that is not square, finite
/// and symmetric; NotPositiveDefinite naming a column of A. Not safe to use
/// from two threads at once; non-copyable, movable.
class SplitCholesky {
public:
    /// Throws finesse::Error for min_rows < 0.
    explicit SplitCholesky(int64_t min_rows = 0);
    SplitCholesky(SplitCholesky&&) noexcept;
    SplitCholesky& operator=(SplitCholesky&&) noexcept;
    ~SplitCholesky();

    /// Factorizes A (square, n >= 1, both triangles stored). The bisection
    /// and the halves' symbolic analyses run once per sparsity pattern. After
    /// any throw no factorization is held and the next factorize() starts
    /// afresh.
    void factorize(const Eigen::SparseMatrix<double>& A);
    /// Solves A x = b with the last successful factorize().
    Eigen::VectorXd solve(const Eigen::VectorXd& b) const;

    bool factorized() const { return factorized_; }
    /// Whether the last pattern was split (false: factorized whole).
    bool split() const { return split_; }
    /// The separator's rows of A, in the dense block's order (empty when whole).
    const std::vector<int32_t>& separator() const { return separator_; }
    /// Rows of each half (0 when whole).
    std::array<int64_t, 2> half_rows() const { return {halves_[0].rows, halves_[1].rows}; }
    /// How many patterns were analyzed (bisection and orderings).
    int symbolic_analyses() const { return analyses_; }
    /// How many factorize() calls reached the numeric factorization.
    int numeric_factorizations() const { return factorizations_; }

private:
    /// One half with the separator: its matrix Mk, where each of Mk's values
    /// comes from in A, its factorization and the trailing factor Lk.
    struct Half {
        std::vector<int32_t> order;   ///< A's row of each of Mk's rows: the half's, then the separator's
        int64_t rows = 0;             ///< the half's own rows (the first `rows` of order)
        Eigen::SparseMatrix<double> matrix;   ///< Mk, both triangles
        std::vector<int64_t> source;          ///< A's value index of each of Mk's values
        CholmodSolver solver{Ordering::NATURAL, CholmodSolver::InputChecks::OFF};
        Eigen::MatrixXd trailing;     ///< Lk: the last |S| rows and columns of Mk's factor
        Eigen::MatrixXd product;      ///< Lk Lk^T, lower triangle
    };

    /// A new pattern: the halves (plan_halves) when A is large enough, then
    /// the pattern remembered.
    void analyze(const Eigen::SparseMatrix<double>& A);
    /// The bisection, the halves' orders and matrices, Ass's place in C.
    void plan_halves(const Eigen::SparseMatrix<double>& A);
    void factorize_half(Half& half, const Eigen::SparseMatrix<double>& A);
    void factorize_separator(const Eigen::SparseMatrix<double>& A);

    int64_t min_rows_;
    SparsityPattern pattern_;  ///< the pattern analyzed
    std::vector<Eigen::SparseMatrix<double>::StorageIndex> mirror_;         ///< mirror_indices of it
    bool split_ = false;
    bool factorized_ = false;
    CholmodSolver whole_{Ordering::METIS, CholmodSolver::InputChecks::OFF};
    std::array<Half, 2> halves_;
    std::vector<int32_t> separator_;
    std::vector<std::pair<int64_t, int64_t>> separator_entries_;  ///< (A's value index, column-major index in C) of Ass's lower triangle
    Eigen::MatrixXd schur_;   ///< C's Cholesky factor (lower triangle, LAPACK's dpotrf)
    int analyses_ = 0;
    int factorizations_ = 0;
};

} // namespace finesse
