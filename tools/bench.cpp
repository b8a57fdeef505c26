// finesse-bench: run time against error for each integrator, ms/step
// against vertex count split into assembly, factorization and solve, and the
// intersection analysis's time against mesh size split into its stages,
// ESEF's steps and wall time to untangle exploded handkerchiefs (the demo's
// seeds, and the tangle family: tools/bench_family.hpp), and the cost
// of continuous collision handling: CCD queries per second on a benchmark's
// queries, and a 10k-vertex cloth falling onto itself and onto a body.
// A benchmark, not a test: it measures and prints, it asserts nothing.
// Results and the command are in docs/benchmarks.md.

#include "dch/intersection_analysis.hpp"
#include "engine/simulation.hpp"
#include "engine/stats.hpp"
#include "geometry/broad_phase.hpp"
#include "geometry/ccd.hpp"
#include "geometry/error.hpp"
#include "geometry/generate.hpp"
#include "geometry/predicates.hpp"
#include "geometry/topology.hpp"
#include "geometry/triangle_intersection.hpp"
#include "solver/implicit_solver.hpp"
#include "tools/bench_clean_step.hpp"
#include "tools/bench_family.hpp"
#include "tools/bench_stall.hpp"
#include "tools/bench_statistics.hpp"
#include "tools/bench_stress.hpp"
#include "tools/ccd_queries.hpp"
#include "tools/tangled_step_flags.hpp"
#include "tools/untangle_overrides.hpp"

#include <CLI/CLI.hpp>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <numbers>
#include <optional>
#include <thread>

namespace {

using namespace finesse;

struct Variant {
    const char* name;
    IntegratorOptions options;
};

/// The swinging handkerchief: flat and horizontal (x-z plane), held along
/// one whole edge, released under gravity: a large, smooth motion. Held at
/// two corners only, the edge between them sags, the cloth compresses
/// sideways and buckles into folds, and without collision handling it
/// passes through itself: the motion is then chaotic and no run converges
/// to another (seen here: the error did not shrink with dt).
Mesh swinging_sheet(int n)
{
    HandkerchiefOptions o;
    o.n = n;
    Mesh mesh = generate_handkerchief(o);
    for (Vec3& p : mesh.x) p = Vec3(p.x(), 0.0, p.y());
    return mesh;
}

struct Run {
    std::vector<Vec3> x;
    double ms_per_step = 0;
    double factorizations_per_step = 0, pcg_iterations_per_step = 0;
};

Run simulate(const Mesh& mesh, const std::vector<int32_t>& pinned, const Material& material,
             const IntegratorOptions& options, double dt, double seconds)
{
    ImplicitSolver solver(mesh, pinned, material, options);
    ClothState state;
    state.x = mesh.x;
    state.v.assign(mesh.x.size(), Vec3::Zero());
    const int steps = static_cast<int>(std::lround(seconds / dt));
    const auto start = std::chrono::steady_clock::now();
    int64_t factorizations = 0, iterations = 0;
    for (int i = 0; i < steps; ++i) {
        solver.assemble(state, dt, Vec3(0, -9.81, 0));
        solver.solve();
        solver.commit(state);
        factorizations += solver.linear_solve_last_step().factorizations;
        iterations += solver.linear_solve_last_step().pcg_iterations;
    }
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    return {state.x, ms / steps, static_cast<double>(factorizations) / steps, static_cast<double>(iterations) / steps};
}

double rms_difference(const std::vector<Vec3>& a, const std::vector<Vec3>& b)
{
    double sum = 0;
    for (std::size_t i = 0; i < a.size(); ++i) sum += (a[i] - b[i]).squaredNorm();
    return std::sqrt(sum / static_cast<double>(a.size()));
}

/// Run time against error: each integrator with a fresh factorization every
/// Newton iteration ("never", the reference's solve too), with the default
/// factorization reuse ("pcg"), and with the earlier element Hessians
/// (per-element eigen-decomposition, "never, eigen"). The error is against
/// the same integrator at dt / 16 with a fresh factorization and the
/// engine's Hessians; "to fresh" is a row's distance from the fresh row of
/// the same integrator and dt.
void accuracy(int n, double seconds, const std::vector<double>& dts, const Material& material)
{
    const Mesh mesh = swinging_sheet(n);
    std::vector<int32_t> pinned;
    for (int32_t i = 0; i <= n; ++i) pinned.push_back(handkerchief_top_left(n) + i);
    IntegratorOptions be, bdf2, be_newton, bdf2_newton;
    bdf2.integrator = bdf2_newton.integrator = Integrator::BDF2;
    be_newton.newton_iterations = bdf2_newton.newton_iterations = 4;
    const Variant variants[] = {{"backward-euler", be},
                                {"bdf2", bdf2},
                                {"backward-euler, 4 Newton", be_newton},
                                {"bdf2, 4 Newton", bdf2_newton}};
    struct Solve {
        const char* name;
        FactorizationReuse reuse;
        HessianProjection projection;
    };
    const Solve solves[] = {{"never", FactorizationReuse::NEVER, HessianProjection::REDUCED},
                            {"pcg", FactorizationReuse::PCG, HessianProjection::REDUCED},
                            {"never, eigen", FactorizationReuse::NEVER, HessianProjection::EIGEN}};
    const double reference_dt = *std::min_element(dts.begin(), dts.end()) / 16;
    std::cout << "\n### Run time against error\n\n"
              << "Swinging handkerchief, " << mesh.vertex_count() << " vertices, bending " << material.bending
              << " N m, damping " << material.damping << " s, " << seconds
              << " s simulated; error = RMS vertex distance from the same integrator at dt = " << reference_dt
              << " s (fresh factorizations); \"to fresh\": from the row with a fresh factorization at the same dt."
              << "\n\n| integrator | linear solve | dt (s) | ms/step | factorizations / step | PCG iterations / step | "
                 "RMS error (m) | RMS difference to fresh (m) |\n|---|---|---|---|---|---|---|---|\n";
    for (const Variant& v : variants) {
        IntegratorOptions fresh_options = v.options;
        fresh_options.linear_solve.reuse = FactorizationReuse::NEVER;
        const Run reference = simulate(mesh, pinned, material, fresh_options, reference_dt, seconds);
        for (double dt : dts) {
            Run fresh;
            for (const Solve& solve : solves) {
                IntegratorOptions o = v.options;
                o.linear_solve.reuse = solve.reuse;
                o.projection = solve.projection;
                const Run run = simulate(mesh, pinned, material, o, dt, seconds);
                if (solve.reuse == FactorizationReuse::NEVER && solve.projection == HessianProjection::REDUCED)
                    fresh = run;
                char to_fresh[32] = "";
                if (&solve != &solves[0]) std::snprintf(to_fresh, sizeof to_fresh, "%.3e", rms_difference(run.x, fresh.x));
                std::printf("| %s | %s | %g | %.2f | %.2f | %.1f | %.3e | %s |\n", v.name, solve.name, dt,
                            run.ms_per_step, run.factorizations_per_step, run.pcg_iterations_per_step,
                            rms_difference(run.x, reference.x), to_fresh);
                std::fflush(stdout);
            }
        }
    }
}

void scaling(const std::vector<int>& sizes, int steps)
{
    std::cout << "\n### ms/step against vertex count\n\n"
              << "Hanging handkerchief, backward Euler, dt = 0.02 s; mean of " << steps
              << " steps after one warm-up step (which also does the symbolic analysis).\n\n"
              << "| vertices | threads | assembly | factorization | solve | step | assembly 1 / 2 threads |\n"
              << "|---|---|---|---|---|---|---|\n";
    for (int n : sizes) {
        double assembly_one = 0;
        for (int threads : {1, 2}) {
            Scene scene = default_scene();
            HandkerchiefOptions sheet;
            sheet.n = n;
            scene.cloths[0].generate = sheet;
            scene.cloths[0].pinned = {handkerchief_top_left(n), handkerchief_top_right(n)};
            Simulation sim(load_scene(scene), SimulationOptions{threads});
            sim.step();
            double assembly = 0, factorization = 0, substitution = 0, total = 0;
            for (int i = 0; i < steps; ++i) {
                const StepStats& s = sim.step();
                for (const auto& [node, ms] : s.node_ms) {
                    total += ms;
                    if (node == "assembly") assembly += ms;
                }
                factorization += sim.cloth_solver(0).factorization_ms_last_step();
                substitution += sim.cloth_solver(0).substitution_ms_last_step();
            }
            assembly /= steps;
            if (threads == 1) assembly_one = assembly;
            std::printf("| %d | %d | %.1f | %.1f | %.1f | %.1f | %s |\n", sim.cloth_mesh(0).vertex_count(), threads,
                        assembly, factorization / steps, substitution / steps, total / steps,
                        threads == 2 ? (std::to_string(assembly_one / assembly).substr(0, 4) + "x").c_str() : "");
            std::fflush(stdout);
        }
    }
}


double milliseconds_since(std::chrono::steady_clock::time_point start)
{
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

double total_ms(const IntersectionAnalysisTimings& t)
{
    return t.broad_phase_ms + t.pair_tests_ms + t.paths_ms + t.coloring_ms;
}

/// An exploded handkerchief of n x n cells (default size and seed) with
/// r0 = the central area's half side, as in thesis 6.3 (r0 = 0.125 m = 0.5 x
/// 0.25 m). With the central fraction about 11 / n every mesh explodes a
/// scaled patch of about 11 x 11 vertices, so the intersecting pairs stay in
/// the thousands while the rest of the sheet, flat at z = 0, grows.
ExplodedHandkerchiefOptions exploded_sheet(int n, double central_fraction)
{
    ExplodedHandkerchiefOptions o;
    o.sheet.n = n;
    o.central_fraction = central_fraction;
    o.r0 = central_fraction * 0.5 * o.sheet.size;
    return o;
}

struct AnalysisCase {
    int n;
    double central_fraction;
    bool brute_force;
};

void analysis(const std::vector<AnalysisCase>& cases, int runs)
{
    const ExplodedHandkerchiefOptions defaults = exploded_sheet(1, 1.0);
    std::cout << "\n### Intersection analysis against triangle count\n\n"
              << "Exploded handkerchiefs (size " << defaults.sheet.size << " m, seed " << defaults.sheet.seed
              << ", r0 = central fraction x " << defaults.r0 << " m); "
              << "analyze_intersections, the fastest of " << runs
              << (runs == 1 ? " run" : " runs")
              << " (by total; its stages shown). \"fill visits\": vertices the coloring's flood fills "
                 "visited, over all intersections.\n\n";
    for (const AnalysisCase& c : cases) {
        const ExplodedHandkerchiefOptions o = exploded_sheet(c.n, c.central_fraction);
        const Mesh flat = generate_handkerchief(o.sheet);
        const Mesh mesh = generate_exploded_handkerchief(o);
        int exploded = 0;
        for (std::size_t v = 0; v < mesh.x.size(); ++v) exploded += mesh.x[v] != flat.x[v];
        std::printf("- n = %d: %zu triangles, %d vertices, central fraction %g, r0 = %g m: %d vertices exploded\n",
                    c.n, mesh.triangles.size(), mesh.vertex_count(), o.central_fraction, o.r0, exploded);
    }
    std::cout << "\n| triangles | vertices | threads | candidate pairs | intersecting pairs | paths | red vertices "
                 "| fill visits | broad phase ms | pair tests ms | paths ms | coloring ms | total ms "
                 "| total 1 / 2 threads |\n"
              << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    std::fflush(stdout);

    struct BruteForce {
        std::size_t triangles = 0;
        int threads = 0;
        double ms = 0, candidates_ms = 0;
        bool same = false;
        double tested_pairs = 0;
    };
    std::vector<BruteForce> brute;
    std::vector<std::string> fallbacks;
    for (const AnalysisCase& c : cases) {
        const Mesh mesh = generate_exploded_handkerchief(exploded_sheet(c.n, c.central_fraction));
        const Topology topology = Topology::build(mesh);
        double total_one = 0;
        for (int threads : {1, 2}) {
            const tbb::global_control parallelism(tbb::global_control::max_allowed_parallelism,
                                                  static_cast<std::size_t>(threads));
            IntersectionAnalysis best;
            double best_total = 0;
            int64_t orient3d_exact = 0, orient2d_exact = 0;
            for (int run = 0; run < runs; ++run) {
                const int64_t before3 = orient3d_exact_fallbacks(), before2 = orient2d_exact_fallbacks();
                IntersectionAnalysis a = analyze_intersections(mesh, topology);
                orient3d_exact = orient3d_exact_fallbacks() - before3;
                orient2d_exact = orient2d_exact_fallbacks() - before2;
                if (run == 0 || total_ms(a.timings) < best_total) {
                    best_total = total_ms(a.timings);
                    best = std::move(a);
                }
            }
            if (threads == 1) total_one = best_total;
            const IntersectionAnalysisTimings& t = best.timings;
            const auto red = std::count(best.coloring.red_vertices.begin(), best.coloring.red_vertices.end(), 1);
            std::printf("| %zu | %d | %d | %lld | %zu | %zu | %lld | %lld | %.1f | %.1f | %.1f | %.1f | %.1f | %s |\n",
                        mesh.triangles.size(), mesh.vertex_count(), threads,
                        static_cast<long long>(best.candidate_pairs), best.paths.pairs.size(), best.paths.paths.size(),
                        static_cast<long long>(red), static_cast<long long>(best.coloring.flood_fill_visits),
                        t.broad_phase_ms, t.pair_tests_ms, t.paths_ms, t.coloring_ms, best_total,
                        threads == 2 ? (std::to_string(total_one / best_total).substr(0, 4) + "x").c_str() : "");
            std::fflush(stdout);
            if (threads == 1)
                fallbacks.push_back(std::to_string(mesh.triangles.size()) + " triangles: " +
                                    std::to_string(orient3d_exact) + " orient3d and " + std::to_string(orient2d_exact) +
                                    " orient2d");

            const double triangles = static_cast<double>(mesh.triangles.size());
            BruteForce b{mesh.triangles.size(), threads, 0, t.broad_phase_ms + t.pair_tests_ms, false,
                         triangles * (triangles - 1) / 2};
            // The brute force tests every pair: on the 10k mesh (5e7 pairs)
            // it takes minutes, so it runs once, with 2 threads only, there.
            const bool large = mesh.triangles.size() > 5000;
            if (c.brute_force && (threads == 2 || !large)) {
                const auto start = std::chrono::steady_clock::now();
                const PairIntersections all = intersect_all_triangle_pairs(mesh, topology);
                b.ms = milliseconds_since(start);
                b.same = all.pairs == best.paths.pairs;
            }
            brute.push_back(b);
        }
    }

    std::cout << "\nExact fallbacks in one analysis (1 thread): ";
    for (std::size_t i = 0; i < fallbacks.size(); ++i) std::cout << (i ? "; " : "") << fallbacks[i];
    std::cout << ".\n\nBrute force: intersect_all_triangle_pairs (every pair of triangles sharing no edge), one run, "
                 "against broad phase + pair tests of the analysis above (the same threads).\n\n"
              << "| triangles | threads | brute force (ms) | broad phase + pair tests (ms) | ratio | same pairs |\n"
              << "|---|---|---|---|---|---|\n";
    const BruteForce* rate = nullptr;  // the largest measured, for the estimates
    for (const BruteForce& b : brute) {
        if (b.ms > 0) {
            std::printf("| %zu | %d | %.1f | %.1f | %.1fx | %s |\n", b.triangles, b.threads, b.ms, b.candidates_ms,
                        b.ms / b.candidates_ms, b.same ? "yes" : "no");
            if (b.threads == 2 && (!rate || b.tested_pairs > rate->tested_pairs)) rate = &b;
        } else if (b.threads == 2 && rate) {
            const double estimate = rate->ms / rate->tested_pairs * b.tested_pairs;
            std::printf("| %zu | %d | not run (%.1e pairs); estimate from the %zu-triangle rate: %.0f s (%.1f h) | "
                        "%.1f | %.0fx (estimate) | |\n",
                        b.triangles, b.threads, b.tested_pairs, rate->triangles, estimate / 1000, estimate / 3.6e6,
                        b.candidates_ms, estimate / b.candidates_ms);
        }
        std::fflush(stdout);
    }
}

/// Thesis 6.3 over many seeds: the built-in demo scene (an exploded
/// handkerchief, corners held, zero gravity, ESEF) per seed, stepped until
/// no triangle pair intersects or `limit` steps. Prints one row per seed and
/// the median and maximum over the clean ones.
void untangle(const std::vector<int>& seeds, int limit, int threads, const bench::UntangleOverrides& esef)
{
    std::printf("\n## ESEF on exploded handkerchiefs (thesis 6.3), %zu seeds, at most %d steps, %d thread(s), %s\n\n",
                seeds.size(), limit, threads, esef.describe().c_str());
    std::printf("| seed | intersecting pairs at start | red vertices at start | steps to clean | wall s | DCH ms "
                "(analysis + schedule + re-mesh + green check) | steps the red count grew | steps a green vertex "
                "turned red (vertices) | steps the green guard redid | impact-zone steps | administrative quits |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
    std::vector<int> steps_to_clean;
    std::vector<double> seconds_to_clean;
    for (const int seed : seeds) {
        Scene scene = untangling_demo_scene(static_cast<uint64_t>(seed));
        esef.apply(scene);
        Simulation sim(load_scene(scene), SimulationOptions{threads});
        int64_t first_pairs = -1, first_red = -1, previous_red = -1, growths = 0, turning_steps = 0, turned = 0,
                redone = 0, zone_steps = 0, quits = 0;
        double dch_ms = 0;
        int clean_at = -1;
        const auto start = std::chrono::steady_clock::now();
        for (int step = 1; step <= limit && clean_at < 0; ++step) {
            const StepStats& s = sim.step();
            if (first_pairs < 0) first_pairs = s.dch.intersecting_pairs, first_red = s.dch.red_vertices;
            growths += previous_red >= 0 && s.dch.red_vertices > previous_red;
            previous_red = s.dch.red_vertices;
            turning_steps += s.dch.green_check.turned_red > 0;
            turned += s.dch.green_check.turned_red;
            redone += s.dch.green_check.redos > 0;
            zone_steps += s.collision.zones > 0;
            quits += s.collision.administrative_quit;
            for (const auto& [node, ms] : s.node_ms)
                if (std::find(DCH_NODES.begin(), DCH_NODES.end(), node) != DCH_NODES.end()) dch_ms += ms;
            // This step's analysis is of the positions the steps before it left.
            if (s.dch.intersecting_pairs == 0) clean_at = step - 1;
        }
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        const std::string clean = clean_at >= 0 ? std::to_string(clean_at)
                                               : "not after " + std::to_string(limit) + " (" +
                                                     std::to_string(sim.last_analysis()->paths.pairs.size()) + " pairs)";
        std::printf("| %d | %lld | %lld | %s | %.1f | %.0f | %lld | %lld (%lld) | %lld | %lld | %lld |\n", seed,
                    static_cast<long long>(first_pairs), static_cast<long long>(first_red), clean.c_str(), wall, dch_ms,
                    static_cast<long long>(growths), static_cast<long long>(turning_steps),
                    static_cast<long long>(turned), static_cast<long long>(redone),
                    static_cast<long long>(zone_steps), static_cast<long long>(quits));
        std::fflush(stdout);
        if (clean_at >= 0) {
            steps_to_clean.push_back(clean_at);
            seconds_to_clean.push_back(wall);
        }
    }
    if (steps_to_clean.empty()) {
        std::printf("\nno seed clean within %d steps\n", limit);
        return;
    }
    std::printf("\n%zu of %zu seeds clean within %d steps; steps to clean: median %.1f, max %d; wall s to clean: "
                "median %.1f, max %.1f (thesis 6.3: 75 steps for its one case)\n",
                steps_to_clean.size(), seeds.size(), limit, median(steps_to_clean),
                *std::max_element(steps_to_clean.begin(), steps_to_clean.end()), median(seconds_to_clean),
                *std::max_element(seconds_to_clean.begin(), seconds_to_clean.end()));
}

// ---------------------------------------------------------------------------
// Collision handling: CCD throughput, and a 10k-vertex cloth in contact.

namespace fs = std::filesystem;

/// base / value, as "1.23x".
std::string ratio_text(double base, double value)
{
    char text[32];
    std::snprintf(text, sizeof text, "%.2fx", base / value);
    return text;
}

/// A percentage of `count` in `total`, with the count: "12 (24%)".
std::string share_text(int64_t count, int64_t total)
{
    char text[48];
    std::snprintf(text, sizeof text, "%lld (%.0f%%)", static_cast<long long>(count),
                  total > 0 ? 100.0 * static_cast<double>(count) / static_cast<double>(total) : 0.0);
    return text;
}

/// CCD queries per second on the sample queries of Wang, Ferguson,
/// Schneider, Jiang, Attene and Panozzo 2021 ("A large-scale benchmark and
/// an inclusion-based algorithm for continuous collision detection"), laid
/// out as DIR/<scene>/vertex-face/*.csv and DIR/<scene>/edge-edge/*.csv,
/// with `finesse ccd`'s settings (the CcdOptions defaults). The time is the
/// fastest of `runs` passes over a type's queries, one thread; reading and
/// rounding the files is not timed. Without `dir` prints why the table is
/// skipped; a `dir` that is not a folder, holds no query file or holds an
/// empty one is an error (Error naming it): pointed at data, the benchmark
/// does not pass without it.
void ccd_throughput(const std::optional<fs::path>& dir, int runs)
{
    std::cout << "\n### CCD queries per second\n\n";
    if (!dir) {
        std::cout << "Skipped: no --ccd-queries DIR given (the sample queries of Wang et al. 2021's CCD benchmark).\n";
        return;
    }
    if (!fs::is_directory(*dir)) throw Error("--ccd-queries " + dir->string() + ": not a folder");
    struct Type {
        const char* name;  ///< also the parent folder of its files
        bool vertex_face;
    };
    const Type types[] = {{"vertex-face", true}, {"edge-edge", false}};
    std::vector<fs::path> files[2];
    int64_t ignored = 0;
    for (const auto& entry : fs::recursive_directory_iterator(*dir)) {
        if (!entry.is_regular_file() || entry.path().extension() != ".csv") continue;
        const std::string folder = entry.path().parent_path().filename().string();
        bool known = false;
        for (int k = 0; k < 2; ++k)
            if (folder == types[k].name) files[k].push_back(entry.path()), known = true;
        ignored += !known;
    }
    const CcdOptions options;  // what `finesse ccd` uses without --eta / --tolerance
    std::printf("`vertex_face_ccd` and `edge_edge_ccd` (`geometry/ccd.hpp`) on every query of %zu files under %s, with "
                "the settings of `finesse ccd`: eta = %g m, parameter tolerance %g, distance tolerance %g m, at most "
                "%lld boxes per query. One thread; the time is the fastest of %d %s over each type's queries (reading "
                "the files not included).%s\n\n",
                files[0].size() + files[1].size(), dir->string().c_str(), options.eta, options.parameter_tolerance,
                options.distance_tolerance, static_cast<long long>(options.max_boxes), runs,
                runs == 1 ? "pass" : "passes",
                ignored ? (" " + std::to_string(ignored) + " .csv files outside vertex-face/ and edge-edge/ folders were "
                                                           "left out.").c_str()
                        : "");
    std::printf("| type | files | queries | colliding | true positives | false positives | false negatives | budget "
                "exhausted | boxes / query | queries / s | µs / query |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
    struct Counts {
        int64_t files = 0, queries = 0, colliding = 0, tp = 0, fp = 0, fn = 0, exhausted = 0, boxes = 0;
        int64_t exhausted_boxes = 0;  ///< boxes of the budget-exhausted queries
        double seconds = 0;
    };
    auto print = [](const char* name, const Counts& c) {
        const double queries = static_cast<double>(c.queries);
        std::printf("| %s | %lld | %lld | %lld | %lld | %lld | %lld | %lld | %.1f | %.0f | %.2f |\n", name,
                    static_cast<long long>(c.files), static_cast<long long>(c.queries),
                    static_cast<long long>(c.colliding), static_cast<long long>(c.tp), static_cast<long long>(c.fp),
                    static_cast<long long>(c.fn), static_cast<long long>(c.exhausted),
                    queries > 0 ? static_cast<double>(c.boxes) / queries : 0.0,
                    c.seconds > 0 ? queries / c.seconds : 0.0, queries > 0 ? 1e6 * c.seconds / queries : 0.0);
        std::fflush(stdout);
    };
    Counts all;
    for (int k = 0; k < 2; ++k) {
        std::sort(files[k].begin(), files[k].end());
        if (files[k].empty())
            throw Error("--ccd-queries " + dir->string() + ": no " + types[k].name + " query files (*/" +
                        types[k].name + "/*.csv)");
        std::vector<CcdQuery> queries;
        for (const fs::path& f : files[k]) {
            CcdQueryFile file = read_ccd_queries(f);
            if (file.queries.empty()) throw Error(f.string() + ": no queries");
            queries.insert(queries.end(), file.queries.begin(), file.queries.end());
        }
        Counts c;
        c.files = static_cast<int64_t>(files[k].size());
        for (int run = 0; run < runs; ++run) {
            Counts r;
            const auto start = std::chrono::steady_clock::now();
            for (const CcdQuery& q : queries) {
                const auto& x = q.points;
                const CcdResult hit = types[k].vertex_face
                                          ? vertex_face_ccd(x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7], options)
                                          : edge_edge_ccd(x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7], options);
                ++r.queries;
                r.colliding += q.truth;
                r.tp += hit.hit && q.truth;
                r.fp += hit.hit && !q.truth;
                r.fn += !hit.hit && q.truth;
                r.exhausted += hit.budget_exhausted;
                r.boxes += hit.boxes;
                if (hit.budget_exhausted) r.exhausted_boxes += hit.boxes;
            }
            r.seconds = milliseconds_since(start) / 1000;
            if (run == 0 || r.seconds < c.seconds) {
                r.files = c.files;
                c = r;  // the counts are the same in every pass
            }
        }
        print(types[k].name, c);
        all.files += c.files, all.queries += c.queries, all.colliding += c.colliding, all.tp += c.tp;
        all.fp += c.fp, all.fn += c.fn, all.exhausted += c.exhausted, all.boxes += c.boxes, all.seconds += c.seconds;
        all.exhausted_boxes += c.exhausted_boxes;
    }
    print("all", all);
    if (all.exhausted > 0)
        std::printf("\nThe %lld budget-exhausted queries (reported as hits, conservatively) examined %lld of the %lld "
                    "boxes (%.0f%%).\n",
                    static_cast<long long>(all.exhausted), static_cast<long long>(all.exhausted_boxes),
                    static_cast<long long>(all.boxes),
                    100.0 * static_cast<double>(all.exhausted_boxes) / static_cast<double>(all.boxes));
}

/// Cloth-cloth and cloth-body separation of the collision scenes, metres:
/// the defaults of CollisionOptions::thickness and ObstacleSpec::thickness.
constexpr double CONTACT_THICKNESS = 2e-3;
/// Height between the layers of a folded sheet, metres.
constexpr double LAYER_GAP = 0.01;

/// Folds a generated handkerchief of n x n cells (side `size`, metres)
/// accordion-wise into `layers` layers of n / layers cells each (n must be a
/// multiple), stacked LAYER_GAP apart along +y with the lowest at y0; each
/// fold line is a grid column, halfway up and pushed out by half a gap (a
/// round crease). The sheet's second axis becomes z; the layers span
/// [-w / 2, w / 2] in x with w = size / layers. The uv stays flat: the
/// folds are bent, not creased, so the sheet opens where it can.
void fold_accordion(Mesh& sheet, int32_t n, double size, int32_t layers, double y0)
{
    const int32_t cells = n / layers;
    const double h = size / n, width = cells * h;
    for (int32_t j = 0; j <= n; ++j)
        for (int32_t i = 0; i <= n; ++i) {
            Vec3& p = sheet.x[j * (n + 1) + i];
            const double z = p.y();
            const int32_t layer = std::min(i / cells, layers - 1);
            const double u = (i - layer * cells) * h;
            double x = layer % 2 == 0 ? u : width - u, y = y0 + layer * LAYER_GAP;
            if (i % cells == 0 && i > 0 && i < n) {
                y -= 0.5 * LAYER_GAP;
                x += (layer % 2 == 1 ? 0.5 : -0.5) * LAYER_GAP;
            }
            p = Vec3(x - 0.5 * width, y, z);
        }
}


/// A free (unpinned) handkerchief of n x n cells, folded by fold_accordion
/// and moved by x_offset along x, with the given obstacles (read by
/// load_scene) and the default cotton, backward Euler, dt = 0.02 s.
LoadedScene folded_sheet_scene(int32_t n, double size, int32_t layers, double y0, double x_offset,
                               std::vector<ObstacleSpec> obstacles)
{
    Scene scene = default_scene();
    HandkerchiefOptions sheet;
    sheet.n = n;
    sheet.size = size;
    scene.cloths[0].generate = sheet;
    scene.cloths[0].pinned.clear();
    scene.obstacles = std::move(obstacles);
    scene.collision.options.thickness = CONTACT_THICKNESS;
    LoadedScene loaded = load_scene(scene);
    fold_accordion(loaded.cloths[0], n, size, layers, y0);
    for (Vec3& p : loaded.cloths[0].x) p.x() += x_offset;
    return loaded;
}

/// Intersecting triangle pairs of the scene's one cloth at positions `x`,
/// with itself and with the obstacles at `time` (pairs of two obstacle
/// triangles are left out: a body may intersect itself; the GarmentCode body
/// does, at the lips). Exact: candidates from the broad phase on the
/// triangles' boxes, then mesh_triangles_intersect, which does not count
/// neighbours that meet only where they share vertices.
int64_t intersecting_pairs(const LoadedScene& scene, const std::vector<Vec3>& x_cloth, double time)
{
    std::vector<Vec3> x;
    std::vector<Tri> tris;
    auto append = [&](const std::vector<Vec3>& positions, const std::vector<Tri>& triangles) {
        const auto offset = static_cast<int32_t>(x.size());
        x.insert(x.end(), positions.begin(), positions.end());
        for (Tri t : triangles) {
            for (int32_t& v : t) v += offset;
            tris.push_back(t);
        }
    };
    append(x_cloth, scene.cloths.at(0).triangles);
    const std::size_t cloth_triangles = tris.size();
    for (std::size_t o = 0; o < scene.obstacles.size(); ++o) {
        const Keyframe pose = obstacle_pose(scene.scene.obstacles[o], time);
        std::vector<Vec3> positions;
        for (const Vec3& p : scene.obstacles[o].x) positions.push_back(apply_pose(pose, p));
        append(positions, scene.obstacles[o].triangles);
    }
    std::vector<Aabb> boxes;
    boxes.reserve(tris.size());
    for (const Tri& t : tris) {
        const std::array<Vec3, 3> corners{x[t[0]], x[t[1]], x[t[2]]};
        boxes.push_back(bounding_box(corners));
    }
    int64_t count = 0;
    for (const IndexPair& p : overlapping_pairs(std::span<const Aabb>(boxes.data(), cloth_triangles), boxes)) {
        if (p.second <= p.first) continue;  // cloth-cloth pairs come in both orders
        const Tri &a = tris[p.first], &b = tris[p.second];
        count += mesh_triangles_intersect(a, {x[a[0]], x[a[1]], x[a[2]]}, b, {x[b[0]], x[b[1]], x[b[2]]});
    }
    return count;
}

/// One scene of the collision table.
struct CollisionCase {
    std::string name;
    std::string description;  ///< for the list above the table
    LoadedScene scene;
};

struct CollisionRun {
    double solve_ms = 0, broad_phase_ms = 0, narrow_phase_ms = 0, response_ms = 0, step_ms = 0;
    int64_t zone_steps = 0, quits = 0, collision_impulses = 0, proximity_impulses = 0;
    int64_t candidates = 0, passes = 0, unresolved_pairs = 0;
    int64_t intersecting_pairs = 0;  ///< the most after any measured step
    double wall_s = 0;               ///< the whole run: warm-up, steps and checks
    std::vector<double> step_times;  ///< ms of each measured step
    std::vector<Vec3> x;             ///< the cloth at the end
};

/// Runs the scene of `c` with `threads` threads: one warm-up step (free fall, and
/// the solver's symbolic analysis), then `steps` measured steps whose stats
/// it sums; after each it checks the cloth exactly for intersections
/// (outside the step, so not in its time) and prints its progress to stderr.
CollisionRun run_collision(const CollisionCase& c, int threads, int steps)
{
    const auto start = std::chrono::steady_clock::now();
    Simulation sim(c.scene, SimulationOptions{threads});
    sim.step();
    CollisionRun r;
    for (int i = 1; i <= steps; ++i) {
        const StepStats& s = sim.step();
        double step_ms = 0;
        for (const auto& [node, ms] : s.node_ms) {
            step_ms += ms;
            if (node == "assembly" || node == "solve") r.solve_ms += ms;
        }
        r.step_ms += step_ms;
        r.step_times.push_back(step_ms);
        const CollisionReport& k = s.collision;
        r.broad_phase_ms += k.broad_phase_ms;
        r.narrow_phase_ms += k.narrow_phase_ms;
        r.response_ms += k.response_ms;
        r.zone_steps += k.zone_passes > 0;
        r.quits += k.administrative_quit;
        r.collision_impulses += k.collision_impulses;
        r.proximity_impulses += k.proximity_impulses;
        r.candidates += k.vertex_face_candidates + k.edge_edge_candidates;
        r.passes += k.impulse_passes + k.zone_passes;
        r.unresolved_pairs += k.unresolved_pairs;
        r.intersecting_pairs =
            std::max(r.intersecting_pairs, intersecting_pairs(c.scene, sim.cloth_state(0).x, sim.time()));
        std::fprintf(stderr, "finesse-bench: %s, %d thread%s: step %d of %d: %.1f s%s\n", c.name.c_str(), threads,
                     threads == 1 ? "" : "s", i, steps, step_ms / 1000,
                     k.administrative_quit ? " (administrative quit)" : "");
    }
    r.x = sim.cloth_state(0).x;
    r.wall_s = milliseconds_since(start) / 1000;
    return r;
}

/// The cost of collision handling on a cloth of n x n cells (n = 100: 10,201
/// vertices; n must be a multiple of 4) in two scenes: folded onto itself
/// and dropped onto a sphere, and folded and dropped over the right shoulder
/// of the body mesh `body` (skipped without it). Each scene runs once per
/// entry of `threads`; the ratio column compares the step time with the
/// first entry's.
void collision(int n, const std::optional<fs::path>& body, const std::vector<fs::path>& scene_files, int steps,
               const std::vector<int>& threads)
{
    // Both sheets are 0.8 m (8 mm cells at n = 100), their layers LAYER_GAP
    // apart: more than the thickness, so they start clean and apart, and
    // close enough that they land on one another within a few steps.
    const double size = 0.8;
    std::vector<CollisionCase> cases;
    std::string skipped;
    if (scene_files.empty()) {
        // Four layers (0.2 x 0.8 m), the lowest 1 cm above a sphere of radius
        // 0.12 m: the layers land on one another on top of the sphere and the
        // ends, longer than the sphere is wide, fold down past it.
        const double radius = 0.12, drop = 0.01;
        const int32_t layers = 4;
        LoadedScene scene = folded_sheet_scene(n, size, layers, 0.0, 0.0, {});
        scene.scene.obstacles.push_back(ObstacleSpec{{}, {}, CONTACT_THICKNESS, {}});  // built here: no file
        scene.obstacles.push_back(generate_uv_sphere(radius, 24, 48, Vec3(0, -radius - drop, 0)));
        char text[512];
        std::snprintf(text, sizeof text,
                      "a %d x %d-cell handkerchief (%d vertices, %g m) folded accordion-wise into %d layers %g m "
                      "apart (%g x %g m), its lowest layer %g m above a static sphere of radius %g m (%d triangles)",
                      n, n, scene.cloths[0].vertex_count(), size, layers, LAYER_GAP, size / layers, size, drop, radius,
                      scene.obstacles[0].triangle_count());
        cases.push_back({"onto itself, on a sphere", text, std::move(scene)});
    }
    if (!scene_files.empty()) {
        // The scene files instead of the built-in sheets.
    } else if (!body) {
        skipped = "no --body FILE given (the GarmentCode mean body, garmentcode-mean_all.obj)";
    } else if (!fs::is_regular_file(*body)) {
        throw Error("--body " + body->string() + ": not a file");
    } else {
        // Two layers (0.4 x 0.8 m), the long side front to back, centred at
        // x = 0.33 m over the right shoulder of the GarmentCode body (y up,
        // metres; the shoulder slopes from y = 1.44 m at the neck, x = 0.13 m,
        // down to the arm, which the sheet's far edge at x = 0.53 m clears),
        // the lowest layer 2 cm above the neck: it drapes over the shoulder,
        // front and back, and its layers press on each other.
        const int32_t layers = 2;
        const double x = 0.33, y0 = 1.46;
        LoadedScene scene = folded_sheet_scene(n, size, layers, y0, x, {ObstacleSpec{*body, {}, CONTACT_THICKNESS, {}}});
        char text[512];
        std::snprintf(text, sizeof text,
                      "the same sheet folded into %d layers (%g x %g m), centred at x = %g m with the lowest layer at "
                      "y = %g m, over the right shoulder of the body mesh %s (%d triangles)",
                      layers, size / layers, size, x, y0, body->filename().string().c_str(),
                      scene.obstacles[0].triangle_count());
        cases.push_back({"over a shoulder", text, std::move(scene)});
    }

    for (const fs::path& file : scene_files) {
        LoadedScene scene = load_scene(read_scene(file));
        char text[512];
        std::snprintf(text, sizeof text, "the scene file %s (%d cloth vertices, %d obstacle triangles)",
                      file.filename().string().c_str(), scene.cloths[0].vertex_count(),
                      scene.obstacles.empty() ? 0 : scene.obstacles[0].triangle_count());
        cases.push_back({file.stem().string(), text, std::move(scene)});
    }

    std::printf("\n### Cloth in collision\n\n"
                "Cotton (the default material), backward Euler, dt = 0.02 s, no pins, gravity, thickness %g m "
                "(cloth-cloth and cloth-body; the defaults). Each run: one warm-up step (free fall; the solver's "
                "symbolic analysis), then %d measured %s; ms and counts per step are means over those. \"solve\": "
                "the assembly and solve nodes; broad phase, narrow phase (CCD) and response (impulses, impact zones) "
                "split the collision node; \"step\": every node (mean; \"median step\": the median). \"candidates / "
                "step\": vertex-face + edge-edge candidates of the step; \"passes / step\": collision-impulse and "
                "impact-zone passes, each of which re-tests the candidates whose vertices the last pass moved. \"intersecting pairs\": the most, after any "
                "measured step, of an exact triangle-triangle test of the cloth against itself and the obstacle "
                "(outside the timing).\n\n",
                CONTACT_THICKNESS, steps, steps == 1 ? "step" : "steps");
    for (const CollisionCase& c : cases)
        std::printf("- %s: %s; intersecting pairs at the start: %lld\n", c.name.c_str(), c.description.c_str(),
                    static_cast<long long>(intersecting_pairs(c.scene, c.scene.cloths[0].x, 0.0)));
    if (!skipped.empty()) std::printf("- over a shoulder: skipped: %s\n", skipped.c_str());
    const std::string base = std::to_string(threads.front()) + (threads.front() == 1 ? " thread" : " threads");
    std::printf("\n| scene | threads | solve ms | broad phase ms | narrow phase ms | response ms | step ms | median step "
                "ms | candidates / step | passes / step | impact-zone steps | administrative quits | collision impulses / step | "
                "proximity impulses / step | unresolved pairs | intersecting pairs | run wall s | step %s / this | "
                "same cloth as %s |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
                base.c_str(), base.c_str());
    std::fflush(stdout);
    for (const CollisionCase& c : cases) {
        CollisionRun first;
        for (std::size_t k = 0; k < threads.size(); ++k) {
            CollisionRun r = run_collision(c, threads[k], steps);
            const double per = 1.0 / steps;
            std::printf("| %s | %d | %.0f | %.0f | %.0f | %.0f | %.0f | %.0f | %.0f | %.1f | %s | %s | %.0f | %.0f | "
                        "%lld | %lld | %.0f | %s | %s |\n",
                        c.name.c_str(), threads[k], r.solve_ms * per, r.broad_phase_ms * per, r.narrow_phase_ms * per,
                        r.response_ms * per, r.step_ms * per, median(r.step_times),
                        static_cast<double>(r.candidates) * per,
                        static_cast<double>(r.passes) * per, share_text(r.zone_steps, steps).c_str(),
                        share_text(r.quits, steps).c_str(), static_cast<double>(r.collision_impulses) * per,
                        static_cast<double>(r.proximity_impulses) * per, static_cast<long long>(r.unresolved_pairs),
                        static_cast<long long>(r.intersecting_pairs), r.wall_s,
                        k == 0 ? "" : ratio_text(first.step_ms, r.step_ms).c_str(),
                        k == 0 ? "" : (r.x == first.x ? "yes" : "no"));
            std::fflush(stdout);
            if (k == 0) first = std::move(r);
        }
    }
}

} // namespace

int main(int argc, char** argv)
{
    CLI::App app{"finesse-bench: integrator accuracy against run time, step cost against mesh size, "
                 "intersection analysis cost against mesh size, ESEF untangling, and collision handling cost"};
    bool quick = false, only_accuracy = false, only_scaling = false, only_analysis = false, only_untangle = false,
         only_collision = false, only_ccd = false, only_clean = false;
    int seeds = 50, untangle_threads = 1, collision_cells = 100, collision_steps = 5;
    std::vector<int> collision_threads = {1};
    std::optional<std::filesystem::path> ccd_queries, body;
    std::vector<std::filesystem::path> collision_scenes;
    app.add_flag("--quick", quick, "small sizes, for a smoke run (numbers not meaningful)");
    app.add_flag("--accuracy", only_accuracy, "only the run time against error table");
    app.add_flag("--scaling", only_scaling, "only the ms/step against vertex count table");
    app.add_flag("--analysis", only_analysis, "only the intersection analysis tables");
    app.add_flag("--untangle", only_untangle, "only ESEF on exploded handkerchiefs (steps and time to clean)");
    app.add_option("--seeds", seeds, "exploded handkerchief seeds 1..N of --untangle")->capture_default_str()->check(CLI::Range(1, 100000));
    std::vector<int> seed_list;
    app.add_option("--seed-list", seed_list, "exploded handkerchief seeds of --untangle, comma-separated (instead of --seeds)")
        ->delimiter(',')
        ->check(CLI::Range(1, 100000));
    std::string fan_rule = "strict";
    app.add_option("--fan-rule", fan_rule, "dch.fan_rule of the --untangle, --untangle-family and --explain-stall runs: strict or predicted")
        ->capture_default_str()
        ->check(CLI::IsMember({"strict", "predicted"}));
    std::string green_guard = "off";
    app.add_option("--green-guard", green_guard, "dch.green_guard of the --untangle, --untangle-family and --explain-stall runs: off, count or vertices")
        ->capture_default_str()
        ->check(CLI::Validator(
            [](const std::string& name) {
                try {
                    parse_green_guard(name);
                    return std::string();
                } catch (const Error& e) {
                    return std::string(e.what());
                }
            },
            "GUARD"));
    bench::UntangleOverrides esef;
    app.add_option("--max-lag", esef.max_lag, "dch.max_lag of the --untangle, --untangle-family and --explain-stall runs (a very large value turns the rule off)")
        ->capture_default_str()
        ->check(CLI::Range(1.0, std::numeric_limits<double>::max()));
    app.add_flag_function("--no-ll-corridors", [&esef](int64_t) { esef.ll_corridors = false; },
                 "dch.ll_corridors false in the --untangle, --untangle-family and --explain-stall runs");
    app.add_option("--loop-bending", esef.loop_bending,
                   "dch.loop_bending of the --untangle, --untangle-family and --explain-stall runs (1: off)")
        ->capture_default_str()
        ->check(CLI::Range(1.0, 1e6));
    app.add_option("--loop-bending-rings", esef.loop_bending_rings,
                   "dch.loop_bending_rings of the --untangle, --untangle-family and --explain-stall runs")
        ->capture_default_str()
        ->check(CLI::Range(1, 100));
    app.add_option("--loop-bending-growth", esef.loop_bending_growth,
                   "dch.loop_bending_growth of the --untangle, --untangle-family and --explain-stall runs (1: the boost "
                   "does not grow)")
        ->capture_default_str()
        ->check(CLI::Range(1.0, 1e6));
    add_tangled_step_flags(app, esef.tangled, "the --untangle, --untangle-family and --explain-stall runs (default: on, as with ESEF)");
    bool only_family = false;
    int family_count = 200, family_steps = 300;
    uint64_t family_first = 1;
    std::vector<uint64_t> family_list;
    app.add_flag("--untangle-family", only_family,
                 "only ESEF on tangles of the family of `finesse generate tangle-family` (share resolved, steps, "
                 "ms per step, red growth)");
    app.add_option("--count", family_count, "tangles of --untangle-family: family seeds first-seed .. first-seed + count - 1")
        ->capture_default_str()
        ->check(CLI::Range(1, 1000000));
    app.add_option("--first-seed", family_first, "first family seed of --untangle-family")->capture_default_str();
    double family_seconds = 0;
    app.add_option("--run-seconds", family_seconds,
                   "cut each --untangle-family run still tangled after this many seconds of wall time (counted as not "
                   "resolved); 0: no cut")
        ->capture_default_str()
        ->check(CLI::NonNegativeNumber);
    app.add_option("--family-seed-list", family_list, "family seeds of --untangle-family, comma-separated (instead of --count)")
        ->delimiter(',');
    bool only_stall = false;
    app.add_flag("--explain-stall", only_stall,
                 "only the stall report: run the demo seeds of --seed-list and the family seeds of "
                 "--family-seed-list for --steps steps, then list what m-CCH defends at the intersections left");
    app.add_option("--steps", family_steps, "step limit of each --untangle-family and --explain-stall run")
        ->capture_default_str()
        ->check(CLI::Range(1, 1000000));
    app.add_option("--untangle-threads", untangle_threads, "threads of the --untangle and --untangle-family runs")->capture_default_str()->check(CLI::Range(1, 256));
    app.add_flag("--collision", only_collision,
                 "only collision handling: CCD queries per second, and a 10k-vertex cloth falling onto itself and "
                 "onto a body");
    app.add_flag("--ccd-only", only_ccd, "only the CCD queries per second table (needs --ccd-queries)");
    app.add_option("--ccd-queries", ccd_queries,
                   "folder of CCD benchmark queries (DIR/*/vertex-face/*.csv, DIR/*/edge-edge/*.csv; the sample "
                   "queries of Wang et al. 2021); without it the CCD table is skipped");
    app.add_option("--body", body, "body mesh OBJ for the drape over a shoulder (the GarmentCode mean body, "
                                   "garmentcode-mean_all.obj); without it that scene is skipped");
    app.add_option("--collision-scene", collision_scenes,
                   "scene files to run in the --collision table instead of the built-in sheets (repeatable; e.g. "
                   "examples/tshirt-on-body.json); each runs its first cloth")
        ->check(CLI::ExistingFile);
    app.add_option("--collision-cells", collision_cells,
                   "cells per side of the --collision sheet, a multiple of 4 (100: 10,201 vertices)")
        ->capture_default_str()
        ->check(CLI::Range(4, 1000))
        ->check(CLI::Validator([](const std::string& v) { return std::stoi(v) % 4 == 0 ? "" : "not a multiple of 4"; },
                               "MULTIPLE OF 4"));
    app.add_option("--collision-steps", collision_steps, "measured steps of each --collision run (after one warm-up step)")
        ->capture_default_str()
        ->check(CLI::Range(1, 100000));
    app.add_option("--collision-threads", collision_threads,
                   "thread counts of the --collision runs, comma-separated (e.g. 1,2); each scene runs once per "
                   "count, the first is the ratio's base")
        ->delimiter(',')
        ->capture_default_str()
        ->check(CLI::Range(1, 256));
    bench::CleanStepOptions clean;
    bool only_blas = false;
    int blas_pairs = 4000;
    app.add_flag("--blas", only_blas,
                 "only the BLAS check: which BLAS is loaded, a factorization + solve, and CHOLMOD on two threads at "
                 "once without CholmodSolver's lock (run once per BLAS, see docs/benchmarks.md)");
    app.add_option("--blas-pairs", blas_pairs, "concurrent factorize + solve pairs of --blas")
        ->capture_default_str()
        ->check(CLI::Range(1, 1000000));
    app.add_flag("--clean-step", only_clean,
                 "only the clean step: CHOLMOD orderings, CHOLMOD's OpenMP threads, and the step without contact of "
                 "a hanging garment and a 50k-vertex handkerchief, with and without factorization reuse");
    app.add_option("--clean-scene", clean.garment_scene,
                   "scene file whose first cloth hangs in the --clean-step tables (e.g. examples/tshirt-on-body.json; "
                   "obstacles and collision dropped, the top pinned)")
        ->check(CLI::ExistingFile);
    app.add_option("--clean-pin-band", clean.pin_band, "m below the garment's highest vertex that are pinned")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    app.add_option("--clean-steps", clean.steps, "measured steps of each garment run of --clean-step")
        ->capture_default_str()
        ->check(CLI::Range(1, 100000));
    app.add_option("--clean-sheet-cells", clean.sheet_cells, "cells per side of the --clean-step handkerchief")
        ->capture_default_str()
        ->check(CLI::Range(4, 1000));
    app.add_option("--clean-sheet-steps", clean.sheet_steps, "measured steps of each handkerchief run of --clean-step")
        ->capture_default_str()
        ->check(CLI::Range(1, 100000));
    app.add_option("--clean-threads", clean.threads, "thread counts of --clean-step, comma-separated")
        ->delimiter(',')
        ->capture_default_str()
        ->check(CLI::Range(1, 256));
    bool only_stress = false;
    bench::StressOptions stress;
    app.add_flag("--stress", only_stress,
                 "only the stability suite: time steps, stiffness, slivers, pin jumps and fast obstacles, each with "
                 "its finiteness, largest energy against its bound, and largest speed");
    app.add_option("--stress-threads", stress.threads, "worker threads of --stress (0: all)")
        ->capture_default_str()
        ->check(CLI::Range(0, 256));
    double seconds = 1.0;
    Material material;
    app.add_option("--seconds", seconds, "simulated time of the accuracy runs")->capture_default_str();
    app.add_option("--bending", material.bending, "bending stiffness of the accuracy runs, N m")->capture_default_str();
    app.add_option("--damping", material.damping, "damping coefficient of the accuracy runs, s")->capture_default_str();
    CLI11_PARSE(app, argc, argv);

    const std::time_t now = std::time(nullptr);
    char date[32];
    std::strftime(date, sizeof date, "%Y-%m-%d", std::gmtime(&now));
    std::string cpu = "unknown CPU";
    std::ifstream cpuinfo("/proc/cpuinfo");
    for (std::string line; std::getline(cpuinfo, line);)
        if (line.rfind("model name", 0) == 0) {
            cpu = line.substr(line.find(':') + 2);
            break;
        }
    std::cout << "finesse-bench " << (quick ? "--quick " : "") << "on " << date << ", " << cpu << ", "
              << std::thread::hardware_concurrency() << " hardware threads\n";

    try {
        const bool everything = !only_accuracy && !only_scaling && !only_analysis && !only_untangle &&
                                !only_collision && !only_ccd && !only_clean && !only_blas && !only_stress && !only_family &&
                                !only_stall;
        if (everything || only_accuracy)
            accuracy(quick ? 4 : 14, quick ? 0.1 : seconds,
                     quick ? std::vector<double>{0.04, 0.02} : std::vector<double>{0.04, 0.02, 0.01, 0.005, 0.0025},
                     material);
        if (everything || only_scaling)
            scaling(quick ? std::vector<int>{5, 10} : std::vector<int>{31, 99, 223}, quick ? 1 : 3);
        if (everything || only_analysis)
            analysis(quick ? std::vector<AnalysisCase>{{8, 0.5, true}, {14, 0.5, true}, {22, 0.5, false}}
                           : std::vector<AnalysisCase>{{22, 0.5, true}, {71, 0.16, true}, {224, 0.05, false}},
                     quick ? 1 : 3);
        esef.fan_rule = parse_fan_rule(fan_rule);
        esef.green_guard = parse_green_guard(green_guard);
        if (everything || only_untangle)
        {
            std::vector<int> list = seed_list;
            if (list.empty())
                for (int seed = 1; seed <= (quick ? 2 : seeds); ++seed) list.push_back(seed);
            untangle(list, quick ? 20 : 200, untangle_threads, esef);
        }
        if (everything || only_family) {
            bench::FamilyOptions family;
            family.seeds = family_list;
            // --quick: two small members (seed 2 is a 339k-pair start, seconds per step).
            if (family.seeds.empty() && quick) family.seeds = {1, 5};
            if (family.seeds.empty())
                for (int k = 0; k < family_count; ++k) family.seeds.push_back(family_first + static_cast<uint64_t>(k));
            family.steps = quick ? 10 : family_steps;
            family.threads = untangle_threads;
            family.run_seconds = family_seconds;
            family.esef = esef;
            bench::untangle_family(family);
        }
        if (only_stall) {
            bench::StallOptions stall;
            stall.demo_seeds.assign(seed_list.begin(), seed_list.end());
            stall.family_seeds = family_list;
            stall.steps = family_steps;
            stall.threads = untangle_threads;
            stall.esef = esef;
            bench::explain_stalls(stall);
        }
        if (only_blas) {
            clean.quick = quick;
            bench::blas_check(clean, quick ? 20 : blas_pairs);
        }
        if (everything || only_clean) {
            clean.quick = quick;
            bench::clean_step(clean);
        }
        if (everything || only_stress) {
            stress.quick = quick;
            bench::stress(stress);
        }
        if (everything || only_collision || only_ccd) {
            std::printf("\n## Collision handling\n");
            ccd_throughput(ccd_queries, quick ? 1 : 3);
            if (everything || only_collision)  // not with --ccd-only alone
                collision(quick ? 12 : collision_cells, body, collision_scenes, quick ? 3 : collision_steps,
                          quick ? std::vector<int>{1, 2} : collision_threads);
        }
    } catch (const std::exception& e) {
        std::cerr << "finesse-bench: error: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
