#include "tools/bench_clean_step.hpp"
#include "tools/bench_statistics.hpp"

#include "engine/scene.hpp"
#include "engine/simulation.hpp"
#include "geometry/generate.hpp"
#include "solver/cholmod_solver.hpp"
#include "solver/split_cholesky.hpp"

#include <Eigen/CholmodSupport>

#include <dlfcn.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

namespace finesse::bench {

namespace {

using SparseMatrix = Eigen::SparseMatrix<double>;
using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point start)
{
    return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}


double mean(const std::vector<double>& v)
{
    double sum = 0;
    for (double x : v) sum += x;
    return v.empty() ? 0 : sum / static_cast<double>(v.size());
}

double rms_difference(const std::vector<Vec3>& a, const std::vector<Vec3>& b)
{
    double sum = 0;
    for (std::size_t i = 0; i < a.size(); ++i) sum += (a[i] - b[i]).squaredNorm();
    return std::sqrt(sum / static_cast<double>(a.size()));
}

struct Case {
    std::string name;
    LoadedScene scene;
    int32_t steps = 0;
};

/// The garment of `file` hanging without contact: no obstacle, no collision
/// handling, the vertices within `band` of its highest point pinned.
Case hanging_garment(const std::filesystem::path& file, double band, int32_t steps)
{
    Scene scene = read_scene(file);
    scene.obstacles.clear();
    scene.collision.enabled = false;
    scene.dch.method = DchMethod::NONE;
    scene.cloths.resize(1);
    LoadedScene loaded = load_scene(scene);
    const std::vector<Vec3>& x = loaded.cloths[0].x;
    double top = -1e300;
    for (const Vec3& p : x) top = std::max(top, p.y());
    std::vector<int32_t>& pinned = loaded.scene.cloths[0].pinned;
    pinned.clear();
    for (int32_t v = 0; v < static_cast<int32_t>(x.size()); ++v)
        if (x[v].y() >= top - band) pinned.push_back(v);
    char name[256];
    std::snprintf(name, sizeof name, "%s hanging (%d vertices, %zu pinned)", file.stem().string().c_str(),
                  loaded.cloths[0].vertex_count(), pinned.size());
    return {name, std::move(loaded), steps};
}

/// Table 4's handkerchief: n x n cells hanging from its two top corners,
/// without collision handling (table 4's step: assembly, solve, commit).
Case hanging_sheet(int32_t n, int32_t steps)
{
    Scene scene = default_scene();
    scene.collision.enabled = false;
    HandkerchiefOptions sheet;
    sheet.n = n;
    scene.cloths[0].generate = sheet;
    scene.cloths[0].pinned = {handkerchief_top_left(n), handkerchief_top_right(n)};
    LoadedScene loaded = load_scene(scene);
    const std::string name = "handkerchief " + std::to_string(n) + " x " + std::to_string(n) + " (" +
                             std::to_string(loaded.cloths[0].vertex_count()) + " vertices)";
    return {name, std::move(loaded), steps};
}

/// The system matrix of `c`'s cloth after its first step.
SparseMatrix first_matrix(const Case& c)
{
    Simulation sim(c.scene, SimulationOptions{1});
    sim.step();
    return sim.cloth_solver(0).system_matrix();
}

void orderings(const std::vector<Case>& cases, int32_t repeats)
{
    std::printf("\n### Fill-reducing orderings\n\n"
                "CholmodSolver (supernodal LL^T) on the system matrix after the first step; each ordering's solver "
                "analyzes once, then the %d rounds take the orderings in turn (factorize, then solve one "
                "right-hand side); medians. \"used\": the ordering CHOLMOD's analysis reports.\n\n"
                "| matrix | rows | ordering | used | analysis ms | nonzeros of L | Gflop | factorization ms | solve ms | "
                "factorization / METIS's |\n|---|---|---|---|---|---|---|---|---|---|\n",
                repeats);
    const Ordering all[] = {Ordering::CHOLMOD_DEFAULT, Ordering::AMD, Ordering::METIS, Ordering::NESDIS};
    for (const Case& c : cases) {
        const SparseMatrix A = first_matrix(c);
        const Eigen::VectorXd b = Eigen::VectorXd::Ones(A.rows());
        std::vector<CholmodSolver> solvers;
        for (Ordering o : all) {
            solvers.emplace_back(o);
            solvers.back().factorize(A);
        }
        std::vector<std::vector<double>> factor(4), solve(4);
        for (int32_t r = 0; r < repeats; ++r)
            for (std::size_t k = 0; k < solvers.size(); ++k) {
                auto t = Clock::now();
                solvers[k].factorize(A);
                factor[k].push_back(ms_since(t));
                t = Clock::now();
                (void)solvers[k].solve(b);
                solve[k].push_back(ms_since(t));
            }
        const double metis = median(factor[2]);
        for (std::size_t k = 0; k < solvers.size(); ++k) {
            const CholmodAnalysis a = solvers[k].analysis();
            std::printf("| %s | %lld | %s | %s | %.1f | %.3g | %.2f | %.1f | %.2f | %.2fx |\n", c.name.c_str(),
                        static_cast<long long>(A.rows()), to_string(all[k]), a.ordering.c_str(), a.ms,
                        a.factor_nonzeros, a.flops / 1e9, median(factor[k]), median(solve[k]),
                        median(factor[k]) / metis);
            std::fflush(stdout);
        }
    }
}

/// CHOLMOD called directly through Eigen (its OpenMP loops ask for
/// CHOLMOD_OMP_NUM_THREADS threads) against CholmodSolver, which runs them on
/// the calling thread; the same matrix, METIS, rounds in turn.
void openmp_threads(const std::vector<Case>& cases, int32_t repeats)
{
    std::printf("\n### CHOLMOD's OpenMP threads\n\n"
                "One numeric factorization (METIS), medians of %d rounds taken in turn: CHOLMOD through Eigen "
                "directly (its OpenMP loops with the %d threads of its build) and through CholmodSolver (the "
                "same loops on the calling thread; its time includes its finite and symmetry checks).\n\n"
                "| matrix | rows | CHOLMOD's OpenMP teams ms | on the calling thread ms | ratio |\n|---|---|---|---|---|\n",
                repeats, CHOLMOD_OMP_NUM_THREADS);
    for (const Case& c : cases) {
        const SparseMatrix A = first_matrix(c);
        Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower> raw;
        raw.cholmod().print = 0;
        raw.cholmod().nmethods = 1;
        raw.cholmod().method[0].ordering = CHOLMOD_METIS;
        raw.analyzePattern(A);
        raw.factorize(A);
        CholmodSolver wrapped(Ordering::METIS);
        wrapped.factorize(A);
        std::vector<double> teams, serial;
        for (int32_t r = 0; r < repeats; ++r) {
            auto t = Clock::now();
            raw.factorize(A);
            teams.push_back(ms_since(t));
            t = Clock::now();
            wrapped.factorize(A);
            serial.push_back(ms_since(t));
        }
        std::printf("| %s | %lld | %.1f | %.1f | %.2fx |\n", c.name.c_str(), static_cast<long long>(A.rows()),
                    median(teams), median(serial), median(teams) / median(serial));
        std::fflush(stdout);
    }
}

/// One CHOLMOD factorization of the whole matrix against SplitCholesky's two
/// halves and separator on 1 and 2 threads; the same matrix, rounds in turn.
void split_factorizations(const std::vector<Case>& cases, int32_t repeats)
{
    std::printf("\n### The factorization in two halves\n\n"
                "CholmodSolver (METIS) on the whole system matrix after the first step against SplitCholesky "
                "(integrator.linear_solve.split_rows): two halves and their separator, the halves side by side on "
                "2 threads; medians of %d rounds taken in turn (factorize, then solve one right-hand side). "
                "\"difference\": |x_split - x_whole| / |x_whole|.\n\n"
                "| matrix | rows | separator rows | halves' rows | whole factorization ms | whole solve ms | split "
                "factorization ms, 1 thread | split solve ms, 1 thread | split factorization ms, 2 threads | split solve "
                "ms, 2 threads | whole / split on 2 threads (factorization) | split 1 thread / 2 threads (factorization) | "
                "same bits on 1 and 2 threads | difference |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
                repeats);
    for (const Case& c : cases) {
        const SparseMatrix A = first_matrix(c);
        const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(A.rows(), 1.0, 2.0);
        CholmodSolver whole(Ordering::METIS);
        whole.factorize(A);
        tbb::task_arena one(1), two(2);
        SplitCholesky split1(0), split2(0);
        one.execute([&] { split1.factorize(A); });
        two.execute([&] { split2.factorize(A); });
        std::vector<double> wf, ws, f1, s1, f2, s2;
        Eigen::VectorXd xw, x1, x2;
        auto time = [](std::vector<double>& out, const auto& f) {
            const auto t = Clock::now();
            f();
            out.push_back(ms_since(t));
        };
        for (int32_t r = 0; r < repeats; ++r) {
            time(wf, [&] { whole.factorize(A); });
            time(ws, [&] { xw = whole.solve(b); });
            one.execute([&] {
                time(f1, [&] { split1.factorize(A); });
                time(s1, [&] { x1 = split1.solve(b); });
            });
            two.execute([&] {
                time(f2, [&] { split2.factorize(A); });
                time(s2, [&] { x2 = split2.solve(b); });
            });
        }
        const auto [h1, h2] = split2.half_rows();
        std::printf("| %s | %lld | %zu | %lld + %lld | %.1f | %.2f | %.1f | %.2f | %.1f | %.2f | %.2fx | %.2fx | %s | "
                    "%.1e |\n",
                    c.name.c_str(), static_cast<long long>(A.rows()), split2.separator().size(),
                    static_cast<long long>(h1), static_cast<long long>(h2), median(wf), median(ws), median(f1),
                    median(s1), median(f2), median(s2), median(wf) / median(f2), median(f1) / median(f2),
                    x1 == x2 ? "yes" : "no", (x2 - xw).norm() / xw.norm());
        std::fflush(stdout);
    }
}

struct StepRun {
    std::vector<double> assembly, solve, step;
    int64_t factorizations = 0, pcg_iterations = 0;
    std::vector<Vec3> x;
    double fresh_ms = 0;  ///< one fresh factorization + solve of the last step's matrix (median)
};

StepRun run_steps(const Case& c, int threads, FactorizationReuse reuse, HessianProjection projection,
                  int32_t repeats)
{
    LoadedScene scene = c.scene;
    scene.scene.integrator.linear_solve.reuse = reuse;
    scene.scene.integrator.projection = projection;
    Simulation sim(std::move(scene), SimulationOptions{threads});
    sim.step();  // warm-up: the symbolic analysis
    StepRun r;
    for (int32_t i = 0; i < c.steps; ++i) {
        const StepStats& s = sim.step();
        double total = 0;
        for (const auto& [node, ms] : s.node_ms) {
            total += ms;
            if (node == "assembly") r.assembly.push_back(ms);
            if (node == "solve") r.solve.push_back(ms);
        }
        r.step.push_back(total);
        r.factorizations += s.factorizations;
        r.pcg_iterations += s.pcg_iterations;
    }
    r.x = sim.cloth_state(0).x;
    // One fresh factorization + solve of the same matrix, in the same run.
    const SparseMatrix& A = sim.cloth_solver(0).system_matrix();
    const Eigen::VectorXd b = Eigen::VectorXd::Ones(A.rows());
    CholmodSolver fresh(Ordering::METIS);
    fresh.factorize(A);
    std::vector<double> times;
    for (int32_t k = 0; k < repeats; ++k) {
        const auto t = Clock::now();
        fresh.factorize(A);
        (void)fresh.solve(b);
        times.push_back(ms_since(t));
    }
    r.fresh_ms = median(times);
    return r;
}

void steps(const std::vector<Case>& cases, const std::vector<int>& threads, int32_t repeats)
{
    const std::string base = std::to_string(threads.front()) + (threads.front() == 1 ? " thread" : " threads");
    std::printf("\n### The clean step\n\n"
                "Each run: one warm-up step, then the measured steps (ms per step: mean, and median for the "
                "step). \"never\": a fresh factorization every step; \"pcg\": the default factorization reuse "
                "(scene-format.md, integrator.linear_solve); \"never, eigen\": a fresh factorization and the "
                "earlier element Hessians (per-element eigen-decompositions). \"fresh factorization + solve\": one CHOLMOD "
                "factorization of the whole matrix and solve (CholmodSolver, on one thread) of the last step's matrix "
                "in the same run (median of %d). \"RMS "
                "difference\": the row's cloth against never's at the end, over all vertices.\n\n"
                "| scene | steps | threads | linear solve | assembly ms | solve ms | step ms | median step ms | "
                "factorizations / step | PCG iterations / step | fresh factorization + solve ms | step / fresh "
                "factorization + solve | step %s / this | same cloth as %s | RMS difference to never (m) |\n"
                "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
                repeats, base.c_str(), base.c_str());
    for (const Case& c : cases) {
        std::vector<StepRun> first;  // per row, at threads.front()
        for (std::size_t t = 0; t < threads.size(); ++t) {
            const StepRun never = run_steps(c, threads[t], FactorizationReuse::NEVER, HessianProjection::REDUCED, repeats);
            const StepRun pcg = run_steps(c, threads[t], FactorizationReuse::PCG, HessianProjection::REDUCED, repeats);
            const StepRun eigen = run_steps(c, threads[t], FactorizationReuse::NEVER, HessianProjection::EIGEN, repeats);
            if (t == 0) first = {never, pcg, eigen};
            const StepRun* runs[] = {&never, &pcg, &eigen};
            const char* names[] = {"never", "pcg", "never, eigen"};
            for (int k = 0; k < 3; ++k) {
                const StepRun& r = *runs[k];
                const double per = 1.0 / static_cast<double>(c.steps);
                char ratio[32] = "", same[8] = "";
                if (t > 0) {
                    std::snprintf(ratio, sizeof ratio, "%.2fx", mean(first[k].step) / mean(r.step));
                    std::snprintf(same, sizeof same, "%s", r.x == first[k].x ? "yes" : "no");
                }
                char rms[32] = "";
                if (k > 0) std::snprintf(rms, sizeof rms, "%.2e", rms_difference(r.x, never.x));
                std::printf("| %s | %d | %d | %s | %.1f | %.1f | %.1f | %.1f | %.2f | %.1f | %.1f | %.2f | %s | %s | %s |\n",
                            c.name.c_str(), c.steps, threads[t], names[k], mean(r.assembly), mean(r.solve),
                            mean(r.step), median(r.step), static_cast<double>(r.factorizations) * per,
                            static_cast<double>(r.pcg_iterations) * per, r.fresh_ms, mean(r.step) / r.fresh_ms, ratio,
                            same, rms);
                std::fflush(stdout);
            }
        }
    }
}

} // namespace

void clean_step(const CleanStepOptions& options)
{
    std::vector<Case> cases;
    if (options.garment_scene)
        cases.push_back(hanging_garment(*options.garment_scene, options.pin_band, options.quick ? 3 : options.steps));
    else
        std::printf("\n(no --clean-scene FILE given: the hanging garment is skipped)\n");
    const int32_t small = options.quick ? 8 : 99;
    std::vector<Case> matrices = cases;
    matrices.push_back(hanging_sheet(small, 1));
    const Case large = hanging_sheet(options.quick ? 12 : options.sheet_cells, options.quick ? 3 : options.sheet_steps);
    matrices.push_back(large);
    const int32_t repeats = options.quick ? 1 : options.repeats;
    orderings(matrices, repeats);
    openmp_threads(matrices, repeats);
    split_factorizations(matrices, repeats);
    cases.push_back(large);
    steps(cases, options.threads, repeats);
}

void blas_check(const CleanStepOptions& options, int32_t pairs)
{
    // The BLAS: OpenBLAS tells its build; otherwise say so.
    std::string blas = "not OpenBLAS (no openblas_get_config: the reference BLAS or another)";
    if (const auto config = reinterpret_cast<char* (*)()>(dlsym(RTLD_DEFAULT, "openblas_get_config"))) {
        blas = std::string("OpenBLAS: ") + config();
        if (const auto threads = reinterpret_cast<int (*)()>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads")))
            blas += ", " + std::to_string(threads()) + " thread(s)";
    }
    const Case c = options.garment_scene ? hanging_garment(*options.garment_scene, options.pin_band, 1)
                                         : hanging_sheet(options.quick ? 12 : 99, 1);
    const SparseMatrix A = first_matrix(c);
    const Eigen::VectorXd b = Eigen::VectorXd::Ones(A.rows());
    CholmodSolver solver(Ordering::METIS);
    solver.factorize(A);
    std::vector<double> times;
    for (int32_t k = 0; k < (options.quick ? 1 : options.repeats); ++k) {
        const auto t = Clock::now();
        solver.factorize(A);
        (void)solver.solve(b);
        times.push_back(ms_since(t));
    }
    // Concurrent CHOLMOD without the lock: the 480 x 480 banded system of
    // tests/solver/cholmod_solver.cpp, the case that once failed.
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
    SparseMatrix B(n, n);
    B.setFromTriplets(t.begin(), t.end());
    const Eigen::VectorXd rhs = Eigen::VectorXd::LinSpaced(n, 1.0, 2.0);
    auto solve_unlocked = [&] {
        Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower> llt;
        llt.cholmod().print = 0;
        llt.compute(B);
        return Eigen::VectorXd(llt.solve(rhs));
    };
    const Eigen::VectorXd expected = solve_unlocked();
    std::atomic<int> wrong{0};
    const auto start = Clock::now();
    tbb::parallel_for(0, pairs, [&](int) {
        if (solve_unlocked() != expected) ++wrong;
    });
    std::printf("\n### BLAS\n\n%s\n\n| matrix | rows | factorization + solve ms (median of %d) | concurrent "
                "factorize + solve pairs without the lock | wrong answers | their wall s |\n|---|---|---|---|---|---|\n"
                "| %s | %lld | %.1f | %d | %d | %.1f |\n",
                blas.c_str(), static_cast<int>(times.size()), c.name.c_str(), static_cast<long long>(A.rows()),
                median(times), pairs, wrong.load(), ms_since(start) / 1000);
    std::fflush(stdout);
}

} // namespace finesse::bench
