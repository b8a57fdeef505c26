#include "solver/cholmod_solver.hpp"

#include "solver/cholmod_process.hpp"
#include "solver/matrix_checks.hpp"

#include <Eigen/CholmodSupport>

#include <cholmod.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>
#include <string>
#include <vector>

namespace finesse {

namespace {

using SparseMatrix = Eigen::SparseMatrix<double>;

/// Eigen's wrapper keeps the cholmod_factor protected; the failing column
/// (L->minor) and the fill-reducing permutation (L->Perm) are needed to name
/// the column of A where the factorization stopped.
class SupernodalLlt : public Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower> {
public:
    const cholmod_factor* factor() const { return m_cholmodFactor; }
};

int cholmod_method(Ordering ordering)
{
    switch (ordering) {
    case Ordering::AMD: return CHOLMOD_AMD;
    case Ordering::METIS: return CHOLMOD_METIS;
    case Ordering::NESDIS: return CHOLMOD_NESDIS;
    case Ordering::NATURAL: return CHOLMOD_NATURAL;
    case Ordering::CHOLMOD_DEFAULT: break;
    }
    return -1;
}

std::string method_name(int method)
{
    switch (method) {
    case CHOLMOD_NATURAL: return "natural";
    case CHOLMOD_GIVEN: return "given";
    case CHOLMOD_AMD: return "amd";
    case CHOLMOD_METIS: return "metis";
    case CHOLMOD_NESDIS: return "nesdis";
    case CHOLMOD_COLAMD: return "colamd";
    case CHOLMOD_POSTORDERED: return "postordered";
    default: return "unknown (" + std::to_string(method) + ")";
    }
}

} // namespace

struct CholmodSolver::Impl {
    SupernodalLlt llt;
    bool analyzed = false;   ///< llt holds a symbolic analysis of (outer, inner)
    bool factorized = false; ///< llt holds a valid numeric factorization
    SparsityPattern pattern;                        ///< the pattern last seen
    std::vector<SparseMatrix::StorageIndex> mirror; ///< mirror_indices of it
    int analyses = 0;
    int factorizations = 0;
    CholmodAnalysis analysis;
    /// cholmod_solve2's solution and workspace, kept from solve to solve.
    cholmod_dense* solution = nullptr;
    cholmod_dense* workspace_y = nullptr;
    cholmod_dense* workspace_e = nullptr;

    ~Impl()
    {
        cholmod_common& common = llt.cholmod();
        for (cholmod_dense** d : {&solution, &workspace_y, &workspace_e})
            if (*d != nullptr) cholmod_free_dense(d, &common);
    }
    Impl(const Impl&) = delete;
    Impl& operator=(const Impl&) = delete;

    explicit Impl(Ordering ordering)
    {
        // One method, no trials (Common->nmethods = 1), unless CHOLMOD is to
        // choose; the postorder stays on (its default) except for NATURAL,
        // whose order is the caller's.
        if (const int method = cholmod_method(ordering); method >= 0) {
            llt.cholmod().nmethods = 1;
            llt.cholmod().method[0].ordering = method;
        }
        if (ordering == Ordering::NATURAL) llt.cholmod().postorder = 0;
        // CHOLMOD's default print level (3) prints "CHOLMOD warning: not
        // positive definite" through SuiteSparse's printf; Eigen leaves it so.
        // The wrapper reports by exception only. error_handler stays NULL
        // (CHOLMOD never aborts; it only sets Common->status).
        llt.cholmod().print = 0;
        llt.cholmod().error_handler = nullptr;
    }
};

const char* to_string(Ordering ordering)
{
    switch (ordering) {
    case Ordering::CHOLMOD_DEFAULT: return "cholmod-default";
    case Ordering::AMD: return "amd";
    case Ordering::METIS: return "metis";
    case Ordering::NESDIS: return "nesdis";
    case Ordering::NATURAL: return "natural";
    }
    return "?";
}

Ordering parse_ordering(const std::string& name)
{
    for (Ordering o : {Ordering::CHOLMOD_DEFAULT, Ordering::AMD, Ordering::METIS, Ordering::NESDIS, Ordering::NATURAL})
        if (name == to_string(o)) return o;
    throw Error("unknown ordering '" + name + "' (known: cholmod-default, amd, metis, nesdis, natural)");
}

CholmodSolver::CholmodSolver(Ordering ordering, InputChecks checks)
    : ordering_(ordering), checks_(checks), impl_(std::make_unique<Impl>(ordering))
{
    (void)blas_thread_safe();  // sets the BLAS up before its first call
}
CholmodSolver::~CholmodSolver() = default;
CholmodSolver::CholmodSolver(CholmodSolver&&) noexcept = default;
CholmodSolver& CholmodSolver::operator=(CholmodSolver&&) noexcept = default;

void CholmodSolver::factorize(const SparseMatrix& A_in)
{
    if (!impl_) impl_ = std::make_unique<Impl>(ordering_); // moved-from
    Impl& s = *impl_;
    s.factorized = false;

    SparseMatrix compressed;
    const SparseMatrix& A = compressed_square(A_in, compressed, "CholmodSolver::factorize");

    if (!s.pattern.same(A)) {
        s.analyzed = false;
        s.pattern.assign(A);
        s.mirror = checks_ == InputChecks::ON ? mirror_indices(A) : std::vector<SparseMatrix::StorageIndex>();
    }
    if (checks_ == InputChecks::ON) check_finite_and_symmetric(A, s.mirror, SYMMETRY_TOLERANCE, "CholmodSolver::factorize");

    std::unique_lock serialized = lock_cholmod_numeric();
    const SerialOpenMp serial;
    cholmod_common& common = s.llt.cholmod();
    if (!s.analyzed) {
        std::unique_lock<std::mutex> analysis;
        if (!serialized.owns_lock()) analysis = lock_cholmod_analysis();
        const auto start = std::chrono::steady_clock::now();
        s.llt.analyzePattern(A);
        ++s.analyses;
        if (common.status < CHOLMOD_OK || s.llt.factor() == nullptr)
            throw Error("CholmodSolver::factorize: CHOLMOD symbolic analysis failed (status " +
                        std::to_string(common.status) + ")");
        s.analysis.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
        s.analysis.ordering = method_name(s.llt.factor()->ordering);
        s.analysis.factor_nonzeros = common.lnz;
        s.analysis.flops = common.fl;
        s.analyzed = true;
    }

    s.llt.factorize(A);
    ++s.factorizations;
    if (common.status < CHOLMOD_OK)
        throw Error("CholmodSolver::factorize: CHOLMOD numeric factorization failed (status " +
                    std::to_string(common.status) + ")");
    const cholmod_factor* L = s.llt.factor();
    if (s.llt.info() == Eigen::NumericalIssue || common.status == CHOLMOD_NOT_POSDEF) {
        // L->minor is the failing column of the permuted matrix P A P^T; Perm
        // maps it back to A's numbering.
        std::string where;
        int64_t column = -1;
        if (L->minor < L->n) {
            const auto k = static_cast<Eigen::Index>(L->minor);
            column = L->Perm ? static_cast<const int*>(L->Perm)[k] : k;
            where = " at column " + std::to_string(column) + " (0-based)";
        }
        throw NotPositiveDefinite("CholmodSolver::factorize: matrix (" + std::to_string(A.rows()) + " x " +
                                      std::to_string(A.cols()) + ") is not positive definite: Cholesky pivot <= 0" +
                                      where,
                                  column);
    }
    s.factorized = true;
}

/// Applies CHOLMOD's solve systems (CHOLMOD_A, CHOLMOD_L, CHOLMOD_P, ...) to
/// b in turn with the held factorization, after the checks of b, and checks
/// the result; `who` names the caller in the errors.
Eigen::VectorXd CholmodSolver::apply(const char* who, std::initializer_list<int> systems, const Eigen::VectorXd& b) const
{
    if (!impl_ || !impl_->factorized)
        throw Error(std::string(who) + ": no factorization (factorize() was not called or failed)");
    Impl& s = *impl_;
    const auto n = static_cast<Eigen::Index>(s.llt.factor()->n);
    if (b.size() != n)
        throw Error(std::string(who) + ": right-hand side has " + std::to_string(b.size()) + " entries, the matrix has " +
                    std::to_string(n) + " rows");
    for (Eigen::Index i = 0; i < n; ++i)
        if (!std::isfinite(b[i]))
            throw Error(std::string(who) + ": b(" + std::to_string(i) + ") = " + format_number(b[i]) + " is not finite");
    Eigen::VectorXd x = b;
    cholmod_common& common = s.llt.cholmod();
    {
        const std::unique_lock serialized = lock_cholmod_numeric();
        const SerialOpenMp serial;
        auto* L = const_cast<cholmod_factor*>(s.llt.factor());
        for (const int system : systems) {
            // The permutation of the natural order is the identity.
            if ((system == CHOLMOD_P || system == CHOLMOD_Pt) && L->ordering == CHOLMOD_NATURAL) continue;
            cholmod_dense in = Eigen::viewAsCholmod(x);
            const int ok = cholmod_solve2(system, L, &in, nullptr, &s.solution, nullptr, &s.workspace_y,
                                          &s.workspace_e, &common);
            // Checked through Common->status, which each CHOLMOD call resets.
            if (!ok || common.status < CHOLMOD_OK)
                throw Error(std::string(who) + ": CHOLMOD solve failed (status " + std::to_string(common.status) + ")");
            const double* values = static_cast<const double*>(s.solution->x);
            std::copy(values, values + n, x.data());
        }
    }
    for (Eigen::Index i = 0; i < n; ++i)
        if (!std::isfinite(x[i]))
            throw Error(std::string(who) + ": solution x(" + std::to_string(i) + ") = " + format_number(x[i]) +
                        " is not finite (matrix too ill-conditioned?)");
    return x;
}

Eigen::VectorXd CholmodSolver::solve(const Eigen::VectorXd& b) const
{
    return apply("CholmodSolver::solve", {CHOLMOD_A}, b);
}

Eigen::VectorXd CholmodSolver::solve_lower(const Eigen::VectorXd& b) const
{
    return apply("CholmodSolver::solve_lower", {CHOLMOD_P, CHOLMOD_L}, b);
}

Eigen::VectorXd CholmodSolver::solve_upper(const Eigen::VectorXd& y) const
{
    return apply("CholmodSolver::solve_upper", {CHOLMOD_Lt, CHOLMOD_Pt}, y);
}

Eigen::MatrixXd CholmodSolver::trailing_factor(Eigen::Index k) const
{
    if (!impl_ || !impl_->factorized)
        throw Error("CholmodSolver::trailing_factor: no factorization (factorize() was not called or failed)");
    const cholmod_factor* L = impl_->llt.factor();
    const auto n = static_cast<Eigen::Index>(L->n);
    if (k < 0 || k > n)
        throw Error("CholmodSolver::trailing_factor: " + std::to_string(k) + " columns asked of a factor of " +
                    std::to_string(n));
    if (!L->is_super || !L->is_ll)
        throw Error("CholmodSolver::trailing_factor: the factor is not a supernodal LL^T (a broken contract)");
    // Supernode j holds columns super[j] .. super[j+1]-1, the row indices
    // s[pi[j] ..] (its own columns first) and the values at px[j], column by
    // column with leading dimension nsrow (CHOLMOD user guide, cholmod_factor).
    Eigen::MatrixXd trailing = Eigen::MatrixXd::Zero(k, k);
    const Eigen::Index first = n - k;
    const auto* super = static_cast<const int*>(L->super);
    const auto* pi = static_cast<const int*>(L->pi);
    const auto* px = static_cast<const int*>(L->px);
    const auto* rows = static_cast<const int*>(L->s);
    const auto* values = static_cast<const double*>(L->x);
    for (std::size_t j = 0; j < L->nsuper; ++j) {
        const Eigen::Index begin = super[j], end = super[j + 1];
        if (end <= first) continue;
        const Eigen::Index nsrow = pi[j + 1] - pi[j];
        for (Eigen::Index col = std::max(begin, first); col < end; ++col)
            for (Eigen::Index r = col - begin; r < nsrow; ++r)
                trailing(rows[pi[j] + r] - first, col - first) = values[px[j] + (col - begin) * nsrow + r];
    }
    return trailing;
}

bool CholmodSolver::factorized() const { return impl_ && impl_->factorized; }
Ordering CholmodSolver::ordering() const { return ordering_; }
CholmodAnalysis CholmodSolver::analysis() const { return impl_ ? impl_->analysis : CholmodAnalysis{}; }
int CholmodSolver::symbolic_analyses() const { return impl_ ? impl_->analyses : 0; }
int CholmodSolver::numeric_factorizations() const { return impl_ ? impl_->factorizations : 0; }

} // namespace finesse
