#include "engine/tangle_family.hpp"

#include "dch/intersection_analysis.hpp"
#include "geometry/error.hpp"
#include "geometry/topology.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <set>

using namespace finesse;

namespace {

/// The first family seeds, the range the tests draw (contiguous, none left
/// out); the scene files of the first READ_BACK_SEEDS are read back.
constexpr uint64_t FIRST_SEED = 1, LAST_SEED = 40, READ_BACK_SEEDS = 20;

/// The start of `scene` as `finesse run` would load it: its analysis.
IntersectionAnalysis start_analysis(const Scene& scene)
{
    const LoadedScene loaded = load_scene(scene);
    REQUIRE(loaded.cloths.size() == 1);
    return analyze_intersections(loaded.cloths[0], Topology::build(loaded.cloths[0]));
}

bool has_decimals_at_most(double value, int decimals)
{
    const double scale = std::pow(10.0, decimals);
    return std::round(value * scale) / scale == value;
}

} // namespace

TEST_SUITE("engine/tangle_family")
{
    TEST_CASE("every draw of seeds 1-40 stays in the family's ranges and the ranges are all drawn")
    {
        const TangleFamilyRanges ranges;
        std::set<int32_t> sheets, corners;
        std::set<bool> jittered, gravity;
        std::set<Explosion> explosions;
        int32_t fewest_cells = 1 << 30, most_cells = 0;
        for (uint64_t seed = FIRST_SEED; seed <= LAST_SEED; ++seed) {
            const TangleFamilyDraw d = draw_tangle_family(seed);
            CAPTURE(describe(d));
            CHECK(d.seed == seed);
            CHECK(d.cells >= ranges.min_cells);
            CHECK(d.cells <= ranges.max_cells);
            CHECK((d.sheets == 1 || d.sheets == 2));
            CHECK((d.held_corners == 2 || d.held_corners == 4));
            CHECK(d.ball_fraction >= ranges.min_ball);
            CHECK(d.ball_fraction <= ranges.max_ball);
            CHECK(d.dt >= ranges.min_dt);
            CHECK(d.dt <= ranges.max_dt);
            CHECK(has_decimals_at_most(d.dt, TANGLE_FAMILY_DECIMALS));
            if (d.jittered) {
                CHECK(d.jitter >= ranges.min_jitter);
                CHECK(d.jitter <= ranges.max_jitter);
            } else {
                CHECK(d.jitter == 0);
            }
            if (d.explosion == Explosion::CENTRAL) {
                CHECK(d.central_fraction >= ranges.min_central);
                CHECK(d.central_fraction <= ranges.max_central);
            } else {
                CHECK(d.central_fraction == 1.0);
            }
            // The scene carries exactly these parameters.
            const Scene& s = d.scene;
            REQUIRE(s.cloths.size() == 1);
            const auto& o = std::get<ExplodedHandkerchiefOptions>(*s.cloths[0].generate);
            CHECK(o.sheet.n == d.cells);
            CHECK(o.sheet.jitter == d.jitter);
            CHECK(o.sheets == d.sheets);
            CHECK(o.central_fraction == d.central_fraction);
            CHECK(!o.all);
            CHECK(o.r0 == d.ball_fraction * o.sheet.size);
            CHECK(s.dt == d.dt);
            CHECK(s.gravity == (d.gravity ? Vec3(0, -9.81, 0) : Vec3::Zero()));
            CHECK(s.dch.method == DchMethod::ESEF);
            CHECK(s.steps == ranges.steps);
            // The held corners: 2 or 4 of each sheet, none of them thrown.
            CHECK(s.cloths[0].pinned.size() == static_cast<std::size_t>(d.held_corners * d.sheets));
            const LoadedScene loaded = load_scene(s);
            HandkerchiefOptions flat = o.sheet;
            const Mesh sheet = generate_handkerchief(flat);
            const int32_t per_sheet = sheet.vertex_count();
            for (const int32_t p : s.cloths[0].pinned) {
                const int32_t local = p % per_sheet, i = local % (d.cells + 1), j = local / (d.cells + 1);
                CAPTURE(p);
                CHECK((i == 0 || i == d.cells));
                CHECK((j == 0 || j == d.cells));
                if (d.held_corners == 2) CHECK(j == d.cells);
                CHECK(loaded.cloths[0].x[p].x() == sheet.x[local].x());
                CHECK(loaded.cloths[0].x[p].y() == sheet.x[local].y());
            }
            sheets.insert(d.sheets), corners.insert(d.held_corners), jittered.insert(d.jittered);
            gravity.insert(d.gravity), explosions.insert(d.explosion);
            fewest_cells = std::min(fewest_cells, d.cells), most_cells = std::max(most_cells, d.cells);
        }
        CHECK(sheets.size() == 2);
        CHECK(corners.size() == 2);
        CHECK(jittered.size() == 2);
        CHECK(gravity.size() == 2);
        CHECK(explosions.size() == 2);
        CHECK(fewest_cells <= 13);
        CHECK(most_cells >= 27);
    }

    TEST_CASE("a seed gives the same scene bytes every time, and another seed other bytes")
    {
        std::set<std::string> texts;
        for (uint64_t seed = FIRST_SEED; seed <= 6; ++seed) {
            const std::string text = tangle_family_scene_json(draw_tangle_family(seed));
            CHECK(tangle_family_scene_json(draw_tangle_family(seed)) == text);
            texts.insert(text);
        }
        CHECK(texts.size() == 6);
    }

    TEST_CASE("the scene file reads back into the same tangle, which starts tangled and without a BLI")
    {
        for (uint64_t seed = FIRST_SEED; seed < FIRST_SEED + READ_BACK_SEEDS; ++seed) {
            const TangleFamilyDraw d = draw_tangle_family(seed);
            CAPTURE(describe(d));
            const Scene read = parse_scene(tangle_family_scene_json(d), "family.json", ".");
            CHECK(read.dt == d.scene.dt);
            CHECK(read.gravity == d.scene.gravity);
            CHECK(read.steps == d.scene.steps);
            CHECK(read.cloths[0].pinned == d.scene.cloths[0].pinned);
            CHECK(read.dch.method == DchMethod::ESEF);
            const Mesh mesh = load_scene(read).cloths[0];
            CHECK(mesh.x == load_scene(d.scene).cloths[0].x);
            const IntersectionAnalysis a = start_analysis(read);
            CHECK(static_cast<int64_t>(a.paths.pairs.size()) == d.intersecting_pairs);
            CHECK(d.intersecting_pairs > 0);
            for (const Intersection& i : a.paths.intersections) CHECK(i.type != IntersectionType::BLI);
        }
    }

    TEST_CASE("a start with a BLI is redrawn, the same way every time, until it has none")
    {
        // Within the family the boundary stays put and the ball (at most 0.3
        // of the side) cannot reach it: no draw of seeds 1-40 has a BLI. A
        // ball of 0.7 of the side reaches past the boundary edges, and most
        // draws then have a BLI, so the redraw runs.
        TangleFamilyRanges ranges;
        ranges.min_ball = ranges.max_ball = 0.7;
        ranges.min_cells = ranges.max_cells = 10;
        int redrawn = 0;
        for (uint64_t seed = FIRST_SEED; seed <= LAST_SEED && redrawn < 3; ++seed) {
            TangleFamilyDraw d;
            try {
                d = draw_tangle_family(seed, ranges);
            } catch (const Error& e) {
                CHECK(std::string(e.what()).find("seed " + std::to_string(seed) + " ") != std::string::npos);
                continue;
            }
            CAPTURE(describe(d));
            CHECK(d.attempts == d.bli_redraws + 1);  // every draw here is tangled
            if (d.bli_redraws == 0) continue;
            ++redrawn;
            for (const Intersection& i : start_analysis(d.scene).paths.intersections)
                CHECK(i.type != IntersectionType::BLI);
            const TangleFamilyDraw again = draw_tangle_family(seed, ranges);
            CHECK(again.attempts == d.attempts);
            CHECK(tangle_family_scene_json(again) == tangle_family_scene_json(d));
        }
        CHECK(redrawn == 3);
    }

    TEST_CASE("ranges the generators cannot build are refused")
    {
        TangleFamilyRanges bad;
        bad.max_jitter = 0.3;
        CHECK_THROWS_AS(draw_tangle_family(1, bad), Error);
        bad = {};
        bad.min_cells = 31;
        CHECK_THROWS_AS(draw_tangle_family(1, bad), Error);
        // A seed whose every draw is refused names the seed: seed 5's
        // central explosion, confined to the centre vertex, tangles nothing.
        bad = {};
        bad.min_central = bad.max_central = 0.01;
        bad.max_attempts = 2;
        REQUIRE(draw_tangle_family(5).explosion == Explosion::CENTRAL);
        CHECK_THROWS_WITH_AS(draw_tangle_family(5, bad), doctest::Contains("seed 5 "), Error);
    }
}
