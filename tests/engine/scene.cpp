#include "engine/scene.hpp"
#include "geometry/body_intersections.hpp"
#include "geometry/error.hpp"
#include "geometry/obj_io.hpp"
#include "geometry/topology.hpp"
#include "tests/support.hpp"

#include <cstdlib>
#include <fstream>

using namespace finesse;
namespace fs = std::filesystem;

namespace {

Scene parse(const std::string& text) { return parse_scene(text, "scene.json", "/scenes"); }

std::string error_of(const std::string& text)
{
    try {
        parse(text);
    } catch (const Error& e) {
        return e.what();
    }
    return "(no error)";
}

const char* MINIMAL = R"({"cloths": [{"generate": {"kind": "handkerchief"}}]})";

} // namespace

TEST_CASE("scene: every default")
{
    const Scene s = parse(MINIMAL);
    REQUIRE(s.cloths.size() == 1);
    CHECK(s.cloths[0].mesh.empty());
    REQUIRE(s.cloths[0].generate);
    CHECK(std::holds_alternative<HandkerchiefOptions>(*s.cloths[0].generate));
    CHECK(s.cloths[0].material.density == Material{}.density);
    CHECK(s.cloths[0].pinned.empty());
    CHECK(s.obstacles.empty());
    CHECK(s.gravity == Vec3(0, -9.81, 0));
    CHECK(s.dt == 0.02);
    CHECK(s.steps == 100);
    CHECK(s.dch.method == DchMethod::NONE);
    CHECK_FALSE(s.dch.gamma);
    CHECK(s.dch.effective_gamma(0.02) == doctest::Approx(0.8));
    CHECK(s.dch.eps_rg_relative == 0.1);
    CHECK(s.dch.eps_ccd == 1e-6);
    CHECK(s.dch.green_guard == GreenGuard::OFF);
    CHECK(s.dch.fan_rule == FanRule::STRICT);
    CHECK(s.dch.max_lag == 2.0);
    CHECK(s.dch.ll_corridors);
    CHECK(s.dch.loop_bending == 10.0);
    CHECK(s.dch.loop_bending_rings == 3);
    CHECK(s.dch.loop_bending_growth == 10.0);
    CHECK(s.dch.loop_bending_patience == 20);
    CHECK(s.dch.loop_bending_max == 1000.0);
    CHECK(s.dch.analysis_every == 25);
    CHECK(s.output.directory == fs::path("/scenes/out"));
    CHECK(s.output.frames);
    CHECK(s.output.every == 1);
    CHECK(s.output.stats);
}

TEST_CASE("scene: every field")
{
    const Scene s = parse(R"({
      "cloths": [{"mesh": "shirt.obj",
                  "material": {"preset": "cotton", "density": 0.2, "stretch": 300, "shear": 30, "bending": 1e-5, "damping": 0},
                  "pinned": [0, 7], "labels": {"2": "collar"},
                  "creases": [{"edge": [3, 4], "angle": 90}]},
                 {"generate": {"kind": "exploded-handkerchief", "n": 10, "size": 1, "jitter": 0.1, "seed": 7,
                               "r0": 0.3, "central_fraction": 0.4, "all": true}}],
      "obstacles": [{"mesh": "../body.obj", "keyframes": [{"time": 0, "translation": [0, 1, 0]},
                                                         {"time": 1.5, "rotation": [0, 90, 0]}]}],
      "gravity": [0, 0, -9.8], "dt": 0.01, "steps": 250,
      "dch": {"method": "esef", "gamma": 0.85, "eps_rg": 0.2, "eps_ccd": 1e-7, "green_guard": "count",
              "fan_rule": "predicted", "max_lag": 3, "analysis_every": 7, "ll_corridors": false,
              "loop_bending": 4.5, "loop_bending_rings": 2, "loop_bending_growth": 3,
              "loop_bending_patience": 7, "loop_bending_max": 40},
      "output": {"directory": "/tmp/run", "frames": false, "every": 5, "stats": false}})");
    CHECK(s.cloths[0].mesh == fs::path("/scenes/shirt.obj"));
    CHECK(s.cloths[0].material.density == 0.2);
    CHECK(s.cloths[0].material.damping == 0.0);
    CHECK(s.cloths[0].pinned == std::vector<int32_t>{0, 7});
    CHECK(s.cloths[0].labels == std::vector<std::pair<int32_t, std::string>>{{2, "collar"}});
    REQUIRE(s.cloths[0].creases.size() == 1);
    CHECK(s.cloths[0].creases[0].rest_angle == doctest::Approx(M_PI / 2));
    const auto& e = std::get<ExplodedHandkerchiefOptions>(*s.cloths[1].generate);
    CHECK(e.sheet.n == 10);
    CHECK(e.sheet.seed == 7);
    CHECK(e.all);
    CHECK(e.central_fraction == 0.4);
    REQUIRE(s.obstacles.size() == 1);
    CHECK(s.obstacles[0].mesh == fs::path("/scenes/../body.obj"));
    REQUIRE(s.obstacles[0].keyframes.size() == 2);
    CHECK(s.obstacles[0].keyframes[1].rotation == Vec3(0, 90, 0));
    CHECK(s.gravity == Vec3(0, 0, -9.8));
    CHECK(s.steps == 250);
    CHECK(s.dch.method == DchMethod::ESEF);
    CHECK(s.dch.effective_gamma(0.01) == 0.85);
    CHECK(s.dch.green_guard == GreenGuard::COUNT);
    CHECK(s.dch.fan_rule == FanRule::PREDICTED);
    CHECK(s.dch.max_lag == 3.0);
    CHECK_FALSE(s.dch.ll_corridors);
    CHECK(s.dch.loop_bending == 4.5);
    CHECK(s.dch.loop_bending_rings == 2);
    CHECK(s.dch.loop_bending_growth == 3.0);
    CHECK(s.dch.loop_bending_patience == 7);
    CHECK(s.dch.loop_bending_max == 40.0);
    CHECK(s.dch.analysis_every == 7);
    CHECK(s.output.directory == fs::path("/tmp/run"));
    CHECK(s.output.every == 5);
}

TEST_CASE("scene: unknown keys are errors naming their JSON path")
{
    CHECK(error_of(R"({"cloths": [{"generate": {"kind": "handkerchief"}}], "gravty": [0, 0, 0]})") ==
          "scene.json: /gravty: unknown key");
    CHECK(error_of(R"({"cloths": [{"generate": {"kind": "handkerchief"}, "material": {"densty": 1}}]})") ==
          "scene.json: /cloths/0/material/densty: unknown key");
    CHECK(error_of(R"({"cloths": [{"generate": {"kind": "tube", "n": 3}}]})") ==
          "scene.json: /cloths/0/generate/n: unknown key");
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj"}], "dch": {"method": "esef", "gama": 0.8}})") ==
          "scene.json: /dch/gama: unknown key");
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj"}], "obstacles": [{"mesh": "b.obj", "keyframes": [{"time": 0, "scale": 2}]}]})") ==
          "scene.json: /obstacles/0/keyframes/0/scale: unknown key");
}

TEST_CASE("scene: wrong types and values name their JSON path")
{
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj"}], "dt": "fast"})") ==
          "scene.json: /dt: expected a number, got a string");
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj"}], "dt": -1})") == "scene.json: /dt: must be > 0");
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj"}], "dch": {"method": "esef", "loop_bending": 0.5}})") ==
          "scene.json: /dch/loop_bending: must be a number >= 1");
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj"}], "dch": {"method": "esef", "loop_bending_rings": 0}})").find(
              "scene.json: /dch/loop_bending_rings:") == 0);
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj"}], "dch": {"method": "esef", "loop_bending_growth": 0.5}})") ==
          "scene.json: /dch/loop_bending_growth: must be a number >= 1");
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj"}], "dch": {"method": "esef", "loop_bending_patience": 0}})").find(
              "scene.json: /dch/loop_bending_patience:") == 0);
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj"}], "dch": {"method": "esef", "loop_bending_max": 5}})") ==
          "scene.json: /dch/loop_bending_max: loop_bending_max (5) must be at least loop_bending (10)");
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj"}], "dch": {"method": "esef", "loop_bending": 2000}})") ==
          "scene.json: /dch/loop_bending: loop_bending_max (1000) must be at least loop_bending (2000)");
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj"}], "steps": 1.5})") ==
          "scene.json: /steps: expected an integer, got a number");
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj"}], "gravity": [0, 1]})") ==
          "scene.json: /gravity: expected an array of 3 numbers");
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj", "pinned": [1, -2]}]})") ==
          "scene.json: /cloths/0/pinned/1: expected a vertex index >= 0");
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj", "labels": {"x": "collar"}}]})") ==
          "scene.json: /cloths/0/labels/x: expected a panel index as the key");
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj", "generate": {"kind": "tube"}}]})") ==
          "scene.json: /cloths/0: give exactly one of \"mesh\" and \"generate\"");
    CHECK(error_of(R"({"cloths": [{"generate": {"kind": "blanket"}}]})") ==
          "scene.json: /cloths/0/generate/kind: expected one of handkerchief, two-handkerchiefs, "
          "exploded-handkerchief, tube, tangle; got 'blanket'");
    CHECK(error_of(R"({"cloths": [{"generate": {"kind": "tangle", "type": "knot"}}]})") ==
          "scene.json: /cloths/0/generate/type: expected one of closed, cross, eight, ll, bibi, bbii, bli; got 'knot'");
    CHECK(error_of(R"({"cloths": [{"generate": {"kind": "tangle", "n": 9}}]})") ==
          "scene.json: /cloths/0/generate/n: must be even");
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj"}], "dch": {"method": "magic"}})") ==
          "scene.json: /dch/method: unknown DCH method 'magic' (known: none, esef, gia, icm, uir)");
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj"}], "dch": {"gamma": 1.0}})") ==
          "scene.json: /dch/gamma: must be in (0, 1)");
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj"}], "dch": {"method": 1}})") ==
          "scene.json: /dch/method: expected a string, got a number");
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj"}], "dch": {"green_guard": true}})") ==
          "scene.json: /dch/green_guard: expected a string, got a boolean");
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj"}], "dch": {"analysis_every": 0}})").find(
              "scene.json: /dch/analysis_every: ") == 0);
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj"}], "dch": {"max_lag": 0.5}})") ==
          "scene.json: /dch/max_lag: must be at least 1");
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj"}], "dch": {"green_guard": "on"}})") ==
          "scene.json: /dch/green_guard: unknown green guard 'on' (known: off, count, vertices)");
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj"}], "dch": {"fan_rule": "loose"}})") ==
          "scene.json: /dch/fan_rule: unknown fan rule 'loose' (known: strict, predicted)");
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj", "material": {"preset": "silk"}}]})") ==
          "scene.json: /cloths/0/material/preset: unknown material preset 'silk' (known: cotton, or an ARCSim material file *.json)");
    CHECK(error_of(R"({"cloths": []})") == "scene.json: /cloths: a scene needs at least one cloth");
    CHECK(error_of(R"([1, 2])") == "scene.json: /: expected an object, got an array");
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj"}], "obstacles": [{"mesh": "b.obj", "keyframes": [{"time": 1}, {"time": 1}]}]})") ==
          "scene.json: /obstacles/0/keyframes/1/time: keyframe times must increase");
}

TEST_CASE("scene: regressions from review: duplicates, overflow, canonical keys, labels")
{
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj"}], "cloths": [{"mesh": "b.obj"}]})") ==
          "scene.json: duplicate key \"cloths\"");
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj"}], "dt": 1e400})").rfind("scene.json: invalid JSON: ", 0) == 0);
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj", "creases": [{"edge": [4294967296, 1]}]}]})") ==
          "scene.json: /cloths/0/creases/0/edge: expected [a, b], two vertex indices");
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj", "labels": {"00": "x"}}]})") ==
          "scene.json: /cloths/0/labels/00: expected a panel index as the key");
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj", "labels": {"0": "two\nlines"}}]})").find("a label must be") !=
          std::string::npos);
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj"}], "steps": 18446744073709551615})") ==
          "scene.json: /steps: must be in [0, 2147483647]");
    const Scene s = parse(R"({"cloths": [{"generate": {"kind": "handkerchief", "seed": 18446744073709551615}}]})");
    CHECK(std::get<HandkerchiefOptions>(*s.cloths[0].generate).seed == UINT64_MAX);
    CHECK(error_of(R"({"cloths": [{"generate": {"kind": "handkerchief", "seed": -1}}]})") ==
          "scene.json: /cloths/0/generate/seed: expected an integer in [0, 2^64 - 1]");
}

TEST_CASE("scene: integrator settings")
{
    const Scene s = parse(R"({"cloths": [{"mesh": "a.obj"}], "integrator": {"method": "bdf2", "newton_iterations": 4}})");
    CHECK(s.integrator.integrator == Integrator::BDF2);
    CHECK(s.integrator.newton_iterations == 4);
    CHECK(parse(MINIMAL).integrator.integrator == Integrator::BACKWARD_EULER);
    CHECK(parse(MINIMAL).integrator.newton_iterations == 1);
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj"}], "integrator": {"method": "rk4"}})") ==
          "scene.json: /integrator/method: unknown integrator 'rk4' (known: backward-euler, bdf2)");
}

TEST_CASE("scene: the linear solve's factorization reuse policy, its defaults and errors")
{
    const Scene s = parse(R"({"cloths": [{"mesh": "a.obj"}], "integrator": {"linear_solve": {"reuse": "never",
        "pcg_tolerance": 1e-4, "pcg_max_iterations": 30, "pcg_refactor_iterations": 0, "split_rows": 0}}})");
    const LinearSolveOptions& o = s.integrator.linear_solve;
    CHECK(o.reuse == FactorizationReuse::NEVER);
    CHECK(o.pcg_tolerance == 1e-4);
    CHECK(o.pcg_max_iterations == 30);
    CHECK(o.pcg_refactor_iterations == 0);
    CHECK(o.split_rows == 0);
    const LinearSolveOptions d = parse(MINIMAL).integrator.linear_solve;
    CHECK(d.reuse == FactorizationReuse::PCG);
    CHECK(d.pcg_tolerance == LinearSolveOptions{}.pcg_tolerance);
    CHECK(d.pcg_max_iterations == LinearSolveOptions{}.pcg_max_iterations);
    CHECK(d.pcg_refactor_iterations == LinearSolveOptions{}.pcg_refactor_iterations);
    CHECK(d.split_rows == LinearSolveOptions{}.split_rows);
    auto with = [](const std::string& linear) {
        return R"({"cloths": [{"mesh": "a.obj"}], "integrator": {"linear_solve": )" + linear + "}}";
    };
    CHECK(error_of(with(R"({"reuse": "always"})")) ==
          "scene.json: /integrator/linear_solve/reuse: unknown factorization reuse 'always' (known: never, pcg)");
    CHECK(error_of(with(R"({"pcg_tolerance": 0})")) == "scene.json: /integrator/linear_solve/pcg_tolerance: must be > 0");
    CHECK(error_of(with(R"({"pcg_tolerance": 1})")) ==
          "scene.json: /integrator/linear_solve/pcg_tolerance: must be in (0, 1)");
    CHECK(error_of(with(R"({"pcg_max_iterations": 0})")) ==
          "scene.json: /integrator/linear_solve/pcg_max_iterations: must be in [1, 10000]");
    CHECK(error_of(with(R"({"pcg_refactor_iterations": -1})")) ==
          "scene.json: /integrator/linear_solve/pcg_refactor_iterations: must be in [0, 10000]");
    CHECK(error_of(with(R"({"split_rows": -3})")) ==
          "scene.json: /integrator/linear_solve/split_rows: must be in [0, 2147483647]");
    CHECK(error_of(with(R"({"tolerance": 0.1})")) == "scene.json: /integrator/linear_solve/tolerance: unknown key");
    CHECK(error_of(with("3")) == "scene.json: /integrator/linear_solve: expected an object, got a number");
}

TEST_CASE("scene: collision settings, with the proximity passes, inelastic zones and contact stiffness")
{
    const Scene s = parse(R"({"cloths": [{"mesh": "a.obj"}],
        "collision": {"thickness": 0.003, "friction": 0.2, "proximity_iterations": 7, "impulse_iterations": 4,
                      "inelastic_iterations": 3, "zone_iterations": 9, "contact_stiffness": 20}})");
    const CollisionOptions& o = s.collision.options;
    CHECK(o.thickness == 0.003);
    CHECK(o.friction == 0.2);
    CHECK(o.proximity_iterations == 7);
    CHECK(o.impulse_iterations == 4);
    CHECK(o.inelastic_iterations == 3);
    CHECK(o.zone_iterations == 9);
    CHECK(s.collision.contact_stiffness == 20);
    const Scene defaults = parse(R"({"cloths": [{"mesh": "a.obj"}]})");
    CHECK(defaults.collision.options.proximity_iterations == 5);
    CHECK(defaults.collision.options.inelastic_iterations == 10);
    CHECK(defaults.collision.contact_stiffness == 100);
    // The collision stages of tangled steps: unset, on with ESEF only.
    CHECK_FALSE(defaults.collision.energy_guard);
    CHECK_FALSE(defaults.collision.relax_response);
    CHECK(defaults.collision.guards_energy(DchMethod::ESEF));
    CHECK(defaults.collision.relaxes_response(DchMethod::ESEF));
    for (const DchMethod other : {DchMethod::NONE, DchMethod::GIA, DchMethod::ICM, DchMethod::UIR}) {
        CHECK_FALSE(defaults.collision.guards_energy(other));
        CHECK_FALSE(defaults.collision.relaxes_response(other));
    }
    const Scene set = parse(R"({"cloths": [{"mesh": "a.obj"}], "collision": {"energy_guard": false, "relax_response": true}})");
    CHECK_FALSE(set.collision.guards_energy(DchMethod::ESEF));
    CHECK(set.collision.relaxes_response(DchMethod::GIA));
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj"}], "collision": {"contact_stiffness": -1}})") ==
          "scene.json: /collision/contact_stiffness: must be >= 0");
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj"}], "collision": {"inelastic_iterations": 1001}})") ==
          "scene.json: /collision/inelastic_iterations: must be in [0, 1000]");
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj"}], "collision": {"proximity_iterations": -1}})") ==
          "scene.json: /collision/proximity_iterations: must be in [0, 1000]");
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj"}], "collision": {"proximity_iterations": 2.5}})") ==
          "scene.json: /collision/proximity_iterations: expected an integer, got a number");
    // The tangle maker: off unless asked for.
    CHECK(defaults.collision.self_collision_after == 0);
    CHECK(parse(R"({"cloths": [{"mesh": "a.obj"}], "collision": {"self_collision_after": 15}})").collision.self_collision_after == 15);
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj"}], "collision": {"self_collision_after": -1}})") ==
          "scene.json: /collision/self_collision_after: must be in [0, 2147483647]");
}

TEST_CASE("scene: bad JSON says where")
{
    const std::string e = error_of("{\"cloths\": [\n  {\"mesh\": \"a.obj\",}\n]}");
    CHECK(e.rfind("scene.json: invalid JSON: parse error at line 2, column 20", 0) == 0);
    CHECK(e.find('\n') == std::string::npos);
}

TEST_CASE("load_scene: meshes, pins, labels and creases checked against the mesh")
{
    const fs::path dir = test::temp_dir("scene");
    HandkerchiefOptions o;
    o.n = 2;
    write_obj(dir / "sheet.obj", generate_handkerchief(o));
    auto load = [&](const std::string& cloth) {
        std::ofstream(dir / "scene.json") << R"({"cloths": [)" << cloth << "]}";
        return load_scene(read_scene(dir / "scene.json"));
    };
    const LoadedScene ok = load(R"({"mesh": "sheet.obj", "pinned": [6, 8], "labels": {"0": "front"},
                                    "creases": [{"edge": [1, 4], "angle": 45}]})");
    REQUIRE(ok.cloths.size() == 1);
    const Topology topo = Topology::build(ok.cloths[0]);
    CHECK(topo.panel_labels[0] == "front");
    CHECK(topo.edge_rest_angle[topo.find_edge(1, 4)] == doctest::Approx(M_PI / 4));

    const std::string where = (dir / "scene.json").string() + ": /cloths/0";
    CHECK_THROWS_WITH_AS(load(R"({"mesh": "sheet.obj", "pinned": [9]})"),
                         (where + "/pinned/0: vertex 9 out of range (9 vertices)").c_str(), Error);
    CHECK_THROWS_WITH_AS(load(R"({"mesh": "sheet.obj", "labels": {"1": "x"}})"),
                         (where + "/labels/1: panel out of range (1 panels)").c_str(), Error);
    CHECK_THROWS_WITH_AS(load(R"({"mesh": "sheet.obj", "creases": [{"edge": [0, 8]}]})"),
                         (where + "/creases/0: (0, 8) is not an edge of the mesh").c_str(), Error);
    CHECK_THROWS_WITH_AS(load(R"({"mesh": "missing.obj"})"),
                         doctest::Contains("missing.obj: cannot read (No such file or directory)"), Error);
    // A curved mesh without uv has no rest shape.
    std::ofstream(dir / "bent.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 1\nf 1 2 3\nf 2 4 3\n";
    CHECK_THROWS_WITH_AS(load(R"({"mesh": "bent.obj"})"), doctest::Contains("not flat"), Error);
    // A flat one is fine: its plane is its rest shape.
    std::ofstream(dir / "flat.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n";
    CHECK(load(R"({"mesh": "flat.obj"})").cloths[0].triangle_count() == 2);
}

TEST_CASE("default scene: a handkerchief pinned at its top corners")
{
    const LoadedScene loaded = load_scene(default_scene());
    REQUIRE(loaded.cloths.size() == 1);
    CHECK(loaded.cloths[0].triangle_count() == 392);
    CHECK(loaded.scene.cloths[0].pinned == std::vector<int32_t>{handkerchief_top_left(14), handkerchief_top_right(14)});
}

TEST_CASE("scene: transforms of cloths and obstacles")
{
    const Scene s = parse(R"({
      "cloths": [{"mesh": "shirt.obj", "transform": {"scale": 2, "rotation": [-90, 0, 0], "translation": [0, 1.2, 0]}},
                 {"generate": {"kind": "tube"}, "transform": {"scale": [1, 0.5, 2]}},
                 {"generate": {"kind": "tube"}}],
      "obstacles": [{"mesh": "body.obj", "transform": {"translation": [0, 0, 0.1]}}]})");
    CHECK(s.cloths[0].transform.scale == Vec3(2, 2, 2));
    CHECK(s.cloths[0].transform.rotation == Vec3(-90, 0, 0));
    CHECK(s.cloths[0].transform.translation == Vec3(0, 1.2, 0));
    CHECK(s.cloths[1].transform.scale == Vec3(1, 0.5, 2));
    CHECK(s.cloths[2].transform.is_identity());
    CHECK(s.obstacles[0].transform.translation == Vec3(0, 0, 0.1));
    CHECK(s.obstacles[0].transform.scale == Vec3::Ones());
}

TEST_CASE("scene: transform errors name their JSON path")
{
    const std::string cloth = R"({"cloths": [{"mesh": "a.obj", "transform": )";
    const std::string obstacle = R"({"cloths": [{"mesh": "a.obj"}], "obstacles": [{"mesh": "b.obj", "transform": )";
    CHECK(error_of(obstacle + R"({"scale": 0}}]})") == "scene.json: /obstacles/0/transform/scale: must be > 0");
    CHECK(error_of(cloth + R"({"scale": -1}}]})") == "scene.json: /cloths/0/transform/scale: must be > 0");
    CHECK(error_of(cloth + R"({"scale": [1, 0, 1]}}]})") == "scene.json: /cloths/0/transform/scale/1: must be > 0");
    CHECK(error_of(cloth + R"({"scale": "big"}}]})") ==
          "scene.json: /cloths/0/transform/scale: expected a number or an array of 3 numbers, got a string");
    CHECK(error_of(cloth + R"({"scale": [1, 2]}}]})") ==
          "scene.json: /cloths/0/transform/scale: expected an array of 3 numbers");
    CHECK(error_of(cloth + R"({"rotation": [0, "x", 0]}}]})") ==
          "scene.json: /cloths/0/transform/rotation/1: expected a finite number");
    CHECK(error_of(cloth + R"({"translation": 3}}]})") ==
          "scene.json: /cloths/0/transform/translation: expected an array of 3 numbers");
    CHECK(error_of(obstacle + R"({"rotate": [0, 0, 0]}}]})") == "scene.json: /obstacles/0/transform/rotate: unknown key");
    CHECK(error_of(cloth + R"([1, 2, 3]}]})") == "scene.json: /cloths/0/transform: expected an object, got an array");
}

TEST_CASE("load_scene: a transform moves the world positions in the order scale, rotation, translation, not the uv")
{
    const fs::path dir = test::temp_dir("scene-transform");
    HandkerchiefOptions o;
    o.n = 2;
    const Mesh sheet = generate_handkerchief(o);
    write_obj(dir / "sheet.obj", sheet);
    write_obj(dir / "ball.obj", generate_uv_sphere(0.1, 4, 6, Vec3::Zero()));
    std::ofstream(dir / "scene.json") << R"({
      "cloths": [{"mesh": "sheet.obj", "transform": {"scale": [2, 3, 1], "rotation": [0, 0, 90], "translation": [1, 2, 3]}},
                 {"generate": {"kind": "handkerchief", "n": 2}, "transform": {"translation": [0, 0, 1]}}],
      "obstacles": [{"mesh": "ball.obj", "transform": {"scale": 2, "translation": [0, 1, 0]},
                     "keyframes": [{"time": 0, "translation": [5, 0, 0], "rotation": [0, 0, 90]}]}]})";
    const LoadedScene loaded = load_scene(read_scene(dir / "scene.json"));
    const Mesh& cloth = loaded.cloths[0];
    const Mesh file = read_obj(dir / "sheet.obj");
    REQUIRE(cloth.vertex_count() == file.vertex_count());
    for (int32_t v = 0; v < cloth.vertex_count(); ++v) {
        CAPTURE(v);
        // Scaled (2x, 3y, z), turned about z by 90 degrees (-3y, 2x, z), moved.
        const Vec3& p = file.x[v];
        CHECK((cloth.x[v] - Vec3(1 - 3 * p.y(), 2 + 2 * p.x(), 3 + p.z())).norm() < 1e-12);
    }
    // The rest shape is the design's: uv as in the file.
    CHECK(cloth.uv_original == file.uv_original);
    CHECK(cloth.uv_current == file.uv_current);
    CHECK(cloth.has_design_uv == file.has_design_uv);
    // A generated cloth moves too, with its uv as generated.
    for (int32_t v = 0; v < loaded.cloths[1].vertex_count(); ++v)
        CHECK(loaded.cloths[1].x[v] == sheet.x[v] + Vec3(0, 0, 1));
    CHECK(loaded.cloths[1].uv_original == sheet.uv_original);
    // The obstacle is transformed when loaded; its keyframe pose applies after,
    // about the world origin.
    const Mesh ball = read_obj(dir / "ball.obj");
    const Keyframe pose = obstacle_pose(loaded.scene.obstacles[0], 0.0);
    for (int32_t v = 0; v < ball.vertex_count(); ++v) {
        CAPTURE(v);
        const Vec3 placed = 2 * ball.x[v] + Vec3(0, 1, 0);
        CHECK((loaded.obstacles[0].x[v] - placed).norm() < 1e-15);
        const Vec3 posed = apply_pose(pose, loaded.obstacles[0].x[v]);
        CHECK((posed - Vec3(5 - placed.y(), placed.x(), placed.z())).norm() < 1e-12);
    }
}

TEST_CASE("scene: ${NAME} in file names is the environment variable NAME")
{
    ::setenv("FINESSE_TEST_DATA", "/data/garments", 1);
    ::setenv("FINESSE_TEST_EMPTY", "", 1);
    ::unsetenv("FINESSE_TEST_UNSET");
    const Scene s = parse(R"({
      "cloths": [{"mesh": "${FINESSE_TEST_DATA}/tshirt.obj"},
                 {"mesh": "rel/${FINESSE_TEST_DATA}x.obj"},
                 {"mesh": "cost$5 and $HOME.obj"}],
      "obstacles": [{"mesh": "${FINESSE_TEST_DATA}/../body.obj"}],
      "output": {"directory": "${FINESSE_TEST_DATA}/out"}})");
    CHECK(s.cloths[0].mesh == fs::path("/data/garments/tshirt.obj"));
    CHECK(s.cloths[1].mesh == fs::path("/scenes/rel//data/garmentsx.obj"));
    CHECK(s.cloths[2].mesh == fs::path("/scenes/cost$5 and $HOME.obj"));  // only ${...} is a reference
    CHECK(s.obstacles[0].mesh == fs::path("/data/garments/../body.obj"));
    CHECK(s.output.directory == fs::path("/data/garments/out"));
}

TEST_CASE("scene: an unset ${NAME} is an error naming the JSON path and the variable")
{
    ::setenv("FINESSE_TEST_EMPTY", "", 1);
    ::unsetenv("FINESSE_TEST_UNSET");
    CHECK(error_of(R"({"cloths": [{"mesh": "${FINESSE_TEST_UNSET}/tshirt.obj"}]})") ==
          "scene.json: /cloths/0/mesh: environment variable FINESSE_TEST_UNSET is not set");
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj"}], "obstacles": [{"mesh": "${FINESSE_TEST_EMPTY}/b.obj"}]})") ==
          "scene.json: /obstacles/0/mesh: environment variable FINESSE_TEST_EMPTY is empty");
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj", "material": {"preset": "${FINESSE_TEST_UNSET}.json"}}]})") ==
          "scene.json: /cloths/0/material/preset: environment variable FINESSE_TEST_UNSET is not set");
    CHECK(error_of(R"({"cloths": [{"mesh": "a.obj"}], "output": {"directory": "${FINESSE_TEST_UNSET}"}})") ==
          "scene.json: /output/directory: environment variable FINESSE_TEST_UNSET is not set");
    const std::string malformed = " (expected ${NAME}, NAME of letters, digits and '_')";
    CHECK(error_of(R"({"cloths": [{"mesh": "a/${DATA.obj"}]})") ==
          "scene.json: /cloths/0/mesh: malformed variable reference at character 2" + malformed);
    CHECK(error_of(R"({"cloths": [{"mesh": "${}/a.obj"}]})") ==
          "scene.json: /cloths/0/mesh: malformed variable reference at character 0" + malformed);
    CHECK(error_of(R"({"cloths": [{"mesh": "${1A}/a.obj"}]})") ==
          "scene.json: /cloths/0/mesh: malformed variable reference at character 0" + malformed);
}

TEST_CASE("examples/tshirt-on-body.json starts without cloth-body or cloth-cloth intersections" *
          doctest::test_suite("external"))
{
    FINESSE_REQUIRE_SHARED_DATA(data);
    ::setenv("FINESSE_DATA", data.string().c_str(), 1);
    const LoadedScene loaded = load_scene(read_scene(fs::path(FINESSE_SOURCE_DIR) / "examples" / "tshirt-on-body.json"));
    REQUIRE(loaded.cloths.size() == 1);
    REQUIRE(loaded.obstacles.size() == 1);
    const Mesh& shirt = loaded.cloths[0];
    const Mesh& body = loaded.obstacles[0];
    CHECK(shirt.vertex_count() == 3546);
    const ClothBodyIntersections start =
        cloth_body_intersections({shirt.x, shirt.triangles}, {body.x, body.triangles});
    CHECK(start.body_closed);
    CHECK(start.inside_vertices.empty());
    CHECK(start.intersecting_pairs.empty());
    CHECK(self_intersecting_triangle_pairs({shirt.x, shirt.triangles}).empty());
    // The garment's rest shape is its design (metres), not moved by the transform.
    CHECK(shirt.has_design_uv);
}
