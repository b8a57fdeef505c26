#include "tools/compare.hpp"

#include "dch/intersection_analysis.hpp"
#include "engine/simulation.hpp"
#include "geometry/error.hpp"
#include "geometry/generate.hpp"
#include "geometry/topology.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <chrono>
#include <cstdio>
#include <mutex>
#include <sstream>

namespace finesse {

namespace {

/// Thesis 6.2's setting, shared by every case: zero gravity ("to facilitate
/// the observation"), a few vertices held, nothing written.
Scene case_scene(GeneratorSpec generate, std::vector<int32_t> pinned)
{
    Scene scene = default_scene();
    scene.cloths[0].generate = std::move(generate);
    scene.cloths[0].pinned = std::move(pinned);
    scene.gravity = Vec3::Zero();
    scene.output.frames = false;
    scene.output.stats = false;
    return scene;
}

/// The two bottom and the two top corners of each of `sheets` handkerchiefs
/// of n x n cells, numbered one after the other.
std::vector<int32_t> sheet_corners(int32_t n, int32_t sheets)
{
    std::vector<int32_t> corners;
    for (int32_t s = 0; s < sheets; ++s) {
        const int32_t base = s * (n + 1) * (n + 1);
        for (const int32_t v : {0, n, handkerchief_top_left(n), handkerchief_top_right(n)}) corners.push_back(base + v);
    }
    return corners;
}

} // namespace

std::vector<ComparisonCase> comparison_cases(const ComparisonCaseOptions& options)
{
    if (options.n < 8 || options.n % 2 != 0) throw Error("comparison cases: n must be even and at least 8");
    std::vector<ComparisonCase> cases;
    static constexpr TangleKind KINDS[] = {TangleKind::CLOSED, TangleKind::CROSS, TangleKind::EIGHT, TangleKind::LL,
                                           TangleKind::BIBI,   TangleKind::BBII,  TangleKind::BLI};
    for (const TangleKind kind : KINDS) {
        TangleOptions tangle;
        tangle.kind = kind;
        tangle.n = options.n;
        const std::string name = to_string(kind);
        cases.push_back({name,
                         "rudimentary " + name + " (thesis 6.2; `generate tangle --type " + name +
                             " --n " + std::to_string(options.n) + "`), vertices 0 and " + std::to_string(options.n) +
                             " held",
                         case_scene(tangle, {0, options.n})});
    }

    Scene demo = untangling_demo_scene(options.seed);
    demo.output.frames = false;
    demo.output.stats = false;
    const std::string seed = std::to_string(options.seed);
    cases.push_back({"exploded-6.3",
                     "exploded handkerchief of thesis 6.3 (14 x 14 cells, central area thrown, seed " + seed +
                         "; `finesse demo`'s scene), the four corners held",
                     demo});

    ExplodedHandkerchiefOptions all;
    all.sheet.seed = options.seed;
    all.all = true;
    const int32_t n = all.sheet.n;
    cases.push_back({"exploded-6.8",
                     "exploded handkerchief of thesis 6.8 (every vertex thrown but the two top corners, seed " + seed +
                         "), the two top corners held",
                     case_scene(all, {handkerchief_top_left(n), handkerchief_top_right(n)})});

    TwoHandkerchiefsOptions crossing;
    crossing.sheet.n = options.n;
    crossing.gap = 0.01;
    crossing.angle = 80;
    const int32_t second = (options.n + 1) * (options.n + 1);
    cases.push_back({"two-crossing",
                     "two handkerchiefs, the second straight through the first at 80 degrees (`generate "
                     "two-handkerchiefs --n " + std::to_string(options.n) +
                         " --angle 80 --gap 0.01`: a straight, near-orthogonal path from boundary to boundary), "
                         "the first's bottom and the second's top corners held",
                     case_scene(crossing, {0, options.n, second + handkerchief_top_left(options.n),
                                           second + handkerchief_top_right(options.n)})});

    ExplodedHandkerchiefOptions two;
    two.sheet.seed = options.seed;
    two.sheets = 2;
    cases.push_back({"two-exploded",
                     "two handkerchiefs 0.05 m apart, the central areas of both thrown into one ball (seed " + seed +
                         "), the four corners of each held",
                     case_scene(two, sheet_corners(two.sheet.n, 2))});
    for (ComparisonCase& c : cases) {
        c.scene.dch.fan_rule = options.fan_rule;
        c.scene.dch.green_guard = options.green_guard;
        options.tangled.apply(c.scene);
    }
    return cases;
}

ComparisonRun run_comparison_case(const ComparisonCase& c, DchMethod method, int32_t step_limit,
                                  double seconds_limit)
{
    if (step_limit < 0) throw Error("comparison: the step limit must be >= 0");
    Scene scene = c.scene;
    scene.dch.method = method;
    ComparisonRun run;
    const auto start = std::chrono::steady_clock::now();
    const auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
    IntersectionAnalysis analysis;
    try {
        Simulation sim(load_scene(scene));
        if (sim.cloth_count() != 1) throw Error(c.name + ": a comparison case has exactly one cloth");
        Mesh mesh = sim.cloth_mesh(0);
        const Topology topology = Topology::build(mesh);
        // The positions after each step, analyzed apart from the method (which
        // the conventional simulator, `none`, does not have).
        const auto analyze = [&] {
            mesh.x = sim.cloth_state(0).x;
            analysis = analyze_intersections(mesh, topology);
            run.pairs.push_back(static_cast<int64_t>(analysis.paths.pairs.size()));
        };
        analyze();
        while (run.pairs.back() > 0 && sim.steps_taken() < step_limit) {
            const StepStats& stats = sim.step();
            for (const auto& [key, value] : stats.dch.counters.values) run.counters[key] += value;
            analyze();
            if (seconds_limit > 0 && elapsed() > seconds_limit && run.pairs.back() > 0 &&
                sim.steps_taken() < step_limit) {
                run.cut_off = true;
                break;
            }
        }
    } catch (const Error& e) {
        run.failure = e.what();
    }
    if (run.failure.empty() && !run.pairs.empty() && run.pairs.back() == 0)
        run.clean_after = static_cast<int32_t>(run.pairs.size() - 1);
    for (const Intersection& i : analysis.paths.intersections) ++run.types_left[std::string(to_string(i.type))];
    run.seconds = elapsed();
    return run;
}

Comparison run_comparison(std::vector<ComparisonCase> cases, std::vector<DchMethod> methods, int32_t step_limit,
                          double seconds_limit, const ComparisonProgress& progress)
{
    Comparison comparison{step_limit, seconds_limit, std::move(cases), std::move(methods), {}};
    const std::size_t m = comparison.methods.size();
    comparison.runs.resize(comparison.cases.size() * m);
    std::mutex report;
    // One run per task: runs differ in cost by orders of magnitude, and each
    // run's own steps are parallel inside.
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, comparison.runs.size(), 1), [&](const auto& range) {
        for (std::size_t k = range.begin(); k != range.end(); ++k) {
            const ComparisonCase& c = comparison.cases[k / m];
            comparison.runs[k] = run_comparison_case(c, comparison.methods[k % m], step_limit, seconds_limit);
            if (progress) {
                const std::lock_guard lock(report);
                progress(c, comparison.methods[k % m], comparison.runs[k]);
            }
        }
    });
    return comparison;
}

std::string comparison_cell(const ComparisonRun& run, int32_t step_limit, double seconds_limit)
{
    const int64_t pairs = run.pairs.empty() ? 0 : run.pairs.back();
    std::string left;
    for (const auto& [type, count] : run.types_left)
        left += (left.empty() ? "" : ", ") + type + " " + std::to_string(count);
    const std::string what = std::to_string(pairs) + " pairs" + (left.empty() ? "" : " (" + left + ")");
    if (!run.failure.empty()) {
        const int64_t step = run.pairs.empty() ? 0 : static_cast<int64_t>(run.pairs.size());
        return "failed at step " + std::to_string(step) + " with " + what + ": " + run.failure;
    }
    if (run.clean_after) return std::to_string(*run.clean_after);
    if (run.cut_off) {
        char budget[32];
        std::snprintf(budget, sizeof budget, "%g", seconds_limit);
        return "cut off after " + std::string(budget) + " s at step " + std::to_string(run.pairs.size() - 1) + ": " +
               what;
    }
    return "unresolved after " + std::to_string(step_limit) + ": " + what;
}

std::string comparison_markdown(const Comparison& comparison)
{
    std::ostringstream out;
    out << "Steps until no triangle pair intersects (at most " << comparison.step_limit << " steps";
    if (comparison.seconds_limit > 0) out << " or " << comparison.seconds_limit << " s of wall time per run";
    out << "), or what is left:\n\n| case |";
    for (const DchMethod m : comparison.methods) out << " `" << to_string(m) << "` |";
    out << "\n|---|";
    for (std::size_t i = 0; i < comparison.methods.size(); ++i) out << "---|";
    out << "\n";
    for (std::size_t c = 0; c < comparison.cases.size(); ++c) {
        const int64_t start = comparison.runs.empty() ? 0 : comparison.run(c, 0).pairs.front();
        out << "| " << comparison.cases[c].name << " (" << start << " pairs) |";
        for (std::size_t m = 0; m < comparison.methods.size(); ++m)
            out << " " << comparison_cell(comparison.run(c, m), comparison.step_limit, comparison.seconds_limit) << " |";
        out << "\n";
    }
    out << "\nThe cases:\n\n";
    for (const ComparisonCase& c : comparison.cases) out << "- `" << c.name << "`: " << c.description << "\n";
    out << "\nWall time of each run, seconds (runs side by side on the worker threads):\n\n| case |";
    for (const DchMethod m : comparison.methods) out << " `" << to_string(m) << "` |";
    out << "\n|---|";
    for (std::size_t i = 0; i < comparison.methods.size(); ++i) out << "---|";
    out << "\n";
    for (std::size_t c = 0; c < comparison.cases.size(); ++c) {
        out << "| " << comparison.cases[c].name << " |";
        for (std::size_t m = 0; m < comparison.methods.size(); ++m) {
            char seconds[32];
            std::snprintf(seconds, sizeof seconds, " %.1f |", comparison.run(c, m).seconds);
            out << seconds;
        }
        out << "\n";
    }
    return out.str();
}

nlohmann::json operations_json(const ComparisonRun& run)
{
    const auto count = [&](const char* key) -> std::optional<int64_t> {
        const auto it = run.counters.find(key);
        return it == run.counters.end() ? std::nullopt : std::optional<int64_t>(it->second);
    };
    const auto pulls = count("pulls"), shrinks = count("shrinks"), across = count("seam_pulls"), darts = count("dart_pulls"),
               green = count("turned_green"), steps = count("steps_to_green");
    if (!pulls || !shrinks || !across || !darts || !green || !steps) return nlohmann::json::object();
    const int64_t all = *pulls + *shrinks, off = all - *across - *darts;
    const auto share = [&](int64_t n) { return all > 0 ? nlohmann::json(static_cast<double>(n) / static_cast<double>(all)) : nlohmann::json(nullptr); };
    return {{"off_seam", off},
            {"on_seam_a", *across},
            {"on_seam_b", *darts},
            {"off_seam_share", share(off)},
            {"on_seam_a_share", share(*across)},
            {"on_seam_b_share", share(*darts)},
            {"mean_steps_to_green", *green > 0 ? nlohmann::json(static_cast<double>(*steps) / static_cast<double>(*green)) : nlohmann::json(nullptr)}};
}

nlohmann::json comparison_json(const Comparison& comparison)
{
    nlohmann::json methods = nlohmann::json::array(), cases = nlohmann::json::array();
    for (const DchMethod m : comparison.methods) methods.push_back(to_string(m));
    for (std::size_t c = 0; c < comparison.cases.size(); ++c) {
        nlohmann::json runs = nlohmann::json::object();
        for (std::size_t m = 0; m < comparison.methods.size(); ++m) {
            const ComparisonRun& r = comparison.run(c, m);
            runs[to_string(comparison.methods[m])] = {
                {"cell", comparison_cell(r, comparison.step_limit, comparison.seconds_limit)},
                {"clean_after", r.clean_after ? nlohmann::json(*r.clean_after) : nlohmann::json(nullptr)},
                {"pairs", r.pairs},
                {"types_left", r.types_left},
                {"failure", r.failure.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.failure)},
                {"cut_off", r.cut_off},
                {"seconds", r.seconds},
                {"counters", r.counters},
                {"operations", operations_json(r)}};
        }
        cases.push_back({{"name", comparison.cases[c].name},
                         {"description", comparison.cases[c].description},
                         {"runs", std::move(runs)}});
    }
    return {{"step_limit", comparison.step_limit},
            {"seconds_limit", comparison.seconds_limit > 0 ? nlohmann::json(comparison.seconds_limit) : nlohmann::json(nullptr)},
            {"methods", methods},
            {"cases", cases}};
}

} // namespace finesse
