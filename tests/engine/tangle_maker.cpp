// The tangle maker of thesis 6.4: cloth-cloth collision handling off for
// the first steps of a scene (collision.self_collision_after).
#include "engine/simulation.hpp"
#include "geometry/generate.hpp"

#include <doctest/doctest.h>

using namespace finesse;

namespace {

/// Two 8 x 8 handkerchiefs 2 cm apart along z, gravity along -z: the lower
/// one held at its four corners, the upper one at its top two, so that it
/// swings down onto (or, without self-collision, through) the lower one.
Scene swinging_sheets(int32_t self_collision_after)
{
    Scene scene = default_scene();
    TwoHandkerchiefsOptions two;
    two.sheet.n = 8;
    two.gap = 0.02;
    scene.cloths[0].generate = two;
    const int32_t n = two.sheet.n, second = (n + 1) * (n + 1);
    scene.cloths[0].pinned = {0, n, handkerchief_top_left(n), handkerchief_top_right(n),
                              second + handkerchief_top_left(n), second + handkerchief_top_right(n)};
    scene.gravity = Vec3(0, 0, -9.81);
    scene.dch.method = DchMethod::ESEF;
    scene.collision.self_collision_after = self_collision_after;
    scene.output.frames = scene.output.stats = false;
    return scene;
}

int64_t skipped(const StepStats& s, const std::string& node)
{
    const auto it = s.skips.find(node);
    return it == s.skips.end() ? 0 : it->second;
}

} // namespace

TEST_CASE("tangle maker: with self-collision off for the first steps the sheets pass through each other, then DCH takes over")
{
    constexpr int K = 12;
    Simulation made(load_scene(swinging_sheets(K)));
    Simulation kept(load_scene(swinging_sheets(0)));
    int64_t most_pairs = 0;
    for (int step = 1; step <= K; ++step) {
        CAPTURE(step);
        const StepStats& s = made.step();
        CHECK(skipped(s, "self_collision") == 1);
        CHECK(skipped(s, "dch_schedule") == 1);  // ESEF waits for the tangle
        CHECK(s.dch.counters.at("pulls") == 0);
        most_pairs = std::max(most_pairs, s.dch.intersecting_pairs);
        const StepStats& k = kept.step();
        CHECK(skipped(k, "self_collision") == 0);
        CHECK(k.dch.intersecting_pairs == 0);  // collision handling keeps them apart
    }
    const StepStats& after = made.step();
    CHECK(skipped(after, "self_collision") == 0);
    CHECK(after.dch.intersecting_pairs > 0);  // the tangle it made, which ESEF now works on
    CHECK(most_pairs > 0);
    CHECK(after.dch.counters.at("pulls") + after.dch.counters.at("shrinks") + after.dch.counters.at("waits") > 0);
}
