#include "geometry/generate.hpp"
#include "geometry/random.hpp"
#include "solver/bending.hpp"
#include "solver/implicit_solver.hpp"
#include "tests/support.hpp"

#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <utility>

using namespace finesse;

namespace {

Mesh sheet(int n)
{
    HandkerchiefOptions o;
    o.n = n;
    return generate_handkerchief(o);
}

std::vector<int32_t> top_corners(int n) { return {handkerchief_top_left(n), handkerchief_top_right(n)}; }

ClothState at_rest(const Mesh& mesh)
{
    ClothState s;
    s.x = mesh.x;
    s.v.assign(mesh.x.size(), Vec3::Zero());
    return s;
}

void step(ImplicitSolver& solver, ClothState& state, double dt, const Vec3& g)
{
    solver.assemble(state, dt, g);
    solver.solve();
    solver.commit(state);
}

/// Height of the centre of a horizontal handkerchief held at its four
/// corners after `seconds` under gravity.
double sag_after(double seconds, double dt, Integrator integrator)
{
    const int n = 6;
    Mesh mesh = sheet(n);
    for (Vec3& p : mesh.x) p = Vec3(p.x(), 0.0, p.y());  // horizontal; the uv rest shape is unchanged
    IntegratorOptions options;
    options.integrator = integrator;
    ImplicitSolver solver(mesh, {0, n, n * (n + 1), n * (n + 1) + n}, Material{}, options);
    ClothState state = at_rest(mesh);
    const int steps = static_cast<int>(std::lround(seconds / dt));
    for (int i = 0; i < steps; ++i) step(solver, state, dt, Vec3(0, -9.81, 0));
    return state.x[(n / 2) * (n + 1) + n / 2].y();
}

/// The incremental potential's central difference at x along a random
/// direction of the free vertices (`direction` gets it, free DOF order).
double potential_slope(const ImplicitSolver& solver, const std::vector<Vec3>& x, Random& random,
                       Eigen::VectorXd& direction)
{
    std::vector<Vec3> plus = x, minus = x;
    const double eps = 1e-6;
    std::vector<double> d;
    for (std::size_t v = 0; v < x.size(); ++v) {
        if (solver.is_pinned()[v]) continue;
        const Vec3 step = random.vec3(-1, 1);
        d.insert(d.end(), {step.x(), step.y(), step.z()});
        plus[v] += eps * step;
        minus[v] -= eps * step;
    }
    direction = Eigen::Map<const Eigen::VectorXd>(d.data(), static_cast<Eigen::Index>(d.size()));
    return (solver.incremental_potential(plus) - solver.incremental_potential(minus)) / (2 * eps);
}

/// `gradient` (the solver's, at x) against the potential's central
/// difference along `samples` random directions, to 1e-6 relative.
void check_gradient(const ImplicitSolver& solver, const std::vector<Vec3>& x, const Eigen::VectorXd& gradient,
                    Random& random, int samples)
{
    for (int k = 0; k < samples; ++k) {
        Eigen::VectorXd d;
        const double fd = potential_slope(solver, x, random, d);
        CAPTURE(k);
        CAPTURE(fd);
        CAPTURE(gradient.dot(d));
        CHECK(std::abs(fd - gradient.dot(d)) <= 1e-6 * std::abs(gradient.dot(d)));
    }
}

/// The 4 x 4 handkerchief with interior vertices jittered by 0.2 of a cell.
Mesh jittered_sheet()
{
    HandkerchiefOptions o;
    o.n = 4;
    o.jitter = 0.2;
    return generate_handkerchief(o);
}

} // namespace

TEST_CASE("implicit solver: a cloth at rest without gravity stays at rest")
{
    for (Integrator integrator : {Integrator::BACKWARD_EULER, Integrator::BDF2}) {
        CAPTURE(to_string(integrator));
        const Mesh mesh = sheet(5);
        IntegratorOptions options;
        options.integrator = integrator;
        ImplicitSolver solver(mesh, {}, Material{}, options);
        ClothState state = at_rest(mesh);
        for (int i = 0; i < 5; ++i) step(solver, state, 0.02, Vec3::Zero());
        for (int32_t v = 0; v < mesh.vertex_count(); ++v) {
            CHECK((state.x[v] - mesh.x[v]).norm() < 1e-12);
            CHECK(state.v[v].norm() < 1e-10);
        }
    }
}

TEST_CASE("implicit solver: free fall matches the integrator's exact discrete answer")
{
    // With no internal forces acting (a rigid sheet), backward Euler gives
    // v_n = n g dt and x_n = x_0 + g dt^2 n (n + 1) / 2.
    const Mesh mesh = sheet(3);
    ImplicitSolver solver(mesh, {}, Material{}, IntegratorOptions{});
    ClothState state = at_rest(mesh);
    const Vec3 g(0, -9.81, 0);
    const double dt = 0.01;
    for (int i = 0; i < 10; ++i) step(solver, state, dt, g);
    for (int32_t v = 0; v < mesh.vertex_count(); ++v) {
        CHECK((state.v[v] - 10 * dt * g).norm() < 1e-9);
        CHECK((state.x[v] - (mesh.x[v] + g * dt * dt * 55.0)).norm() < 1e-9);
    }
}

TEST_CASE("implicit solver: pinned vertices never move; a hanging handkerchief settles")
{
    const int n = 8;
    const Mesh mesh = sheet(n);
    Material material;
    material.damping = 0.05;
    ImplicitSolver solver(mesh, top_corners(n), material, IntegratorOptions{});
    ClothState state = at_rest(mesh);
    double first_speed = 0;
    for (int i = 0; i < 600; ++i) {
        step(solver, state, 0.02, Vec3(0, -9.81, 0));
        double speed = 0;
        for (const Vec3& v : state.v) speed = std::max(speed, v.norm());
        if (i == 10) first_speed = speed;
        for (int32_t p : top_corners(n)) REQUIRE(state.x[p] == mesh.x[p]);
    }
    double speed = 0;
    for (const Vec3& v : state.v) speed = std::max(speed, v.norm());
    CAPTURE(first_speed);
    CHECK(speed < 1e-3);
    CHECK(speed < 0.01 * first_speed);
    double lowest = 1e9;
    for (const Vec3& p : state.x) lowest = std::min(lowest, p.y());
    CHECK(lowest < -0.25);  // it hangs below where it started
    CHECK(solver.symbolic_analyses() == 1);
}

TEST_CASE("implicit solver: the sag converges as dt shrinks")
{
    for (Integrator integrator : {Integrator::BACKWARD_EULER, Integrator::BDF2}) {
        CAPTURE(to_string(integrator));
        const double reference = sag_after(0.5, 0.02 / 32, integrator);
        double previous_error = 1e9;
        for (double dt : {0.02, 0.01, 0.005}) {
            const double error = std::abs(sag_after(0.5, dt, integrator) - reference);
            CAPTURE(dt);
            CAPTURE(error);
            CHECK(error < previous_error);
            previous_error = error;
        }
        CHECK(reference < -0.01);  // it does sag
    }
}

TEST_CASE("implicit solver: 1,000 steps at dt = 0.1 s with 100x stiffer cloth stay finite and bounded")
{
    const int n = 6;
    const Mesh mesh = sheet(n);
    Material stiff;
    stiff.stretch *= 100;
    stiff.shear *= 100;
    stiff.bending *= 100;
    for (Integrator integrator : {Integrator::BACKWARD_EULER, Integrator::BDF2}) {
        CAPTURE(to_string(integrator));
        IntegratorOptions options;
        options.integrator = integrator;
        ImplicitSolver solver(mesh, top_corners(n), stiff, options);
        ClothState state = at_rest(mesh);
        for (int i = 0; i < 1000; ++i) step(solver, state, 0.1, Vec3(0, -9.81, 0));
        for (int32_t v = 0; v < mesh.vertex_count(); ++v) {
            REQUIRE(state.x[v].allFinite());
            CHECK(state.x[v].norm() < 2.0);  // the sheet is 0.5 m: it hangs, it does not fly away
        }
    }
}

TEST_CASE("implicit solver: Newton iterations with a line search lower the incremental potential further")
{
    const int n = 5;
    const Mesh mesh = sheet(n);
    IntegratorOptions one, many;
    many.newton_iterations = 8;
    ImplicitSolver linear(mesh, top_corners(n), Material{}, one), newton(mesh, top_corners(n), Material{}, many);
    ClothState a = at_rest(mesh), b = at_rest(mesh);
    for (int i = 0; i < 20; ++i) {
        step(linear, a, 0.04, Vec3(0, -9.81, 0));
        step(newton, b, 0.04, Vec3(0, -9.81, 0));
    }
    CHECK(newton.newton_iterations_last_step() >= 1);
    double differ = 0;
    for (int32_t v = 0; v < mesh.vertex_count(); ++v) differ = std::max(differ, (a.x[v] - b.x[v]).norm());
    CHECK(differ > 0);      // the nonlinear solve is not the linearised one ...
    CHECK(differ < 0.05);   // ... but close to it at this dt
}

TEST_CASE("implicit solver: the relaxation keeps held vertices along their directions and never raises the potential")
{
    const int n = 6;
    const Mesh mesh = sheet(n);
    ImplicitSolver solver(mesh, top_corners(n), Material{}, IntegratorOptions{});
    ClothState state = at_rest(mesh);
    const Vec3 g(0, -9.81, 0);
    for (int i = 0; i < 5; ++i) step(solver, state, 0.04, g);
    solver.assemble(state, 0.04, g);
    solver.solve();
    SUBCASE("vertices pushed out of the sheet, held along the push")
    {
        // What a response does: three vertices moved 2 cm off the sheet.
        std::vector<Vec3>& x = solver.proposed_positions();
        std::vector<Vec3> held(x.size(), Vec3::Zero());
        for (const int32_t v : {8, 9, 16}) {
            held[v] = Vec3(0.3, 0.2, 1).normalized();
            x[v] += 0.02 * held[v];
        }
        const std::vector<Vec3> before = x;
        const ImplicitSolver::Relaxation r = solver.relax(held);
        CHECK(r.step > 0);
        CHECK(r.potential_after < r.potential_before);
        CHECK(r.potential_after == doctest::Approx(solver.incremental_potential(x)).epsilon(1e-14));
        double moved = 0;
        for (int32_t v = 0; v < mesh.vertex_count(); ++v) {
            moved = std::max(moved, (x[v] - before[v]).norm());
            if (held[v].squaredNorm() > 0) CHECK(std::abs(held[v].dot(x[v] - before[v])) < 1e-12);
        }
        CHECK(moved > 1e-4);  // the sheet did settle around them
        for (const int32_t v : top_corners(n)) CHECK(x[v] == before[v]);
    }
    SUBCASE("nothing held: a further Newton step from the linearised one")
    {
        const ImplicitSolver::Relaxation r = solver.relax(std::vector<Vec3>(mesh.x.size(), Vec3::Zero()));
        CHECK(r.potential_after <= r.potential_before);
    }
    SUBCASE("the committed state's energy is known before the commit")
    {
        const EnergyReport predicted = solver.committed_energy(solver.proposed_positions(), state, g);
        solver.commit(state);
        const EnergyReport e = solver.energy(state, g);
        CHECK(predicted.total() == e.total());
        CHECK(predicted.kinetic == e.kinetic);
    }
}

TEST_CASE("implicit solver: a uv edit refreshes only the touched rest data, equal to a rebuild")
{
    const int n = 4;
    Mesh mesh = sheet(n);
    ImplicitSolver solver(mesh, {}, Material{}, IntegratorOptions{});
    const int32_t centre = 2 * (n + 1) + 2;
    mesh.uv_current[centre] += Vec2(0.01, -0.005);
    std::vector<int32_t> touched;
    for (int32_t t = 0; t < mesh.triangle_count(); ++t)
        if (std::count(mesh.uv_triangles[t].begin(), mesh.uv_triangles[t].end(), centre)) touched.push_back(t);
    REQUIRE(touched.size() == 6);
    const RestRefresh r = solver.refresh_rest(mesh, touched);
    CHECK(r.triangles == 6);
    CHECK(r.hinges == 12);  // 6 spokes + 6 rim edges of the fan
    const ImplicitSolver rebuilt(mesh, {}, Material{}, IntegratorOptions{});
    for (int32_t t = 0; t < mesh.triangle_count(); ++t) {
        CHECK(solver.rest().triangles[t].area == rebuilt.rest().triangles[t].area);
        CHECK(solver.rest().triangles[t].dm_inverse == rebuilt.rest().triangles[t].dm_inverse);
    }
    for (std::size_t h = 0; h < rebuilt.rest().hinges.size(); ++h) {
        CHECK(solver.rest().hinge_rest[h].edge_length == rebuilt.rest().hinge_rest[h].edge_length);
        CHECK(solver.rest().hinge_rest[h].area_sum == rebuilt.rest().hinge_rest[h].area_sum);
    }
    CHECK(solver.rest().vertex_mass == rebuilt.rest().vertex_mass);
}

TEST_CASE("implicit solver: the incremental potential's gradient matches central differences")
{
    // Phi = inertia + h^2 (membrane + bending) + damping + contact planes,
    // as the solver assembles it, for both integrators, with damping and pins.
    const int n = 4;
    const Mesh mesh = jittered_sheet();
    Material material;
    material.damping = 0.05;
    Random random(41);
    for (Integrator integrator : {Integrator::BACKWARD_EULER, Integrator::BDF2}) {
        CAPTURE(to_string(integrator));
        IntegratorOptions options;
        options.integrator = integrator;
        ImplicitSolver solver(mesh, top_corners(n), material, options);
        ClothState state = at_rest(mesh);
        step(solver, state, 0.02, Vec3(0, -9.81, 0));  // BDF2 now has a history
        for (Vec3& p : state.x) p += random.vec3(-0.01, 0.01);
        for (int32_t p : top_corners(n)) state.x[p] = mesh.x[p];
        // Contact planes, some of their vertices behind them, some in front.
        std::vector<ContactPlane> planes;
        for (int32_t v = 0; v < mesh.vertex_count(); v += 3)
            planes.push_back({v, random.vec3(-1, 1).normalized(), random.uniform(-0.01, 0.01)});
        planes.front().offset = 1.0;  // far behind
        solver.set_contact_planes(planes, 10.0);
        solver.assemble(state, 0.02, Vec3(0, -9.81, 0));
        std::vector<Vec3> x = state.x;
        for (Vec3& p : x) p += random.vec3(-0.005, 0.005);
        check_gradient(solver, x, solver.incremental_gradient(x), random, 10);
    }
}

TEST_CASE("implicit solver: a bending boost multiplies the boosted hinges' bending only, and the gradient matches central differences")
{
    const int n = 4;
    const Mesh mesh = jittered_sheet();
    ImplicitSolver solver(mesh, top_corners(n), Material{}, IntegratorOptions{});
    Random random(43);
    ClothState state = at_rest(mesh);
    for (Vec3& p : state.x) p += random.vec3(-0.02, 0.02);  // bent
    const Vec3 g(0, -9.81, 0);
    const auto& hinges = solver.rest().hinges;
    REQUIRE(hinges.size() > 4);
    std::vector<double> own(hinges.size());
    for (std::size_t h = 0; h < hinges.size(); ++h) {
        const auto& v = hinges[h].v;
        own[h] = bending_energy_value(state.x[v[0]], state.x[v[1]], state.x[v[2]], state.x[v[3]],
                                      solver.rest().hinge_rest[h], Material{}.bending);
    }
    const double plain = solver.energy(state, g).bending;
    std::vector<int32_t> boosted;
    double expected = plain;
    for (std::size_t h = 0; h < hinges.size(); h += 2) {
        boosted.push_back(static_cast<int32_t>(h));
        expected += 6.0 * own[h];
    }
    solver.set_bending_boost(boosted, 7.0);
    CHECK(solver.boosted_hinges() == static_cast<int64_t>(boosted.size()));
    CHECK(solver.energy(state, g).bending == doctest::Approx(expected).epsilon(1e-12));
    // The gradient of the potential the solve minimizes, boost included.
    solver.assemble(state, 0.02, g);
    check_gradient(solver, state.x, solver.incremental_gradient(state.x), random, 5);
    // An empty list restores every hinge; bad input is refused and changes nothing.
    solver.set_bending_boost({}, 7.0);
    CHECK(solver.boosted_hinges() == 0);
    CHECK(solver.energy(state, g).bending == plain);
    const std::vector<int32_t> one = {0};
    CHECK_THROWS_AS(solver.set_bending_boost(one, 0.5), Error);
    CHECK_THROWS_AS(solver.set_bending_boost(one, std::numeric_limits<double>::infinity()), Error);
    const std::vector<int32_t> outside = {static_cast<int32_t>(hinges.size())};
    CHECK_THROWS_AS(solver.set_bending_boost(outside, 2.0), Error);
    CHECK(solver.energy(state, g).bending == plain);
}

TEST_CASE("implicit solver: contact planes cut the normal motion of a sheet landing flat to 1 / (1 + stiffness)")
{
    // A flat sheet at rest falls as a whole (no strain, so no elastic or
    // damping force): per vertex m (x - x_hat) + k m (x - offset) n = 0 along
    // the plane's normal, so x moves by -dt^2 g / (1 + k) instead of -dt^2 g.
    const Mesh mesh = sheet(5);
    ImplicitSolver solver(mesh, {}, Material{}, IntegratorOptions{});
    ClothState state = at_rest(mesh);
    const double dt = 0.02, g = 9.81;
    for (const double k : {0.0, 1.0, 10.0, 100.0}) {
        CAPTURE(k);
        std::vector<ContactPlane> planes;
        for (int32_t v = 0; v < mesh.vertex_count(); ++v) planes.push_back({v, Vec3::UnitZ(), state.x[v].z()});
        solver.set_contact_planes(planes, k);
        solver.assemble(state, dt, Vec3(0, 0, -g));
        solver.solve();
        const std::vector<Vec3>& x = solver.proposed_positions();
        for (int32_t v = 0; v < mesh.vertex_count(); ++v) {
            CHECK(x[v].z() - state.x[v].z() == doctest::Approx(-dt * dt * g / (1 + k)).epsilon(1e-9));
            CHECK(std::abs(x[v].x() - state.x[v].x()) < 1e-12);
        }
    }
    CHECK_THROWS_WITH(solver.set_contact_planes({{mesh.vertex_count(), Vec3::UnitZ(), 0.0}}, 1.0),
                      "contact planes: vertex out of range");
    CHECK_THROWS_WITH(solver.set_contact_planes({}, -1.0), "contact planes: stiffness must be >= 0");
}

namespace {

/// The system matrix M + h^2 K (no damping) of the first linearised step
/// from `state`, rebuilt the slow way: every element's Hessian (the
/// solver's projection) added entry by entry in element order into a
/// map, as the serial scatter before the parallel gather did.
std::map<std::pair<int, int>, double> scattered_system(const ImplicitSolver& solver, const Mesh& mesh,
                                                       const ClothState& state, double h, HessianProjection projection,
                                                       const Material& material)
{
    std::vector<int32_t> dof(mesh.x.size(), -1);
    int32_t free = 0;
    for (int32_t v = 0; v < mesh.vertex_count(); ++v)
        if (!solver.is_pinned()[v]) dof[v] = free++;
    std::map<std::pair<int, int>, double> k;
    auto scatter = [&](const auto& corners, const auto& hessian) {
        const int n = static_cast<int>(corners.size());
        for (int a = 0; a < n; ++a)
            for (int b = 0; b < n; ++b) {
                if (dof[corners[a]] < 0 || dof[corners[b]] < 0) continue;
                for (int r = 0; r < 3; ++r)
                    for (int c = 0; c < 3; ++c)
                        k[{3 * dof[corners[a]] + r, 3 * dof[corners[b]] + c}] += hessian(3 * a + r, 3 * b + c);
            }
    };
    const auto& x = state.x;
    for (int32_t t = 0; t < mesh.triangle_count(); ++t) {
        const Tri& tri = mesh.triangles[t];
        scatter(tri, membrane_energy(x[tri[0]], x[tri[1]], x[tri[2]], solver.rest().triangles[t], material, projection)
                         .hessian);
    }
    for (std::size_t i = 0; i < solver.rest().hinges.size(); ++i) {
        const auto& v = solver.rest().hinges[i].v;
        scatter(v, bending_energy(x[v[0]], x[v[1]], x[v[2]], x[v[3]], solver.rest().hinge_rest[i], material.bending,
                                  projection)
                       .hessian);
    }
    for (auto& [entry, value] : k) value *= h * h;
    for (int32_t v = 0; v < mesh.vertex_count(); ++v)
        if (dof[v] >= 0)
            for (int r = 0; r < 3; ++r) k[{3 * dof[v] + r, 3 * dof[v] + r}] += solver.rest().vertex_mass[v];
    return k;
}

} // namespace

TEST_CASE("implicit solver: the gathered matrix has the bits of a serial scatter in element order, for every projection")
{
    // A crumpled, pinned sheet: every entry sums several triangles and hinges.
    const int n = 5;
    HandkerchiefOptions o;
    o.n = n;
    o.jitter = 0.2;
    const Mesh mesh = generate_handkerchief(o);
    Material material;
    material.damping = 0;  // the system is then M + h^2 K exactly
    Random random(43);
    ClothState state = at_rest(mesh);
    for (Vec3& p : state.x) p += random.vec3(-0.02, 0.02);
    for (const HessianProjection projection :
         {HessianProjection::EIGEN, HessianProjection::REDUCED, HessianProjection::PER_TERM}) {
        CAPTURE(static_cast<int>(projection));
        IntegratorOptions options;
        options.projection = projection;
        ImplicitSolver solver(mesh, top_corners(n), material, options);
        solver.assemble(state, 0.02, Vec3(0, -9.81, 0));
        solver.solve();
        const auto expected = scattered_system(solver, mesh, state, 0.02, projection, material);
        const Eigen::SparseMatrix<double>& a = solver.system_matrix();
        std::size_t stored = 0;
        for (int col = 0; col < a.outerSize(); ++col)
            for (Eigen::SparseMatrix<double>::InnerIterator it(a, col); it; ++it) {
                const auto found = expected.find({static_cast<int>(it.row()), static_cast<int>(it.col())});
                REQUIRE(found != expected.end());
                CHECK(it.value() == found->second);  // the same bits: same terms, same order
                ++stored;
            }
        CHECK(stored == expected.size());  // the pattern holds exactly the element blocks
        // Exactly symmetric.
        CHECK(Eigen::SparseMatrix<double>(a.transpose()).isApprox(a, 0.0));
    }
}

TEST_CASE("implicit solver: the same bits with 1 and 2 threads, with and without factorization reuse")
{
    const int n = 14;
    const Mesh mesh = sheet(n);
    Material material;
    for (const FactorizationReuse reuse : {FactorizationReuse::NEVER, FactorizationReuse::PCG}) {
        CAPTURE(to_string(reuse));
        auto run = [&](int threads) {
            tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
            IntegratorOptions options;
            options.linear_solve.reuse = reuse;
            ImplicitSolver solver(mesh, top_corners(n), material, options);
            ClothState state = at_rest(mesh);
            int32_t iterations = 0;
            for (int i = 0; i < 20; ++i) {
                step(solver, state, 0.02, Vec3(0, -9.81, 0));
                iterations += solver.linear_solve_last_step().pcg_iterations;
            }
            if (reuse == FactorizationReuse::PCG) CHECK(iterations > 0);
            return state.x;
        };
        CHECK(run(1) == run(2));
    }
}

TEST_CASE("implicit solver: with PCG reuse the trajectory stays within its tolerance's reach of the fresh one")
{
    // The hanging handkerchief of the sag test: PCG at the default tolerance
    // against a fresh factorization every step, after 1 s.
    const int n = 10;
    const Mesh mesh = sheet(n);
    IntegratorOptions fresh_options, reuse_options;
    fresh_options.linear_solve.reuse = FactorizationReuse::NEVER;
    ImplicitSolver fresh(mesh, top_corners(n), Material{}, fresh_options), reuse(mesh, top_corners(n), Material{}, reuse_options);
    ClothState a = at_rest(mesh), b = at_rest(mesh);
    int32_t factorizations = 0;
    for (int i = 0; i < 50; ++i) {
        step(fresh, a, 0.02, Vec3(0, -9.81, 0));
        step(reuse, b, 0.02, Vec3(0, -9.81, 0));
        factorizations += reuse.linear_solve_last_step().factorizations;
    }
    double rms = 0, travelled = 0;
    for (int32_t v = 0; v < mesh.vertex_count(); ++v) {
        rms += (a.x[v] - b.x[v]).squaredNorm();
        travelled += (a.x[v] - mesh.x[v]).squaredNorm();
    }
    rms = std::sqrt(rms / mesh.vertex_count());
    travelled = std::sqrt(travelled / mesh.vertex_count());
    CAPTURE(rms);
    CAPTURE(travelled);
    CAPTURE(factorizations);
    CHECK(factorizations < 50);                                                   // it did reuse
    CHECK(rms < 10 * reuse_options.linear_solve.pcg_tolerance * travelled);       // and stayed close
}

TEST_CASE("implicit solver: a non-finite state or element throws naming the vertex or the element")
{
    const int n = 4;
    const Mesh mesh = sheet(n);
    const Vec3 g(0, -9.81, 0);
    {
        // Caught at the start of assembly, before anything is computed from it.
        ImplicitSolver solver(mesh, top_corners(n), Material{}, IntegratorOptions{});
        ClothState state = at_rest(mesh);
        state.v[3].z() = std::numeric_limits<double>::infinity();
        try {
            solver.assemble(state, 0.02, g);
            FAIL("no throw");
        } catch (const Error& e) {
            CHECK(std::string(e.what()) == "vertex 3: velocity is not finite at the start of the step");
        }
    }
    {
        // Finite, positive, absurd: every membrane Hessian overflows; the
        // first triangle is named (the CHOLMOD check would only have named
        // a matrix entry).
        Material absurd;
        absurd.stretch = absurd.shear = 1e308;
        ImplicitSolver solver(mesh, top_corners(n), absurd, IntegratorOptions{});
        ClothState state = at_rest(mesh);
        try {
            solver.assemble(state, 0.02, g);
            FAIL("no throw");
        } catch (const Error& e) {
            CHECK(std::string(e.what()) == "triangle 0 (vertices 0, 1, 6): membrane Hessian is not finite");
        }
    }
}

TEST_CASE("implicit solver: a system matrix that is not positive definite is named by its vertex and stiffest element")
{
    // A rest triangle 1e-6 of a cell thin (uv only: triangle 36's corner,
    // vertex 21, onto its cell's diagonal) under a regular sheet: a strain
    // of 1e6 and a stiffness (3.5e18 N/m) that M + h^2 K cannot hold in
    // doubles.
    const int n = 8;
    Mesh mesh = sheet(n);
    const double h = 0.5 / n;
    const int32_t moved = 2 * (n + 1) + 3, anchor = 2 * (n + 1) + 2, across = 3 * (n + 1) + 3;
    REQUIRE(mesh.triangles[36] == Tri{anchor, moved, across});
    mesh.uv_current[moved] =
        0.5 * (mesh.uv_current[anchor] + mesh.uv_current[across]) + 1e-6 * h * Vec2(1, -1) / std::sqrt(2.0);
    ImplicitSolver solver(mesh, top_corners(n), Material{}, IntegratorOptions{});
    ClothState state = at_rest(mesh);
    std::string message;
    int64_t column = -1;
    ClothState last;
    for (int i = 0; i < 3 && message.empty(); ++i) {
        last = state;
        try {
            step(solver, state, 0.02, Vec3(0, -9.81, 0));
        } catch (const NotPositiveDefinite& e) {
            message = e.what();
            column = e.column();
        }
    }
    CAPTURE(message);
    REQUIRE(column >= 0);
    // Vertices before the pinned top corners: free vertex = vertex id.
    CHECK(message.rfind("vertex 21 (" + std::string(1, "xyz"[column % 3]) + ", mass ", 0) == 0);
    CHECK(column / 3 == 21);
    CHECK(message.find("its stiffest element: triangle 36 (vertices 20, 21, 30)") != std::string::npos);
    CHECK(message.find("the system matrix is not positive definite there") != std::string::npos);
    CHECK(state.x == last.x);  // the failed step committed nothing
    CHECK(state.v == last.v);
}
