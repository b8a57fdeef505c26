#include "solver/cholmod_solver.hpp"

#include "geometry/error.hpp"
#include "tests/support.hpp"

#include <Eigen/SparseCore>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <dlfcn.h>
#include <unistd.h>

using namespace finesse;

namespace {

using SparseMatrix = Eigen::SparseMatrix<double>;
using Triplets = std::vector<Eigen::Triplet<double>>;

/// Residual bound for the well-conditioned test matrices below (condition
/// numbers up to about 1e4): backward-stable Cholesky gives ~1e-14.
constexpr double RESIDUAL_TOLERANCE = 1e-10;

double relative_residual(const SparseMatrix& A, const Eigen::VectorXd& x, const Eigen::VectorXd& b)
{
    return (A * x - b).norm() / b.norm();
}

/// Adds a symmetric edge (i, j) with weight w > 0 to a graph Laplacian.
void add_edge(Triplets& t, int i, int j, double w)
{
    t.emplace_back(i, i, w);
    t.emplace_back(j, j, w);
    t.emplace_back(i, j, -w);
    t.emplace_back(j, i, -w);
}

/// Weighted graph Laplacian of a 1D chain (rows == 1) or a rows x cols grid,
/// random edge weights in [0.5, 2], plus random diagonal shift in [0.1, 1]:
/// symmetric positive definite. `extra` random long-range edges make the
/// pattern irregular.
SparseMatrix random_spd(int rows, int cols, int extra, std::mt19937& rng)
{
    std::uniform_real_distribution<double> weight(0.5, 2.0), shift(0.1, 1.0);
    const int n = rows * cols;
    Triplets t;
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) {
            const int v = r * cols + c;
            if (c + 1 < cols) add_edge(t, v, v + 1, weight(rng));
            if (r + 1 < rows) add_edge(t, v, v + cols, weight(rng));
            t.emplace_back(v, v, shift(rng));
        }
    std::uniform_int_distribution<int> vertex(0, n - 1);
    for (int e = 0; e < extra; ++e) {
        const int i = vertex(rng), j = vertex(rng);
        if (i != j) add_edge(t, i, j, weight(rng));
    }
    SparseMatrix A(n, n);
    A.setFromTriplets(t.begin(), t.end());
    return A;
}

Eigen::VectorXd random_vector(Eigen::Index n, std::mt19937& rng)
{
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    Eigen::VectorXd b(n);
    for (Eigen::Index i = 0; i < n; ++i) b[i] = u(rng);
    return b;
}

SparseMatrix from_triplets(int n, const Triplets& t)
{
    SparseMatrix A(n, n);
    A.setFromTriplets(t.begin(), t.end());
    return A;
}

/// Runs f and returns the message of the exception it throws, or "" if none.
/// Sets `typed` to whether it was a NotPositiveDefinite.
std::string error_message(const std::function<void()>& f, bool& typed)
{
    typed = false;
    try {
        f();
    } catch (const NotPositiveDefinite& e) {
        typed = true;
        return e.what();
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}

/// Everything written to stdout and stderr (file descriptors 1 and 2, so
/// C library printf from CHOLMOD too) while f runs.
std::string captured_output(const std::function<void()>& f)
{
    std::fflush(stdout);
    std::fflush(stderr);
    std::FILE* sink = std::tmpfile();
    REQUIRE(sink != nullptr);
    const int saved_out = dup(1), saved_err = dup(2);
    dup2(fileno(sink), 1);
    dup2(fileno(sink), 2);
    try {
        f();
    } catch (...) {
    }
    std::fflush(stdout);
    std::fflush(stderr);
    dup2(saved_out, 1);
    dup2(saved_err, 2);
    close(saved_out);
    close(saved_err);
    std::string text;
    std::rewind(sink);
    for (int c; (c = std::fgetc(sink)) != EOF;) text.push_back(static_cast<char>(c));
    std::fclose(sink);
    return text;
}

} // namespace

TEST_CASE("cholmod: random SPD systems solve to a small residual")
{
    std::mt19937 rng(20240611);
    struct Shape {
        int rows, cols, extra;
    };
    // 1D chains and 2D grids, 10 to 5000 unknowns.
    const std::vector<Shape> shapes = {{1, 10, 0},  {1, 10, 3},   {1, 1000, 50},  {1, 5000, 0},
                                       {4, 5, 2},   {10, 10, 20}, {30, 40, 100}, {50, 100, 200}};
    for (const Shape& shape : shapes) {
        CAPTURE(shape.rows);
        CAPTURE(shape.cols);
        CAPTURE(shape.extra);
        const SparseMatrix A = random_spd(shape.rows, shape.cols, shape.extra, rng);
        const Eigen::VectorXd b = random_vector(A.rows(), rng);
        CholmodSolver solver;
        solver.factorize(A);
        const Eigen::VectorXd x = solver.solve(b);
        CHECK(relative_residual(A, x, b) < RESIDUAL_TOLERANCE);
        CHECK(solver.symbolic_analyses() == 1);
        CHECK(solver.numeric_factorizations() == 1);
        // A second right-hand side re-uses the factorization.
        const Eigen::VectorXd b2 = random_vector(A.rows(), rng);
        CHECK(relative_residual(A, solver.solve(b2), b2) < RESIDUAL_TOLERANCE);
    }
}

TEST_CASE("cholmod: same pattern, new values: no re-analysis, new answer")
{
    std::mt19937 rng(7);
    const SparseMatrix A1 = random_spd(20, 25, 30, rng);
    // Same index arrays, new values: A2 = 3 A1 + 5 I (A1 stores its whole diagonal).
    SparseMatrix A2 = A1;
    for (int col = 0; col < A2.outerSize(); ++col)
        for (SparseMatrix::InnerIterator it(A2, col); it; ++it)
            it.valueRef() = 3.0 * it.value() + (it.row() == it.col() ? 5.0 : 0.0);
    const Eigen::VectorXd b = random_vector(A1.rows(), rng);

    CholmodSolver solver;
    solver.factorize(A1);
    const Eigen::VectorXd x1 = solver.solve(b);
    CHECK(relative_residual(A1, x1, b) < RESIDUAL_TOLERANCE);

    solver.factorize(A2);
    CHECK(solver.symbolic_analyses() == 1);
    CHECK(solver.numeric_factorizations() == 2);
    const Eigen::VectorXd x2 = solver.solve(b);
    CHECK(relative_residual(A2, x2, b) < RESIDUAL_TOLERANCE);
    // It really used the new values: x2 does not solve the old system.
    CHECK(relative_residual(A1, x2, b) > 1e-3);

    // The same pattern given as an uncompressed matrix is still the same pattern.
    SparseMatrix uncompressed(A1.rows(), A1.cols());
    uncompressed.reserve(Eigen::VectorXi::Constant(A1.cols(), 12));
    for (int col = 0; col < A1.outerSize(); ++col)
        for (SparseMatrix::InnerIterator it(A1, col); it; ++it) uncompressed.insert(it.row(), it.col()) = it.value();
    REQUIRE(!uncompressed.isCompressed());
    solver.factorize(uncompressed);
    CHECK(solver.symbolic_analyses() == 1);
    CHECK(relative_residual(A1, solver.solve(b), b) < RESIDUAL_TOLERANCE);
}

TEST_CASE("cholmod: a changed pattern re-analyzes")
{
    std::mt19937 rng(11);
    const SparseMatrix A1 = random_spd(1, 50, 0, rng);
    const Eigen::VectorXd b = random_vector(50, rng);
    CholmodSolver solver;
    solver.factorize(A1);
    CHECK(solver.symbolic_analyses() == 1);

    // Same size, one more edge (0, 40): different inner array.
    Triplets t;
    for (int col = 0; col < A1.outerSize(); ++col)
        for (SparseMatrix::InnerIterator it(A1, col); it; ++it) t.emplace_back(it.row(), it.col(), it.value());
    add_edge(t, 0, 40, 0.7);
    const SparseMatrix A2 = from_triplets(50, t);
    solver.factorize(A2);
    CHECK(solver.symbolic_analyses() == 2);
    CHECK(relative_residual(A2, solver.solve(b), b) < RESIDUAL_TOLERANCE);

    // Same size, same nonzero count and same outer array, different inner
    // array: edges (0, 40), (1, 41) against (0, 41), (1, 40).
    const auto with_edges = [&](int first, int second) {
        Triplets u;
        for (int col = 0; col < A1.outerSize(); ++col)
            for (SparseMatrix::InnerIterator it(A1, col); it; ++it) u.emplace_back(it.row(), it.col(), it.value());
        add_edge(u, 0, first, 0.7);
        add_edge(u, 1, second, 0.9);
        return from_triplets(50, u);
    };
    const SparseMatrix P = with_edges(40, 41), Q = with_edges(41, 40);
    REQUIRE(P.nonZeros() == Q.nonZeros());
    REQUIRE(std::equal(P.outerIndexPtr(), P.outerIndexPtr() + 51, Q.outerIndexPtr()));
    solver.factorize(P);
    CHECK(solver.symbolic_analyses() == 3);
    CHECK(relative_residual(P, solver.solve(b), b) < RESIDUAL_TOLERANCE);
    solver.factorize(Q);
    CHECK(solver.symbolic_analyses() == 4);
    CHECK(relative_residual(Q, solver.solve(b), b) < RESIDUAL_TOLERANCE);

    // Back to the first pattern: analyzed again (only the last one is kept).
    solver.factorize(A1);
    CHECK(solver.symbolic_analyses() == 5);
    CHECK(relative_residual(A1, solver.solve(b), b) < RESIDUAL_TOLERANCE);

    // A different size.
    const SparseMatrix A3 = random_spd(6, 7, 5, rng);
    solver.factorize(A3);
    CHECK(solver.symbolic_analyses() == 6);
    CHECK(solver.numeric_factorizations() == 6);
    const Eigen::VectorXd b3 = random_vector(42, rng);
    CHECK(relative_residual(A3, solver.solve(b3), b3) < RESIDUAL_TOLERANCE);
    CHECK_THROWS_AS((void)solver.solve(b), Error); // wrong size now
}

TEST_CASE("cholmod: indefinite matrix throws NotPositiveDefinite, quietly, and the solver recovers")
{
    CholmodSolver solver;
    const SparseMatrix indefinite = from_triplets(3, {{0, 0, 1.0}, {1, 1, -1.0}, {2, 2, 1.0}});
    bool typed = false;
    std::string message;
    const std::string output = captured_output([&] { message = error_message([&] { solver.factorize(indefinite); }, typed); });
    CHECK(typed);
    CHECK(message.find("not positive definite") != std::string::npos);
    CHECK(message.find("column 1 ") != std::string::npos);
    // The column as a number too, for callers that map it back to their
    // own elements (ImplicitSolver names the vertex).
    try {
        CholmodSolver another;
        another.factorize(indefinite);
        FAIL("no throw");
    } catch (const NotPositiveDefinite& e) {
        CHECK(e.column() == 1);
    }
    CHECK(output.empty()); // CHOLMOD printed nothing
    CAPTURE(message);
    CAPTURE(output);

    // No factorization is held after the failure.
    CHECK_THROWS_AS((void)solver.solve(Eigen::VectorXd::Ones(3)), Error);

    // Same pattern, now SPD: usable, without re-analysis.
    const SparseMatrix spd = from_triplets(3, {{0, 0, 1.0}, {1, 1, 2.0}, {2, 2, 4.0}});
    solver.factorize(spd);
    CHECK(solver.symbolic_analyses() == 1);
    CHECK(solver.numeric_factorizations() == 2);
    const Eigen::VectorXd x = solver.solve(Eigen::Vector3d(1, 1, 1));
    CHECK(x[0] == doctest::Approx(1.0));
    CHECK(x[1] == doctest::Approx(0.5));
    CHECK(x[2] == doctest::Approx(0.25));

    // A different SPD pattern works too.
    std::mt19937 rng(3);
    const SparseMatrix A = random_spd(8, 9, 4, rng);
    const Eigen::VectorXd b = random_vector(A.rows(), rng);
    solver.factorize(A);
    CHECK(relative_residual(A, solver.solve(b), b) < RESIDUAL_TOLERANCE);
}

TEST_CASE("cholmod: the failing column is named in A's numbering")
{
    // Tridiagonal, diagonal 4 and off-diagonal -0.1, except A(7,7) = -1: every
    // elimination order meets a negative pivot at column 7 and only there,
    // whatever permutation CHOLMOD's ordering picks.
    Triplets t;
    for (int i = 0; i < 10; ++i) t.emplace_back(i, i, i == 7 ? -1.0 : 4.0);
    for (int i = 0; i + 1 < 10; ++i) {
        t.emplace_back(i, i + 1, -0.1);
        t.emplace_back(i + 1, i, -0.1);
    }
    CholmodSolver solver;
    bool typed = false;
    const std::string message = error_message([&] { solver.factorize(from_triplets(10, t)); }, typed);
    CAPTURE(message);
    CHECK(typed);
    CHECK(message.find("column 7 ") != std::string::npos);

    // Semidefinite: an explicit zero diagonal.
    const SparseMatrix zero = from_triplets(2, {{0, 0, 0.0}, {1, 1, 0.0}});
    CHECK_THROWS_AS(solver.factorize(zero), NotPositiveDefinite);
}

TEST_CASE("cholmod: a non-symmetric matrix throws naming the entry")
{
    CholmodSolver solver;
    bool typed = true;
    // Numerically non-symmetric: A(1,0) = 2, A(0,1) = 1.
    std::string message = error_message(
        [&] { solver.factorize(from_triplets(2, {{0, 0, 4.0}, {1, 1, 4.0}, {1, 0, 2.0}, {0, 1, 1.0}})); }, typed);
    CAPTURE(message);
    CHECK_FALSE(typed);
    CHECK(message.find("not symmetric") != std::string::npos);
    CHECK(message.find("A(1, 0) = 2") != std::string::npos);
    CHECK(message.find("A(0, 1) = 1") != std::string::npos);

    // Structurally non-symmetric: only the lower triangle stored.
    message = error_message([&] { solver.factorize(from_triplets(3, {{0, 0, 4.0}, {1, 1, 4.0}, {2, 2, 4.0}, {2, 0, 1.0}})); },
                            typed);
    CHECK_FALSE(typed);
    CHECK(message.find("A(2, 0) = 1 but A(0, 2) = 0") != std::string::npos);

    // The tolerance is relative to max|A|: 1e-9 off on a matrix of size ~4
    // fails, 1e-15 off passes.
    const auto nearly = [](double off) {
        return from_triplets(2, {{0, 0, 4.0}, {1, 1, 4.0}, {1, 0, 1.0}, {0, 1, 1.0 + off}});
    };
    CHECK_THROWS_AS(solver.factorize(nearly(1e-9)), Error);
    CHECK_NOTHROW(solver.factorize(nearly(1e-15)));
    // Scaled by 1e6 the same relative asymmetry still passes.
    CHECK_NOTHROW(solver.factorize(SparseMatrix(1e6 * nearly(1e-15))));
    CHECK(solver.numeric_factorizations() == 2);

    // Not square.
    CHECK_THROWS_AS(solver.factorize(SparseMatrix(2, 3)), Error);
    CHECK_THROWS_AS(solver.factorize(SparseMatrix(0, 0)), Error);
}

TEST_CASE("cholmod: a non-finite entry throws naming the entry")
{
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double inf = std::numeric_limits<double>::infinity();
    CholmodSolver solver;
    bool typed = true;
    std::string message = error_message(
        [&] {
            solver.factorize(
                from_triplets(3, {{0, 0, 4.0}, {1, 1, 4.0}, {2, 2, 4.0}, {2, 1, nan}, {1, 2, nan}}));
        },
        typed);
    CAPTURE(message);
    CHECK_FALSE(typed);
    CHECK(message.find("A(2, 1) = nan is not finite") != std::string::npos);

    message = error_message([&] { solver.factorize(from_triplets(2, {{0, 0, 4.0}, {1, 1, inf}})); }, typed);
    CHECK(message.find("A(1, 1) = inf is not finite") != std::string::npos);
    CHECK(solver.numeric_factorizations() == 0);
    CHECK(solver.symbolic_analyses() == 0);
}

TEST_CASE("cholmod: solve needs a factorization and a finite right-hand side")
{
    CholmodSolver solver;
    CHECK_THROWS_AS((void)solver.solve(Eigen::VectorXd::Ones(3)), Error);

    solver.factorize(from_triplets(2, {{0, 0, 2.0}, {1, 1, 2.0}}));
    CHECK_THROWS_AS((void)solver.solve(Eigen::VectorXd::Ones(3)), Error);
    CHECK_THROWS_AS((void)solver.solve(Eigen::Vector2d(1, std::numeric_limits<double>::quiet_NaN())), Error);

    // A failed factorize() drops the previous factorization.
    CHECK_THROWS_AS(solver.factorize(from_triplets(2, {{0, 0, 2.0}, {1, 1, -2.0}})), NotPositiveDefinite);
    CHECK_THROWS_AS((void)solver.solve(Eigen::Vector2d(1, 1)), Error);
}

TEST_CASE("cholmod: a moved solver keeps its factorization")
{
    std::mt19937 rng(5);
    const SparseMatrix A = random_spd(5, 6, 3, rng);
    const Eigen::VectorXd b = random_vector(A.rows(), rng);
    CholmodSolver solver;
    solver.factorize(A);
    CholmodSolver moved = std::move(solver);
    CHECK(moved.symbolic_analyses() == 1);
    CHECK(relative_residual(A, moved.solve(b), b) < RESIDUAL_TOLERANCE);
    CholmodSolver assigned;
    assigned = std::move(moved);
    CHECK(relative_residual(A, assigned.solve(b), b) < RESIDUAL_TOLERANCE);
}

TEST_CASE("cholmod: solvers used on several threads at once give the answer of one alone")
{
    // Two simulations side by side (an embedding application's threads,
    // `finesse compare`) each factorize and solve their own systems; before
    // the process-wide CHOLMOD lock about a fifth of such solves came out
    // wrong (the BLAS under CHOLMOD shares its buffers between threads).
    const int n = 480;
    std::vector<Eigen::Triplet<double>> t;
    for (int i = 0; i < n; ++i) {
        t.emplace_back(i, i, 10.0 + (i % 7));
        for (const int d : {1, 9, 17, 40})
            if (i + d < n) {
                t.emplace_back(i, i + d, -1.0 / d);
                t.emplace_back(i + d, i, -1.0 / d);
            }
    }
    Eigen::SparseMatrix<double> A(n, n);
    A.setFromTriplets(t.begin(), t.end());
    const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(n, 1.0, 2.0);
    CholmodSolver alone;
    alone.factorize(A);
    const Eigen::VectorXd expected = alone.solve(b);
    std::atomic<int> wrong{0};
    tbb::parallel_for(0, 2000, [&](int) {
        CholmodSolver s;
        s.factorize(A);
        if (s.solve(b) != expected) ++wrong;
    });
    CHECK(wrong.load() == 0);
}

TEST_CASE("cholmod: every fill-reducing ordering solves, and the analysis reports what it used")
{
    std::mt19937 rng(17);
    const SparseMatrix A = random_spd(30, 40, 60, rng);
    const Eigen::VectorXd b = random_vector(A.rows(), rng);
    for (const Ordering ordering :
         {Ordering::CHOLMOD_DEFAULT, Ordering::AMD, Ordering::METIS, Ordering::NESDIS, Ordering::NATURAL}) {
        CAPTURE(to_string(ordering));
        CholmodSolver solver(ordering);
        CHECK(solver.ordering() == ordering);
        CHECK(solver.analysis().factor_nonzeros == 0);  // nothing analyzed yet
        CHECK_FALSE(solver.factorized());
        solver.factorize(A);
        CHECK(solver.factorized());
        CHECK(relative_residual(A, solver.solve(b), b) < RESIDUAL_TOLERANCE);
        const CholmodAnalysis a = solver.analysis();
        // At least the lower triangle of A, at most a dense factor.
        CHECK(a.factor_nonzeros >= (A.nonZeros() + A.rows()) / 2);
        CHECK(a.factor_nonzeros <= A.rows() * (A.rows() + 1) / 2);
        CHECK(a.flops > 0);
        CHECK(a.ms >= 0);
        if (ordering == Ordering::CHOLMOD_DEFAULT) CHECK((a.ordering == "amd" || a.ordering == "metis"));
        else CHECK(a.ordering == to_string(ordering));
        // A moved-from solver keeps its ordering.
        CholmodSolver moved = std::move(solver);
        solver.factorize(A);
        CHECK(solver.ordering() == ordering);
        CHECK(relative_residual(A, solver.solve(b), b) < RESIDUAL_TOLERANCE);
    }
    CHECK(parse_ordering("metis") == Ordering::METIS);
    CHECK(parse_ordering("cholmod-default") == Ordering::CHOLMOD_DEFAULT);
    bool typed = false;
    CHECK(error_message([] { (void)parse_ordering("colamd"); }, typed) ==
          "unknown ordering 'colamd' (known: cholmod-default, amd, metis, nesdis, natural)");
}

TEST_CASE("cholmod: a solve's two halves, and the trailing factor is the Cholesky factor of the Schur complement")
{
    std::mt19937 rng(29);
    const SparseMatrix A = random_spd(10, 12, 20, rng);
    const Eigen::VectorXd b = random_vector(A.rows(), rng);
    CholmodSolver metis(Ordering::METIS);
    CHECK_THROWS_AS(metis.solve_lower(b), Error);
    CHECK_THROWS_AS(metis.trailing_factor(1), Error);
    metis.factorize(A);
    const Eigen::VectorXd x = metis.solve(b);
    CHECK((metis.solve_upper(metis.solve_lower(b)) - x).norm() <= 1e-12 * x.norm());

    // In the natural order, the last k columns of L factor A22 - A21 A11^-1 A12.
    CholmodSolver natural(Ordering::NATURAL);
    natural.factorize(A);
    const Eigen::Index n = A.rows(), k = 15;
    const Eigen::MatrixXd dense = Eigen::MatrixXd(A);
    const Eigen::MatrixXd A11 = dense.topLeftCorner(n - k, n - k);
    const Eigen::MatrixXd A21 = dense.bottomLeftCorner(k, n - k);
    const Eigen::MatrixXd schur = dense.bottomRightCorner(k, k) - A21 * A11.llt().solve(A21.transpose());
    const Eigen::MatrixXd expected = schur.llt().matrixL();
    const Eigen::MatrixXd trailing = natural.trailing_factor(k);
    CHECK((trailing - expected).norm() <= 1e-12 * expected.norm());
    CHECK(trailing.triangularView<Eigen::StrictlyUpper>().toDenseMatrix().norm() == 0);
    CHECK(natural.trailing_factor(0).size() == 0);
    CHECK((natural.trailing_factor(n) - Eigen::MatrixXd(dense.llt().matrixL())).norm() <= 1e-12 * dense.norm());
    CHECK_THROWS_AS(natural.trailing_factor(n + 1), Error);
    CHECK_THROWS_AS(natural.trailing_factor(-1), Error);
}

TEST_CASE("cholmod: factorize and solve leave the calling thread's OpenMP settings as they found them")
{
    // The wrapper runs CHOLMOD's OpenMP loops (and an OpenMP BLAS) on one
    // thread: max-active-levels 0 and num-threads 1 during its calls; the
    // caller's own settings come back.
    using Get = int (*)();
    using Set = void (*)(int);
    const auto get_levels = reinterpret_cast<Get>(dlsym(RTLD_DEFAULT, "omp_get_max_active_levels"));
    const auto set_levels = reinterpret_cast<Set>(dlsym(RTLD_DEFAULT, "omp_set_max_active_levels"));
    const auto get_threads = reinterpret_cast<Get>(dlsym(RTLD_DEFAULT, "omp_get_max_threads"));
    const auto set_threads = reinterpret_cast<Set>(dlsym(RTLD_DEFAULT, "omp_set_num_threads"));
    if (!get_levels || !set_levels || !get_threads || !set_threads) {
        MESSAGE("skipped: CHOLMOD is not built with OpenMP here");
        return;
    }
    const int levels_before = get_levels(), threads_before = get_threads();
    std::mt19937 rng(19);
    const SparseMatrix A = random_spd(20, 20, 10, rng);
    for (const int levels : {1, 3})
        for (const int threads : {1, 3}) {
            set_levels(levels);
            set_threads(threads);
            CholmodSolver solver;
            solver.factorize(A);
            (void)solver.solve(random_vector(A.rows(), rng));
            CHECK(get_levels() == levels);
            CHECK(get_threads() == threads);
        }
    set_levels(levels_before);
    set_threads(threads_before);
}

TEST_CASE("cholmod: a pthreads OpenBLAS runs one thread per call unless the environment chose")
{
    // Debian's preferred OpenBLAS (libopenblas0-pthread) would otherwise take
    // every core for each call, beside TBB's workers (docs/benchmarks.md, table 19).
    const auto parallel = reinterpret_cast<int (*)()>(dlsym(RTLD_DEFAULT, "openblas_get_parallel"));
    const auto threads = reinterpret_cast<int (*)()>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
    if (!parallel || !threads || parallel() != 1) {
        MESSAGE("skipped: the BLAS here is not the pthreads OpenBLAS");
        return;
    }
    if (std::getenv("OPENBLAS_NUM_THREADS") || std::getenv("GOTO_NUM_THREADS") || std::getenv("OMP_NUM_THREADS")) {
        MESSAGE("skipped: the environment sets the BLAS threads");
        return;
    }
    const CholmodSolver solver;
    CHECK(threads() == 1);
}
