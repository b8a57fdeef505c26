#include "dch/loop_bending.hpp"

#include "geometry/error.hpp"
#include "solver/material.hpp"
#include "tests/dch/analysis_checks.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <set>

using namespace finesse;
using finesse::test::analyze;
using finesse::test::Analyzed;
using finesse::test::tangle;

namespace {

std::set<int32_t> marked(const std::vector<uint8_t>& core)
{
    std::set<int32_t> out;
    for (std::size_t v = 0; v < core.size(); ++v)
        if (core[v]) out.insert(static_cast<int32_t>(v));
    return out;
}

} // namespace

TEST_CASE("loop bending: ring 1 is the loop vertices, each further ring one mesh edge more, BLIs left out")
{
    const Analyzed a = analyze(tangle(TangleKind::LL, 8));
    std::set<int32_t> loops;
    for (const Intersection& i : a.analysis.paths.intersections) {
        REQUIRE(i.type == IntersectionType::LL);
        loops.insert(i.loop_vertices.begin(), i.loop_vertices.end());
    }
    REQUIRE(!loops.empty());
    CHECK(marked(loop_bending_core(a.analysis.paths, a.topology, 1)) == loops);
    std::set<int32_t> ring2 = loops;
    for (const EdgeKey& e : a.topology.edges)
        if (loops.count(e[0]) || loops.count(e[1])) ring2.insert({e[0], e[1]});
    CHECK(marked(loop_bending_core(a.analysis.paths, a.topology, 2)) == ring2);

    // The hinges: those with a corner of one of their triangles in the core.
    const RestState rest = build_rest_state(a.mesh, a.topology, Material{});
    const std::vector<uint8_t> core = loop_bending_core(a.analysis.paths, a.topology, 1);
    const std::vector<int32_t> hinges = loop_bending_hinges(rest.hinges, core, 0);
    for (std::size_t h = 0; h < rest.hinges.size(); ++h) {
        const auto& v = rest.hinges[h].v;
        const bool touches = std::any_of(v.begin(), v.end(), [&](int32_t x) { return loops.count(x) > 0; });
        CHECK(std::binary_search(hinges.begin(), hinges.end(), static_cast<int32_t>(h)) == touches);
    }
    CHECK(!hinges.empty());

    // A BLI's loop vertex is the BLI-Resolver's: no core, no hinge.
    const Analyzed bli = analyze(tangle(TangleKind::BLI, 8));
    REQUIRE(std::any_of(bli.analysis.paths.intersections.begin(), bli.analysis.paths.intersections.end(),
                        [](const Intersection& i) { return i.type == IntersectionType::BLI && !i.loop_vertices.empty(); }));
    const bool only_bli = std::all_of(bli.analysis.paths.intersections.begin(), bli.analysis.paths.intersections.end(),
                                      [](const Intersection& i) { return i.type == IntersectionType::BLI; });
    REQUIRE(only_bli);
    CHECK(loop_bending_core(bli.analysis.paths, bli.topology, 3).empty());
    CHECK(loop_bending_hinges(rest.hinges, {}, 0).empty());
    CHECK_THROWS_AS(loop_bending_core(a.analysis.paths, a.topology, 0), Error);
}

TEST_CASE("loop bending: the schedule grows the boost while no step finds fewer pairs than all before, and resets on progress")
{
    LoopBendingSchedule schedule(10, 10, 3, 1000);
    // Progress: every new fewest count is the base factor.
    CHECK(schedule.next(50) == 10);
    CHECK(schedule.next(40) == 10);
    CHECK(schedule.stalled_steps() == 0);
    // A stall: 40 or more for 3 steps, then 6, then 9: 10x, 100x, then the cap.
    const std::vector<int64_t> stalled = {40, 45, 41, 40, 60, 40, 41, 42, 43, 44, 45, 46};
    std::vector<double> factors;
    for (const int64_t pairs : stalled) factors.push_back(schedule.next(pairs));
    CHECK(factors == std::vector<double>{10, 10, 100, 100, 100, 1000, 1000, 1000, 1000, 1000, 1000, 1000});
    CHECK(schedule.stalled_steps() == 12);
    // A new fewest count: back to the base, the stall counted afresh.
    CHECK(schedule.next(39) == 10);
    CHECK(schedule.stalled_steps() == 0);
    CHECK(schedule.next(39) == 10);

    // Growth 1: the boost stays the base; the cap holds a growth that overshoots it.
    LoopBendingSchedule flat(10, 1, 1, 1000);
    for (int k = 0; k < 10; ++k) CHECK(flat.next(5) == 10);
    LoopBendingSchedule capped(10, 7, 1, 50);
    CHECK(capped.next(5) == 10);
    CHECK(capped.next(5) == 50);
    CHECK(capped.next(5) == 50);

    CHECK_THROWS_AS(LoopBendingSchedule(0.5, 10, 3, 1000), Error);
    CHECK_THROWS_AS(LoopBendingSchedule(10, 10, 3, 5), Error);
    CHECK_THROWS_AS(LoopBendingSchedule(10, 0.9, 3, 1000), Error);
    CHECK_THROWS_AS(LoopBendingSchedule(10, 10, 0, 1000), Error);
}
