// `finesse compare`: the comparison cases, the runs, the table and the plot.

#include "tools/compare.hpp"

#include "dch/intersection_analysis.hpp"
#include "engine/simulation.hpp"
#include "geometry/topology.hpp"
#include "tools/plot.hpp"

#include <doctest/doctest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <set>
#include <sstream>

using namespace finesse;

namespace {

const ComparisonCase& find_case(const std::vector<ComparisonCase>& cases, const std::string& name)
{
    const auto it = std::find_if(cases.begin(), cases.end(), [&](const ComparisonCase& c) { return c.name == name; });
    REQUIRE(it != cases.end());
    return *it;
}

/// The analysis of a case's initial state.
IntersectionAnalysis initial_analysis(const ComparisonCase& c)
{
    const LoadedScene loaded = load_scene(c.scene);
    REQUIRE(loaded.cloths.size() == 1);
    return analyze_intersections(loaded.cloths[0], Topology::build(loaded.cloths[0]));
}

std::set<std::string> types(const IntersectionAnalysis& a)
{
    std::set<std::string> out;
    for (const Intersection& i : a.paths.intersections) out.insert(std::string(to_string(i.type)));
    return out;
}

} // namespace

TEST_CASE("compare: the built-in cases are the seven types and the exploded and two-handkerchief tangles")
{
    const std::vector<ComparisonCase> cases = comparison_cases();
    std::vector<std::string> names;
    for (const ComparisonCase& c : cases) names.push_back(c.name);
    CHECK(names == std::vector<std::string>{"closed", "cross", "eight", "ll", "bibi", "bbii", "bli", "exploded-6.3",
                                            "exploded-6.8", "two-crossing", "two-exploded"});
    for (const ComparisonCase& c : cases) {
        CAPTURE(c.name);
        CHECK(c.scene.gravity == Vec3::Zero());
        CHECK_FALSE(c.scene.cloths[0].pinned.empty());
        CHECK_FALSE(c.description.empty());
    }
    // Each rudimentary case is one intersection of the type it is named after.
    for (std::size_t k = 0; k < 7; ++k) {
        CAPTURE(cases[k].name);
        const IntersectionAnalysis a = initial_analysis(cases[k]);
        REQUIRE(a.paths.intersections.size() == 1);
        std::string type(to_string(a.paths.intersections[0].type));
        std::transform(type.begin(), type.end(), type.begin(), [](unsigned char ch) { return std::tolower(ch); });
        CHECK(type == cases[k].name);
    }
    // 6.3 confines the throw to the central area to avoid BLI; 6.8 does not.
    CHECK_FALSE(types(initial_analysis(find_case(cases, "exploded-6.3"))).count("BLI"));
    CHECK(types(initial_analysis(find_case(cases, "exploded-6.8"))).count("BLI"));
    // One straight path from boundary to boundary.
    const IntersectionAnalysis crossing = initial_analysis(find_case(cases, "two-crossing"));
    REQUIRE(crossing.paths.paths.size() == 1);
    CHECK(crossing.paths.paths[0].type == IntersectionType::BIBI);
    // The two sheets tangle into each other, not only each into itself.
    const LoadedScene two = load_scene(find_case(cases, "two-exploded").scene);
    const IntersectionAnalysis a = analyze_intersections(two.cloths[0], Topology::build(two.cloths[0]));
    const int32_t first_sheet_triangles = two.cloths[0].triangle_count() / 2;
    CHECK(std::any_of(a.paths.pairs.begin(), a.paths.pairs.end(), [&](const IndexPair& p) {
        return (p.first < first_sheet_triangles) != (p.second < first_sheet_triangles);
    }));
    CHECK_THROWS_AS(comparison_cases({7, 1}), Error);
}

TEST_CASE("compare: a run's pairs are the analysis of each step and it stops at the first clean state")
{
    const std::vector<ComparisonCase> cases = comparison_cases();
    const ComparisonCase& eight = find_case(cases, "eight");
    const ComparisonRun run = run_comparison_case(eight, DchMethod::ESEF, 40);
    CHECK(run.failure.empty());
    REQUIRE(run.clean_after);
    REQUIRE(run.pairs.size() == static_cast<std::size_t>(*run.clean_after) + 1);
    CHECK(run.pairs.back() == 0);
    for (std::size_t k = 0; k + 1 < run.pairs.size(); ++k) CHECK(run.pairs[k] > 0);
    CHECK(run.types_left.empty());
    CHECK(comparison_cell(run, 40) == std::to_string(*run.clean_after));

    // The same numbers from a simulation stepped here.
    Scene scene = eight.scene;
    scene.dch.method = DchMethod::ESEF;
    Simulation sim(load_scene(scene));
    Mesh mesh = sim.cloth_mesh(0);
    const Topology topology = Topology::build(mesh);
    std::map<std::string, int64_t> counters;
    for (std::size_t k = 0; k < run.pairs.size(); ++k) {
        if (k > 0)
            for (const auto& [key, value] : sim.step().dch.counters.values) counters[key] += value;
        mesh.x = sim.cloth_state(0).x;
        CHECK(static_cast<int64_t>(analyze_intersections(mesh, topology).paths.pairs.size()) == run.pairs[k]);
    }
    CHECK(run.counters == counters);
    // Table 6.1's row: one panel, so every edge shortening is off the seam.
    const nlohmann::json operations = operations_json(run);
    CHECK(operations["off_seam"] == counters["pulls"] + counters["shrinks"]);
    CHECK(operations["off_seam"].get<int64_t>() > 0);
    CHECK(operations["on_seam_a"] == 0);
    CHECK(operations["on_seam_b"] == 0);
    CHECK(operations["off_seam_share"] == 1.0);
    if (counters["turned_green"] > 0)
        CHECK(operations["mean_steps_to_green"] == static_cast<double>(counters["steps_to_green"]) / static_cast<double>(counters["turned_green"]));

    // The conventional simulator does not untangle: the limit ends the run.
    const ComparisonRun none = run_comparison_case(eight, DchMethod::NONE, 5);
    CHECK(operations_json(none).empty());
    CHECK_FALSE(none.clean_after);
    CHECK(none.pairs.size() == 6);
    CHECK(none.pairs.back() > 0);
    CHECK(none.types_left == std::map<std::string, int64_t>{{"EIGHT", 1}});
    CHECK(comparison_cell(none, 5) ==
          "unresolved after 5: " + std::to_string(none.pairs.back()) + " pairs (EIGHT 1)");

    ComparisonRun failed = none;
    failed.failure = "a vertex left the simulation";
    CHECK(comparison_cell(failed, 5) == "failed at step 6 with " + std::to_string(none.pairs.back()) +
                                            " pairs (EIGHT 1): a vertex left the simulation");
    CHECK_THROWS_AS(run_comparison_case(eight, DchMethod::NONE, -1), Error);

    // A wall-time budget stops a run after the step that overruns it.
    const ComparisonRun cut = run_comparison_case(eight, DchMethod::NONE, 1000, 1e-9);
    CHECK(cut.cut_off);
    CHECK(cut.pairs.size() == 2);  // the first step is always taken
    CHECK(comparison_cell(cut, 1000, 1e-9) ==
          "cut off after 1e-09 s at step 1: " + std::to_string(cut.pairs.back()) + " pairs (EIGHT 1)");
}

TEST_CASE("compare: the same table with 1 and 2 threads")
{
    std::vector<ComparisonCase> cases = comparison_cases();
    cases = {find_case(cases, "ll"), find_case(cases, "two-crossing")};
    const std::vector<DchMethod> methods{DchMethod::NONE, DchMethod::GIA, DchMethod::ESEF};
    const auto run_with = [&](std::size_t threads) {
        const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
        int reported = 0;
        Comparison c = run_comparison(cases, methods, 8, 0.0,
                                      [&](const ComparisonCase&, DchMethod, const ComparisonRun&) { ++reported; });
        CHECK(reported == 6);
        return c;
    };
    const Comparison one = run_with(1), two = run_with(2);
    REQUIRE(one.runs.size() == 6);
    for (std::size_t k = 0; k < one.runs.size(); ++k) {
        CHECK(one.runs[k].pairs == two.runs[k].pairs);
        CHECK(one.runs[k].types_left == two.runs[k].types_left);
    }
    // Each run equals the run alone.
    CHECK(one.run(1, 2).pairs == run_comparison_case(cases[1], DchMethod::ESEF, 8).pairs);

    // The table: one row per case, one column per method, the cells as above.
    const std::string md = comparison_markdown(one);
    CHECK(md.find("| case | `none` | `gia` | `esef` |") != std::string::npos);
    CHECK(md.find("| ll (" + std::to_string(one.run(0, 0).pairs.front()) + " pairs) | " +
                  comparison_cell(one.run(0, 0), 8) + " | " + comparison_cell(one.run(0, 1), 8) + " | " +
                  comparison_cell(one.run(0, 2), 8) + " |") != std::string::npos);
    CHECK(md.find("- `two-crossing`: two handkerchiefs") != std::string::npos);

    const nlohmann::json j = comparison_json(one);
    CHECK(j["step_limit"] == 8);
    CHECK(j["seconds_limit"].is_null());
    CHECK(j["cases"][0]["runs"]["gia"]["cut_off"] == false);
    CHECK(j["methods"] == nlohmann::json{"none", "gia", "esef"});
    REQUIRE(j["cases"].size() == 2);
    CHECK(j["cases"][1]["name"] == "two-crossing");
    const nlohmann::json& esef = j["cases"][0]["runs"]["esef"];
    CHECK(esef["pairs"].get<std::vector<int64_t>>() == one.run(0, 2).pairs);
    CHECK(esef["cell"] == comparison_cell(one.run(0, 2), 8));
    CHECK(esef["clean_after"] == (one.run(0, 2).clean_after ? nlohmann::json(*one.run(0, 2).clean_after)
                                                            : nlohmann::json(nullptr)));
    CHECK(j["cases"][0]["runs"]["none"]["types_left"] == nlohmann::json{{"LL", 1}});
}

TEST_CASE("compare: the plot has a panel per case and a curve per method")
{
    const std::vector<PairCurves> panels{
        {"closed", {{"none", {40, 40, 40}}, {"esef", {40, 12, 0}}}},
        {"ll & co", {{"none", {7, 7, 7}}, {"esef", {7, 3, 3}}}},
    };
    std::ostringstream a, b;
    write_pair_curves_svg(a, panels, 3, "a <title>");
    write_pair_curves_svg(b, panels, 3, "a <title>");
    const std::string svg = a.str();
    CHECK(svg == b.str());
    CHECK(svg.rfind("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg ", 0) == 0);
    CHECK(std::count(svg.begin(), svg.end(), '<') == std::count(svg.begin(), svg.end(), '>'));
    CHECK(svg.find("<title>a &lt;title&gt;</title>") != std::string::npos);
    CHECK(svg.find(">ll &amp; co</text>") != std::string::npos);
    std::size_t curves = 0, dots = 0;
    for (auto at = svg.find("<polyline class=\"method\""); at != std::string::npos;
         at = svg.find("<polyline class=\"method\"", at + 1))
        ++curves;
    for (auto at = svg.find("<circle"); at != std::string::npos; at = svg.find("<circle", at + 1)) ++dots;
    CHECK(curves == 4);
    CHECK(dots == 1);  // only closed/esef reaches 0

    std::ostringstream sink;
    CHECK_THROWS_AS(write_pair_curves_svg(sink, {}, 3, ""), Error);
    CHECK_THROWS_AS(write_pair_curves_svg(sink, {panels[0], {"other", {{"gia", {1}}, {"esef", {1}}}}}, 3, ""), Error);
}

namespace {

/// One documented cell of a baseline: docs/benchmarks.md table 10 (the
/// cell of `finesse compare --steps 1000`) and docs/baselines.md's "What it
/// achieves here" tables (pairs after 200 steps, or -1 where the run is clean
/// before that).
struct DocumentedCell {
    const char* name;
    const char* cell_1000;
    int64_t pairs_after_200;
};

/// Runs `method` on table 10's rudimentary cases and two-crossing for 1,000
/// steps and holds every run to its documented cell.
void check_documented_column(DchMethod method, const std::vector<DocumentedCell>& cells)
{
    constexpr int32_t STEPS = 1000;
    std::vector<ComparisonCase> cases;
    const std::vector<ComparisonCase> all = comparison_cases();
    for (const DocumentedCell& cell : cells) cases.push_back(find_case(all, cell.name));
    const Comparison comparison = run_comparison(cases, {method}, STEPS);
    for (std::size_t k = 0; k < cells.size(); ++k) {
        CAPTURE(cells[k].name);
        const ComparisonRun& run = comparison.run(k, 0);
        CHECK(comparison_cell(run, STEPS) == cells[k].cell_1000);
        if (cells[k].pairs_after_200 < 0) {
            REQUIRE(run.clean_after);
            CHECK(*run.clean_after < 200);
        } else {
            REQUIRE(run.pairs.size() > 200);
            CHECK(run.pairs[200] == cells[k].pairs_after_200);
        }
    }
}

} // namespace

// Table 10's baseline columns (docs/benchmarks.md) and docs/baselines.md's
// outcomes, asserted: 1,000 steps of every rudimentary case and two-crossing
// per method (none and GIA about 70 s of CPU each, ICM and UIR about 10 s).
TEST_CASE("compare: table 10's none column is the documented one")
{
    check_documented_column(DchMethod::NONE, {
                                                 {"closed", "unresolved after 1000: 38 pairs (CLOSED 1)", 38},
                                                 {"cross", "unresolved after 1000: 29 pairs (CROSS 1)", 29},
                                                 {"eight", "unresolved after 1000: 22 pairs (EIGHT 1)", 22},
                                                 {"ll", "unresolved after 1000: 19 pairs (LL 1)", 19},
                                                 {"bibi", "unresolved after 1000: 13 pairs (BIBI 1)", 13},
                                                 {"bbii", "unresolved after 1000: 26 pairs (BBII 1)", 26},
                                                 {"bli", "unresolved after 1000: 13 pairs (BLI 1)", 13},
                                                 {"two-crossing", "unresolved after 1000: 31 pairs (BIBI 1)", 31},
                                             });
}

TEST_CASE("compare: table 10's gia column is the documented one")
{
    check_documented_column(DchMethod::GIA, {
                                                {"closed", "13", -1},
                                                {"cross", "unresolved after 1000: 29 pairs (CROSS 1)", 29},
                                                {"eight", "unresolved after 1000: 22 pairs (EIGHT 1)", 22},
                                                {"ll", "unresolved after 1000: 19 pairs (LL 1)", 19},
                                                {"bibi", "unresolved after 1000: 13 pairs (BIBI 1)", 13},
                                                {"bbii", "unresolved after 1000: 46 pairs (BIBI 1)", 46},
                                                {"bli", "unresolved after 1000: 13 pairs (BLI 1)", 13},
                                                {"two-crossing", "unresolved after 1000: 31 pairs (BIBI 1)", 31},
                                            });
}

TEST_CASE("compare: table 10's icm column is the documented one")
{
    check_documented_column(DchMethod::ICM, {
                                                {"closed", "10", -1},
                                                {"cross", "9", -1},
                                                {"eight", "5", -1},
                                                {"ll", "9", -1},
                                                {"bibi", "155", -1},
                                                {"bbii", "261", 9},
                                                {"bli", "unresolved after 1000: 10 pairs (BLI 1)", 10},
                                                {"two-crossing", "unresolved after 1000: 31 pairs (BIBI 1)", 31},
                                            });
}

TEST_CASE("compare: table 10's uir column is the documented one")
{
    check_documented_column(DchMethod::UIR, {
                                                {"closed", "2", -1},
                                                {"cross", "unresolved after 1000: 29 pairs (CROSS 1)", 29},
                                                {"eight", "unresolved after 1000: 22 pairs (EIGHT 1)", 22},
                                                {"ll", "unresolved after 1000: 19 pairs (LL 1)", 19},
                                                {"bibi", "8", -1},
                                                {"bbii", "12", -1},
                                                {"bli", "unresolved after 1000: 13 pairs (BLI 1)", 13},
                                                {"two-crossing", "64", -1},
                                            });
}

// Table 11's cells that do not depend on the machine (docs/benchmarks.md):
// ICM's on both exploded cases and GIA's and UIR's on exploded-6.3 (200
// steps, about 40 s of CPU each). The other cells are wall-time cut-offs
// (each step of `none` on these tangles takes about a second), not asserted.
TEST_CASE("compare: table 11's cells that finish within their step limit are the documented ones")
{
    constexpr int32_t STEPS = 200;
    const std::vector<ComparisonCase> all = comparison_cases();
    const Comparison icm = run_comparison({find_case(all, "exploded-6.3"), find_case(all, "two-exploded")},
                                          {DchMethod::ICM}, STEPS);
    CHECK(comparison_cell(icm.run(0, 0), STEPS) == "18");
    CHECK(comparison_cell(icm.run(1, 0), STEPS) == "21");
    const Comparison baselines = run_comparison({find_case(all, "exploded-6.3")}, {DchMethod::GIA, DchMethod::UIR}, STEPS);
    CHECK(comparison_cell(baselines.run(0, 0), STEPS) == "unresolved after 200: 904 pairs (CLOSED 29, CROSS 5, LL 6)");
    CHECK(comparison_cell(baselines.run(0, 1), STEPS) == "unresolved after 200: 897 pairs (CLOSED 33, CROSS 6, LL 3)");
}
