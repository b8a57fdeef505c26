// finesse-bench: run time against error for each integrator, ms/step
// against vertex count split into assembly, factorization and solve, and the
// intersection analysis's time against mesh size split into its stages, and
// ESEF's steps and wall time to untangle exploded handkerchiefs.
// A benchmark, not a test: it measures and prints, it asserts nothing.
// Results and the command are in docs/benchmarks.md.

#include "dch/intersection_analysis.hpp"
#include "engine/simulation.hpp"
#include "engine/stats.hpp"
#include "geometry/generate.hpp"
#include "geometry/predicates.hpp"
#include "geometry/topology.hpp"
#include "solver/implicit_solver.hpp"

#include <CLI/CLI.hpp>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iostream>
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
    for (int i = 0; i < steps; ++i) {
        solver.assemble(state, dt, Vec3(0, -9.81, 0));
        solver.solve();
        solver.commit(state);
    }
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    return {state.x, ms / steps};
}

double rms_difference(const std::vector<Vec3>& a, const std::vector<Vec3>& b)
{
    double sum = 0;
    for (std::size_t i = 0; i < a.size(); ++i) sum += (a[i] - b[i]).squaredNorm();
    return std::sqrt(sum / static_cast<double>(a.size()));
}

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
    const double reference_dt = *std::min_element(dts.begin(), dts.end()) / 16;
    std::cout << "\n### Run time against error\n\n"
              << "Swinging handkerchief, " << mesh.vertex_count() << " vertices, bending " << material.bending
              << " N m, damping " << material.damping << " s, " << seconds
              << " s simulated; error = RMS vertex distance from the same integrator at dt = " << reference_dt
              << " s.\n\n| integrator | dt (s) | ms/step | RMS error (m) |\n|---|---|---|---|\n";
    for (const Variant& v : variants) {
        const Run reference = simulate(mesh, pinned, material, v.options, reference_dt, seconds);
        for (double dt : dts) {
            const Run run = simulate(mesh, pinned, material, v.options, dt, seconds);
            std::printf("| %s | %g | %.2f | %.3e |\n", v.name, dt, run.ms_per_step, rms_difference(run.x, reference.x));
            std::fflush(stdout);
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
void untangle(int seeds, int limit, int threads)
{
    std::printf("\n## ESEF on exploded handkerchiefs (thesis 6.3), %d seeds, at most %d steps, %d thread(s)\n\n",
                seeds, limit, threads);
    std::printf("| seed | intersecting pairs at start | red vertices at start | steps to clean | wall s | DCH ms "
                "(analysis + schedule + re-mesh) | steps the red count grew | impact-zone steps | administrative quits |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|\n");
    std::vector<int> steps_to_clean;
    std::vector<double> seconds_to_clean;
    for (int seed = 1; seed <= seeds; ++seed) {
        Simulation sim(load_scene(untangling_demo_scene(static_cast<uint64_t>(seed))), SimulationOptions{threads});
        int64_t first_pairs = -1, first_red = -1, previous_red = -1, growths = 0, zone_steps = 0, quits = 0;
        double dch_ms = 0;
        int clean_at = -1;
        const auto start = std::chrono::steady_clock::now();
        for (int step = 1; step <= limit && clean_at < 0; ++step) {
            const StepStats& s = sim.step();
            if (first_pairs < 0) first_pairs = s.dch.intersecting_pairs, first_red = s.dch.red_vertices;
            growths += previous_red >= 0 && s.dch.red_vertices > previous_red;
            previous_red = s.dch.red_vertices;
            zone_steps += s.collision.zones > 0;
            quits += s.collision.administrative_quit;
            for (const auto& [node, ms] : s.node_ms)
                if (std::find(DCH_NODES.begin(), DCH_NODES.end(), node) != DCH_NODES.end()) dch_ms += ms;
            if (s.dch.intersecting_pairs == 0) clean_at = step;
        }
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        const std::string clean = clean_at > 0 ? std::to_string(clean_at)
                                               : "not after " + std::to_string(limit) + " (" +
                                                     std::to_string(sim.last_analysis()->paths.pairs.size()) + " pairs)";
        std::printf("| %d | %lld | %lld | %s | %.1f | %.0f | %lld | %lld | %lld |\n", seed,
                    static_cast<long long>(first_pairs), static_cast<long long>(first_red), clean.c_str(), wall, dch_ms,
                    static_cast<long long>(growths), static_cast<long long>(zone_steps), static_cast<long long>(quits));
        std::fflush(stdout);
        if (clean_at > 0) {
            steps_to_clean.push_back(clean_at);
            seconds_to_clean.push_back(wall);
        }
    }
    if (steps_to_clean.empty()) {
        std::printf("\nno seed clean within %d steps\n", limit);
        return;
    }
    const auto median = [](auto values) {
        std::sort(values.begin(), values.end());
        const std::size_t n = values.size();
        return n % 2 ? double(values[n / 2]) : 0.5 * (double(values[n / 2 - 1]) + double(values[n / 2]));
    };
    std::printf("\n%zu of %d seeds clean within %d steps; steps to clean: median %.1f, max %d; wall s to clean: "
                "median %.1f, max %.1f (thesis 6.3: 75 steps for its one case)\n",
                steps_to_clean.size(), seeds, limit, median(steps_to_clean),
                *std::max_element(steps_to_clean.begin(), steps_to_clean.end()), median(seconds_to_clean),
                *std::max_element(seconds_to_clean.begin(), seconds_to_clean.end()));
}

} // namespace

int main(int argc, char** argv)
{
    CLI::App app{"finesse-bench: integrator accuracy against run time, step cost against mesh size, and "
                 "intersection analysis cost against mesh size"};
    bool quick = false, only_accuracy = false, only_scaling = false, only_analysis = false, only_untangle = false;
    int seeds = 50, untangle_threads = 1;
    app.add_flag("--quick", quick, "small sizes, for a smoke run (numbers not meaningful)");
    app.add_flag("--accuracy", only_accuracy, "only the run time against error table");
    app.add_flag("--scaling", only_scaling, "only the ms/step against vertex count table");
    app.add_flag("--analysis", only_analysis, "only the intersection analysis tables");
    app.add_flag("--untangle", only_untangle, "only ESEF on exploded handkerchiefs (steps and time to clean)");
    app.add_option("--seeds", seeds, "exploded handkerchief seeds 1..N of --untangle")->capture_default_str()->check(CLI::Range(1, 100000));
    app.add_option("--untangle-threads", untangle_threads, "threads of the --untangle runs")->capture_default_str()->check(CLI::Range(1, 256));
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
        const bool everything = !only_accuracy && !only_scaling && !only_analysis && !only_untangle;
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
        if (everything || only_untangle)
            untangle(quick ? 2 : seeds, quick ? 20 : 200, untangle_threads);
    } catch (const std::exception& e) {
        std::cerr << "finesse-bench: error: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
