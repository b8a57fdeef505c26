#include "tools/stress_cases.hpp"

#include "engine/simulation.hpp"
#include "geometry/body_intersections.hpp"
#include "geometry/error.hpp"
#include "geometry/generate.hpp"
#include "solver/implicit_solver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

namespace finesse::stress {

namespace {

/// Cells per side of every stress sheet: 289 vertices, 512 triangles, small
/// enough that the whole suite runs in CI, large enough to fold and wrap.
constexpr int32_t SHEET_CELLS = 16;
constexpr double SHEET_SIZE = 0.5;  ///< m
/// Simulated time of the pinned-sheet cases, s: the sheet falls from
/// horizontal about its pinned edge and swings through the vertical (its
/// fastest); at least MIN_STEPS steps at large dt.
constexpr double SWING_TIME = 0.6;
constexpr int32_t MIN_STEPS = 20;
/// Height of the pinned sheets, m: their gravitational energy is measured
/// from y = 0, so they start with m g y of it (the "largest / start" column).
constexpr double SHEET_HEIGHT = 1.0;
/// Simulated time between two exact intersection checks, s.
constexpr double CHECK_INTERVAL = 0.02;
/// Steps of every case in the quick (smoke) run.
constexpr int32_t QUICK_STEPS = 3;

struct Factors {
    double membrane = 1, bending = 1;
};

std::string factor_text(double f)
{
    char text[32];
    std::snprintf(text, sizeof text, "%gx", f);
    return text;
}

/// A 16 x 16 handkerchief held at its two top corners, turned horizontal
/// (the x-z plane at y = SHEET_HEIGHT), so that it falls and swings about
/// the pinned edge and folds: cotton with the membrane (stretch and shear)
/// and bending stiffness scaled, backward Euler, collision handling on.
Scene pinned_sheet(double dt, Factors f)
{
    Scene scene = default_scene();
    HandkerchiefOptions sheet;
    sheet.n = SHEET_CELLS;
    sheet.size = SHEET_SIZE;
    ClothSpec& cloth = scene.cloths[0];
    cloth.generate = sheet;
    cloth.pinned = {handkerchief_top_left(SHEET_CELLS), handkerchief_top_right(SHEET_CELLS)};
    cloth.transform.rotation = Vec3(90, 0, 0);  // (x, y, 0) -> (x, 0, y): horizontal
    cloth.transform.translation = Vec3(0, SHEET_HEIGHT, 0);
    cloth.material.stretch *= f.membrane;
    cloth.material.shear *= f.membrane;
    cloth.material.bending *= f.bending;
    scene.dt = dt;
    scene.steps = std::max(MIN_STEPS, static_cast<int32_t>(std::lround(SWING_TIME / dt)));
    return scene;
}

std::string sheet_settings(double dt, Factors f, int32_t steps)
{
    char text[256];
    std::snprintf(text, sizeof text, "dt %g s, membrane %s, bending %s, %dx%d sheet pinned at 2 corners, %d steps", dt,
                  factor_text(f.membrane).c_str(), factor_text(f.bending).c_str(), SHEET_CELLS, SHEET_CELLS, steps);
    return text;
}

StressCase sheet_case(std::string name, double dt, Factors f, bool quick)
{
    Scene scene = pinned_sheet(dt, f);
    if (quick) scene.steps = std::min(scene.steps, QUICK_STEPS);
    StressCase c;
    c.name = std::move(name);
    c.steps = scene.steps;
    c.settings = sheet_settings(dt, f, c.steps);
    c.scene = load_scene(scene);
    return c;
}

/// Grid vertex (i, j) of the sheet.
int32_t grid(int32_t i, int32_t j) { return j * (SHEET_CELLS + 1) + i; }

/// Turns triangles of the sheet into slivers of relative size `epsilon`:
/// at each of nine interior cells (i, j), i, j in {3, 7, 11}, its corner
/// (i + 1, j) moves. Alternately a cap: onto the cell's diagonal (i, j)-
/// (i + 1, j + 1), `epsilon` cells short of it, so the cell's lower triangle
/// has height epsilon h (area / longest edge^2 = epsilon / (2 sqrt 2)); or a
/// needle: to `epsilon` cells from (i, j), so the two triangles on that edge
/// have it epsilon h long (ratio epsilon / 4). The vertex stays inside its
/// star (a convex hexagon in the regular grid), so no other triangle
/// degenerates or flips. `world`: the world position moves with the uv (the
/// sheet stays at rest); otherwise only uv_current and uv_original (the
/// rest shape changes under a cloth that does not: it starts strained).
void make_slivers(Mesh& mesh, double epsilon, bool world)
{
    const double h = SHEET_SIZE / SHEET_CELLS;
    int k = 0;
    for (int32_t j : {3, 7, 11})
        for (int32_t i : {3, 7, 11}) {
            const int32_t moved = grid(i + 1, j), anchor = grid(i, j), across = grid(i + 1, j + 1);
            const Vec2 a = mesh.uv_original[anchor], b = mesh.uv_original[across];
            const Vec2 target = k++ % 2 == 0 ? Vec2(0.5 * (a + b) + epsilon * h * Vec2(1, -1) / std::sqrt(2.0))
                                             : Vec2(a + epsilon * h * Vec2(1, 0));
            const Vec2 shift = target - mesh.uv_original[moved];
            mesh.uv_original[moved] = target;
            mesh.uv_current[moved] = target;
            // The sheet's uv is its world (x, y) before the transform turned
            // it horizontal: (x, y, 0) -> (x, 0, y).
            if (world) mesh.x[moved] += Vec3(shift.x(), 0, shift.y());
        }
}

/// The pinned sheet with make_slivers(epsilon, world); collision handling
/// off unless `collisions` (a sliver thinner than the collision thickness
/// has vertex-triangle pairs closer than it at rest: see stress_cases()).
StressCase sliver_case(double epsilon, bool world, bool collisions, bool quick)
{
    Scene scene = pinned_sheet(0.02, {});
    scene.collision.enabled = collisions;
    if (quick) scene.steps = std::min(scene.steps, QUICK_STEPS);
    StressCase c;
    char text[256];
    std::snprintf(text, sizeof text, "slivers %g%s%s", epsilon, world ? "" : ", uv only",
                  collisions ? ", collisions" : "");
    c.name = text;
    c.steps = scene.steps;
    std::snprintf(text, sizeof text, "%s; 9 slivers (caps and needles) %g of a cell thin, %s; collision handling %s",
                  sheet_settings(0.02, {}, c.steps).c_str(), epsilon,
                  world ? "world at rest" : "rest shape only (starts strained)", collisions ? "on" : "off");
    c.settings = text;
    c.scene = load_scene(scene);
    make_slivers(c.scene.cloths[0], epsilon, world);
    return c;
}

/// The pinned sheet with its pins (the top corners) moved by `jump` before
/// step `jump_step`, stepped by ImplicitSolver alone.
StressCase pin_jump_case(std::string name, const Vec3& jump, int32_t jump_step, bool quick)
{
    Scene scene = pinned_sheet(0.02, {});
    scene.collision.enabled = false;
    if (quick) {
        scene.steps = QUICK_STEPS;
        jump_step = 2;
    }
    StressCase c;
    c.name = std::move(name);
    c.steps = scene.steps;
    char text[256];
    std::snprintf(text, sizeof text,
                  "%s; both pins moved by (%g, %g, %g) m before step %d; no collision handling (ImplicitSolver alone)",
                  sheet_settings(0.02, {}, c.steps).c_str(), jump.x(), jump.y(), jump.z(), jump_step);
    c.settings = text;
    c.scene = load_scene(scene);
    c.solver_only = true;
    c.pin_jump_step = jump_step;
    c.pin_jump = jump;
    c.bound = EnergyBoundKind::PIN_JUMP;
    return c;
}

/// The pinned sheet starting with its top corners `spread` apart beyond
/// their rest distance (each moved spread / 2 outward along x): the first
/// step starts from a top edge stretched (0.5 + spread) / 0.5 times.
StressCase pins_apart_case(double spread, bool quick)
{
    Scene scene = pinned_sheet(0.02, {});
    if (quick) scene.steps = std::min(scene.steps, QUICK_STEPS);
    StressCase c;
    char text[256];
    std::snprintf(text, sizeof text, "pins %g m apart", spread);
    c.name = text;
    c.steps = scene.steps;
    std::snprintf(text, sizeof text, "%s; the pins start %g m farther apart than at rest",
                  sheet_settings(0.02, {}, c.steps).c_str(), spread);
    c.settings = text;
    c.scene = load_scene(scene);
    Mesh& mesh = c.scene.cloths[0];
    mesh.x[handkerchief_top_left(SHEET_CELLS)].x() -= 0.5 * spread;
    mesh.x[handkerchief_top_right(SHEET_CELLS)].x() += 0.5 * spread;
    return c;
}

/// A free sheet (no pins), horizontal at y = 0, zero gravity, and a sphere
/// of radius 0.1 m starting 0.05 m above its centre and moving straight
/// down through it at `speed`: the cloth is caught and carried.
StressCase obstacle_case(double speed, double dt, int32_t steps, bool quick)
{
    Scene scene = pinned_sheet(dt, {});
    scene.cloths[0].pinned.clear();
    scene.cloths[0].transform.translation = Vec3::Zero();
    scene.gravity = Vec3::Zero();
    if (quick) steps = std::min(steps, QUICK_STEPS);
    scene.steps = steps;
    const double radius = 0.1, start = radius + 0.05, duration = steps * dt;
    ObstacleSpec sphere;  // built here: no file
    sphere.keyframes = {Keyframe{0.0, Vec3::Zero(), Vec3::Zero()},
                        Keyframe{duration, Vec3(0, -speed * duration, 0), Vec3::Zero()}};
    StressCase c;
    char text[256];
    std::snprintf(text, sizeof text, "sphere %g m/s", speed);
    c.name = text;
    c.steps = steps;
    std::snprintf(text, sizeof text,
                  "dt %g s, %dx%d free sheet, zero gravity, sphere r %g m through its centre at %g m/s (%g m per "
                  "step), %d steps",
                  dt, SHEET_CELLS, SHEET_CELLS, radius, speed, speed * dt, steps);
    c.settings = text;
    c.scene = load_scene(scene);
    c.scene.scene.obstacles.push_back(sphere);  // after load_scene: the mesh is built here, not read
    c.scene.obstacles.push_back(generate_uv_sphere(radius, 12, 24, Vec3(0, start, 0)));
    c.bound = EnergyBoundKind::MOVING_OBSTACLE;
    c.obstacle_speed = speed;
    return c;
}

bool all_finite(const std::vector<Vec3>& v)
{
    return std::all_of(v.begin(), v.end(), [](const Vec3& p) { return p.allFinite(); });
}

double ms_since(std::chrono::steady_clock::time_point start)
{
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

/// The energy bound of `run` once its start (and, for PIN_JUMP, the state
/// after the last jump) is known: E_ref + ENERGY_SLACK x scale.
void set_passive_bound(StressRun& run, const EnergyReport& start, double weight, double diagonal)
{
    run.energy_scale = weight * diagonal + start.membrane + start.bending + start.kinetic;
    run.energy_bound = start.total() + ENERGY_SLACK * run.energy_scale;
}

double rest_diagonal(const Mesh& mesh)
{
    Eigen::Vector2d lo = mesh.uv_current.front(), hi = lo;
    for (const Vec2& u : mesh.uv_current) {
        lo = lo.cwiseMin(u);
        hi = hi.cwiseMax(u);
    }
    return (hi - lo).norm();
}

void record(StressRun& run, int32_t step, const ClothState& state, double energy, double speed)
{
    run.steps_run = step;
    if (!all_finite(state.x) || !all_finite(state.v) || !std::isfinite(energy)) {
        run.finite = false;
        run.first_non_finite_step = step;
        return;
    }
    run.energies.push_back(energy);
    if (energy > run.max_energy || run.energies.size() == 1) {
        run.max_energy = energy;
        run.max_energy_step = step;
    }
    run.max_speed = std::max(run.max_speed, speed);
}

double max_speed(const ClothState& state)
{
    double s = 0;
    for (const Vec3& v : state.v) s = std::max(s, v.norm());
    return s;
}

StressRun run_solver(const StressCase& c, int32_t newton_iterations)
{
    const Scene& scene = c.scene.scene;
    const Mesh& mesh = c.scene.cloths.at(0);
    IntegratorOptions integrator = scene.integrator;
    integrator.newton_iterations = newton_iterations;
    ImplicitSolver solver(mesh, scene.cloths[0].pinned, scene.cloths[0].material, integrator);
    ClothState state;
    state.x = mesh.x;
    state.v.assign(mesh.x.size(), Vec3::Zero());
    StressRun run;
    for (double m : solver.rest().vertex_mass) run.mass += m;
    const double weight = run.mass * scene.gravity.norm(), diagonal = rest_diagonal(mesh);
    const EnergyReport start = solver.energy(state, scene.gravity);
    run.initial_energy = start.total();
    set_passive_bound(run, start, weight, diagonal);
    double ms = 0;
    for (int32_t step = 1; step <= c.steps; ++step) {
        if (step == c.pin_jump_step) {
            for (int32_t v : scene.cloths[0].pinned) state.x[v] += c.pin_jump;
            // The jump's work is what it adds to the energy; from here on
            // nothing does work again. (Before it the case is the "dt 0.02 s"
            // one, held to its own bound there.)
            set_passive_bound(run, solver.energy(state, scene.gravity), weight, diagonal);
        }
        const auto begin = std::chrono::steady_clock::now();
        try {
            solver.assemble(state, scene.dt, scene.gravity);
            solver.solve();
            solver.commit(state);
        } catch (const std::exception& e) {
            run.error = e.what();
            run.steps_run = step - 1;
            break;
        }
        ms += ms_since(begin);
        record(run, step, state, solver.energy(state, scene.gravity).total(), max_speed(state));
        if (!run.finite) break;
    }
    run.ms_per_step = run.steps_run > 0 ? ms / run.steps_run : 0;
    return run;
}

StressRun run_simulation(const StressCase& c, int32_t newton_iterations, int threads)
{
    LoadedScene loaded = c.scene;
    loaded.scene.integrator.newton_iterations = newton_iterations;
    const Scene& scene = c.scene.scene;
    Simulation sim(std::move(loaded), SimulationOptions{threads});
    StressRun run;
    for (double m : sim.cloth_solver(0).rest().vertex_mass) run.mass += m;
    const EnergyReport start = sim.cloth_solver(0).energy(sim.cloth_state(0), scene.gravity);
    run.initial_energy = start.total();
    if (c.bound == EnergyBoundKind::MOVING_OBSTACLE) {
        // stress_cases.hpp: B' = U(0) + m V^2 / 2 (the cloth starts at rest),
        // raised by the slack; E <= (sqrt(B') + sqrt(m / 2) V)^2.
        const double v = c.obstacle_speed, b = start.membrane + start.bending + 0.5 * run.mass * v * v;
        run.energy_scale = b;
        run.energy_bound = std::pow(std::sqrt((1 + ENERGY_SLACK) * b) + std::sqrt(0.5 * run.mass) * v, 2);
    } else {
        set_passive_bound(run, start, run.mass * scene.gravity.norm(), rest_diagonal(c.scene.cloths[0]));
    }
    const bool check = scene.collision.enabled;
    // The exact check costs several steps of this sheet (coplanar neighbours
    // take the exact predicates' slow path), so it runs once per
    // CHECK_INTERVAL of simulated time: every step at dt >= 0.02 s.
    const int32_t check_every = std::max(1, static_cast<int32_t>(std::lround(CHECK_INTERVAL / scene.dt)));
    if (check) run.max_self_pairs = run.max_obstacle_pairs = 0;
    const Mesh& cloth = c.scene.cloths[0];
    double ms = 0;
    for (int32_t step = 1; step <= c.steps; ++step) {
        const auto begin = std::chrono::steady_clock::now();
        try {
            const StepStats& s = sim.step();
            ms += ms_since(begin);
            run.unresolved_pairs += s.collision.unresolved_pairs;
            run.administrative_quits += s.collision.administrative_quit;
            record(run, step, sim.cloth_state(0), s.energy.total(), s.max_velocity);
        } catch (const std::exception& e) {
            run.error = e.what();
            run.steps_run = step - 1;
            break;
        }
        if (!run.finite) break;
        if (!check || (step % check_every != 0 && step != c.steps)) continue;
        const std::vector<Vec3>& x = sim.cloth_state(0).x;
        const TriangleSoup soup{x, cloth.triangles};
        run.max_self_pairs =
            std::max(run.max_self_pairs, static_cast<int64_t>(self_intersecting_triangle_pairs(soup).size()));
        for (int32_t o = 0; o < static_cast<int32_t>(c.scene.obstacles.size()); ++o) {
            const std::vector<Vec3> body = sim.obstacle_positions(o, sim.time());
            const auto pairs = intersecting_triangle_pairs(soup, {body, c.scene.obstacles[o].triangles});
            run.max_obstacle_pairs = std::max(run.max_obstacle_pairs, static_cast<int64_t>(pairs.size()));
        }
    }
    run.ms_per_step = run.steps_run > 0 ? ms / run.steps_run : 0;
    return run;
}

} // namespace

std::vector<StressCase> stress_cases(bool quick)
{
    std::vector<StressCase> cases;
    for (double dt : {0.005, 0.02, 0.05, 0.1}) {
        char name[64];
        std::snprintf(name, sizeof name, "dt %g s", dt);
        cases.push_back(sheet_case(name, dt, {}, quick));
    }
    for (double membrane : {1.0, 10.0, 100.0})
        for (double bending : {1.0, 10.0, 100.0}) {
            if (membrane == 1 && bending == 1) continue;  // the dt 0.02 s case
            const std::string name = "membrane " + factor_text(membrane) + ", bending " + factor_text(bending);
            cases.push_back(sheet_case(name, 0.02, {membrane, bending}, quick));
        }
    cases.push_back(sheet_case("100x both, dt 0.1 s", 0.1, {100, 100}, quick));
    cases.push_back(sheet_case("100x both, dt 0.005 s", 0.005, {100, 100}, quick));
    // Slivers without collision handling: the solver's own limits.
    for (double epsilon : {1e-2, 1e-5, 1e-9, 1e-10}) cases.push_back(sliver_case(epsilon, true, false, quick));
    for (double epsilon : {1e-2, 1e-5}) cases.push_back(sliver_case(epsilon, false, false, quick));
    // With collision handling: the slivers (3e-4 m and 3e-7 m thin) are
    // thinner than the 2 mm thickness, so their own corners are "in contact"
    // at rest (a finding: docs/benchmarks.md table 20).
    for (double epsilon : {1e-2, 1e-5}) cases.push_back(sliver_case(epsilon, true, true, quick));
    cases.push_back(pins_apart_case(1.0, quick));
    cases.push_back(pin_jump_case("pins jump 1 m up", Vec3(0, 1, 0), 15, quick));
    cases.push_back(pin_jump_case("pins jump 1 m sideways", Vec3(1, 0, 0), 15, quick));
    for (double speed : {5.0, 20.0, 50.0}) cases.push_back(obstacle_case(speed, 0.02, 20, quick));
    return cases;
}

StressRun run_stress_case(const StressCase& c, int32_t newton_iterations, int threads)
{
    return c.solver_only ? run_solver(c, newton_iterations) : run_simulation(c, newton_iterations, threads);
}

namespace {

std::string g3(double x)
{
    char t[32];
    std::snprintf(t, sizeof t, "%.3g", x);
    return t;
}

/// The cells of one run: finite, largest energy (step), / start, / bound, speed, ms/step.
std::string run_cells(const StressRun& r)
{
    std::string finite = r.finite ? "yes" : "no (step " + std::to_string(r.first_non_finite_step) + ")";
    if (!r.error.empty()) finite = "threw at step " + std::to_string(r.steps_run + 1);
    if (r.energies.empty()) return finite + " | - | - | - | - | - |";
    const std::string start = std::abs(r.initial_energy) > 0 ? g3(r.max_energy / r.initial_energy) : "(start 0)";
    return finite + " | " + g3(r.max_energy) + " (" + std::to_string(r.max_energy_step) + ") | " + start + " | " +
           g3(r.max_energy / r.energy_bound) + " | " + g3(r.max_speed) + " | " + g3(r.ms_per_step) + " |";
}

} // namespace

std::string stress_table(const std::vector<StressCase>& cases, const std::vector<StressRun>& linearised,
                         const std::vector<StressRun>& newton)
{
    const std::string n = std::to_string(NEWTON_ITERATIONS);
    std::string out =
        "| case | settings | start J | bound J | finite | largest E J (step) | / start | / bound | largest speed m/s | "
        "ms/step | Newton " + n + ": finite | largest E J (step) | / start | / bound | largest speed m/s | ms/step | "
        "intersecting pairs |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    std::vector<std::string> errors;
    for (std::size_t i = 0; i < cases.size(); ++i) {
        const StressRun &a = linearised[i], &b = newton[i];
        const int64_t pairs =
            std::max(a.max_self_pairs + a.max_obstacle_pairs, b.max_self_pairs + b.max_obstacle_pairs);
        out += "| " + cases[i].name + " | " + cases[i].settings + " | " + g3(a.initial_energy) + " | " +
               g3(a.energy_bound) + " | " + run_cells(a) + " " + run_cells(b) + " " +
               (a.max_self_pairs < 0 ? std::string("-") : std::to_string(pairs)) + " |\n";
        for (const StressRun* r : {&a, &b})
            if (!r->error.empty())
                errors.push_back(cases[i].name + (r == &a ? " (linearised)" : " (Newton " + n + ")") + ": " + r->error);
    }
    if (!errors.empty()) {
        out += "\nWhat the failing steps threw:\n\n";
        for (const std::string& e : errors) out += "- " + e + "\n";
    }
    return out;
}

} // namespace finesse::stress
