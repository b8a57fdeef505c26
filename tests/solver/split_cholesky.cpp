#include "solver/split_cholesky.hpp"

#include "geometry/error.hpp"
#include "tests/solver/cloth_systems.hpp"
#include "tests/support.hpp"

#include <tbb/global_control.h>

#include <algorithm>
#include <random>
#include <string>
#include <vector>

using namespace finesse;
using namespace finesse::test;

namespace {

/// Two systems side by side that share no entry (two cloths in one matrix).
SparseMatrix two_blocks(const SparseMatrix& A, const SparseMatrix& B)
{
    std::vector<Eigen::Triplet<double>> t;
    for (int col = 0; col < A.outerSize(); ++col)
        for (SparseMatrix::InnerIterator it(A, col); it; ++it) t.emplace_back(it.row(), it.col(), it.value());
    for (int col = 0; col < B.outerSize(); ++col)
        for (SparseMatrix::InnerIterator it(B, col); it; ++it)
            t.emplace_back(A.rows() + it.row(), A.cols() + it.col(), it.value());
    SparseMatrix M(A.rows() + B.rows(), A.cols() + B.cols());
    M.setFromTriplets(t.begin(), t.end());
    M.makeCompressed();
    return M;
}

/// Sets the diagonal entry (r, r) of A to `value`.
void set_diagonal(SparseMatrix& A, Eigen::Index r, double value)
{
    A.coeffRef(r, r) = value;
}

std::string thrown(const std::function<void()>& f)
{
    try {
        f();
    } catch (const std::exception& e) {
        return e.what();
    }
    return "";
}

} // namespace

TEST_CASE("split cholesky: a cloth system splits in two halves and a separator and solves as CHOLMOD does")
{
    std::mt19937 rng(3);
    const SparseMatrix A = grid_system(30, 24, 1.0, 100.0, 0.3, rng);  // 2,160 rows
    SplitCholesky split(0);
    split.factorize(A);
    REQUIRE(split.split());
    const auto [h1, h2] = split.half_rows();
    const auto s = static_cast<int64_t>(split.separator().size());
    CHECK(h1 > 0);
    CHECK(h2 > 0);
    CHECK(s > 0);
    CHECK(h1 + h2 + s == A.rows());
    // A grid of 30 x 24 nodes is cut by about one line of nodes, not more than two.
    CHECK(s <= 3 * 2 * 30);
    // The separator's rows come in a node's three coordinates.
    CHECK(s % 3 == 0);

    CholmodSolver whole;
    whole.factorize(A);
    for (int k = 0; k < 3; ++k) {
        const Eigen::VectorXd b = random_vector(A.rows(), rng);
        const Eigen::VectorXd x = split.solve(b);
        CHECK(relative_residual(A, x, b) < 1e-12);
        CHECK((x - whole.solve(b)).norm() <= 1e-11 * x.norm());
    }
    CHECK(split.symbolic_analyses() == 1);
    CHECK(split.numeric_factorizations() == 1);
}

TEST_CASE("split cholesky: new values of the same pattern re-use the bisection and give the new answer")
{
    std::mt19937 rng(5);
    const SparseMatrix A = grid_system(20, 20, 1.0, 50.0, 0.3, rng);
    SplitCholesky split(0);
    split.factorize(A);
    const std::vector<int32_t> separator = split.separator();
    for (int k = 0; k < 3; ++k) {
        const SparseMatrix B = perturbed(A, 0.2, rng);
        split.factorize(B);
        const Eigen::VectorXd b = random_vector(B.rows(), rng);
        CHECK(relative_residual(B, split.solve(b), b) < 1e-12);
    }
    CHECK(split.separator() == separator);
    CHECK(split.symbolic_analyses() == 1);
    CHECK(split.numeric_factorizations() == 4);

    // Another pattern: analyzed afresh.
    const SparseMatrix C = grid_system(16, 25, 1.0, 50.0, 0.3, rng);
    split.factorize(C);
    const Eigen::VectorXd c = random_vector(C.rows(), rng);
    CHECK(relative_residual(C, split.solve(c), c) < 1e-12);
    CHECK(split.symbolic_analyses() == 2);
}

TEST_CASE("split cholesky: the same bits with 1 and 2 threads")
{
    auto run = [](int threads) {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
        std::mt19937 rng(11);
        const SparseMatrix A = grid_system(36, 30, 1.0, 100.0, 0.3, rng);
        SplitCholesky split(0);
        std::vector<Eigen::VectorXd> out;
        for (int k = 0; k < 3; ++k) {
            split.factorize(perturbed(A, 0.1, rng));
            out.push_back(split.solve(random_vector(A.rows(), rng)));
        }
        return out;
    };
    CHECK(run(1) == run(2));
}

TEST_CASE("split cholesky: below min_rows the matrix is factorized whole, to the bit as by CHOLMOD")
{
    std::mt19937 rng(13);
    const SparseMatrix A = grid_system(12, 10, 1.0, 100.0, 0.3, rng);
    SplitCholesky split(A.rows() + 1);
    split.factorize(A);
    CHECK_FALSE(split.split());
    CHECK(split.separator().empty());
    CholmodSolver whole;
    whole.factorize(A);
    const Eigen::VectorXd b = random_vector(A.rows(), rng);
    CHECK(split.solve(b) == whole.solve(b));
    CHECK_THROWS_AS(SplitCholesky(-1), Error);
}

TEST_CASE("split cholesky: pieces that share no entry split and solve; a bisection that leaves a half empty factorizes whole")
{
    std::mt19937 rng(17);
    const SparseMatrix A = two_blocks(grid_system(10, 10, 1.0, 80.0, 0.3, rng), grid_system(10, 10, 1.0, 80.0, 0.3, rng));
    SplitCholesky split(0);
    split.factorize(A);
    REQUIRE(split.split());
    const Eigen::VectorXd b = random_vector(A.rows(), rng);
    CHECK(relative_residual(A, split.solve(b), b) < 1e-12);

    // Two nodes without a coupling: METIS puts both in one half.
    const SparseMatrix B = two_blocks(grid_system(1, 1, 2.0, 0.0, 0.0, rng), grid_system(1, 1, 3.0, 0.0, 0.0, rng));
    split.factorize(B);
    CHECK_FALSE(split.split());
    const Eigen::VectorXd c = random_vector(B.rows(), rng);
    CHECK(relative_residual(B, split.solve(c), c) < 1e-14);
}

TEST_CASE("split cholesky: a matrix that is not positive definite names its column in A's numbering, and the solver recovers")
{
    std::mt19937 rng(19);
    const SparseMatrix A = grid_system(20, 18, 1.0, 100.0, 0.3, rng);
    SplitCholesky split(0);
    split.factorize(A);
    REQUIRE(split.split());
    REQUIRE(!split.separator().empty());
    // One row of the separator (the halves' factorizations fail in their
    // separator blocks) and one inside a half.
    std::vector<int32_t> rows = {split.separator()[1]};
    for (int32_t r = 7; r < A.rows(); ++r)
        if (std::find(split.separator().begin(), split.separator().end(), r) == split.separator().end()) {
            rows.push_back(r);
            break;
        }
    for (const int32_t r : rows) {
        CAPTURE(r);
        SparseMatrix B = A;
        set_diagonal(B, r, -1.0);
        int64_t column = -2;
        std::string message;
        try {
            split.factorize(B);
        } catch (const NotPositiveDefinite& e) {
            column = e.column();
            message = e.what();
        }
        CHECK(column == r);
        CHECK(message.find("SplitCholesky::factorize: matrix (1080 x 1080) is not positive definite") == 0);
        CHECK(message.find("at column " + std::to_string(r) + " (0-based)") != std::string::npos);
        CHECK_FALSE(split.factorized());
        CHECK_THROWS_AS(split.solve(Eigen::VectorXd::Ones(A.rows())), Error);
    }
    split.factorize(A);
    const Eigen::VectorXd b = random_vector(A.rows(), rng);
    CHECK(relative_residual(A, split.solve(b), b) < 1e-12);
    CHECK(split.symbolic_analyses() == 1);
}

TEST_CASE("split cholesky: halves that factorize and a separator whose Schur complement does not")
{
    // Three nodes in a path, 0 - 2 - 1, three coordinates each: A_kk = I,
    // A_k2 = I, A_22 = 1.5 I. Each half with the separator is positive
    // definite (1.5 - 1 > 0); the whole is not (1.5 - 1 - 1 < 0).
    std::vector<Eigen::Triplet<double>> t;
    for (int d = 0; d < 3; ++d) {
        t.emplace_back(d, d, 1.0);
        t.emplace_back(3 + d, 3 + d, 1.0);
        t.emplace_back(6 + d, 6 + d, 1.5);
        for (int k = 0; k < 2; ++k) {
            t.emplace_back(3 * k + d, 6 + d, 1.0);
            t.emplace_back(6 + d, 3 * k + d, 1.0);
        }
    }
    SparseMatrix A(9, 9);
    A.setFromTriplets(t.begin(), t.end());
    SplitCholesky split(0);
    int64_t column = -2;
    try {
        split.factorize(A);
    } catch (const NotPositiveDefinite& e) {
        column = e.column();
    }
    REQUIRE(split.separator() == std::vector<int32_t>{6, 7, 8});
    CHECK(column == 6);
    CHECK_FALSE(split.factorized());
}

TEST_CASE("split cholesky: bad input is named like CholmodSolver names it")
{
    std::mt19937 rng(23);
    SparseMatrix A = grid_system(8, 8, 1.0, 10.0, 0.3, rng);
    SplitCholesky split(0);
    CHECK(thrown([&] { split.solve(Eigen::VectorXd::Ones(A.rows())); }) ==
          "SplitCholesky::solve: no factorization (factorize() was not called or failed)");
    CHECK(thrown([&] { split.factorize(SparseMatrix(3, 4)); }) ==
          "SplitCholesky::factorize: matrix is 3 x 4, not square with at least one row");
    SparseMatrix nonsymmetric = A;
    nonsymmetric.coeffRef(4, 1) += 1.0;
    CHECK(thrown([&] { split.factorize(nonsymmetric); }).find("SplitCholesky::factorize: matrix not symmetric: A(4, 1)") == 0);
    SparseMatrix infinite = A;
    infinite.coeffRef(2, 2) = std::numeric_limits<double>::infinity();
    CHECK(thrown([&] { split.factorize(infinite); }) == "SplitCholesky::factorize: A(2, 2) = inf is not finite");
    split.factorize(A);
    CHECK(thrown([&] { split.solve(Eigen::VectorXd::Ones(3)); }) ==
          "SplitCholesky::solve: right-hand side has 3 entries, the matrix has 192 rows");
    Eigen::VectorXd b = Eigen::VectorXd::Ones(A.rows());
    b[5] = std::numeric_limits<double>::quiet_NaN();
    CHECK(thrown([&] { split.solve(b); }) == "SplitCholesky::solve: b(5) = nan is not finite");
}
