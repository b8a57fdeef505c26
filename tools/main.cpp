// The `finesse` command-line tool. Every error is one line on stderr and a
// non-zero exit; every file it writes is written atomically.

#include "dch/intersection_analysis.hpp"
#include "engine/scene.hpp"
#include "engine/simulation.hpp"
#include "engine/stats.hpp"
#include "engine/tangle_family.hpp"
#include "geometry/atomic_file.hpp"
#include "geometry/ccd.hpp"
#include "tools/ccd_queries.hpp"
#include "geometry/error.hpp"
#include "geometry/generate.hpp"
#include "geometry/obj_io.hpp"
#include "geometry/topology.hpp"
#include "geometry/validate.hpp"
#include "tools/analysis_report.hpp"
#include "tools/check_report.hpp"
#include "tools/compare.hpp"
#include "tools/frame_writer.hpp"
#include "tools/mesh_report.hpp"
#include "tools/plot.hpp"
#include "tools/tangled_step_flags.hpp"

#include <CLI/CLI.hpp>
#include <tbb/global_control.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <optional>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <unistd.h>

namespace {

using namespace finesse;
namespace fs = std::filesystem;

/// Exit codes (docs/cli.md).
constexpr int EXIT_OK = 0;
constexpr int EXIT_ERROR = 1;    ///< bad input file, IO failure
constexpr int EXIT_USAGE = 2;    ///< bad command line
constexpr int EXIT_INVALID = 3;  ///< `info`: validation errors; `ccd --check`: a false negative
constexpr int EXIT_BODY_INTERSECTIONS = 4;  ///< `check`: the scene starts with cloth-body intersections

void add_sheet_options(CLI::App& app, HandkerchiefOptions& o)
{
    app.add_option("--n", o.n, "grid cells per side")->capture_default_str()->check(CLI::Range(1, 4096));
    app.add_option("--size", o.size, "side length, metres")->capture_default_str()->check(CLI::PositiveNumber);
    app.add_option("--jitter", o.jitter, "irregularity of interior vertices, fraction of a cell")
        ->capture_default_str()
        ->check(CLI::Range(0.0, 0.24));
    app.add_option("--seed", o.seed, "random seed, 0 to 2^64 - 1")->capture_default_str()->check(CLI::NonNegativeNumber);
}

struct GenerateCommand {
    HandkerchiefOptions handkerchief;
    TwoHandkerchiefsOptions two;
    ExplodedHandkerchiefOptions exploded;
    TubeOptions tube;
    TangleOptions tangle;
    std::string tangle_type = "closed";
    uint64_t family_seed = 1;
    std::string output;

    void add(CLI::App& root)
    {
        CLI::App* gen = root.add_subcommand("generate", "generate a test mesh as OBJ, or a scene of the tangle family as JSON");
        gen->require_subcommand(1);
        auto kind = [&](const char* name, const char* what) {
            CLI::App* k = gen->add_subcommand(name, what);
            k->add_option("-o,--output", output, "OBJ file to write")->required();
            return k;
        };
        CLI::App* h = kind("handkerchief", "n x n square sheet, one panel, in the x-y plane");
        add_sheet_options(*h, handkerchief);
        h->add_option("--label", handkerchief.label, "panel label (OBJ group)")->capture_default_str();
        h->final_callback([this] { write(handkerchief); });

        CLI::App* t = kind("two-handkerchiefs", "two sheets, the second moved by --gap along z and turned by --angle");
        add_sheet_options(*t, two.sheet);
        t->add_option("--gap", two.gap, "distance between the sheet centres along z, metres")->capture_default_str();
        t->add_option("--angle", two.angle, "rotation of the second sheet about x, degrees")->capture_default_str();
        t->final_callback([this] { write(two); });

        CLI::App* e = kind("exploded-handkerchief", "thesis 6.3: central vertices thrown into a ball of radius r0");
        add_sheet_options(*e, exploded.sheet);
        e->add_option("--r0", exploded.r0, "ball radius, metres")->capture_default_str()->check(CLI::NonNegativeNumber);
        e->add_option("--central", exploded.central_fraction, "central area, fraction of the half side")
            ->capture_default_str()
            ->check(CLI::Range(0.0, 1.0));
        e->add_flag("--all", exploded.all, "thesis 6.8: every vertex but the two top corners");
        e->add_option("--sheets", exploded.sheets, "1, or 2 handkerchiefs thrown into one ball")
            ->capture_default_str()
            ->check(CLI::Range(1, 2));
        e->add_option("--gap", exploded.gap, "with --sheets 2: distance between the sheet centres along z, metres")
            ->capture_default_str();
        e->final_callback([this] { write(exploded); });

        CLI::App* u = kind("tube", "two panels seamed along both long sides");
        u->add_option("--columns", tube.columns, "cells across one panel")->capture_default_str()->check(CLI::Range(2, 4096));
        u->add_option("--rows", tube.rows, "cells along the tube")->capture_default_str()->check(CLI::Range(1, 4096));
        u->add_option("--width", tube.width, "panel width, metres")->capture_default_str()->check(CLI::PositiveNumber);
        u->add_option("--height", tube.height, "tube length, metres")->capture_default_str()->check(CLI::PositiveNumber);
        u->final_callback([this] { write(tube); });

        CLI::App* g = kind("tangle", "thesis 6.2: one rudimentary tangle per intersection type");
        g->add_option("--type", tangle_type, "closed, cross, eight, ll, bibi, bbii or bli")
            ->capture_default_str()
            ->check(CLI::IsMember({"closed", "cross", "eight", "ll", "bibi", "bbii", "bli"}));
        g->add_option("--n", tangle.n, "grid cells per side of each sheet (even)")
            ->capture_default_str()
            ->check(CLI::Range(8, 1024));
        g->add_option("--size", tangle.size, "side length, metres")->capture_default_str()->check(CLI::PositiveNumber);
        g->final_callback([this] {
            tangle.kind = parse_tangle_kind(tangle_type);
            write(tangle);
        });

        CLI::App* f = gen->add_subcommand(
            "tangle-family", "a scene drawn from the untangling family (docs/benchmarks.md, the tangle family)");
        f->add_option("-o,--output", output, "scene JSON file to write")->required();
        f->add_option("--seed", family_seed, "family seed, 0 to 2^64 - 1")->capture_default_str()->check(CLI::NonNegativeNumber);
        f->final_callback([this] { write_family(); });
    }

    void write_family() const
    {
        const TangleFamilyDraw draw = draw_tangle_family(family_seed);
        const std::string text = tangle_family_scene_json(draw);
        write_file_atomically(fs::path(output), [&](std::ostream& out) { out << text; });
        std::cout << "wrote " << output << " (tangle-family " << describe(draw) << "; " << draw.intersecting_pairs
                  << " intersecting pairs, " << draw.attempts << (draw.attempts == 1 ? " draw" : " draws") << ")\n";
    }

    void write(const GeneratorSpec& spec) const
    {
        const Mesh mesh = generate(spec);
        write_obj(fs::path(output), mesh);
        std::cout << "wrote " << output << " (" << generator_kind(spec) << ": " << mesh.vertex_count() << " vertices, "
                  << mesh.triangle_count() << " triangles)\n";
    }
};

int info(const std::string& file, bool json)
{
    ObjReadInfo read;
    const Mesh mesh = read_obj(file, {}, &read);
    const nlohmann::json report = mesh_report(mesh, file, &read);
    if (json) std::cout << report.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
    else print_mesh_report(std::cout, report);
    return report["validation"]["ok"].get<bool>() ? EXIT_OK : EXIT_INVALID;
}

int analyze(const std::string& file, bool json, int32_t threads)
{
    const Mesh mesh = read_obj(file);
    for (int32_t v = 0; v < mesh.vertex_count(); ++v)
        if (!mesh.x[v].allFinite())
            throw Error(file + ": vertex " + std::to_string(v) + " has a non-finite position");
    const Topology topology = Topology::build(mesh);
    std::optional<tbb::global_control> limit;
    if (threads > 0)
        limit.emplace(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
    IntersectionAnalysis analysis;
    try {
        analysis = analyze_intersections(mesh, topology);
    } catch (const Error& e) {
        throw Error(file + ": " + e.what());
    }
    const nlohmann::json report = analysis_report(mesh, topology, analysis, file);
    if (json) std::cout << report.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
    else print_analysis_report(std::cout, report, analysis);
    return EXIT_OK;
}

int check(const std::string& file, bool json)
{
    const LoadedScene loaded = load_scene(read_scene(file));
    const Scene& s = loaded.scene;
    const nlohmann::json report = check_report(loaded, file);
    if (json) std::cout << report.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
    else print_check_report(std::cout, report);
    if (s.dch.green_guard != GreenGuard::OFF && s.dch.method != DchMethod::ESEF)
        std::cerr << "finesse: warning: " << file << ": /dch/green_guard: " << to_string(s.dch.green_guard)
                  << " has no effect with method " << to_string(s.dch.method) << " (ESEF only)\n";
    if (s.dch.fan_rule != FanRule::STRICT && s.dch.method != DchMethod::ESEF)
        std::cerr << "finesse: warning: " << file << ": /dch/fan_rule: " << to_string(s.dch.fan_rule)
                  << " has no effect with method " << to_string(s.dch.method) << " (ESEF only)\n";
    if (s.dch.method == DchMethod::ESEF && s.dch.fan_rule == FanRule::PREDICTED &&
        s.dch.green_guard != GreenGuard::VERTICES)
        std::cerr << "finesse: warning: " << file << ": /dch/fan_rule: predicted without green_guard \"vertices\" "
                  << "can turn green vertices red (docs/scene-format.md#dch)\n";
    if (s.dch.gamma && *s.dch.gamma < gamma_min(s.dt))
        std::cerr << "finesse: warning: " << file << ": /dch/gamma: " << *s.dch.gamma << " is below gamma_min(dt) = "
                  << gamma_min(s.dt) << "; the simulation may be unstable\n";
    return starts_with_body_intersections(report) ? EXIT_BODY_INTERSECTIONS : EXIT_OK;
}

std::string frame_name(int64_t step, int32_t cloth, int32_t cloths)
{
    char name[64];
    if (cloths == 1) std::snprintf(name, sizeof name, "frame_%06lld.obj", static_cast<long long>(step));
    else std::snprintf(name, sizeof name, "frame_%06lld_cloth%d.obj", static_cast<long long>(step), cloth);
    return name;
}

/// Steps a scene, writing OBJ frames and stats.jsonl to the output folder.
/// stats.jsonl grows as stats.jsonl.partial and is renamed when the run ends.
int run_scene(Scene scene, std::optional<int32_t> steps, const std::string& out_dir, int32_t threads)
{
    if (steps) scene.steps = *steps;
    if (!out_dir.empty()) scene.output.directory = out_dir;
    Simulation sim(load_scene(scene), SimulationOptions{threads});
    const fs::path dir = scene.output.directory;
    // Each step's frames are written while the next step runs.
    FrameWriter frames;
    auto write_frames = [&] {
        if (!scene.output.frames || sim.steps_taken() % scene.output.every != 0) return;
        std::vector<Frame> set;
        for (int32_t c = 0; c < sim.cloth_count(); ++c)
            set.push_back({dir / frame_name(sim.steps_taken(), c, sim.cloth_count()), sim.cloth_mesh(c),
                           sim.cloth_state(c).x});
        frames.write(std::move(set));
    };
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) throw Error(dir.string() + ": cannot create output folder (" + ec.message() + ")");
    const fs::path stats_path = dir / "stats.jsonl", partial = dir / "stats.jsonl.partial";
    std::ofstream stats;
    if (scene.output.stats) {
        stats.open(partial, std::ios::trunc);
        if (!stats) throw Error(partial.string() + ": cannot write");
    }
    write_frames();
    const bool progress = ::isatty(STDERR_FILENO);
    double total_ms = 0;
    for (int32_t i = 0; i < scene.steps; ++i) {
        const StepStats& s = [&]() -> const StepStats& {
            const std::string kept =
                scene.output.stats ? " (the steps before it are in " + partial.string() + ")" : "";
            try {
                return sim.step();
            } catch (const Error& e) {  // Simulation::step names the step
                if (progress) std::cerr << "\n";
                throw Error(e.what() + kept);
            } catch (const std::exception& e) {
                if (progress) std::cerr << "\n";
                throw Error("step " + std::to_string(i + 1) + ": " + e.what() + kept);
            }
        }();
        for (const auto& [node, ms] : s.node_ms) total_ms += ms;
        if (scene.output.stats) stats << stats_json_line(s) << '\n';
        write_frames();
        if (progress) {
            constexpr int BAR = 30;
            const int filled = static_cast<int>(BAR * (i + 1) / std::max(1, scene.steps));
            std::cerr << "\r[" << std::string(filled, '#') << std::string(BAR - filled, '.') << "] " << i + 1 << "/"
                      << scene.steps << " steps, " << total_ms / (i + 1) << " ms/step" << std::flush;
        }
    }
    if (progress && scene.steps > 0) std::cerr << "\n";
    frames.finish();
    if (scene.output.stats) {
        stats.close();
        if (!stats) throw Error(partial.string() + ": write failed");
        fs::rename(partial, stats_path, ec);
        if (ec) throw Error(stats_path.string() + ": cannot rename (" + ec.message() + ")");
    }
    std::cout << "ran " << scene.steps << " steps of " << scene.dt << " s; output in "
              << fs::absolute(dir).lexically_normal().string() << "\n";
    return EXIT_OK;
}

/// `finesse ccd`: runs every query of a benchmark file, prints one 0/1 per
/// query, or with --check the confusion counts against the truth column.
int ccd(const std::string& file, const std::string& type, bool check, bool json, const CcdOptions& options)
{
    const CcdQueryFile queries = read_ccd_queries(file);
    std::vector<int> results;
    int64_t tp = 0, fp = 0, tn = 0, fn = 0, boxes = 0, exhausted = 0;
    for (const CcdQuery& q : queries.queries) {
        const auto& x = q.points;
        const CcdResult r = type == "vf" ? vertex_face_ccd(x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7], options)
                                         : edge_edge_ccd(x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7], options);
        results.push_back(r.hit);
        boxes += r.boxes;
        exhausted += r.budget_exhausted;
        (r.hit ? (q.truth ? tp : fp) : (q.truth ? fn : tn))++;
    }
    const std::size_t n = queries.queries.size();
    if (json) {
        nlohmann::json out = {{"file", file}, {"type", type}, {"queries", n}};
        if (check)
            out.update({{"true_positives", tp}, {"false_positives", fp}, {"true_negatives", tn}, {"false_negatives", fn},
                        {"boxes", boxes}, {"budget_exhausted", exhausted}, {"inexact_coordinates", queries.inexact_coordinates}});
        else
            out["results"] = results;
        std::cout << out.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
    } else if (check) {
        std::cout << file << ": " << n << " queries: " << tp << " true positives, " << fp << " false positives, " << tn
                  << " true negatives, " << fn << " false negatives (" << boxes << " boxes, " << exhausted
                  << " budget-exhausted)\n";
    } else {
        for (int r : results) std::cout << r << "\n";
    }
    return check && fn > 0 ? EXIT_INVALID : EXIT_OK;
}

/// `finesse plot`: the untangling plot (thesis Figure 6.5) of a run's
/// stats.jsonl, as SVG.
/// Reads the stats file and writes its plot (atomically); returns the series.
DchSeries write_plot(const std::string& file, const std::string& output, const UntanglingPlotOptions& options)
{
    std::istringstream in(read_file(file));
    DchSeries series = read_dch_series(in, file);
    write_file_atomically(output, [&](std::ostream& out) { write_untangling_plot_svg(out, series, options); });
    return series;
}

int plot(const std::string& file, const std::string& output, const UntanglingPlotOptions& options)
{
    const DchSeries series = write_plot(file, output, options);
    std::cout << "wrote " << output << " (" << series.steps.size() << " steps)\n";
    return EXIT_OK;
}

/// The main job on the built-in scene (engine/scene.hpp's
/// untangling_demo_scene: an exploded handkerchief untangled by ESEF):
/// writes its frames, stats and untangling plot to DIR, and says how the
/// tangle went.
int demo(const std::string& out_dir)
{
    const Scene scene = untangling_demo_scene();
    const int code = run_scene(scene, std::nullopt, out_dir, 0);
    if (code != EXIT_OK) return code;
    const fs::path dir = out_dir.empty() ? scene.output.directory : fs::path(out_dir);
    const fs::path svg = dir / "untangling.svg";
    UntanglingPlotOptions options;
    options.title = "finesse demo: an exploded handkerchief untangled by ESEF";
    const DchSeries series = write_plot((dir / "stats.jsonl").string(), svg.string(), options);
    const auto clean = std::find_if(series.steps.begin(), series.steps.end(),
                                    [](const auto& s) { return s.intersecting_pairs == 0; });
    std::cout << "intersecting triangle pairs: " << series.steps.front().intersecting_pairs << " at step 1, ";
    if (clean == series.steps.end())
        std::cout << series.steps.back().intersecting_pairs << " left after step " << series.steps.back().step << "\n";
    else
        std::cout << "none from step " << clean->step << " on\n";
    std::cout << "untangling plot: " << fs::absolute(svg).lexically_normal().string() << "\n";
    return EXIT_OK;
}

/// `finesse compare`'s choices.
struct CompareCommand {
    std::string out_dir = "finesse-compare";
    int32_t steps = 1000;  ///< thesis Tables 2.4 and 2.5: "simulated up to 1000 time-steps"
    double run_seconds = 0;  ///< wall-time budget per run; 0: none
    std::vector<std::string> methods, cases;
    ComparisonCaseOptions case_options;
    int32_t threads = 0;
};

/// The items of `all` whose names `wanted` lists, in `all`'s order (all of
/// them when `wanted` is empty); a name that is not there is a usage error.
template <typename T, typename Name>
std::vector<T> chosen(const std::vector<T>& all, const std::vector<std::string>& wanted, Name name, const char* what)
{
    if (wanted.empty()) return all;
    std::string known;
    for (const T& item : all) known += (known.empty() ? "" : ", ") + std::string(name(item));
    for (const std::string& w : wanted)
        if (std::none_of(all.begin(), all.end(), [&](const T& item) { return name(item) == w; }))
            throw CLI::ValidationError("--" + std::string(what), "unknown name '" + w + "' (known: " + known + ")");
    std::vector<T> out;
    for (const T& item : all)
        if (std::find(wanted.begin(), wanted.end(), name(item)) != wanted.end()) out.push_back(item);
    return out;
}

/// Every chosen method on every chosen case; writes compare.md, compare.json
/// and compare.svg to the output folder, and prints the table.
int compare(const CompareCommand& command)
{
    const std::vector<DchMethod> methods = chosen(std::vector<DchMethod>(std::begin(DCH_METHODS), std::end(DCH_METHODS)),
                                                  command.methods, [](DchMethod m) { return std::string(to_string(m)); },
                                                  "methods");
    std::vector<ComparisonCase> cases = chosen(comparison_cases(command.case_options), command.cases,
                                               [](const ComparisonCase& c) { return c.name; }, "cases");
    const fs::path dir = command.out_dir;
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) throw Error(dir.string() + ": cannot create output folder (" + ec.message() + ")");
    std::optional<tbb::global_control> threads;
    if (command.threads > 0)
        threads.emplace(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(command.threads));
    std::cerr << "finesse compare: " << cases.size() << " cases x " << methods.size() << " methods, at most "
              << command.steps << " steps each\n";
    const Comparison comparison =
        run_comparison(std::move(cases), methods, command.steps, command.run_seconds,
                       [&](const ComparisonCase& c, DchMethod m, const ComparisonRun& r) {
                           std::cerr << "  " << c.name << " / " << to_string(m) << ": "
                                     << comparison_cell(r, command.steps, command.run_seconds) << " (" << r.seconds
                                     << " s)\n";
                       });
    const std::string markdown = comparison_markdown(comparison);
    write_file_atomically(dir / "compare.md", [&](std::ostream& out) { out << markdown; });
    write_file_atomically(dir / "compare.json",
                          [&](std::ostream& out) { out << comparison_json(comparison).dump(1) << "\n"; });
    std::vector<PairCurves> panels;
    for (std::size_t c = 0; c < comparison.cases.size(); ++c) {
        PairCurves& panel = panels.emplace_back();
        panel.title = comparison.cases[c].name;
        for (std::size_t m = 0; m < comparison.methods.size(); ++m)
            panel.curves.emplace_back(to_string(comparison.methods[m]), comparison.run(c, m).pairs);
    }
    write_file_atomically(dir / "compare.svg", [&](std::ostream& out) {
        write_pair_curves_svg(out, panels, command.steps, "finesse compare: intersecting pairs per method");
    });
    std::cout << markdown << "\nwrote compare.md, compare.json and compare.svg to "
              << fs::absolute(dir).lexically_normal().string() << "\n";
    return EXIT_OK;
}

} // namespace

int main(int argc, char** argv)
{
    CLI::App app{"finesse: cloth simulation with continuous collision handling and untangling"};
    app.set_version_flag("--version", std::string("finesse ") + FINESSE_VERSION);
    app.require_subcommand(1);

    GenerateCommand generate_command;
    generate_command.add(app);

    std::string file;
    bool json = false;
    int code = EXIT_OK;
    CLI::App* info_cmd = app.add_subcommand("info", "counts, panels, seams, boundary loops and validation of an OBJ");
    info_cmd->add_option("MESH", file, "OBJ file")->required();
    info_cmd->add_flag("--json", json, "machine-readable output");
    info_cmd->final_callback([&] { code = info(file, json); });

    int32_t threads = 0;
    CLI::App* analyze_cmd =
        app.add_subcommand("analyze", "intersection analysis of an OBJ: intersecting pairs, typed paths, coloring");
    analyze_cmd->add_option("MESH", file, "OBJ file")->required();
    analyze_cmd->add_flag("--json", json, "machine-readable output (docs/cli.md)");
    analyze_cmd->add_option("--threads", threads, "worker threads, 0 = all cores")->capture_default_str()->check(CLI::NonNegativeNumber);
    analyze_cmd->final_callback([&] { code = analyze(file, json, threads); });

    CLI::App* check_cmd = app.add_subcommand(
        "check", "read a scene file and every mesh it names, validate them and report the start's intersections");
    check_cmd->add_option("SCENE", file, "scene JSON file")->required();
    check_cmd->add_flag("--json", json, "machine-readable output (docs/cli.md)");
    check_cmd->final_callback([&] { code = check(file, json); });

    std::string out_dir;
    std::optional<int32_t> steps;
    CLI::App* run_cmd = app.add_subcommand("run", "step a scene, writing OBJ frames and stats.jsonl");
    run_cmd->add_option("SCENE", file, "scene JSON file")->required();
    run_cmd->add_option("--steps", steps, "number of steps (default: the scene's)")->check(CLI::NonNegativeNumber);
    run_cmd->add_option("--out", out_dir, "output folder (default: the scene's)");
    run_cmd->add_option("--threads", threads, "worker threads, 0 = all cores")->capture_default_str()->check(CLI::NonNegativeNumber);
    run_cmd->final_callback([&] { code = run_scene(read_scene(file), steps, out_dir, threads); });

    std::string ccd_type;
    bool check_truth = false;
    CcdOptions ccd_options;
    CLI::App* ccd_cmd = app.add_subcommand("ccd", "continuous collision detection on a benchmark query file");
    ccd_cmd->add_option("FILE", file, "query file: 8 rows of x_num,x_den,y_num,y_den,z_num,z_den,truth per query")
        ->required();
    ccd_cmd->add_option("--type", ccd_type, "vf (vertex-face) or ee (edge-edge)")
        ->required()
        ->check(CLI::IsMember({"vf", "ee"}));
    ccd_cmd->add_flag("--check", check_truth, "count true/false positives/negatives against the truth column");
    ccd_cmd->add_flag("--json", json, "machine-readable output");
    ccd_cmd->add_option("--eta", ccd_options.eta, "minimum separation")->capture_default_str()->check(CLI::NonNegativeNumber);
    ccd_cmd->add_option("--tolerance", ccd_options.parameter_tolerance, "parameter-box tolerance")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    ccd_cmd->final_callback([&] { code = ccd(file, ccd_type, check_truth, json, ccd_options); });

    std::string output;
    UntanglingPlotOptions plot_options;
    CLI::App* plot_cmd =
        app.add_subcommand("plot", "plot a run's untangling: DCH ms per step (log) and red vertices, as SVG");
    plot_cmd->add_option("STATS", file, "stats.jsonl of a run with a DCH method")->required();
    plot_cmd->add_option("-o,--output", output, "SVG file to write")
        ->required()
        ->check(CLI::Validator(
            [](std::string& path) -> std::string {
                std::string ext = fs::path(path).extension().string();
                std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
                return ext == ".svg" ? "" : path + ": only SVG is written (name the output FILE.svg)";
            },
            "FILE.svg"));
    plot_cmd->add_option("--title", plot_options.title, "title above the plot");
    plot_cmd->add_option("--width", plot_options.width, "picture width, px")->capture_default_str()->check(CLI::Range(400.0, 20000.0));
    plot_cmd->add_option("--height", plot_options.height, "picture height, px")->capture_default_str()->check(CLI::Range(250.0, 20000.0));
    plot_cmd->final_callback([&] { code = plot(file, output, plot_options); });

    CLI::App* demo_cmd = app.add_subcommand("demo", "untangle the built-in exploded handkerchief: frames, stats, plot");
    demo_cmd->add_option("--out", out_dir, "output folder (default: finesse-out)");
    demo_cmd->final_callback([&] { code = demo(out_dir); });

    CompareCommand compare_command;
    CLI::App* compare_cmd = app.add_subcommand(
        "compare", "every untangling method on every comparison case: table (Markdown, JSON) and plot (SVG)");
    compare_cmd->add_option("--out", compare_command.out_dir, "output folder")->capture_default_str();
    compare_cmd->add_option("--steps", compare_command.steps, "step limit of each run")
        ->capture_default_str()
        ->check(CLI::NonNegativeNumber);
    compare_cmd->add_option("--run-seconds", compare_command.run_seconds,
                            "wall-time budget of each run, seconds; 0 = none (the cut-off then depends on the machine)")
        ->capture_default_str()
        ->check(CLI::NonNegativeNumber);
    compare_cmd->add_option("--methods", compare_command.methods, "methods, comma-separated (default: all)")
        ->delimiter(',');
    compare_cmd->add_option("--cases", compare_command.cases, "cases, comma-separated (default: all)")->delimiter(',');
    compare_cmd->add_option("--n", compare_command.case_options.n, "cells per side of the rudimentary tangles (even)")
        ->capture_default_str()
        ->check(CLI::Range(8, 1024));
    compare_cmd
        ->add_option_function<std::string>(
            "--fan-rule", [&](const std::string& name) { compare_command.case_options.fan_rule = parse_fan_rule(name); },
            "ESEF's dch.fan_rule in every case: strict (default) or predicted")
        ->check(CLI::IsMember({"strict", "predicted"}));
    compare_cmd
        ->add_option_function<std::string>(
            "--green-guard",
            [&](const std::string& name) { compare_command.case_options.green_guard = parse_green_guard(name); },
            "ESEF's dch.green_guard in every case: off (default), count or vertices")
        ->check(CLI::IsMember({"off", "count", "vertices"}));
    add_tangled_step_flags(
        *compare_cmd, compare_command.case_options.tangled, "every case and method (default: on with ESEF, off with the others; scene-format.md)");
    compare_cmd->add_option("--seed", compare_command.case_options.seed, "seed of the exploded handkerchiefs")
        ->capture_default_str();
    compare_cmd->add_option("--threads", compare_command.threads, "worker threads, 0 = all cores")
        ->capture_default_str()
        ->check(CLI::NonNegativeNumber);
    compare_cmd->final_callback([&] { code = compare(compare_command); });

    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        std::cerr << "finesse: error: " << e.what() << " (see finesse --help)\n";
        return EXIT_USAGE;
    } catch (const finesse::Error& e) {
        std::cerr << "finesse: error: " << e.what() << "\n";
        return EXIT_ERROR;
    } catch (const std::exception& e) {
        std::cerr << "finesse: internal error: " << e.what() << "\n";
        return EXIT_ERROR;
    }
    return code;
}
