#include "engine/simulation.hpp"
#include "engine/stats.hpp"
#include "engine/tangle_family.hpp"
#include "geometry/obj_io.hpp"
#include "tests/dch/baseline_checks.hpp"
#include "tests/support.hpp"

#include <nlohmann/json.hpp>

#include <fstream>
#include <functional>
#include <limits>
#include <memory>
#include <set>
#include <sstream>
#include <tuple>

using namespace finesse;

namespace {

Scene hanging(int n, int steps)
{
    Scene scene = default_scene();
    HandkerchiefOptions sheet;
    sheet.n = n;
    sheet.jitter = 0.2;
    scene.cloths[0].generate = sheet;
    scene.cloths[0].pinned = {handkerchief_top_left(n), handkerchief_top_right(n)};
    scene.steps = steps;
    return scene;
}

/// `s` as a stats.jsonl line without its wall times, which differ from
/// run to run.
std::string stats_line_without_times(StepStats s)
{
    for (auto& [node, ms] : s.node_ms) ms = 0;
    s.dch.analysis = {};
    s.collision.broad_phase_ms = s.collision.narrow_phase_ms = s.collision.response_ms = 0;
    s.relaxation.first_response_ms = s.relaxation.solve_ms = 0;
    s.energy_guard_ms = 0;
    return stats_json_line(s);
}

std::string run_bytes(int threads)
{
    Simulation sim(load_scene(hanging(12, 30)), SimulationOptions{threads});
    std::ostringstream out;
    for (int i = 0; i < 30; ++i) sim.step();
    write_obj(out, sim.cloth_mesh(0), sim.cloth_state(0).x);
    return out.str();
}

} // namespace

TEST_CASE("simulation: the same bytes with 1 and 2 threads")
{
    const std::string one = run_bytes(1), two = run_bytes(2);
    CHECK(one.size() > 1000);
    CHECK(one == two);
}

TEST_CASE("simulation: stats name every node, count skips and refreshes")
{
    Simulation sim(load_scene(hanging(6, 3)));
    const StepStats& first = sim.step();
    CHECK(first.step == 1);
    CHECK(first.time == doctest::Approx(0.02));
    REQUIRE(first.node_ms.size() == 6);
    CHECK(first.node_ms[0].first == "rest_refresh");
    CHECK(first.node_ms[1].first == "contact_planes");
    CHECK(first.node_ms[4].first == "collision");
    CHECK(first.node_ms[5].first == "commit");
    CHECK(first.skips.at("body_collision") == 1);  // no obstacle
    CHECK(first.skips.at("contact_planes") == 1);
    CHECK(first.contact_planes == 0);
    CHECK(first.skips.at("rest_refresh") == 1);
    CHECK(first.refreshed.triangles == 0);
    CHECK(first.max_velocity > 0);
    CHECK(first.symbolic_analyses == 1);
    CHECK(first.factorizations == 1);  // the first step has no factorization to reuse
    CHECK(first.pcg_iterations == 0);

    sim.set_uv(0, 3 * 7 + 3, sim.cloth_mesh(0).uv_current[3 * 7 + 3] + Vec2(0.001, 0));
    const StepStats& second = sim.step();
    CHECK(second.refreshed.triangles == 6);
    CHECK(second.skips.count("rest_refresh") == 0);
    CHECK(second.symbolic_analyses == 1);  // a uv edit changes values, not the pattern
    CHECK(sim.cloth_mesh(0).uv_original[3 * 7 + 3] != sim.cloth_mesh(0).uv_current[3 * 7 + 3]);

    const auto line = nlohmann::json::parse(stats_json_line(second));
    CHECK(line["step"] == 2);
    CHECK(line["refreshes"]["triangles"] == 6);
    CHECK(line["ms"].contains("solve"));
    CHECK(line["factorizations"] == second.factorizations);
    CHECK(line["pcg_iterations"] == second.pcg_iterations);
    CHECK(second.factorizations + second.pcg_iterations >= 1);  // the step was solved one way or the other
    CHECK(line["energy"]["total"].get<double>() ==
          doctest::Approx(second.energy.membrane + second.energy.bending + second.energy.gravity + second.energy.kinetic));
}

TEST_CASE("simulation: every Berkeley material hangs stably at dt = 0.02 s" * doctest::test_suite("external"))
{
    FINESSE_REQUIRE_SHARED_DATA(data);
    const std::filesystem::path materials = data / "garments" / "berkeley" / "materials";
    int files = 0;
    for (const auto& entry : std::filesystem::directory_iterator(materials)) {
        if (entry.path().extension() != ".json") continue;
        ++files;
        CAPTURE(entry.path().filename().string());
        const Scene scene = parse_scene(R"({"cloths": [{"generate": {"kind": "handkerchief", "n": 8},
                                            "material": {"preset": ")" + entry.path().filename().string() + R"("},
                                            "pinned": [72, 80]}], "steps": 150})",
                                        "berkeley.json", materials);
        Simulation sim(load_scene(scene));
        for (int i = 0; i < scene.steps; ++i) sim.step();
        for (const Vec3& p : sim.cloth_state(0).x) {
            REQUIRE(p.allFinite());
            CHECK(p.norm() < 2.0);
        }
    }
    CHECK(files == 10);  // the library's 10 materials: a folder without them fails
}

TEST_CASE("simulation: with ESEF on a scene that never tangles only the analysis runs and the bytes are the same")
{
    const auto bytes = [](DchMethod method, std::vector<StepStats>* stats) {
        Scene scene = hanging(8, 12);
        scene.dch.method = method;
        Simulation sim(load_scene(scene));
        for (int i = 0; i < 12; ++i) {
            const StepStats& s = sim.step();
            if (stats) stats->push_back(s);
        }
        std::ostringstream out;
        write_obj(out, sim.cloth_mesh(0), sim.cloth_state(0).x);
        return out.str();
    };
    std::vector<StepStats> stats;
    const std::string off = bytes(DchMethod::NONE, nullptr), on = bytes(DchMethod::ESEF, &stats);
    CHECK(off == on);
    const StepStats& last = stats.back();
    REQUIRE(last.node_ms.size() == 9);
    CHECK(last.node_ms[0].first == "intersection_analysis");
    CHECK(last.node_ms[1].first == "dch_schedule");
    CHECK(last.node_ms[7].first == "green_check");
    CHECK(last.skips.at("dch_schedule") == 1);
    // Nothing intersects: nothing can turn red, and the check is skipped.
    CHECK(last.skips.at("green_check") == 1);
    CHECK_FALSE(last.dch.green_check.ran);
    CHECK(last.dch.enabled);
    CHECK(last.dch.intersecting_pairs == 0);
    CHECK(last.dch.intersections_by_type.at("CLOSED") == 0);
    const auto line = nlohmann::json::parse(stats_json_line(last));
    CHECK(line["dch"]["intersecting_pairs"] == 0);
    CHECK(line["dch"]["intersections_by_type"].size() == 7);
    CHECK(line["ms"].contains("intersection_analysis"));
}

TEST_CASE("simulation: GIA and ICM on a scene that never tangles skip their node and the bytes are the conventional ones")
{
    const auto run = [](DchMethod method, std::vector<StepStats>* stats) {
        Scene scene = hanging(8, 12);
        scene.dch.method = method;
        Simulation sim(load_scene(scene));
        for (int i = 0; i < 12; ++i) {
            const StepStats& s = sim.step();
            if (stats) stats->push_back(s);
        }
        std::ostringstream out;
        write_obj(out, sim.cloth_mesh(0), sim.cloth_state(0).x);
        return out.str();
    };
    const std::string conventional = run(DchMethod::NONE, nullptr);
    for (const auto& [method, group, counter] : {std::tuple{DchMethod::GIA, "gia", "regions"},
                                                 std::tuple{DchMethod::ICM, "icm", "piercings"}}) {
        CAPTURE(group);
        std::vector<StepStats> stats;
        CHECK(conventional == run(method, &stats));
        for (const StepStats& s : stats) {
            REQUIRE(s.node_ms.size() == 9);
            CHECK(s.node_ms[1].first == "dch_schedule");
            CHECK(s.skips.at("dch_schedule") == 1);
            CHECK(s.skips.at("green_check") == 1);  // the baselines claim nothing of the colors
            CHECK(s.dch.counters.at(counter) == 0);
        }
        const auto line = nlohmann::json::parse(stats_json_line(stats.back()));
        CHECK(line["dch"][group][counter] == 0);
        CHECK(line["dch"][group].size() == stats.back().dch.counters.values.size());
        CHECK(!line["dch"].contains("pulls"));
    }
}

TEST_CASE("simulation: stats.jsonl keeps ESEF's counters at the top level of dch in their order")
{
    Scene scene = hanging(6, 2);
    scene.dch.method = DchMethod::ESEF;
    Simulation sim(load_scene(scene));
    const nlohmann::ordered_json line = nlohmann::ordered_json::parse(stats_json_line(sim.step()));
    std::vector<std::string> keys;
    for (const auto& [key, value] : line["dch"].items()) keys.push_back(key);
    const std::vector<std::string> expected = {
        "intersecting_pairs", "paths", "intersections_by_type", "red_vertices", "out_most_red_vertices",
        "red_star_triangles", "corridor_vertices", "boosted_hinges", "loop_bending_factor", "pulls", "shrinks", "revokes", "tit_rejections", "waits", "no_target", "seam_pulls", "dart_pulls", "convexifications", "turned_green", "steps_to_green", "seam_skips",
        "displaced_uv_vertices", "bli_paths", "gave_up", "resting", "lagging", "analysis", "analysis_ms"};
    CHECK(keys == expected);
}

TEST_CASE("simulation: ESEF starts pulling on a tangle and owns the pair policy")
{
    Scene scene = default_scene();
    TangleOptions tangle;
    tangle.kind = TangleKind::CLOSED;
    tangle.n = 8;
    scene.cloths[0].generate = tangle;
    scene.cloths[0].pinned = {0, 8, 72, 80};
    scene.gravity = Vec3::Zero();
    scene.dch.method = DchMethod::ESEF;
    Simulation sim(load_scene(scene));
    const StepStats& first = sim.step();
    CHECK(first.dch.intersecting_pairs > 0);
    CHECK(first.dch.intersections_by_type.at("CLOSED") == 1);
    CHECK(first.dch.red_vertices > 0);
    CHECK(first.dch.counters.at("pulls") > 0);
    CHECK(first.skips.count("dch_schedule") == 0);
    // The fan re-mesh (rest refresh) follows the schedule in the same step.
    CHECK(first.skips.count("rest_refresh") == 0);
    CHECK(first.refreshed.triangles > 0);
    const StepStats& second = sim.step();
    CHECK(second.dch.counters.at("pulls") > 0);
    REQUIRE(sim.last_analysis() != nullptr);
    CHECK_THROWS(sim.set_pair_policy(std::make_unique<DefaultPairPolicy>(0.001)));
}

TEST_CASE("simulation: the DCH method sees set_uv's edits and its own in the cloths' numbering")
{
    // Two cloths, a CLOSED tangle and a small sheet: the uv the method works
    // on must be the cloths' uv_current, concatenated, after set_uv on either
    // cloth and after ESEF's own edits.
    Scene scene = test::tangle_scene(TangleKind::CLOSED, DchMethod::ESEF);
    ClothSpec sheet;
    HandkerchiefOptions small;
    small.n = 4;
    sheet.generate = small;
    sheet.pinned = {0};
    scene.cloths.push_back(sheet);
    // A uv edited before the simulation starts is the method's too.
    LoadedScene loaded = load_scene(scene);
    loaded.cloths.at(1).uv_current[3] += Vec2(0.001, 0.0005);
    Simulation sim(std::move(loaded));
    const auto agrees = [&] {
        std::vector<Vec2> all;
        for (int32_t c = 0; c < sim.cloth_count(); ++c)
            all.insert(all.end(), sim.cloth_mesh(c).uv_current.begin(), sim.cloth_mesh(c).uv_current.end());
        const std::span<const Vec2> seen = sim.untangling_uv();
        return std::vector<Vec2>(seen.begin(), seen.end()) == all;
    };
    CHECK(agrees());
    CHECK(sim.untangling_uv()[sim.cloth_mesh(0).uv_vertex_count() + 3] == sim.cloth_mesh(1).uv_current[3]);
    sim.set_uv(1, 6, sim.cloth_mesh(1).uv_current[6] + Vec2(0.002, 0.001));
    sim.set_uv(0, 10, sim.cloth_mesh(0).uv_current[10] + Vec2(-0.001, 0));
    CHECK(agrees());
    bool edited = false;
    for (int step = 1; step <= 4; ++step) {
        const StepStats& s = sim.step();
        edited |= s.dch.counters.at("pulls") + s.dch.counters.at("shrinks") > 0;
        CHECK(agrees());
    }
    CHECK(edited);
    CHECK(sim.cloth_mesh(1).uv_current[6] != sim.cloth_mesh(1).uv_original[6]);

    Simulation plain(load_scene(test::tangle_scene(TangleKind::CLOSED, DchMethod::NONE)));
    CHECK(plain.untangling_uv().empty());
}

TEST_CASE("simulation: ESEF untangles the six rudimentary cases with a red count that never grows and uv back home")
{
    // Thesis 6.2 setting: zero gravity, two corners of the sheet held (of
    // the lower sheet, for the two-sheet cases: the other one floats). The
    // conventional simulator keeps each of these tangled.
    for (const TangleKind kind : {TangleKind::CLOSED, TangleKind::LL, TangleKind::EIGHT, TangleKind::CROSS,
                                  TangleKind::BIBI, TangleKind::BBII}) {
        CAPTURE(to_string(kind));
        const auto scene_with = [&](DchMethod method) { return test::tangle_scene(kind, method); };
        Simulation sim(load_scene(scene_with(DchMethod::ESEF)));
        int64_t red = std::numeric_limits<int64_t>::max();
        int clean_at = -1;
        // BIBI gives only red* triangles, each shrunk until the crossing moves
        // on to its neighbour; BBII pulls a whole strip end back out: slower
        // (measured: BIBI clean after 60 steps, BBII after 104, since
        // collision impulses end a pair's step at its separation instead of
        // overshooting it up to tenfold).
        const int limit = kind == TangleKind::BIBI || kind == TangleKind::BBII ? 150 : 40;
        for (int step = 1; step <= limit && clean_at < 0; ++step) {
            const StepStats& s = sim.step();
            CAPTURE(step);
            CHECK(s.dch.red_vertices <= red); // thesis 4.4: no green vertex turns red
            if (s.dch.green_check.ran) CHECK(s.dch.green_check.turned_red == 0);
            red = s.dch.red_vertices;
            if (s.dch.intersecting_pairs == 0) clean_at = step;
        }
        MESSAGE(std::string(to_string(kind)) << ": clean after " << clean_at << " steps");
        REQUIRE(clean_at > 0);
        // Nothing tangles any more: the revokes take every uv vertex home
        // (from the 0.02 scale floor in 18 steps).
        for (int k = 0; k < 30; ++k) sim.step();
        CHECK(sim.last_analysis()->paths.pairs.empty());
        const Mesh& mesh = sim.cloth_mesh(0);
        CHECK(mesh.uv_current == mesh.uv_original);

        // Without DCH the same scene is as tangled after 20 steps.
        Simulation plain(load_scene(scene_with(DchMethod::NONE)));
        for (int k = 0; k < 20; ++k) plain.step();
        Mesh moved = plain.cloth_mesh(0);
        moved.x = plain.cloth_state(0).x;
        const Topology topology = Topology::build(moved);
        CHECK(!analyze_intersections(moved, topology).paths.pairs.empty());
    }
}

namespace {

/// Vertices red in `after` that are green in `before`.
std::vector<int32_t> turned_red(const IntersectionAnalysis& before, const IntersectionAnalysis& after)
{
    std::vector<int32_t> out;
    for (std::size_t v = 0; v < before.coloring.red_vertices.size(); ++v)
        if (after.coloring.red_vertices[v] && !before.coloring.red_vertices[v]) out.push_back(static_cast<int32_t>(v));
    return out;
}

} // namespace

namespace {

/// Exploded seeds FIRST_SEED..LAST_SEED (thesis 6.3's recipe) with the DCH
/// settings `configure` makes, each for up to 200 steps, checking along
/// every run thesis 4.4's first part (no green vertex turns red, so the red
/// count never grows; each triangle pair that starts to intersect was a
/// pair of red triangles when the step began) and that each stall is an LL
/// with collision handling running clean (no administrative quit in its
/// last 50 steps); a clean run's uv must come home. Returns the seeds that
/// stalled.
constexpr uint64_t FIRST_SEED = 1, LAST_SEED = 50;
template <class Configure>
std::vector<uint64_t> untangle_exploded_seeds(const Configure& configure)
{
    std::vector<uint64_t> stalled;
    for (uint64_t seed = FIRST_SEED; seed <= LAST_SEED; ++seed) {
        CAPTURE(seed);
        Scene scene = untangling_demo_scene(seed);
        configure(scene.dch);
        Simulation sim(load_scene(scene));
        int clean_at = -1, last_quit = 0;
        int64_t first_pairs = -1, red_growths = 0, previous_red = -1;
        IntersectionAnalysis before;
        for (int step = 1; step <= 200 && clean_at < 0; ++step) {
            const StepStats& s = sim.step();
            if (s.collision.administrative_quit) last_quit = step;
            const IntersectionAnalysis& now = *sim.last_analysis();
            if (step > 1) {
                CAPTURE(step);
                std::set<IndexPair> old(before.paths.pairs.begin(), before.paths.pairs.end());
                for (const IndexPair& p : now.paths.pairs)
                    if (!old.count(p))
                        CHECK((before.coloring.red_triangles[p.first] && before.coloring.red_triangles[p.second]));
                CHECK(turned_red(before, now).empty());
            }
            if (s.dch.green_check.ran) CHECK(s.dch.green_check.turned_red == 0);
            if (first_pairs < 0) first_pairs = s.dch.intersecting_pairs;
            red_growths += previous_red >= 0 && s.dch.red_vertices > previous_red;
            previous_red = s.dch.red_vertices;
            if (s.dch.intersecting_pairs == 0) clean_at = step;
            before = now;
        }
        MESSAGE("seed " << seed << ": " << first_pairs << " intersecting pairs, clean after " << clean_at << " steps");
        CHECK(red_growths == 0);
        CHECK(first_pairs > 100);
        if (clean_at < 0) {
            stalled.push_back(seed);
            const IntersectionAnalysis& left = *sim.last_analysis();
            CHECK(!left.paths.intersections.empty());
            for (const Intersection& i : left.paths.intersections) CHECK(i.type == IntersectionType::LL);
            CHECK(last_quit <= 150);
            continue;
        }
        for (int k = 0; k < 30; ++k) sim.step();
        CHECK(sim.last_analysis()->paths.pairs.empty());
        CHECK(sim.cloth_mesh(0).uv_current == sim.cloth_mesh(0).uv_original);
    }
    std::ostringstream list;
    for (const uint64_t seed : stalled) list << " " << seed;
    MESSAGE("stalled on an LL:" << (stalled.empty() ? " none" : list.str()));
    return stalled;
}

} // namespace

TEST_CASE("simulation: ESEF untangles every exploded handkerchief 1-50 (thesis 6.3) within 200 steps and brings the uv home")
{
    // The thesis's recipe: a 14 x 14 handkerchief (392 triangles; the
    // thesis's has 388) whose central area is thrown into a ball of radius
    // 0.125 m; zero gravity, the four corners held. The thesis resolves its
    // case in 75 steps. Here every seed from 1 to 50, none left out. Along
    // every run (thesis 4.4's first part):
    //  - no green vertex turns red, so the red count never grows;
    //  - each triangle pair that starts to intersect was a pair of red
    //    triangles when the step began: m-CCH lets nothing else cross.
    // Every run is clean within 200 steps and its uv comes home. Seeds 15,
    // 40 and 44 stalled on an LL before LL corridors (dch/coloring.hpp).
    const std::vector<uint64_t> stalled = untangle_exploded_seeds([](DchSettings&) {});
    CHECK(stalled.empty());
}

namespace {

/// Runs `scene` (frames and stats off) for at most `steps` steps or until
/// it is clean, checking thesis 4.4's first part on every tangled step (no
/// green vertex turns red, the red count never grows); `each` sees every
/// tangled step's stats. Returns the simulation where it stopped.
std::unique_ptr<Simulation> untangle_checked(Scene scene, int steps, const std::function<void(const StepStats&)>& each)
{
    scene.output.frames = scene.output.stats = false;
    auto sim = std::make_unique<Simulation>(load_scene(scene));
    int64_t previous_red = -1;
    for (int step = 1; step <= steps; ++step) {
        CAPTURE(step);
        const StepStats& s = sim->step();
        if (s.dch.intersecting_pairs == 0) break;
        CHECK(s.dch.green_check.ran);
        CHECK(s.dch.green_check.turned_red == 0);
        if (previous_red >= 0) CHECK(s.dch.red_vertices <= previous_red);
        previous_red = s.dch.red_vertices;
        each(s);
    }
    return sim;
}

/// Tangle family member `seed`, its scene changed by `change`, run by untangle_checked.
std::unique_ptr<Simulation> untangle_member(uint64_t seed, const std::function<void(Scene&)>& change, int steps,
                                            const std::function<void(const StepStats&)>& each)
{
    Scene scene = draw_tangle_family(seed).scene;
    change(scene);
    return untangle_checked(scene, steps, each);
}

} // namespace

TEST_CASE("simulation: an LL whose loop vertices lie apart over green cloth closes along its corridor (tangle family member 24)")
{
    // Member 24 (two 12-cell sheets, the whole of each thrown): without LL
    // corridors it ends on an LL between loop vertices that are not
    // neighbours, with green cloth between them, which no crossing m-CCH
    // allows can close (dch/coloring.hpp). With them it is clean, and thesis
    // 4.4's first part holds along the run.
    const auto run = [](bool corridors) {
        int64_t corridor_steps = 0;
        auto sim = untangle_member(
            24, [&](Scene& scene) { scene.dch.ll_corridors = corridors; }, 300,
            [&](const StepStats& s) { corridor_steps += s.dch.corridor_vertices > 0; });
        CHECK((corridors ? corridor_steps > 0 : corridor_steps == 0));
        return sim;
    };
    const auto with = run(true);
    CHECK(with->last_analysis()->paths.pairs.empty());

    const auto without = run(false);
    const IntersectionAnalysis& left = *without->last_analysis();
    REQUIRE(!left.paths.pairs.empty());
    // Mesh edges in the analysis's numbering (the cloths one after another).
    std::set<EdgeKey> edges;
    for (int32_t c = 0, offset = 0; c < without->cloth_count(); ++c) {
        const Mesh& mesh = without->cloth_mesh(c);
        for (const auto& t : mesh.triangles)
            for (int k = 0; k < 3; ++k) edges.insert(edge_key(offset + t[k], offset + t[(k + 1) % 3]));
        offset += mesh.vertex_count();
    }
    bool apart = false;
    for (const Intersection& i : left.paths.intersections) {
        CHECK(i.type == IntersectionType::LL);
        REQUIRE(i.loop_vertices.size() == 2);
        apart |= !edges.count(edge_key(i.loop_vertices[0], i.loop_vertices[1]));
    }
    CHECK(apart);
}

TEST_CASE("simulation: the loop bending opens the hinge that holds an LL between neighbouring loop vertices shut (tangle family member 124)")
{
    // Member 124 (one 24-cell sheet, the whole of it thrown, 2 corners held)
    // ends, without the boost, on an LL whose loop vertices are the two ends
    // of one edge: its two triangles folded shut, the next triangles out
    // through each other, both vertex-triangle ways out in a green vertex's
    // fan (docs/benchmarks.md, "The LLs whose loop vertices are
    // neighbours"). With the default boost of the hinges around the loop
    // vertices it is clean, and thesis 4.4's first part holds along the run.
    REQUIRE(DchSettings{}.loop_bending > 1);
    const auto run = [](double boost) {
        int64_t boosted_steps = 0;
        auto sim = untangle_member(
            124, [&](Scene& scene) { scene.dch.loop_bending = boost; }, 300,
            [&](const StepStats& s) { boosted_steps += s.dch.boosted_hinges > 0; });
        CHECK((boost > 1 ? boosted_steps > 0 : boosted_steps == 0));
        // Once clean, no hinge is boosted.
        if (sim->last_analysis()->paths.pairs.empty()) CHECK(sim->step().dch.boosted_hinges == 0);
        return sim;
    };
    CHECK(run(DchSettings{}.loop_bending)->last_analysis()->paths.pairs.empty());

    const auto without = run(1);
    const IntersectionAnalysis& left = *without->last_analysis();
    REQUIRE(left.paths.intersections.size() == 1);
    const Intersection& ll = left.paths.intersections.front();
    CHECK(ll.type == IntersectionType::LL);
    REQUIRE(ll.loop_vertices.size() == 2);
    const Mesh& mesh = without->cloth_mesh(0);
    bool neighbours = false;
    for (const auto& t : mesh.triangles)
        for (int k = 0; k < 3; ++k)
            neighbours |= edge_key(t[k], t[(k + 1) % 3]) == edge_key(ll.loop_vertices[0], ll.loop_vertices[1]);
    CHECK(neighbours);
}

TEST_CASE("simulation: the loop bending grows while the tangle stalls, and frees what the flat boost leaves (tangle family member 154)")
{
    // Member 154 (one 13-cell jittered sheet, the whole of it thrown, 2
    // corners held, gravity) ends on an LL with the boost held at
    // loop_bending; growing it while no step finds fewer pairs than all
    // before frees it (docs/benchmarks.md, "The loop bending grows while a
    // tangle stalls"). Thesis 4.4's first part holds along both runs.
    REQUIRE(DchSettings{}.loop_bending_growth > 1);
    const auto run = [](double growth) {
        double largest = 1;
        auto sim = untangle_member(
            154, [&](Scene& scene) { scene.dch.loop_bending_growth = growth; }, 300, [&](const StepStats& s) {
                largest = std::max(largest, s.dch.loop_bending_factor);
                if (s.dch.boosted_hinges == 0) CHECK(s.dch.loop_bending_factor == 1);
            });
        CHECK(largest <= DchSettings{}.loop_bending_max);
        CHECK((growth > 1 ? largest > DchSettings{}.loop_bending : largest <= DchSettings{}.loop_bending));
        return sim;
    };
    CHECK(run(DchSettings{}.loop_bending_growth)->last_analysis()->paths.pairs.empty());
    const auto flat = run(1);
    const IntersectionAnalysis& left = *flat->last_analysis();
    REQUIRE_FALSE(left.paths.pairs.empty());
    for (const Intersection& i : left.paths.intersections) CHECK(i.type == IntersectionType::LL);
}

TEST_CASE("simulation: the energy guard keeps an untangling step from creating energy, where the response ran away")
{
    // Tangle family member 8 (13 cells, central explosion, gravity): the
    // proximity impulses leave more membrane energy than each step began
    // with, and it compounds (docs/benchmarks.md, "The run-away"): 10^4 J
    // by step 16, and the system matrix is not positive definite later.
    Scene scene = draw_tangle_family(8).scene;
    scene.output.frames = false;
    scene.collision.energy_guard = scene.collision.relax_response = false;
    // The run-away as measured, before the loop bending (which changes this
    // trajectory: 1.8e3 J by step 16 with it, and no guard).
    scene.dch.loop_bending = 1;
    Simulation unguarded(load_scene(scene));
    double unguarded_peak = 0;
    for (int step = 1; step <= 16; ++step) unguarded_peak = std::max(unguarded_peak, unguarded.step().energy.membrane);
    CHECK(unguarded_peak > 5e3);

    scene.collision.energy_guard = true;
    Simulation guarded(load_scene(scene));
    double guarded_peak = 0;
    int shortened = 0;
    for (int step = 1; step <= 40; ++step) {
        CAPTURE(step);
        const StepStats& s = guarded.step();
        guarded_peak = std::max(guarded_peak, s.energy.membrane);
        REQUIRE(s.dch.intersecting_pairs > 0);
        // Every tangled step is guarded, ends at most at its start's energy,
        // and the state committed is the one the guard measured.
        CHECK(s.energy_guard.ran);
        CHECK(s.energy_guard.end_energy <= s.energy_guard.start_energy);
        CHECK(s.energy.total() == doctest::Approx(s.energy_guard.end_energy).epsilon(1e-12));
        shortened += s.energy_guard.scale < 1;
    }
    CHECK(shortened > 0);
    CHECK(guarded_peak < 1e3);
}

TEST_CASE("simulation: the relaxation after the response keeps thesis 4.4's conditions and the same bytes with 1 and 2 threads")
{
    // Tangle family member 8 again, with both stages of a tangled step.
    const auto run = [](int threads) {
        Scene scene = draw_tangle_family(8).scene;
        scene.output.frames = false;
        scene.collision.energy_guard = true;
        scene.collision.relax_response = true;
        Simulation sim(load_scene(scene), SimulationOptions{threads});
        IntersectionAnalysis before;
        std::string lines;
        int relaxed = 0;
        for (int step = 1; step <= 40; ++step) {
            CAPTURE(step);
            StepStats s = sim.step();
            const IntersectionAnalysis& now = *sim.last_analysis();
            if (step > 1) {
                // Only red triangles start to intersect, and no green vertex turns red.
                std::set<IndexPair> old(before.paths.pairs.begin(), before.paths.pairs.end());
                for (const IndexPair& p : now.paths.pairs)
                    if (!old.count(p))
                        CHECK((before.coloring.red_triangles[p.first] && before.coloring.red_triangles[p.second]));
                CHECK(turned_red(before, now).empty());
            }
            before = now;
            if (s.dch.intersecting_pairs > 0) {
                CHECK(s.relaxation.ran);
                CHECK(s.relaxation.potential_drop >= 0);
                CHECK(s.energy_guard.end_energy <= s.energy_guard.start_energy);
                relaxed += s.relaxation.held_vertices > 0 && s.relaxation.potential_drop > 0;
            }
            lines += stats_line_without_times(s) + "\n";
        }
        CHECK(relaxed > 20);
        std::ostringstream out;
        write_obj(out, sim.cloth_mesh(0), sim.cloth_state(0).x);
        return lines + out.str();
    };
    CHECK(run(1) == run(2));
}

TEST_CASE("simulation: the energy guard stands aside on clean steps and when an obstacle moves, and says so")
{
    // A moving obstacle, far from the cloth: the guard's argument needs the
    // vertices the response may not move to stay put, so it skips.
    const std::filesystem::path dir = test::temp_dir("energy_guard_moving");
    const std::filesystem::path obj = dir / "far.obj";
    {
        Mesh far;
        far.x = {Vec3(5, 5, 5), Vec3(6, 5, 5), Vec3(5, 6, 5)};
        far.triangles = {Tri{0, 1, 2}};
        std::ofstream out(obj);
        write_obj(out, far);
    }
    Scene scene = test::tangle_scene(TangleKind::CLOSED, DchMethod::ESEF);
    ObstacleSpec moving;
    moving.mesh = obj;
    moving.keyframes = {Keyframe{0.0, Vec3::Zero(), Vec3::Zero()}, Keyframe{10.0, Vec3(1, 0, 0), Vec3::Zero()}};
    scene.obstacles.push_back(moving);
    scene.collision.energy_guard = true;
    Simulation sim(load_scene(scene));
    const StepStats& s = sim.step();
    REQUIRE(s.dch.intersecting_pairs > 0);
    CHECK(!s.energy_guard.ran);
    CHECK(s.skips.at("energy_guard") == 1);

    // A clean cloth: nothing for the guard to do.
    Scene plain = test::tangle_scene(TangleKind::CLOSED, DchMethod::NONE);
    plain.collision.energy_guard = true;
    Simulation clean(load_scene(plain));
    const StepStats& c = clean.step();
    CHECK(!c.energy_guard.ran);
    CHECK(c.skips.at("energy_guard") == 1);
}

TEST_CASE("simulation: with the predicted fan rule and the vertices guard, ESEF untangles every exploded seed 1-50 within 200 steps")
{
    // The LL stall (docs/benchmarks.md, "The LL stall"): the strict fan rule
    // defends the finesse pairs that would undo it. The predicted rule lets
    // them cross unless the solve's end positions say the crossing makes a
    // green vertex a loop vertex; the guard redoes the steps where the
    // prediction was wrong. No seed of the range may stall, and the checks
    // of thesis 4.4's first part hold along every run.
    const std::vector<uint64_t> stalled = untangle_exploded_seeds([](DchSettings& dch) {
        dch.fan_rule = FanRule::PREDICTED;
        dch.green_guard = GreenGuard::VERTICES;
    });
    CHECK(stalled.empty());
}


namespace {

/// `finesse compare`'s exploded-6.8: every vertex thrown but the two top
/// corners, which are held; zero gravity; ESEF.
Scene exploded_everywhere_scene()
{
    ExplodedHandkerchiefOptions all;
    all.all = true;
    const int32_t n = all.sheet.n;
    Scene scene = default_scene();
    scene.cloths[0].generate = all;
    scene.cloths[0].pinned = {handkerchief_top_left(n), handkerchief_top_right(n)};
    scene.gravity = Vec3::Zero();
    scene.output.frames = scene.output.stats = false;
    scene.dch.method = DchMethod::ESEF;
    return scene;
}

} // namespace

TEST_CASE("simulation: ESEF on a sheet tangled nearly everywhere (thesis 6.8) stays bounded: the world keeps up with the uv")
{
    // 223 of exploded-6.8's 225 vertices are red at the start, and collision
    // handling holds many subjects back. Without dch.max_lag the pulls kept
    // shortening behind them, the membrane energy grew from 3 J at step 10
    // to 1,900 J by step 23, the speeds to 10^12 m/s and the factorization
    // failed at step 33 (docs/benchmarks.md table 14).
    Simulation sim(load_scene(exploded_everywhere_scene()));
    int64_t first_pairs = -1, last_pairs = -1, lagging = 0;
    double first_membrane = 0;
    for (int step = 1; step <= 40; ++step) {
        CAPTURE(step);
        const StepStats& s = sim.step();
        if (step == 1) {
            first_pairs = s.dch.intersecting_pairs;
            first_membrane = s.energy.membrane;
        }
        lagging += s.dch.counters.at("lagging");
        last_pairs = s.dch.intersecting_pairs;
        CHECK(s.energy.membrane <= first_membrane);
        CHECK(s.max_velocity < 20.0);
    }
    MESSAGE("exploded-6.8: " << first_pairs << " pairs at step 1, " << last_pairs << " at step 40, " << lagging
                             << " lagging holds");
    CHECK(first_pairs > 10000);
    CHECK(last_pairs < first_pairs / 10);
    CHECK(lagging > 0);
}

TEST_CASE("simulation: ESEF's green check counts the vertices a step turns red and hands its analysis to the next step")
{
    // Exploded seed 1's first steps. The count is checked against the
    // analyses; it is 0 throughout, as the coloring keeps green vertices
    // green (dch/coloring.hpp), where the coloring of earlier versions
    // turned 13 green vertices red in this run.
    Simulation sim(load_scene(untangling_demo_scene(1)));
    IntersectionAnalysis before, fresh;
    int64_t previous_turned = -1, turning_steps = 0;
    for (int step = 1; step <= 8; ++step) {
        CAPTURE(step);
        const StepStats s = sim.step();
        const IntersectionAnalysis& now = *sim.last_analysis();
        if (step > 1) {
            // The analysis taken over from the last step's check is the one
            // a fresh analysis of the positions it left gives.
            CHECK(s.skips.count("intersection_analysis") == 1);
            CHECK(fresh.paths.pairs == now.paths.pairs);
            CHECK(fresh.coloring.red_vertices == now.coloring.red_vertices);
            CHECK(fresh.coloring.red_star_triangles == now.coloring.red_star_triangles);
            // The last step's check counted what the two analyses show.
            CHECK(static_cast<int64_t>(turned_red(before, now).size()) == previous_turned);
            turning_steps += previous_turned > 0;
        } else {
            CHECK(s.skips.count("intersection_analysis") == 0);
        }
        REQUIRE(s.dch.green_check.ran);
        CHECK(s.dch.green_check.redos == 0);  // the guard is off by default
        previous_turned = s.dch.green_check.turned_red;
        Mesh moved = sim.cloth_mesh(0);
        moved.x = sim.cloth_state(0).x;
        fresh = analyze_intersections(moved, Topology::build(moved));
        const nlohmann::ordered_json line = nlohmann::ordered_json::parse(stats_json_line(s));
        CHECK(line["dch"]["green_check"]["turned_red"] == s.dch.green_check.turned_red);
        // After ESEF's counters, before the analysis stage times.
        std::vector<std::string> keys;
        for (const auto& [key, value] : line["dch"].items()) keys.push_back(key);
        REQUIRE(keys.size() >= 4);
        CHECK(keys[keys.size() - 4] == "lagging");
        CHECK(keys[keys.size() - 3] == "green_check");
        CHECK(keys[keys.size() - 2] == "analysis");
        CHECK(line["dch"]["analysis"] == (step > 1 ? "green_check" : "ran"));
        CHECK(keys.back() == "analysis_ms");
        before = now;
    }
    CHECK(turning_steps == 0);
}

TEST_CASE("simulation: once untangled, a clean start skips the analysis, with the bytes of analyzing every step")
{
    // Exploded seed 1 is clean after 12 steps. From then on each step starts
    // intersection-free (the last analysis found nothing and collision
    // handling defended every pair), so its analysis is skipped, except at
    // least once every analysis_every steps; the method sees the same (empty)
    // analysis either way, so the run is the same to the byte.
    const auto run = [](int32_t every, std::vector<StepStats>& stats, std::vector<std::vector<Vec3>>& starts) {
        Scene scene = untangling_demo_scene(1);
        scene.dch.analysis_every = every;
        Simulation sim(load_scene(scene));
        for (int i = 0; i < 40; ++i) {
            starts.push_back(sim.cloth_state(0).x);
            stats.push_back(sim.step());
        }
        std::ostringstream out;
        write_obj(out, sim.cloth_mesh(0), sim.cloth_state(0).x);
        return out.str();
    };
    std::vector<StepStats> every_step, skipping;
    std::vector<std::vector<Vec3>> starts_every, starts;
    const std::string reference = run(1, every_step, starts_every);
    const std::string skipped = run(4, skipping, starts);
    CHECK(skipped == reference);
    for (const StepStats& s : every_step) CHECK(s.dch.analysis_source != AnalysisSource::CLEAN_START);
    int clean_starts = 0, in_a_row = 0;
    const Mesh mesh = load_scene(untangling_demo_scene(1)).cloths[0];
    const Topology topology = Topology::build(mesh);
    for (std::size_t i = 0; i < skipping.size(); ++i) {
        CAPTURE(i);
        const StepStats& s = skipping[i];
        if (s.dch.analysis_source != AnalysisSource::CLEAN_START) {
            in_a_row = 0;
            continue;
        }
        ++clean_starts;
        ++in_a_row;
        CHECK(in_a_row <= 3);  // the periodic analysis: at least one in every 4 steps
        CHECK(s.skips.at("intersection_analysis") == 1);
        CHECK(s.dch.analysis.broad_phase_ms == 0);
        CHECK(s.dch.intersecting_pairs == 0);
        // The premise is real: the skipped start is intersection-free.
        Mesh start = mesh;
        start.x = starts[i];
        CHECK(analyze_intersections(start, topology).paths.pairs.empty());
        CHECK(nlohmann::json::parse(stats_json_line(s))["dch"]["analysis"] == "clean_start");
    }
    CHECK(clean_starts >= 15);
}

TEST_CASE("simulation: an edit from the host between steps makes the next step analyze")
{
    Scene scene = untangling_demo_scene(1);
    scene.dch.analysis_every = 1000;
    Simulation sim(load_scene(scene));
    int step = 0;
    for (; step < 40 && sim.step().dch.analysis_source != AnalysisSource::CLEAN_START; ++step) {
    }
    REQUIRE(step < 40);
    CHECK(sim.step().dch.analysis_source == AnalysisSource::CLEAN_START);
    // The same uv again: still an edit the step's collision handling never saw.
    sim.set_uv(0, 0, sim.cloth_mesh(0).uv_current[0]);
    CHECK(sim.step().dch.analysis_source == AnalysisSource::RAN);
    CHECK(sim.step().dch.analysis_source == AnalysisSource::CLEAN_START);
}

TEST_CASE("simulation: a scene that never tangles analyzes once, and always with a conventional policy's baseline")
{
    // ESEF: the first analysis finds nothing, every later start is proven
    // clean. GIA claims nothing of its policy, so it analyzes every step.
    for (const DchMethod method : {DchMethod::ESEF, DchMethod::GIA}) {
        CAPTURE(to_string(method));
        Scene scene = hanging(8, 12);
        scene.dch.method = method;
        Simulation sim(load_scene(scene));
        int ran = 0;
        for (int i = 0; i < 12; ++i) ran += sim.step().dch.analysis_source == AnalysisSource::RAN;
        CHECK(ran == (method == DchMethod::ESEF ? 1 : 12));
    }
}

TEST_CASE("simulation: with either green guard exploded seed 1 runs as without: nothing turns red, nothing is redone")
{
    // The guard redoes a step whose outcome turned a green vertex red (or
    // grew the red count); with this coloring no exploded run has one, so
    // the guard must leave the run alone (its widening is tested on
    // MCchPolicy::guard, its redo on exploded-6.8 below). The first 12
    // steps, the bytes of stats and frame.
    const auto run = [](GreenGuard guard) {
        Scene scene = untangling_demo_scene(1);
        scene.dch.green_guard = guard;
        Simulation sim(load_scene(scene));
        std::string lines;
        for (int step = 1; step <= 12; ++step) {
            StepStats s = sim.step();
            CHECK(s.dch.green_check.redos == 0);
            CHECK(s.dch.green_check.turned_red == 0);
            lines += stats_line_without_times(s) + "\n";
        }
        std::ostringstream out;
        write_obj(out, sim.cloth_mesh(0), sim.cloth_state(0).x);
        return lines + out.str();
    };
    const std::string off = run(GreenGuard::OFF);
    CHECK(run(GreenGuard::COUNT) == off);
    CHECK(run(GreenGuard::VERTICES) == off);
}

TEST_CASE("simulation: where green vertices can turn red (thesis 6.8), the vertices guard redoes the step and none does")
{
    // exploded-6.8 is red almost everywhere, outside the conditions of
    // dch/coloring.hpp's argument: its first step turns green vertices red
    // (2). The vertices guard redoes that step's collision handling with
    // more red-red pairs defended until none turns red.
    const auto first_steps = [](GreenGuard guard, int steps) {
        Scene scene = exploded_everywhere_scene();
        scene.dch.green_guard = guard;
        Simulation sim(load_scene(scene));
        std::vector<GreenCheckReport> out;
        for (int step = 1; step <= steps; ++step) out.push_back(sim.step().dch.green_check);
        return out;
    };
    const std::vector<GreenCheckReport> off = first_steps(GreenGuard::OFF, 1);
    REQUIRE(off[0].ran);
    CHECK(off[0].turned_red > 0);
    CHECK(off[0].redos == 0);
    for (const GreenCheckReport& g : first_steps(GreenGuard::VERTICES, 3)) {
        REQUIRE(g.ran);
        CHECK(g.redos > 0);
        CHECK(g.guarded_vertices > 0);
        CHECK(g.turned_red == 0);
    }
}

TEST_CASE("simulation: ESEF with the count green guard gives the same bytes with 1 and 2 threads")
{
    // Exploded seed 1, 20 steps (nothing is redone: see above).
    const auto run = [](int threads) {
        Scene scene = untangling_demo_scene(1);
        scene.dch.green_guard = GreenGuard::COUNT;
        Simulation sim(load_scene(scene), SimulationOptions{threads});
        int64_t redone = 0;
        std::string lines;
        for (int step = 1; step <= 20; ++step) {
            StepStats s = sim.step();
            redone += s.dch.green_check.redos > 0;
            lines += stats_line_without_times(s) + "\n";
        }
        CHECK(redone == 0);
        std::ostringstream out;
        write_obj(out, sim.cloth_mesh(0), sim.cloth_state(0).x);
        return lines + out.str();
    };
    CHECK(run(1) == run(2));
}

