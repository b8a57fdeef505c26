#include "solver/linear_solver.hpp"

#include "geometry/error.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <chrono>
#include <cmath>

namespace finesse {

namespace {

/// Entries per chunk of the deterministic reductions: the chunks, and so the
/// order of the additions, depend only on the vector's length.
constexpr std::size_t REDUCTION_GRAIN = 4096;

double dot(const Eigen::VectorXd& a, const Eigen::VectorXd& b)
{
    const auto n = static_cast<std::size_t>(a.size());
    return tbb::parallel_deterministic_reduce(
        tbb::blocked_range<std::size_t>(0, n, REDUCTION_GRAIN), 0.0,
        [&](const tbb::blocked_range<std::size_t>& r, double sum) {
            for (std::size_t i = r.begin(); i != r.end(); ++i) sum += a[static_cast<Eigen::Index>(i)] * b[static_cast<Eigen::Index>(i)];
            return sum;
        },
        [](double x, double y) { return x + y; });
}

double milliseconds_since(std::chrono::steady_clock::time_point start)
{
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

} // namespace

const char* to_string(FactorizationReuse reuse) { return reuse == FactorizationReuse::PCG ? "pcg" : "never"; }

FactorizationReuse parse_factorization_reuse(const std::string& name)
{
    if (name == "never") return FactorizationReuse::NEVER;
    if (name == "pcg") return FactorizationReuse::PCG;
    throw Error("unknown factorization reuse '" + name + "' (known: never, pcg)");
}

Eigen::VectorXd multiply_symmetric(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& x)
{
    Eigen::VectorXd y(A.cols());
    const auto* outer = A.outerIndexPtr();
    const auto* inner = A.innerIndexPtr();
    const double* values = A.valuePtr();
    const bool compressed = A.isCompressed();
    tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, A.cols(), 256), [&](const auto& range) {
        for (Eigen::Index j = range.begin(); j != range.end(); ++j) {
            const auto end = compressed ? outer[j + 1] : outer[j] + A.innerNonZeroPtr()[j];
            double sum = 0;
            for (auto k = outer[j]; k < end; ++k) sum += values[k] * x[inner[k]];
            y[j] = sum;
        }
    });
    return y;
}

// split_rows < 0 is refused by SplitCholesky's constructor, before this body.
LinearSolver::LinearSolver(const LinearSolveOptions& options) : options_(options), cholesky_(options.split_rows)
{
    if (!(options.pcg_tolerance > 0 && options.pcg_tolerance < 1))
        throw Error("linear solve: pcg_tolerance must be in (0, 1)");
    if (options.pcg_max_iterations < 1) throw Error("linear solve: pcg_max_iterations must be >= 1");
    if (options.pcg_refactor_iterations < 0) throw Error("linear solve: pcg_refactor_iterations must be >= 0");
}

Eigen::VectorXd LinearSolver::solve(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& b)
{
    return solve_from(A, b, nullptr);
}

Eigen::VectorXd LinearSolver::solve(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& b,
                                    const Eigen::VectorXd& guess)
{
    if (guess.size() != A.rows())
        throw Error("LinearSolver::solve: initial guess has " + std::to_string(guess.size()) +
                    " entries, the matrix has " + std::to_string(A.rows()) + " rows");
    return solve_from(A, b, &guess);
}

Eigen::VectorXd LinearSolver::solve_from(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& b,
                                         const Eigen::VectorXd* guess)
{
    ++counters_.solves;
    counters_.last_relative_residual = 0;
    if (b.size() != A.rows())
        throw Error("LinearSolver::solve: right-hand side has " + std::to_string(b.size()) + " entries, the matrix has " +
                    std::to_string(A.rows()) + " rows");
    if (options_.reuse == FactorizationReuse::PCG && !stale_ && cholesky_.factorized() && factor_size_ == A.rows()) {
        Eigen::VectorXd x = guess ? *guess : Eigen::VectorXd::Zero(b.size());
        const auto start = std::chrono::steady_clock::now();
        const int32_t before = counters_.pcg_iterations;
        const bool converged = pcg(A, b, x);
        counters_.solve_ms += milliseconds_since(start);
        if (converged) {
            if (counters_.pcg_iterations - before > options_.pcg_refactor_iterations) stale_ = true;
            return x;
        }
    }
    const auto start = std::chrono::steady_clock::now();
    stale_ = false;
    ++counters_.factorizations;
    factor_size_ = -1;
    cholesky_.factorize(A);
    factor_size_ = A.rows();
    const auto factorized = std::chrono::steady_clock::now();
    Eigen::VectorXd x = cholesky_.solve(b);
    counters_.factorization_ms += std::chrono::duration<double, std::milli>(factorized - start).count();
    counters_.solve_ms += milliseconds_since(factorized);
    counters_.last_relative_residual = 0;
    return x;
}

bool LinearSolver::pcg(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& b, Eigen::VectorXd& x)
{
    // Preconditioned conjugate gradients (Saad, Iterative Methods for Sparse
    // Linear Systems, 2nd ed., Algorithm 9.1) from x = 0, with M^-1 the held
    // factorization's solve: M is an earlier system matrix, so M^-1 A is
    // close to I while the matrix changes little, and CG converges in a few
    // iterations. M is SPD, so this is CG on an SPD system.
    const double b_norm = std::sqrt(dot(b, b));
    if (b_norm == 0) {
        x.setZero();
        return true;
    }
    const double target = options_.pcg_tolerance * b_norm;
    Eigen::VectorXd r = b - multiply_symmetric(A, x);
    if (std::sqrt(dot(r, r)) <= target) return true;
    Eigen::VectorXd z = cholesky_.solve(r);
    Eigen::VectorXd p = z;
    double rz = dot(r, z);
    for (int32_t k = 1; k <= options_.pcg_max_iterations; ++k) {
        ++counters_.pcg_iterations;
        const Eigen::VectorXd q = multiply_symmetric(A, p);
        const double curvature = dot(p, q);
        // Breakdown (not SPD to rounding, or a zero direction): give up, refactorize.
        if (!(curvature > 0) || !(rz > 0)) return false;
        const double alpha = rz / curvature;
        x += alpha * p;
        r -= alpha * q;
        const double r_norm = std::sqrt(dot(r, r));
        if (r_norm <= target) {
            counters_.last_relative_residual = r_norm / b_norm;
            return true;
        }
        if (k == options_.pcg_max_iterations) break;
        z = cholesky_.solve(r);
        const double rz_next = dot(r, z);
        p = z + (rz_next / rz) * p;
        rz = rz_next;
    }
    return false;
}

} // namespace finesse
