#include "solver/linear_solver.hpp"

#include "geometry/error.hpp"
#include "tests/solver/cloth_systems.hpp"
#include "tests/support.hpp"

#include <Eigen/SparseCore>

#include <tbb/global_control.h>

#include <random>
#include <vector>

using namespace finesse;
using namespace finesse::test;

TEST_CASE("linear solve: multiply_symmetric is A x, the same bits with 1 and 2 threads")
{
    std::mt19937 rng(1);
    const SparseMatrix A = grid_system(20, 30, 1.0, 50.0, 0.5, rng);
    const Eigen::VectorXd x = random_vector(A.cols(), rng);
    Eigen::VectorXd one, two;
    {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
        one = multiply_symmetric(A, x);
    }
    {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
        two = multiply_symmetric(A, x);
    }
    CHECK(one == two);
    CHECK((one - A * x).norm() <= 1e-14 * (A * x).norm());
}

TEST_CASE("linear solve: never reusing factorizes every solve and solves directly")
{
    std::mt19937 rng(2);
    LinearSolveOptions options;
    options.reuse = FactorizationReuse::NEVER;
    LinearSolver solver(options);
    const SparseMatrix A = grid_system(15, 15, 1.0, 100.0, 0.3, rng);
    for (int k = 0; k < 3; ++k) {
        const SparseMatrix B = perturbed(A, 0.01, rng);
        const Eigen::VectorXd b = random_vector(B.rows(), rng);
        CHECK(relative_residual(B, solver.solve(B, b), b) < 1e-12);
    }
    CHECK(solver.counters().solves == 3);
    CHECK(solver.counters().factorizations == 3);
    CHECK(solver.counters().pcg_iterations == 0);
    CHECK(solver.symbolic_analyses() == 1);
}

TEST_CASE("linear solve: PCG reuses the factorization while the matrix changes little, to its tolerance")
{
    std::mt19937 rng(3);
    LinearSolveOptions options;
    options.pcg_tolerance = 1e-8;
    options.pcg_max_iterations = 30;
    options.pcg_refactor_iterations = 30;  // this test: only the cap refactorizes
    LinearSolver solver(options);
    const SparseMatrix A = grid_system(15, 15, 1.0, 100.0, 0.3, rng);
    const Eigen::VectorXd b0 = random_vector(A.rows(), rng);
    // The first solve has nothing to reuse.
    CHECK(relative_residual(A, solver.solve(A, b0), b0) < 1e-12);
    CHECK(solver.counters().factorizations == 1);
    CHECK(solver.counters().pcg_iterations == 0);
    // A 1% change: PCG with the held factorization, no new factorization, and
    // the residual it promises (checked independently, not from PCG's recurrence).
    for (int k = 0; k < 5; ++k) {
        const SparseMatrix B = perturbed(A, 0.01, rng);
        const Eigen::VectorXd b = random_vector(B.rows(), rng);
        const int32_t before = solver.counters().pcg_iterations;
        const Eigen::VectorXd x = solver.solve(B, b);
        CAPTURE(k);
        CHECK(relative_residual(B, x, b) < 1e-7);  // 1e-8 from the recurrence, rounding on top
        CHECK(solver.counters().pcg_iterations > before);
        CHECK(solver.counters().last_relative_residual <= 1e-8);
    }
    CHECK(solver.counters().factorizations == 1);
    // The same matrix as the factorization: one iteration.
    const int32_t before = solver.counters().pcg_iterations;
    const Eigen::VectorXd b = random_vector(A.rows(), rng);
    CHECK(relative_residual(A, solver.solve(A, b), b) < 1e-7);
    CHECK(solver.counters().pcg_iterations - before == 1);
    // b = 0 gives 0 at once.
    CHECK(solver.solve(A, Eigen::VectorXd::Zero(A.rows())) == Eigen::VectorXd::Zero(A.rows()));
    CHECK(solver.counters().factorizations == 1);
}

TEST_CASE("linear solve: a matrix PCG cannot solve within its cap is factorized afresh, and counted")
{
    std::mt19937 rng(4);
    LinearSolveOptions options;
    options.pcg_tolerance = 1e-10;
    options.pcg_max_iterations = 3;
    LinearSolver solver(options);
    const SparseMatrix A = grid_system(15, 15, 1.0, 100.0, 0.3, rng);
    (void)solver.solve(A, random_vector(A.rows(), rng));
    // Stiffness 50x and weights reshuffled: far from A.
    const SparseMatrix B = grid_system(15, 15, 1.0, 5000.0, 0.9, rng);
    const Eigen::VectorXd b = random_vector(B.rows(), rng);
    const Eigen::VectorXd x = solver.solve(B, b);
    CHECK(solver.counters().factorizations == 2);
    CHECK(solver.counters().pcg_iterations == 3);  // spent, then given up
    CHECK(relative_residual(B, x, b) < 1e-12);     // the direct solve's answer
    CHECK(solver.counters().last_relative_residual == 0);
    // B's factorization is held now: B again takes one iteration.
    (void)solver.solve(B, b);
    CHECK(solver.counters().factorizations == 2);
    CHECK(solver.counters().pcg_iterations == 4);
}

TEST_CASE("linear solve: a PCG solve over pcg_refactor_iterations makes the next solve refactorize")
{
    std::mt19937 rng(5);
    LinearSolveOptions options;
    options.pcg_tolerance = 1e-10;
    options.pcg_max_iterations = 100;
    options.pcg_refactor_iterations = 2;
    LinearSolver solver(options);
    const SparseMatrix A = grid_system(15, 15, 1.0, 100.0, 0.3, rng);
    (void)solver.solve(A, random_vector(A.rows(), rng));
    const SparseMatrix B = perturbed(A, 0.2, rng);
    const Eigen::VectorXd b = random_vector(B.rows(), rng);
    (void)solver.solve(B, b);  // converges, in more than 2 iterations
    REQUIRE(solver.counters().pcg_iterations > 2);
    CHECK(solver.counters().factorizations == 1);
    const int32_t iterations = solver.counters().pcg_iterations;
    CHECK(relative_residual(B, solver.solve(B, b), b) < 1e-12);  // refactorized first: a direct solve
    CHECK(solver.counters().factorizations == 2);
    CHECK(solver.counters().pcg_iterations == iterations);
}

TEST_CASE("linear solve: an initial guess is where PCG starts; the exact answer costs no iteration")
{
    std::mt19937 rng(6);
    LinearSolveOptions options;
    options.pcg_tolerance = 1e-8;
    LinearSolver solver(options);
    const SparseMatrix A = grid_system(10, 12, 1.0, 100.0, 0.3, rng);
    const Eigen::VectorXd b = random_vector(A.rows(), rng);
    const Eigen::VectorXd x = solver.solve(A, b);  // the first solve: direct
    const Eigen::VectorXd again = solver.solve(A, b, x);
    CHECK(solver.counters().pcg_iterations == 0);  // x already meets the tolerance
    CHECK(again == x);
    // From a guess off by a little, fewer iterations than from 0.
    const SparseMatrix B = perturbed(A, 0.05, rng);
    const Eigen::VectorXd b2 = random_vector(B.rows(), rng);
    LinearSolver other(options);
    (void)other.solve(A, b);
    const Eigen::VectorXd from_zero = other.solve(B, b2);
    const int32_t cold = other.counters().pcg_iterations;
    const int32_t before = solver.counters().pcg_iterations;
    const Eigen::VectorXd warm = solver.solve(B, b2, Eigen::VectorXd(from_zero + 1e-6 * random_vector(B.rows(), rng)));
    CHECK(solver.counters().pcg_iterations - before < cold);
    CHECK(relative_residual(B, warm, b2) < 1e-7);
    CHECK_THROWS_AS((void)solver.solve(B, b, Eigen::VectorXd::Zero(3)), Error);
    CHECK_THROWS_AS((void)solver.solve(B, Eigen::VectorXd::Zero(3)), Error);
}

TEST_CASE("linear solve: PCG gives the same bits with 1 and 2 threads")
{
    auto run = [](int threads) {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
        std::mt19937 rng(7);
        LinearSolveOptions options;
        options.pcg_tolerance = 1e-9;
        LinearSolver solver(options);
        const SparseMatrix A = grid_system(40, 40, 1.0, 100.0, 0.3, rng);  // 4,800 unknowns: several chunks
        std::vector<Eigen::VectorXd> out;
        out.push_back(solver.solve(A, random_vector(A.rows(), rng)));
        for (int k = 0; k < 3; ++k)
            out.push_back(solver.solve(perturbed(A, 0.02, rng), random_vector(A.rows(), rng)));
        CHECK(solver.counters().pcg_iterations > 3);
        return out;
    };
    CHECK(run(1) == run(2));
}

TEST_CASE("linear solve: options are checked")
{
    LinearSolveOptions o;
    o.pcg_tolerance = 0;
    CHECK_THROWS_AS(LinearSolver{o}, Error);
    o.pcg_tolerance = 1;
    CHECK_THROWS_AS(LinearSolver{o}, Error);
    o = {};
    o.pcg_max_iterations = 0;
    CHECK_THROWS_AS(LinearSolver{o}, Error);
    o = {};
    o.pcg_refactor_iterations = -1;
    CHECK_THROWS_AS(LinearSolver{o}, Error);
    o = {};
    o.split_rows = -1;
    CHECK_THROWS_AS(LinearSolver{o}, Error);
    CHECK(parse_factorization_reuse("pcg") == FactorizationReuse::PCG);
    CHECK(parse_factorization_reuse("never") == FactorizationReuse::NEVER);
    CHECK_THROWS_WITH_AS(parse_factorization_reuse("sometimes"),
                         "unknown factorization reuse 'sometimes' (known: never, pcg)", Error);
}
