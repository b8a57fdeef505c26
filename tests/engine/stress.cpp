// The stability suite (issue 17, "Stress"): the cases of tools/stress_cases.hpp,
// which finesse-bench --stress prints as docs/benchmarks.md table 20, held to
// what a stable run must show; and a step that cannot be solved failing with
// an error that names the step and the element.

#include "engine/simulation.hpp"
#include "geometry/obj_io.hpp"
#include "solver/cholmod_solver.hpp"
#include "tests/support.hpp"
#include "tools/stress_cases.hpp"

#include <algorithm>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <string>

using namespace finesse;
using namespace finesse::stress;

namespace {

/// Which run of a case CI holds to the case's energy bound.
enum class Held {
    /// The default linearised step: every assertion.
    LINEARISED,
    /// The linearised step stays finite, error-free and intersection-free,
    /// but overshoots the bound in its first steps (the linearisation of a
    /// stiff, non-convex energy from far from equilibrium, measured in table
    /// 20); Newton with its line search (NEWTON_ITERATIONS) is held to it.
    NEWTON,
    /// A finding, shown in table 20 and not asserted here (the reason is
    /// given where the case is listed).
    FINDING,
};

/// Every case of stress_cases(), by name: a new case must be placed here.
const std::map<std::string, Held>& held()
{
    static const std::map<std::string, Held> cases = {
        {"dt 0.005 s", Held::LINEARISED},
        {"dt 0.02 s", Held::LINEARISED},
        {"dt 0.05 s", Held::NEWTON},  // linearised: 0.52 J against 0.39 J
        {"dt 0.1 s", Held::NEWTON},   // linearised: 3.5 J against 0.39 J
        {"membrane 1x, bending 10x", Held::LINEARISED},
        {"membrane 1x, bending 100x", Held::LINEARISED},
        {"membrane 10x, bending 1x", Held::LINEARISED},
        {"membrane 10x, bending 10x", Held::LINEARISED},
        {"membrane 10x, bending 100x", Held::LINEARISED},
        {"membrane 100x, bending 1x", Held::NEWTON},  // linearised: 0.42 J against 0.39 J
        {"membrane 100x, bending 10x", Held::LINEARISED},
        {"membrane 100x, bending 100x", Held::LINEARISED},
        {"100x both, dt 0.1 s", Held::NEWTON},  // linearised: 3.8 J against 0.39 J
        {"100x both, dt 0.005 s", Held::LINEARISED},
        {"slivers 0.01", Held::LINEARISED},
        {"slivers 1e-05", Held::LINEARISED},
        {"slivers 1e-09", Held::LINEARISED},
        // The linearised step lifts a world sliver 2e-12 m thin by microns
        // out of plane (its membrane has no transverse stiffness at rest),
        // a strain of 1e6: 2e12 J.
        {"slivers 1e-10", Held::NEWTON},
        {"slivers 0.01, uv only", Held::LINEARISED},
        // Rest triangles 3e-7 m thin under world triangles 3e-2 m wide: a
        // strain of 1e5 whose stiffness M + h^2 K cannot hold in doubles;
        // the step fails with the error the last test case checks.
        {"slivers 1e-05, uv only", Held::FINDING},
        // Thinner than the 2 mm collision thickness: the slivers' own
        // corners are "in contact" at rest, and collision handling pushes
        // them apart (1.3 J at 1e-2; at 1e-5 the energy explodes and step 10
        // fails): collision handling's limit, not the solver's (the same
        // slivers without it are held above).
        {"slivers 0.01, collisions", Held::FINDING},
        {"slivers 1e-05, collisions", Held::FINDING},
        {"pins 1 m apart", Held::LINEARISED},
        {"pins jump 1 m up", Held::NEWTON},        // linearised: 9,232 J against 6,275 J
        {"pins jump 1 m sideways", Held::NEWTON},  // linearised: 5,826 J against 5,468 J
        {"sphere 5 m/s", Held::NEWTON},            // linearised: 3.6 J against 2.0 J
        {"sphere 20 m/s", Held::NEWTON},           // linearised: 2,723 J against 31 J
        // 1 m per step, five sphere diameters: the contact planes of the
        // sphere's start no longer describe where it passes, and even Newton
        // reaches 7.7e4 J against 197 J (it stays finite).
        {"sphere 50 m/s", Held::FINDING},
    };
    return cases;
}

/// The assertions of one run. Each catches a regression:
/// - a step that throws: a case the engine could take now fails;
/// - non-finite positions or velocities (run_stress_case checks every one
///   after every step): NaN or overflow reaching the state;
/// - an energy above the bound (EnergyBoundKind, derived from the case's
///   physics, not fitted to the run): an instability, which grows
///   geometrically and crosses any fixed bound within a few steps, or energy
///   injected by a broken response;
/// - intersecting triangle pairs (exact test, cloth with itself and with the
///   obstacle) with collision handling on: a pass-through.
void check_run(const StressCase& c, const StressRun& r, bool energy)
{
    CAPTURE(c.name);
    CAPTURE(c.settings);
    CAPTURE(r.error);
    CHECK(r.error.empty());
    CHECK(r.finite);
    CHECK(r.steps_run == c.steps);
    if (energy) {
        CAPTURE(r.max_energy_step);
        CAPTURE(r.energy_scale);
        CHECK(r.max_energy <= r.energy_bound);
    }
    if (c.scene.scene.collision.enabled && !c.solver_only) {
        CHECK(r.max_self_pairs == 0);
        CHECK(r.max_obstacle_pairs == 0);
    } else {
        CHECK(r.max_self_pairs == -1);  // not checked: nothing to check
    }
}

} // namespace

TEST_CASE("stress: every case of the suite is placed and its bound follows its derivation" * doctest::test_suite("stress"))
{
    const std::vector<StressCase> cases = stress_cases(true);
    std::set<std::string> names;
    for (const StressCase& c : cases) {
        CAPTURE(c.name);
        CHECK(held().count(c.name) == 1);
        names.insert(c.name);
    }
    CHECK(names.size() == cases.size());   // names are unique
    CHECK(names.size() == held().size());  // and none is listed that is not a case

    // The bounds, recomputed from their derivation (stress_cases.hpp) on one
    // case of each kind, so that a change to run_stress_case's arithmetic
    // shows here.
    for (const StressCase& c : cases) {
        if (c.name != "dt 0.02 s" && c.name != "sphere 20 m/s" && c.name != "pins 1 m apart") continue;
        CAPTURE(c.name);
        const StressRun r = run_stress_case(c);
        const double m = r.mass, v = c.obstacle_speed;
        CHECK(m == doctest::Approx(0.15 * 0.5 * 0.5));  // cotton, 0.5 m square
        if (c.bound == EnergyBoundKind::MOVING_OBSTACLE) {
            // Zero gravity, at rest and unstretched: B' = m V^2 / 2, E <= (sqrt(1.1 B') + sqrt(m / 2) V)^2.
            CHECK(r.initial_energy == 0);
            CHECK(r.energy_bound == doctest::Approx(std::pow(std::sqrt(1.1) + 1, 2) * 0.5 * m * v * v));
        } else {
            // E(0) + 0.1 (m g D + elastic and kinetic at the start).
            const double drop = m * 9.81 * std::sqrt(0.5);
            CHECK(r.energy_bound == doctest::Approx(r.initial_energy + ENERGY_SLACK * r.energy_scale));
            CHECK(r.energy_scale >= doctest::Approx(drop));
            if (c.name == "dt 0.02 s") CHECK(r.energy_scale == doctest::Approx(drop));
            if (c.name == "pins 1 m apart") CHECK(r.energy_scale > 100 * drop);  // the pins' stretch is counted
        }
    }
}

TEST_CASE("stress: with the default linearised step every case stays finite and intersection-free with no step "
          "failing and those it does not overshoot stay within their energy bound" *
          doctest::test_suite("stress"))
{
    for (const StressCase& c : stress_cases()) {
        const Held h = held().at(c.name);
        if (h == Held::FINDING) continue;
        const StressRun r = run_stress_case(c, 1);
        check_run(c, r, h == Held::LINEARISED);
    }
}

TEST_CASE("stress: with Newton and its line search the cases the linearised step overshoots stay within their bound" *
          doctest::test_suite("stress"))
{
    for (const StressCase& c : stress_cases()) {
        if (held().at(c.name) != Held::NEWTON) continue;
        const StressRun r = run_stress_case(c, NEWTON_ITERATIONS);
        check_run(c, r, true);
    }
}

namespace {

/// The message and type of what one step of `sim` throws ("" if it does not).
std::string step_error(Simulation& sim, bool& not_positive_definite, int64_t& column)
{
    not_positive_definite = false;
    column = -1;
    try {
        sim.step();
    } catch (const NotPositiveDefinite& e) {
        not_positive_definite = true;
        column = e.column();
        return e.what();
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}

LoadedScene small_sheet()
{
    Scene scene = default_scene();
    HandkerchiefOptions sheet;
    sheet.n = 6;
    scene.cloths[0].generate = sheet;
    scene.cloths[0].pinned = {handkerchief_top_left(6), handkerchief_top_right(6)};
    return load_scene(scene);
}

} // namespace

TEST_CASE("stress: a step that cannot be solved throws one line naming the step and the cloth and the element "
          "and commits nothing" *
          doctest::test_suite("stress"))
{
    bool npd = false;
    int64_t column = -1;

    SUBCASE("a non-finite position (a NaN handed in with the scene) names the vertex")
    {
        LoadedScene loaded = small_sheet();
        loaded.cloths[0].x[9].y() = std::numeric_limits<double>::quiet_NaN();
        Simulation sim(loaded);
        const std::string message = step_error(sim, npd, column);
        CHECK(message == "step 1: /cloths/0: vertex 9: position is not finite at the start of the step");
        CHECK(!npd);
        CHECK(sim.steps_taken() == 0);  // the step count and time stay
        CHECK(sim.time() == 0);
    }

    SUBCASE("an absurd stiffness that overflows names the first element whose Hessian is not finite")
    {
        LoadedScene loaded = small_sheet();
        loaded.scene.cloths[0].material.stretch = 1e308;  // finite and positive: check_material accepts it
        loaded.scene.cloths[0].material.shear = 1e308;
        Simulation sim(loaded);
        const std::vector<Vec3> before = sim.cloth_state(0).x;
        const std::string message = step_error(sim, npd, column);
        CHECK(message == "step 1: /cloths/0: triangle 0 (vertices 0, 1, 8): membrane Hessian is not finite");
        CHECK(sim.cloth_state(0).x == before);  // nothing committed
        CHECK(sim.steps_taken() == 0);
    }

    SUBCASE("finite element Hessians whose sum overflows name the vertex")
    {
        LoadedScene loaded = small_sheet();
        loaded.scene.cloths[0].material.stretch = 1e308;
        Simulation sim(loaded);
        const std::string message = step_error(sim, npd, column);
        // Vertex 8, the first interior one: its six triangles' terms overflow
        // where a boundary vertex's fewer do not.
        CHECK(message == "step 1: /cloths/0: vertex 8: the sum of its elements' finite stiffnesses is not finite");
    }

    SUBCASE("a uv edit to a zero-area rest triangle names the step and the triangle, and the next step again")
    {
        Simulation sim(small_sheet());
        sim.step();
        sim.step();
        const std::vector<Vec3> x = sim.cloth_state(0).x, v = sim.cloth_state(0).v;
        // uv vertex 8 onto the line through its triangle 1's other corners
        // (uv vertices 0 and 16, the cell's diagonal): area 0.
        const Mesh& mesh = sim.cloth_mesh(0);
        REQUIRE(mesh.uv_triangles[1] == Tri{0, 8, 7});
        sim.set_uv(0, 8, 0.5 * (mesh.uv_current[0] + mesh.uv_current[7]));
        const std::string message = step_error(sim, npd, column);
        CHECK(message.rfind("step 3: /cloths/0: triangle ", 0) == 0);
        CHECK(message.find("degenerate uv rest shape") != std::string::npos);
        CAPTURE(message);
        CHECK(sim.steps_taken() == 2);
        CHECK(sim.cloth_state(0).x == x);
        CHECK(sim.cloth_state(0).v == v);
        CHECK(step_error(sim, npd, column) == message);  // it does not go away by itself
    }

    SUBCASE("a system matrix that is not positive definite names the vertex and its stiffest element")
    {
        // The suite's "slivers 1e-05, uv only": rest triangles 3e-7 m thin
        // under world triangles 3 cm wide.
        for (const StressCase& c : stress_cases(true)) {
            if (c.name != "slivers 1e-05, uv only") continue;
            Simulation sim(c.scene);
            const std::vector<Vec3> before = sim.cloth_state(0).x;
            const std::string message = step_error(sim, npd, column);
            CAPTURE(message);
            CHECK(npd);  // the type survives the step graph and the prefixes
            CHECK(message.rfind("step 1: /cloths/0: vertex ", 0) == 0);
            // The vertex is the one of the failing column (free vertex
            // column / 3: vertices before it are free unless pinned, and the
            // pins are the two top corners, after every sliver).
            const int32_t vertex = static_cast<int32_t>(column / 3);
            CHECK(message.find("vertex " + std::to_string(vertex) + " (" + "xyz"[column % 3]) != std::string::npos);
            CHECK(message.find("its stiffest element: triangle ") != std::string::npos);
            // The pivot fails a vertex away from the cause; the cloth's
            // stiffest element is named too, and it is a sliver: a triangle
            // of one of the nine moved vertices (i + 1, j), i, j in {3, 7, 11}.
            const std::string cloths = "the cloth's: triangle ";
            const std::size_t at = message.find(cloths);
            REQUIRE(at != std::string::npos);
            const Tri& sliver = c.scene.cloths[0].triangles.at(std::stoul(message.substr(at + cloths.size())));
            const std::set<int32_t> moved{55, 59, 63, 123, 127, 131, 191, 195, 199};
            CHECK(std::any_of(sliver.begin(), sliver.end(), [&](int32_t v) { return moved.count(v) == 1; }));
            CHECK(message.find("not positive definite") != std::string::npos);
            CHECK(message.find('\n') == std::string::npos);
            CHECK(sim.cloth_state(0).x == before);
            CHECK(sim.steps_taken() == 0);
        }
        CHECK(column >= 0);
    }
}

TEST_CASE("stress: a zero-area rest triangle is refused when the scene is loaded with the triangle named" *
          doctest::test_suite("stress"))
{
    // The loader's validate() rejects area / edge^2 <= 1e-12; anything
    // above runs (the suite's slivers reach 2.5e-11).
    Mesh mesh = generate_handkerchief({4, 0.5});
    // uv vertex 6 onto the line through the other two corners of triangle 1 (0, 6, 5).
    REQUIRE(mesh.uv_triangles[1] == Tri{0, 6, 5});
    mesh.uv_original[6] = 0.5 * (mesh.uv_original[0] + mesh.uv_original[5]);
    mesh.uv_current = mesh.uv_original;
    const std::filesystem::path dir = test::temp_dir("stress-zero-area");
    {
        std::ofstream out(dir / "flat.obj");
        write_obj(out, mesh, mesh.x);
    }
    const Scene scene =
        parse_scene(R"({"cloths": [{"mesh": "flat.obj", "pinned": [20, 24]}]})", "zero-area.json", dir);
    try {
        load_scene(scene);
        FAIL("loaded");
    } catch (const Error& e) {
        const std::string message = e.what();
        CAPTURE(message);
        CHECK(message.rfind("zero-area.json: /cloths/0: ", 0) == 0);
        CHECK(message.find("triangle 1: degenerate uv triangle") != std::string::npos);
    }
}
