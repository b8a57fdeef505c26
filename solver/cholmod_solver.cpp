#include "solver/cholmod_solver.hpp"

#include <Eigen/CholmodSupport>

#include <cholmod.h>
#include <dlfcn.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <limits>
#include <mutex>
#include <sstream>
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

/// Held around CHOLMOD's computations, across all solvers of the process:
/// always around a symbolic analysis (METIS and CHOLMOD's ordering code,
/// once per pattern), and around numeric factorizations and solves unless
/// the BLAS is known to be safe from several threads (blas_thread_safe).
/// Without it, solvers of different simulations running side by side (an
/// embedding application's threads, `finesse compare`) corrupt each other's
/// results under the serial OpenBLAS, which shares its work buffers between
/// threads: 4,000 factorize+solve pairs of one 480 x 480 system on TBB's
/// threads gave a wrong solution in 17-30% of them without the lock
/// (docs/benchmarks.md, table 19). One simulation solves its cloths one
/// after the other, so it never waits here.
std::mutex& cholmod_lock()
{
    static std::mutex lock;
    return lock;
}

/// Whether the BLAS in the process may be called from several threads at
/// once: OpenBLAS built for threads (pthreads or OpenMP, which
/// openblas_get_parallel reports as 1 or 2) keeps its buffers per thread,
/// and 4,000 concurrent pairs gave no wrong answer under either (table 19).
/// The serial OpenBLAS (0) does not, and another BLAS is not known here:
/// both keep the lock.
///
/// The first call also gives the pthreads OpenBLAS one thread per call,
/// unless the environment chose (OPENBLAS_NUM_THREADS, GOTO_NUM_THREADS or
/// OMP_NUM_THREADS set). Its own pool would otherwise take every core for
/// each call, beside TBB's workers: a second BLAS thread made the T-shirt's
/// factorization + solve slower (48 against 32 ms, table 19), and it is
/// Debian's preferred OpenBLAS (the highest alternatives priority). The
/// OpenMP build needs nothing here (SerialOpenMp below).
bool blas_thread_safe()
{
    static const bool safe = [] {
        const auto parallel = reinterpret_cast<int (*)()>(dlsym(RTLD_DEFAULT, "openblas_get_parallel"));
        const int kind = parallel != nullptr ? parallel() : 0;
        constexpr int PTHREADS = 1;
        const bool environment_chose =
            std::getenv("OPENBLAS_NUM_THREADS") || std::getenv("GOTO_NUM_THREADS") || std::getenv("OMP_NUM_THREADS");
        if (kind == PTHREADS && !environment_chose)
            if (const auto set = reinterpret_cast<void (*)(int)>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads")))
                set(1);
        return kind != 0;
    }();
    return safe;
}

/// The lock for a numeric factorization or solve: taken unless blas_thread_safe().
std::unique_lock<std::mutex> numeric_lock()
{
    return blas_thread_safe() ? std::unique_lock<std::mutex>() : std::unique_lock<std::mutex>(cholmod_lock());
}

/// Runs CHOLMOD's OpenMP loops, and an OpenMP BLAS under it, on the calling
/// thread alone while it lives. Debian's CHOLMOD 3.0.14 is built with OpenMP
/// and asks for 4 threads in each of the supernodal factorization's copy and
/// scatter loops (CHOLMOD_OMP_NUM_THREADS, fixed at its build, whatever
/// OMP_NUM_THREADS says). On 2 cores, next to TBB's workers, those teams spin
/// and sleep on every supernode: on a T-shirt's matrix (10,149 rows) one
/// factorization took 2.5x as long with them (docs/benchmarks.md, table 17).
/// max-active-levels 0 makes every parallel region inactive, so it runs on
/// its one thread; num-threads 1 as well, because the OpenMP build of
/// OpenBLAS sizes its work by omp_get_max_threads() and, given a team of one
/// for a job split in two, waits forever for the missing thread (seen: a
/// hang in its first dgemm). Both settings are the calling thread's own
/// (libgomp's per-thread ICVs) and are restored afterwards. The OpenMP
/// runtime is looked up at run time, so a CHOLMOD built without OpenMP needs
/// nothing.
class SerialOpenMp {
public:
    SerialOpenMp()
    {
        const Functions& f = functions();
        if (!f.set_levels) return;
        saved_levels_ = f.get_levels();
        saved_threads_ = f.get_threads();
        f.set_levels(0);
        f.set_threads(1);
    }
    ~SerialOpenMp()
    {
        const Functions& f = functions();
        if (!f.set_levels) return;
        f.set_threads(saved_threads_);
        f.set_levels(saved_levels_);
    }
    SerialOpenMp(const SerialOpenMp&) = delete;
    SerialOpenMp& operator=(const SerialOpenMp&) = delete;

private:
    struct Functions {
        int (*get_levels)() = nullptr;
        void (*set_levels)(int) = nullptr;
        int (*get_threads)() = nullptr;
        void (*set_threads)(int) = nullptr;
    };
    static const Functions& functions()
    {
        static const Functions f = [] {
            Functions g;
            g.get_levels = reinterpret_cast<int (*)()>(dlsym(RTLD_DEFAULT, "omp_get_max_active_levels"));
            g.set_levels = reinterpret_cast<void (*)(int)>(dlsym(RTLD_DEFAULT, "omp_set_max_active_levels"));
            g.get_threads = reinterpret_cast<int (*)()>(dlsym(RTLD_DEFAULT, "omp_get_max_threads"));
            g.set_threads = reinterpret_cast<void (*)(int)>(dlsym(RTLD_DEFAULT, "omp_set_num_threads"));
            if (!g.get_levels || !g.set_levels || !g.get_threads || !g.set_threads) g = {};
            return g;
        }();
        return f;
    }
    int saved_levels_ = 0, saved_threads_ = 1;
};

std::string entry(Eigen::Index row, Eigen::Index col)
{
    return "A(" + std::to_string(row) + ", " + std::to_string(col) + ")";
}

std::string number(double value, int digits = std::numeric_limits<double>::max_digits10)
{
    std::ostringstream out;
    out << std::setprecision(digits) << value;
    return out.str();
}

void check_finite(const SparseMatrix& A)
{
    for (Eigen::Index col = 0; col < A.outerSize(); ++col)
        for (SparseMatrix::InnerIterator it(A, col); it; ++it)
            if (!std::isfinite(it.value()))
                throw Error("CholmodSolver::factorize: " + entry(it.row(), it.col()) + " = " + number(it.value()) +
                            " is not finite");
}

/// For each stored entry k = (i, j) of a compressed pattern, the index of
/// its mirror (j, i), or -1 when the pattern does not store it. Computed once
/// per pattern, so the symmetry check of every factorize() is one pass over
/// the values (it built A - A^T before: two sparse allocations per step).
std::vector<SparseMatrix::StorageIndex> mirror_indices(const SparseMatrix& A)
{
    using Index = SparseMatrix::StorageIndex;
    std::vector<Index> mirror(static_cast<std::size_t>(A.nonZeros()), -1);
    const Index* outer = A.outerIndexPtr();
    const Index* inner = A.innerIndexPtr();
    for (Index col = 0; col < A.outerSize(); ++col)
        for (Index k = outer[col]; k < outer[col + 1]; ++k) {
            const Index row = inner[k];
            const Index* begin = inner + outer[row];
            const Index* end = inner + outer[row + 1];
            const Index* found = std::lower_bound(begin, end, col);
            if (found != end && *found == col) mirror[k] = static_cast<Index>(found - inner);
        }
    return mirror;
}

/// Entrywise |A - A^T| <= SYMMETRY_TOLERANCE * max|A|; A is finite and
/// `mirror` is mirror_indices of its pattern.
void check_symmetric(const SparseMatrix& A, const std::vector<SparseMatrix::StorageIndex>& mirror)
{
    const double* values = A.valuePtr();
    double max_abs = 0;
    for (Eigen::Index k = 0; k < A.nonZeros(); ++k) max_abs = std::max(max_abs, std::abs(values[k]));
    const double tolerance = CholmodSolver::SYMMETRY_TOLERANCE * max_abs;
    for (Eigen::Index col = 0; col < A.outerSize(); ++col)
        for (auto k = A.outerIndexPtr()[col]; k < A.outerIndexPtr()[col + 1]; ++k) {
            const double mirrored = mirror[k] < 0 ? 0.0 : values[mirror[k]];
            const double difference = std::abs(values[k] - mirrored);
            if (difference > tolerance) {
                const Eigen::Index i = A.innerIndexPtr()[k], j = col;
                throw Error("CholmodSolver::factorize: matrix not symmetric: " + entry(i, j) + " = " +
                            number(values[k]) + " but " + entry(j, i) + " = " + number(mirrored) + " (difference " +
                            number(difference, 3) + " > " + number(CholmodSolver::SYMMETRY_TOLERANCE, 3) +
                            " * max|A| = " + number(tolerance, 3) + ")");
            }
        }
}

int cholmod_method(Ordering ordering)
{
    switch (ordering) {
    case Ordering::AMD: return CHOLMOD_AMD;
    case Ordering::METIS: return CHOLMOD_METIS;
    case Ordering::NESDIS: return CHOLMOD_NESDIS;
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
    std::vector<SparseMatrix::StorageIndex> outer, inner;  ///< the pattern last seen
    std::vector<SparseMatrix::StorageIndex> mirror;        ///< mirror_indices of (outer, inner)
    int analyses = 0;
    int factorizations = 0;
    CholmodAnalysis analysis;

    explicit Impl(Ordering ordering)
    {
        // One method, no trials (Common->nmethods = 1), unless CHOLMOD is to
        // choose; the postorder stays on (its default).
        if (const int method = cholmod_method(ordering); method >= 0) {
            llt.cholmod().nmethods = 1;
            llt.cholmod().method[0].ordering = method;
        }
        // CHOLMOD's default print level (3) prints "CHOLMOD warning: not
        // positive definite" through SuiteSparse's printf; Eigen leaves it so.
        // The wrapper reports by exception only. error_handler stays NULL
        // (CHOLMOD never aborts; it only sets Common->status).
        llt.cholmod().print = 0;
        llt.cholmod().error_handler = nullptr;
    }

    bool same_pattern(const SparseMatrix& A) const
    {
        const auto n_outer = static_cast<std::size_t>(A.outerSize()) + 1;
        const auto nnz = static_cast<std::size_t>(A.nonZeros());
        return outer.size() == n_outer && inner.size() == nnz &&
               std::equal(outer.begin(), outer.end(), A.outerIndexPtr()) &&
               std::equal(inner.begin(), inner.end(), A.innerIndexPtr());
    }
};

const char* to_string(Ordering ordering)
{
    switch (ordering) {
    case Ordering::CHOLMOD_DEFAULT: return "cholmod-default";
    case Ordering::AMD: return "amd";
    case Ordering::METIS: return "metis";
    case Ordering::NESDIS: return "nesdis";
    }
    return "?";
}

Ordering parse_ordering(const std::string& name)
{
    for (Ordering o : {Ordering::CHOLMOD_DEFAULT, Ordering::AMD, Ordering::METIS, Ordering::NESDIS})
        if (name == to_string(o)) return o;
    throw Error("unknown ordering '" + name + "' (known: cholmod-default, amd, metis, nesdis)");
}

CholmodSolver::CholmodSolver(Ordering ordering) : ordering_(ordering), impl_(std::make_unique<Impl>(ordering))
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

    if (A_in.rows() != A_in.cols() || A_in.rows() == 0)
        throw Error("CholmodSolver::factorize: matrix is " + std::to_string(A_in.rows()) + " x " +
                    std::to_string(A_in.cols()) + ", not square with at least one row");

    // Pattern comparison needs the compressed index arrays (an uncompressed
    // matrix has unused slots in its inner array).
    SparseMatrix compressed;
    if (!A_in.isCompressed()) {
        compressed = A_in;
        compressed.makeCompressed();
    }
    const SparseMatrix& A = A_in.isCompressed() ? A_in : compressed;

    check_finite(A);
    if (!s.same_pattern(A)) {
        s.analyzed = false;
        s.outer.assign(A.outerIndexPtr(), A.outerIndexPtr() + A.outerSize() + 1);
        s.inner.assign(A.innerIndexPtr(), A.innerIndexPtr() + A.nonZeros());
        s.mirror = mirror_indices(A);
    }
    check_symmetric(A, s.mirror);

    std::unique_lock serialized = numeric_lock();
    const SerialOpenMp serial;
    cholmod_common& common = s.llt.cholmod();
    if (!s.analyzed) {
        std::unique_lock analysis(cholmod_lock(), std::defer_lock);
        if (!serialized.owns_lock()) analysis.lock();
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

Eigen::VectorXd CholmodSolver::solve(const Eigen::VectorXd& b) const
{
    if (!impl_ || !impl_->factorized)
        throw Error("CholmodSolver::solve: no factorization (factorize() was not called or failed)");
    Impl& s = *impl_;
    const auto n = static_cast<Eigen::Index>(s.llt.factor()->n);
    if (b.size() != n)
        throw Error("CholmodSolver::solve: right-hand side has " + std::to_string(b.size()) +
                    " entries, the matrix has " + std::to_string(n) + " rows");
    for (Eigen::Index i = 0; i < n; ++i)
        if (!std::isfinite(b[i]))
            throw Error("CholmodSolver::solve: b(" + std::to_string(i) + ") = " + number(b[i]) + " is not finite");
    Eigen::VectorXd x;
    {
        const std::unique_lock serialized = numeric_lock();
        const SerialOpenMp serial;
        x = s.llt.solve(b);
    }
    // Checked through Common->status, which each CHOLMOD call resets, rather
    // than Eigen's info(), which stays NumericalIssue after one failed solve.
    if (s.llt.cholmod().status < CHOLMOD_OK)
        throw Error("CholmodSolver::solve: CHOLMOD solve failed (status " + std::to_string(s.llt.cholmod().status) +
                    ")");
    for (Eigen::Index i = 0; i < n; ++i)
        if (!std::isfinite(x[i]))
            throw Error("CholmodSolver::solve: solution x(" + std::to_string(i) + ") = " + number(x[i]) +
                        " is not finite (matrix too ill-conditioned?)");
    return x;
}

bool CholmodSolver::factorized() const { return impl_ && impl_->factorized; }
Ordering CholmodSolver::ordering() const { return ordering_; }
CholmodAnalysis CholmodSolver::analysis() const { return impl_ ? impl_->analysis : CholmodAnalysis{}; }
int CholmodSolver::symbolic_analyses() const { return impl_ ? impl_->analyses : 0; }
int CholmodSolver::numeric_factorizations() const { return impl_ ? impl_->factorizations : 0; }

} // namespace finesse
