#include "solver/split_cholesky.hpp"

#include "geometry/error.hpp"
#include "solver/cholmod_process.hpp"
#include "solver/matrix_checks.hpp"

#include <cholmod.h>
#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <numeric>
#include <string>

// LAPACK and BLAS (the library CHOLMOD's supernodal kernels call), with
// gfortran's hidden lengths of the character arguments at the end.
extern "C" {
void dsyrk_(const char* uplo, const char* trans, const int* n, const int* k, const double* alpha, const double* a,
            const int* lda, const double* beta, double* c, const int* ldc, std::size_t, std::size_t);
void dpotrf_(const char* uplo, const int* n, double* a, const int* lda, int* info, std::size_t);
void dpotrs_(const char* uplo, const int* n, const int* nrhs, const double* a, const int* lda, double* b,
             const int* ldb, int* info, std::size_t);
}

namespace finesse {

namespace {

using SparseMatrix = Eigen::SparseMatrix<double>;
using StorageIndex = SparseMatrix::StorageIndex;

constexpr const char* WHO = "SplitCholesky::factorize";

/// A CHOLMOD workspace for the symbolic stage's calls, freed on scope exit.
class Common {
public:
    Common()
    {
        cholmod_start(&common_);
        common_.print = 0;
        common_.error_handler = nullptr;
    }
    ~Common() { cholmod_finish(&common_); }
    Common(const Common&) = delete;
    Common& operator=(const Common&) = delete;
    cholmod_common* get() { return &common_; }

private:
    cholmod_common common_;
};

/// The graph of A's row groups (`group` rows each): an edge between two
/// groups when A stores an entry between their rows. Upper triangle of a
/// symmetric pattern, as cholmod_bisect and cholmod_metis read it (stype 1),
/// restricted to the groups with part[g] == keep (all when keep < 0), in the
/// numbering of `index` (-1 for a group left out).
cholmod_sparse* group_graph(const SparseMatrix& A, int64_t group, const std::vector<int32_t>& index, cholmod_common* c)
{
    int64_t kept = 0;
    for (int32_t i : index) kept += i >= 0;
    std::vector<std::vector<int32_t>> neighbours(static_cast<std::size_t>(kept));
    for (Eigen::Index col = 0; col < A.outerSize(); ++col) {
        const int32_t gc = index[static_cast<std::size_t>(col / group)];
        if (gc < 0) continue;
        for (SparseMatrix::InnerIterator it(A, col); it; ++it) {
            const int32_t gr = index[static_cast<std::size_t>(it.row() / group)];
            if (gr >= 0 && gr < gc) neighbours[static_cast<std::size_t>(gc)].push_back(gr);
        }
    }
    std::size_t entries = 0;
    for (auto& n : neighbours) {
        std::sort(n.begin(), n.end());
        n.erase(std::unique(n.begin(), n.end()), n.end());
        entries += n.size();
    }
    cholmod_sparse* graph = cholmod_allocate_sparse(static_cast<std::size_t>(kept), static_cast<std::size_t>(kept),
                                                    entries, 1, 1, 1, CHOLMOD_PATTERN, c);
    if (graph == nullptr) throw Error(std::string(WHO) + ": CHOLMOD could not allocate the bisection's graph");
    auto* p = static_cast<int*>(graph->p);
    auto* i = static_cast<int*>(graph->i);
    std::size_t k = 0;
    for (std::size_t g = 0; g < neighbours.size(); ++g) {
        p[g] = static_cast<int>(k);
        for (int32_t n : neighbours[g]) i[k++] = n;
    }
    p[neighbours.size()] = static_cast<int>(k);
    return graph;
}

/// Each group's part: 0 or 1 for the halves, 2 for the separator
/// (cholmod_bisect: METIS_ComputeVertexSeparator on the compressed graph).
std::vector<int32_t> bisect(const SparseMatrix& A, int64_t group)
{
    const auto groups = static_cast<std::size_t>(A.rows() / group);
    std::vector<int32_t> all(groups);
    std::iota(all.begin(), all.end(), 0);
    Common common;
    cholmod_sparse* graph = group_graph(A, group, all, common.get());
    std::vector<int32_t> part(groups, 0);
    const auto separator = cholmod_bisect(graph, nullptr, 0, 1, part.data(), common.get());
    cholmod_free_sparse(&graph, common.get());
    if (separator < 0 || common.get()->status < CHOLMOD_OK)
        throw Error(std::string(WHO) + ": CHOLMOD's bisection failed (status " + std::to_string(common.get()->status) +
                    ")");
    return part;
}

/// The groups with part[g] == half, in METIS's fill-reducing order of their
/// graph, postordered (cholmod_metis).
std::vector<int32_t> half_order(const SparseMatrix& A, int64_t group, const std::vector<int32_t>& part, int32_t half)
{
    std::vector<int32_t> index(part.size(), -1), groups;
    for (std::size_t g = 0; g < part.size(); ++g)
        if (part[g] == half) {
            index[g] = static_cast<int32_t>(groups.size());
            groups.push_back(static_cast<int32_t>(g));
        }
    Common common;
    cholmod_sparse* graph = group_graph(A, group, index, common.get());
    std::vector<int32_t> perm(groups.size());
    std::iota(perm.begin(), perm.end(), 0);
    if (cholmod_nnz(graph, common.get()) == 0) {  // no edge: any order is fill-free (METIS rejects the graph)
        cholmod_free_sparse(&graph, common.get());
        return groups;
    }
    const int ok = cholmod_metis(graph, nullptr, 0, 1, perm.data(), common.get());
    cholmod_free_sparse(&graph, common.get());
    if (!ok || common.get()->status < CHOLMOD_OK)
        throw Error(std::string(WHO) + ": METIS's ordering of a half failed (status " +
                    std::to_string(common.get()->status) + ")");
    std::vector<int32_t> ordered(groups.size());
    for (std::size_t k = 0; k < groups.size(); ++k) ordered[k] = groups[static_cast<std::size_t>(perm[k])];
    return ordered;
}

/// A[order, order] with both triangles, and the index in A's values of each
/// of its values.
void submatrix(const SparseMatrix& A, const std::vector<int32_t>& order, SparseMatrix& M, std::vector<int64_t>& source)
{
    std::vector<int32_t> position(static_cast<std::size_t>(A.rows()), -1);
    for (std::size_t k = 0; k < order.size(); ++k) position[static_cast<std::size_t>(order[k])] = static_cast<int32_t>(k);
    const auto m = static_cast<Eigen::Index>(order.size());
    std::vector<std::vector<std::pair<int32_t, int64_t>>> columns(order.size());
    for (Eigen::Index col = 0; col < A.outerSize(); ++col) {
        const int32_t c = position[static_cast<std::size_t>(col)];
        if (c < 0) continue;
        for (auto k = A.outerIndexPtr()[col]; k < A.outerIndexPtr()[col + 1]; ++k) {
            const int32_t r = position[static_cast<std::size_t>(A.innerIndexPtr()[k])];
            if (r >= 0) columns[static_cast<std::size_t>(c)].emplace_back(r, k);
        }
    }
    int64_t entries = 0;
    for (auto& column : columns) {
        std::sort(column.begin(), column.end());
        entries += static_cast<int64_t>(column.size());
    }
    M = SparseMatrix(m, m);
    M.resizeNonZeros(static_cast<Eigen::Index>(entries));
    source.resize(static_cast<std::size_t>(entries));
    StorageIndex k = 0;
    for (Eigen::Index c = 0; c < m; ++c) {
        M.outerIndexPtr()[c] = k;
        for (const auto& [r, from] : columns[static_cast<std::size_t>(c)]) {
            M.innerIndexPtr()[k] = r;
            M.valuePtr()[k] = 0;
            source[static_cast<std::size_t>(k)] = from;
            ++k;
        }
    }
    M.outerIndexPtr()[m] = k;
}

/// Rethrows a half's failure: a NotPositiveDefinite with the column in A's
/// numbering, anything else as it is.
[[noreturn]] void rethrow_in_a(const std::exception_ptr& failed, const std::vector<int32_t>& order, Eigen::Index n)
{
    try {
        std::rethrow_exception(failed);
    } catch (const NotPositiveDefinite& e) {
        std::string where;
        int64_t column = -1;
        if (e.column() >= 0 && e.column() < static_cast<int64_t>(order.size())) {
            column = order[static_cast<std::size_t>(e.column())];
            where = " at column " + std::to_string(column) + " (0-based)";
        }
        throw NotPositiveDefinite(std::string(WHO) + ": matrix (" + std::to_string(n) + " x " + std::to_string(n) +
                                      ") is not positive definite: Cholesky pivot <= 0" + where,
                                  column);
    }
}

} // namespace

SplitCholesky::SplitCholesky(int64_t min_rows) : min_rows_(min_rows)
{
    if (min_rows < 0) throw Error("SplitCholesky: min_rows must be >= 0");
}
SplitCholesky::SplitCholesky(SplitCholesky&&) noexcept = default;
SplitCholesky& SplitCholesky::operator=(SplitCholesky&&) noexcept = default;
SplitCholesky::~SplitCholesky() = default;

void SplitCholesky::analyze(const SparseMatrix& A)
{
    ++analyses_;
    split_ = false;
    separator_.clear();
    separator_entries_.clear();
    whole_ = CholmodSolver(Ordering::METIS, CholmodSolver::InputChecks::OFF);
    for (Half& half : halves_) half = Half{};
    if (A.rows() >= min_rows_ && A.rows() >= 2) plan_halves(A);
    mirror_ = mirror_indices(A);
    pattern_.assign(A);
}

void SplitCholesky::plan_halves(const SparseMatrix& A)
{
    // The bisection and the halves' orders, over groups of rows.
    const int64_t group = A.rows() % 3 == 0 ? 3 : 1;
    std::vector<int32_t> part;
    std::array<std::vector<int32_t>, 2> ordered;
    {
        const auto analysis = lock_cholmod_analysis();
        part = bisect(A, group);
        for (int32_t h = 0; h < 2; ++h) ordered[static_cast<std::size_t>(h)] = half_order(A, group, part, h);
    }
    if (ordered[0].empty() || ordered[1].empty()) return;

    for (std::size_t g = 0; g < part.size(); ++g)
        if (part[g] == 2)
            for (int64_t r = 0; r < group; ++r) separator_.push_back(static_cast<int32_t>(static_cast<int64_t>(g) * group + r));
    for (std::size_t h = 0; h < 2; ++h) {
        Half& half = halves_[h];
        for (int32_t g : ordered[h])
            for (int64_t r = 0; r < group; ++r) half.order.push_back(static_cast<int32_t>(g * group + r));
        half.rows = static_cast<int64_t>(half.order.size());
        half.order.insert(half.order.end(), separator_.begin(), separator_.end());
        submatrix(A, half.order, half.matrix, half.source);
    }

    // Ass's lower triangle, in C's column-major order.
    std::vector<int32_t> position(static_cast<std::size_t>(A.rows()), -1);
    for (std::size_t q = 0; q < separator_.size(); ++q) position[static_cast<std::size_t>(separator_[q])] = static_cast<int32_t>(q);
    const auto s = static_cast<int64_t>(separator_.size());
    for (Eigen::Index col = 0; col < A.outerSize(); ++col) {
        const int32_t c = position[static_cast<std::size_t>(col)];
        if (c < 0) continue;
        for (auto k = A.outerIndexPtr()[col]; k < A.outerIndexPtr()[col + 1]; ++k) {
            const int32_t r = position[static_cast<std::size_t>(A.innerIndexPtr()[k])];
            if (r >= c) separator_entries_.emplace_back(k, static_cast<int64_t>(c) * s + r);
        }
    }
    split_ = true;
}

void SplitCholesky::factorize_half(Half& half, const SparseMatrix& A)
{
    double* values = half.matrix.valuePtr();
    for (std::size_t k = 0; k < half.source.size(); ++k) values[k] = A.valuePtr()[half.source[k]];
    half.solver.factorize(half.matrix);
    const auto s = static_cast<Eigen::Index>(separator_.size());
    half.trailing = half.solver.trailing_factor(s);
    half.product.setZero(s, s);
    if (s == 0) return;
    const int n = static_cast<int>(s);
    const double one = 1, zero = 0;
    const auto blas = lock_cholmod_numeric();
    const SerialOpenMp serial;
    dsyrk_("L", "N", &n, &n, &one, half.trailing.data(), &n, &zero, half.product.data(), &n, 1, 1);
}

void SplitCholesky::factorize_separator(const SparseMatrix& A)
{
    const auto s = static_cast<Eigen::Index>(separator_.size());
    schur_ = halves_[0].product + halves_[1].product;
    for (const auto& [from, to] : separator_entries_) schur_.data()[to] -= A.valuePtr()[from];
    if (s == 0) return;
    const int n = static_cast<int>(s);
    int info = 0;
    {
        const auto blas = lock_cholmod_numeric();
        const SerialOpenMp serial;
        dpotrf_("L", &n, schur_.data(), &n, &info, 1);
    }
    if (info < 0) throw Error(std::string(WHO) + ": LAPACK's dpotrf rejected argument " + std::to_string(-info));
    if (info > 0) {
        const int64_t column = separator_[static_cast<std::size_t>(info - 1)];
        throw NotPositiveDefinite(std::string(WHO) + ": matrix (" + std::to_string(A.rows()) + " x " +
                                      std::to_string(A.cols()) + ") is not positive definite: Cholesky pivot <= 0 at column " +
                                      std::to_string(column) + " (0-based)",
                                  column);
    }
}

void SplitCholesky::factorize(const SparseMatrix& A_in)
{
    factorized_ = false;
    SparseMatrix compressed;
    const SparseMatrix& A = compressed_square(A_in, compressed, WHO);
    if (!pattern_.same(A)) {
        pattern_.clear();  // a throw below leaves no pattern analyzed
        analyze(A);
    }
    check_finite_and_symmetric(A, mirror_, CholmodSolver::SYMMETRY_TOLERANCE, WHO);
    ++factorizations_;

    if (!split_) {
        whole_.factorize(A);
        factorized_ = true;
        return;
    }

    // The halves side by side, each failure kept for its half, so the error
    // reported does not depend on which thread finished first.
    std::array<std::exception_ptr, 2> failed;
    auto half = [&](std::size_t h) {
        try {
            factorize_half(halves_[h], A);
        } catch (...) {
            failed[h] = std::current_exception();
        }
    };
    if (blas_thread_safe())
        tbb::parallel_invoke([&] { half(0); }, [&] { half(1); });
    else
        for (std::size_t h = 0; h < 2; ++h) half(h);
    for (std::size_t h = 0; h < 2; ++h)
        if (failed[h]) rethrow_in_a(failed[h], halves_[h].order, A.rows());
    factorize_separator(A);
    factorized_ = true;
}

Eigen::VectorXd SplitCholesky::solve(const Eigen::VectorXd& b) const
{
    if (!factorized_) throw Error("SplitCholesky::solve: no factorization (factorize() was not called or failed)");
    if (!split_) return whole_.solve(b);
    const Eigen::Index n = pattern_.rows();
    if (b.size() != n)
        throw Error("SplitCholesky::solve: right-hand side has " + std::to_string(b.size()) + " entries, the matrix has " +
                    std::to_string(n) + " rows");
    for (Eigen::Index i = 0; i < n; ++i)
        if (!std::isfinite(b[i]))
            throw Error("SplitCholesky::solve: b(" + std::to_string(i) + ") = " + format_number(b[i]) + " is not finite");

    // With Fk = [Lkk 0; Lsk Lk] Mk's Cholesky factor (Lk its trailing block,
    // Aks = Lkk Lsk^T):
    // Forward: yk = Fk^-1 [bk; 0] in each half. Its separator part is
    // yks = -Lk^-1 Lsk Lkk^-1 bk = -Lk^-1 Ask Akk^-1 bk, so Lk yks is the
    // half's share of the separator's right-hand side:
    //     r = bs - As1 A11^-1 b1 - As2 A22^-1 b2 = bs + L1 y1s + L2 y2s.
    const auto s = static_cast<Eigen::Index>(separator_.size());
    std::array<Eigen::VectorXd, 2> y;
    std::array<Eigen::VectorXd, 2> share;
    auto forward = [&](std::size_t h) {
        const Half& half = halves_[h];
        Eigen::VectorXd r = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(half.order.size()));
        for (int64_t i = 0; i < half.rows; ++i) r[i] = b[half.order[static_cast<std::size_t>(i)]];
        y[h] = half.solver.solve_lower(r);
        share[h] = half.trailing.triangularView<Eigen::Lower>() * y[h].tail(s);
    };
    // Backward: Fk^-T [ykk; Lk^T xs] gives xs back, and
    // xk = Lkk^-T (ykk - Lsk^T xs) = Akk^-1 (bk - Aks xs).
    Eigen::VectorXd x(n);
    Eigen::VectorXd xs;
    auto backward = [&](std::size_t h) {
        const Half& half = halves_[h];
        y[h].tail(s) = half.trailing.triangularView<Eigen::Lower>().transpose() * xs;
        const Eigen::VectorXd xh = half.solver.solve_upper(y[h]);
        for (int64_t i = 0; i < half.rows; ++i) x[half.order[static_cast<std::size_t>(i)]] = xh[i];
    };
    const bool side_by_side = blas_thread_safe();
    if (side_by_side)
        tbb::parallel_invoke([&] { forward(0); }, [&] { forward(1); });
    else
        for (std::size_t h = 0; h < 2; ++h) forward(h);

    xs.resize(s);
    for (Eigen::Index q = 0; q < s; ++q) xs[q] = b[separator_[static_cast<std::size_t>(q)]] + share[0][q] + share[1][q];
    if (s > 0) {
        const int size = static_cast<int>(s), one = 1;
        int info = 0;
        const auto blas = lock_cholmod_numeric();
        const SerialOpenMp serial;
        dpotrs_("L", &size, &one, schur_.data(), &size, xs.data(), &size, &info, 1);
        if (info != 0) throw Error("SplitCholesky::solve: LAPACK's dpotrs rejected argument " + std::to_string(-info));
    }

    if (side_by_side)
        tbb::parallel_invoke([&] { backward(0); }, [&] { backward(1); });
    else
        for (std::size_t h = 0; h < 2; ++h) backward(h);
    for (Eigen::Index q = 0; q < s; ++q) x[separator_[static_cast<std::size_t>(q)]] = xs[q];
    for (Eigen::Index i = 0; i < n; ++i)
        if (!std::isfinite(x[i]))
            throw Error("SplitCholesky::solve: solution x(" + std::to_string(i) + ") = " + format_number(x[i]) +
                        " is not finite (matrix too ill-conditioned?)");
    return x;
}

} // namespace finesse
