// The tangle maker of thesis 6.4: cloth-cloth collision handling off for
// the first steps of a scene (collision.self_collision_after).
#include "engine/simulation.hpp"
#include "geometry/error.hpp"
#include "geometry/generate.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <string>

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

TEST_CASE("drags: the dragged vertices follow their keyframed path exactly, with its velocity, and pull the cloth along")
{
    // The default handkerchief, its two top corners dragged 0.2 m along +x
    // over 0.5 s (the path is held after its last keyframe).
    Scene scene = default_scene();
    scene.output.frames = scene.output.stats = false;
    const int32_t n = 14;
    const std::vector<int32_t> corners = {handkerchief_top_left(n), handkerchief_top_right(n)};
    scene.cloths[0].pinned.clear();
    PinDrag drag;
    drag.vertices = corners;
    drag.keyframes = {Keyframe{0.0, Vec3::Zero(), Vec3::Zero()}, Keyframe{0.5, Vec3(0.2, 0, 0), Vec3::Zero()}};
    scene.cloths[0].drags = {drag};
    const LoadedScene loaded = load_scene(scene);
    const std::vector<Vec3> start = loaded.cloths[0].x;
    Simulation sim(loaded);
    double mean_x = 0;
    for (const Vec3& p : start) mean_x += p.x() / static_cast<double>(start.size());
    for (int step = 1; step <= 30; ++step) {
        CAPTURE(step);
        sim.step();
        const double t = step * scene.dt, moved = 0.2 * std::min(1.0, t / 0.5);
        for (const int32_t v : corners) {
            CHECK((sim.cloth_state(0).x[v] - (start[v] + Vec3(moved, 0, 0))).norm() < 1e-15);
            const double speed = t <= 0.5 + 1e-12 ? 0.4 : 0.0;  // 0.2 m over 0.5 s, then held
            CHECK((sim.cloth_state(0).v[v] - Vec3(speed, 0, 0)).norm() < 1e-9);
        }
    }
    double now_x = 0;
    for (const Vec3& p : sim.cloth_state(0).x) now_x += p.x() / static_cast<double>(start.size());
    CHECK(now_x - mean_x > 0.1);  // the cloth came along

    // The same bytes with 1 and 2 threads.
    const auto run = [&](int threads) {
        Simulation s(load_scene(scene), SimulationOptions{threads});
        for (int step = 0; step < 15; ++step) s.step();
        return s.cloth_state(0).x;
    };
    CHECK(run(1) == run(2));
}

TEST_CASE("drags: a drag needs vertices in range and keyframes in order")
{
    const auto error_of = [](const std::string& text) {
        try {
            load_scene(parse_scene(text, "scene.json", "."));
        } catch (const Error& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    const std::string cloth = R"("cloths": [{"generate": {"kind": "handkerchief", "n": 4}, "drags": )";
    CHECK(error_of("{" + cloth + R"([{"vertices": [0, 30], "keyframes": [{"time": 0}]}]}]})") ==
          "scene.json: /cloths/0/drags/0/vertices/1: vertex 30 out of range (25 vertices)");
    CHECK(error_of("{" + cloth + R"([{"vertices": [0], "keyframes": []}]}]})") ==
          "scene.json: /cloths/0/drags/0/keyframes: a drag needs at least one keyframe");
    CHECK(error_of("{" + cloth + R"([{"vertices": [], "keyframes": [{"time": 0}]}]}]})") ==
          "scene.json: /cloths/0/drags/0/vertices: a drag needs at least one vertex");
    CHECK(error_of("{" + cloth + R"([{"vertices": [1], "keyframes": [{"time": 1}, {"time": 0.5}]}]}]})") ==
          "scene.json: /cloths/0/drags/0/keyframes/1/time: keyframe times must increase");
    CHECK(error_of("{" + cloth + R"([{"vertices": [1], "keyframes": [{"time": 0, "speed": 2}]}]}]})") ==
          "scene.json: /cloths/0/drags/0/keyframes/0/speed: unknown key");
    const Scene ok = parse_scene("{" + cloth + R"([{"vertices": [24], "keyframes": [{"time": 0.5, "translation": [0, 0, 0.1]}]}]}]})",
                                 "scene.json", ".");
    REQUIRE(ok.cloths[0].drags.size() == 1);
    CHECK(ok.cloths[0].drags[0].vertices == std::vector<int32_t>{24});
    CHECK(ok.cloths[0].drags[0].keyframes[0].translation == Vec3(0, 0, 0.1));
}
