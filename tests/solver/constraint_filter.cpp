#include "geometry/error.hpp"
#include "geometry/random.hpp"
#include "solver/constraint_filter.hpp"
#include "tests/support.hpp"

#include <Eigen/Dense>

#include <vector>

using namespace finesse;

namespace {

/// A random symmetric positive definite 3n x 3n matrix of 3x3 blocks with
/// a sparse block pattern (the diagonal and each block (i, i + 1)), both
/// triangles stored, every block of the pattern whole.
Eigen::SparseMatrix<double> block_spd(int n, Random& rng)
{
    Eigen::MatrixXd dense = Eigen::MatrixXd::Zero(3 * n, 3 * n);
    for (int i = 0; i < n; ++i)
        for (int j = i; j <= std::min(i + 1, n - 1); ++j)
            for (int r = 0; r < 3; ++r)
                for (int c = 0; c < 3; ++c) dense(3 * i + r, 3 * j + c) = rng.uniform(-1, 1);
    dense = (dense + dense.transpose()).eval();
    dense += 10.0 * Eigen::MatrixXd::Identity(3 * n, 3 * n);
    std::vector<Eigen::Triplet<double>> entries;
    for (int i = 0; i < n; ++i)
        for (int j = std::max(i - 1, 0); j <= std::min(i + 1, n - 1); ++j)
            for (int r = 0; r < 3; ++r)
                for (int c = 0; c < 3; ++c) entries.emplace_back(3 * i + r, 3 * j + c, dense(3 * i + r, 3 * j + c));
    Eigen::SparseMatrix<double> A(3 * n, 3 * n);
    A.setFromTriplets(entries.begin(), entries.end());
    A.makeCompressed();
    return A;
}

} // namespace

TEST_CASE("constraint filter: S A S + (I - S) block by block, and the filtered solve minimises over the allowed motions")
{
    Random rng(7);
    const int n = 6;
    const Eigen::SparseMatrix<double> A = block_spd(n, rng);
    std::vector<Vec3> directions(n, Vec3::Zero());
    directions[1] = Vec3(1, 2, -2).normalized();
    directions[2] = Vec3(0, 0, 1);
    directions[5] = Vec3(-3, 1, 0.5).normalized();
    Eigen::MatrixXd S = Eigen::MatrixXd::Identity(3 * n, 3 * n);
    for (int i = 0; i < n; ++i)
        S.block<3, 3>(3 * i, 3 * i) -= directions[i] * directions[i].transpose();
    const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(3 * n, 3 * n);
    const Eigen::MatrixXd expected = S * Eigen::MatrixXd(A) * S + (I - S);

    Eigen::SparseMatrix<double> filtered = A;
    filter_block_system(A, directions, filtered);
    CHECK((Eigen::MatrixXd(filtered) - expected).cwiseAbs().maxCoeff() < 1e-12);
    CHECK(filtered.nonZeros() == A.nonZeros());  // the pattern is kept, for the solver's analysis

    Eigen::VectorXd b(3 * n);
    for (int k = 0; k < 3 * n; ++k) b[k] = rng.uniform(-1, 1);
    Eigen::VectorXd rhs = b;
    filter_vector(directions, rhs);
    CHECK((rhs - S * b).cwiseAbs().maxCoeff() < 1e-14);
    Eigen::VectorXd dx = Eigen::MatrixXd(filtered).llt().solve(rhs);
    // The held components are zero, and the quadratic's gradient A dx - b
    // has nothing left in the allowed directions.
    for (int i = 0; i < n; ++i) CHECK(std::abs(directions[i].dot(dx.segment<3>(3 * i))) < 1e-12);
    CHECK((S * (Eigen::MatrixXd(A) * dx - b)).cwiseAbs().maxCoeff() < 1e-10);
    // A matrix of another pattern is a broken contract.
    Eigen::SparseMatrix<double> wrong(3 * n, 3 * n);
    wrong.setIdentity();
    CHECK_THROWS_AS(filter_block_system(A, directions, wrong), Error);
}
