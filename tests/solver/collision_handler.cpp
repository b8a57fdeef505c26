#include "engine/simulation.hpp"
#include "geometry/broad_phase.hpp"
#include "geometry/ccd.hpp"
#include "geometry/distance.hpp"
#include "geometry/generate.hpp"
#include "geometry/obj_io.hpp"
#include "geometry/random.hpp"
#include "geometry/triangle_intersection.hpp"
#include "solver/collision_handler.hpp"
#include "tests/support.hpp"

#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>

using namespace finesse;

namespace {

/// A handkerchief in the x-z plane folded accordion-wise into `layers`
/// layers `gap` apart (fold lines on grid columns), lowest layer at height y0.
Mesh folded_handkerchief(int layers, int cells_per_layer, double gap, double y0)
{
    HandkerchiefOptions o;
    o.n = layers * cells_per_layer;
    o.size = 0.45;
    Mesh mesh = generate_handkerchief(o);
    const double h = o.size / o.n, width = cells_per_layer * h;
    for (int32_t j = 0; j <= o.n; ++j)
        for (int32_t i = 0; i <= o.n; ++i) {
            Vec3& p = mesh.x[j * (o.n + 1) + i];
            const double z = p.y();  // the sheet's second axis becomes z
            const int layer = std::min(i / cells_per_layer, layers - 1);
            const double u = (i - layer * cells_per_layer) * h;
            double x = layer % 2 == 0 ? u : width - u, y = y0 + layer * gap;
            if (i % cells_per_layer == 0 && i > 0 && i < o.n) {
                // A fold line: halfway up, pushed out by half a gap (a round crease).
                y -= 0.5 * gap;
                x += (layer % 2 == 1 ? 0.5 : -0.5) * gap;
            }
            p = Vec3(x - 0.5 * width, y, z);
        }
    return mesh;
}


/// Intersecting triangle pairs among `tris` at positions x (exact test,
/// candidates from the broad phase, which equals brute force), leaving out
/// pairs of two obstacle triangles (ids >= cloth_triangles): a body may
/// intersect itself (the GarmentCode body does, at the lips).
int64_t intersecting_pairs(const std::vector<Vec3>& x, const std::vector<Tri>& tris, std::size_t cloth_triangles)
{
    std::vector<Aabb> boxes;
    for (const Tri& t : tris) {
        const std::array<Vec3, 3> c{x[t[0]], x[t[1]], x[t[2]]};
        boxes.push_back(bounding_box(c));
    }
    int64_t count = 0;
    const std::span<const Aabb> cloth_boxes(boxes.data(), cloth_triangles);
    for (const IndexPair& p : overlapping_pairs(cloth_boxes, boxes)) {
        if (p.second <= p.first) continue;  // each pair once
        const Tri &a = tris[p.first], &b = tris[p.second];
        count += mesh_triangles_intersect(a, {x[a[0]], x[a[1]], x[a[2]]}, b, {x[b[0]], x[b[1]], x[b[2]]});
    }
    return count;
}

/// Smallest distance over the cloth's vertex-face and edge-edge pairs (not
/// sharing a vertex) that are within `reach`.
double closest_defended_pair(const Mesh& cloth, const std::vector<Vec3>& x, double reach)
{
    std::vector<Tri> tris = cloth.triangles;
    CollisionOptions options;
    options.thickness = reach;
    const CollisionHandler handler(tris, cloth.triangle_count(), cloth.vertex_count(), 0.0, options);
    const std::vector<double> inverse_mass(x.size(), 1.0);
    double closest = INFINITY;
    for (const auto& c : handler.candidates(x, x, inverse_mass, DefaultPairPolicy(reach))) {
        const double d = c.vertex_face ? point_triangle_distance(x[c.v[0]], x[c.v[1]], x[c.v[2]], x[c.v[3]]).squared_distance
                                       : edge_edge_distance(x[c.v[0]], x[c.v[1]], x[c.v[2]], x[c.v[3]]).squared_distance;
        closest = std::min(closest, std::sqrt(d));
    }
    return closest;
}

} // namespace

TEST_CASE("collision handler: a vertex thrown through a triangle is stopped at the separation")
{
    // Triangle 0 still (pinned), vertex 3 of triangle 1 flying through it.
    std::vector<Tri> tris = {{0, 1, 2}, {3, 4, 5}};
    const std::vector<Vec3> x0 = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0.2, 0.2, 0.1}, {0.2, 3, 3}, {3, 0.2, 3}};
    std::vector<Vec3> x1 = x0;
    x1[3] = {0.2, 0.2, -0.5};
    const std::vector<double> inverse_mass = {0, 0, 0, 1, 1, 1};
    CollisionOptions options;
    options.thickness = 0.01;
    CollisionHandler handler(tris, 2, 6, 0.0, options);
    const CollisionReport r = handler.resolve(x0, x1, inverse_mass, DefaultPairPolicy(0.01), 0.02);
    CHECK(r.proximity_impulses + r.collision_impulses >= 1);
    CHECK_FALSE(r.administrative_quit);
    CHECK(r.broad_phase_ms > 0);  // the timing split: every part measured, none negative
    CHECK(r.narrow_phase_ms > 0);
    CHECK(r.response_ms >= 0);
    CHECK(x1[3].z() >= 0.005);  // at least the minimum separation above
    CcdOptions ccd;
    ccd.eta = 0.005;
    CHECK_FALSE(vertex_face_ccd(x0[3], x0[0], x0[1], x0[2], x1[3], x1[0], x1[1], x1[2], ccd).hit);
    for (int i = 0; i < 3; ++i) CHECK(x1[i] == x0[i]);  // pinned never move
}

TEST_CASE("collision handler: the response does not depend on how far the broad phase's boxes reach")
{
    // A whole sheet thrown into a ball (thesis 6.8), each vertex moving at
    // random by up to a few thicknesses: thousands of candidates, hundreds
    // of pairs near, collisions and impact zones. A larger reach finds more
    // candidates at the start and grows fewer boxes later; the response must
    // take the same pairs part, in the same order, to the same bytes.
    ExplodedHandkerchiefOptions o;
    o.sheet.n = 14;
    o.all = true;
    const Mesh mesh = generate_exploded_handkerchief(o);
    const std::vector<double> inverse_mass(mesh.x.size(), 1.0);
    const DefaultPairPolicy policy(2e-3);
    for (const uint64_t seed : {1, 2, 3}) {
        CAPTURE(seed);
        Random random(seed);
        std::vector<Vec3> x1 = mesh.x;
        for (Vec3& p : x1) p += random.vec3(-8e-3, 8e-3);
        const auto resolve = [&](double reach) {
            CollisionOptions options;
            options.reach_allowance = reach;
            CollisionHandler handler(mesh.triangles, mesh.triangle_count(), mesh.vertex_count(), 0.0, options);
            std::vector<Vec3> x = x1;
            const CollisionReport r = handler.resolve(mesh.x, x, inverse_mass, policy, 0.02);
            return std::make_pair(x, r);
        };
        const auto [x_base, base] = resolve(CollisionCandidates::BASE_REACH_ALLOWANCE);
        CHECK(base.proximity_impulses > 100);
        CHECK(base.broad_phase.grown_primitives > 0);
        for (const double reach : {2.0, 6.0}) {
            CAPTURE(reach);
            const auto [x, r] = resolve(reach);
            CHECK(r.vertex_face_candidates + r.edge_edge_candidates >
                  base.vertex_face_candidates + base.edge_edge_candidates);
            CHECK(r.broad_phase.grown_primitives < base.broad_phase.grown_primitives);
            CHECK(x == x_base);
            CHECK(r.proximity_impulses == base.proximity_impulses);
            CHECK(r.collision_impulses == base.collision_impulses);
            CHECK(r.inelastic_passes == base.inelastic_passes);
            CHECK(r.zone_passes == base.zone_passes);
        }
    }
    CollisionOptions too_short;
    too_short.reach_allowance = 0.5;
    CHECK_THROWS_AS(CollisionHandler(mesh.triangles, mesh.triangle_count(), mesh.vertex_count(), 0.0, too_short),
                    Error);
}

TEST_CASE("collision handler: an impact zone moves rigidly: a true rotation keeps its distances")
{
    // Four vertices of unequal masses spinning fast (half a radian per
    // step) about a tilted axis, plus a drift and some deformation the
    // rigid motion must take out. (The linearised spin x0 + dt omega x r
    // would stretch the zone by 12%.)
    const std::vector<Vec3> x0 = {{-0.3, -0.2, 0.05}, {0.3, -0.2, 0}, {0, 0.35, -0.04}, {0.02, 0.01, 0.3}, {5, 5, 5}};
    const std::vector<double> inverse_mass = {1.0, 0.5, 2.0, 1.0, 1.0};
    const double dt = 0.02;
    const Vec3 axis = Vec3(0.2, -0.1, 1).normalized(), drift(0.3, -1, 0.2), spin = 0.5 / dt * axis;
    std::vector<Vec3> v(x0.size());
    for (std::size_t i = 0; i < x0.size(); ++i) v[i] = drift + spin.cross(x0[i]) + Vec3(0.1 * static_cast<double>(i), -0.05 * static_cast<double>(i), 0.02);
    const std::vector<Vec3> v_before = v;
    const std::vector<int32_t> zone = {0, 1, 2, 3};
    move_rigidly(zone, x0, inverse_mass, dt, v);
    CHECK(v[4] == v_before[4]); // outside the zone: untouched
    for (int i = 0; i < 4; ++i)
        for (int j = i + 1; j < 4; ++j) {
            CAPTURE(i);
            CAPTURE(j);
            const Vec3 a = x0[i] + dt * v[i], b = x0[j] + dt * v[j];
            CHECK((a - b).norm() == doctest::Approx((x0[i] - x0[j]).norm()).epsilon(1e-12));
        }
    // Linear momentum is kept.
    Vec3 before = Vec3::Zero(), after = Vec3::Zero();
    for (const int32_t i : zone) {
        before += v_before[i] / inverse_mass[i];
        after += v[i] / inverse_mass[i];
    }
    CHECK((after - before).norm() < 1e-12 * before.norm());
    // A zone with a pinned vertex stays still.
    std::vector<double> pinned = inverse_mass;
    pinned[2] = 0;
    std::vector<Vec3> w = v_before;
    move_rigidly(zone, x0, pinned, dt, w);
    for (const int32_t i : zone)
        CHECK((i == 2 ? w[i] == v_before[i] : w[i] == Vec3::Zero()));
}

TEST_CASE("collision handler: a policy can let pairs cross, or leave triangles out")
{
    struct CrossAll final : PairPolicy {
        PairDecision vertex_face(int32_t, int32_t) const override { return {false, 0}; }
        PairDecision edge_edge(int32_t, int32_t, int32_t, int32_t) const override { return {false, 0}; }
    };
    struct OmitFirst final : DefaultPairPolicy {
        OmitFirst() : DefaultPairPolicy(0.01) {}
        bool triangle_collides(int32_t t) const override { return t != 0; }
    };
    std::vector<Tri> tris = {{0, 1, 2}, {3, 4, 5}};
    const std::vector<Vec3> x0 = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0.2, 0.2, 0.1}, {0.2, 3, 3}, {3, 0.2, 3}};
    const std::vector<double> inverse_mass = {0, 0, 0, 1, 1, 1};
    CollisionHandler handler(tris, 2, 6, 0.0, CollisionOptions{});
    for (const PairPolicy* policy : std::initializer_list<const PairPolicy*>{new CrossAll, new OmitFirst}) {
        std::vector<Vec3> x1 = x0;
        x1[3] = {0.2, 0.2, -0.5};
        handler.resolve(x0, x1, inverse_mass, *policy, 0.02);
        CHECK(x1[3].z() == -0.5);  // passed through untouched
        delete policy;
    }
}

namespace {

struct DropResult {
    std::vector<Vec3> x;            ///< cloth positions at the end
    int quits = 0;                  ///< steps with an administrative quit
    int64_t carried = 0;            ///< carried vertices, summed over steps
    double first_energy = 0;        ///< total energy after the first step, J
    double largest_energy = 0;      ///< largest total energy after any step, J
};

/// Runs `scene_file` for `steps` steps and checks after every step, exactly,
/// that no cloth triangle intersects another or an obstacle triangle, and
/// that no defended cloth pair is closer than its minimum separation. A
/// cloth that starts with defended pairs closer than that (`close_start`:
/// a garment's panels meet at its seams closer than the thickness) has no
/// such guarantee; its pairs must stay apart (never touch) and the closest
/// is reported.
DropResult drop_and_check(const std::filesystem::path& scene_file, int steps, bool close_start = false)
{
    Simulation sim(load_scene(read_scene(scene_file)));
    const Mesh& cloth = sim.cloth_mesh(0);
    const double thickness = sim.scene().collision.options.thickness;
    const double eta = sim.scene().collision.options.min_separation_fraction * thickness;
    std::vector<Tri> all = cloth.triangles;
    int32_t offset = cloth.vertex_count();
    const LoadedScene loaded = load_scene(read_scene(scene_file));
    for (const Mesh& obstacle : loaded.obstacles) {
        for (Tri t : obstacle.triangles) {
            for (int32_t& v : t) v += offset;
            all.push_back(t);
        }
        offset += obstacle.vertex_count();
    }
    auto everything = [&] {
        std::vector<Vec3> x = sim.cloth_state(0).x;
        for (int32_t o = 0; o < static_cast<int32_t>(loaded.obstacles.size()); ++o) {
            const std::vector<Vec3> s = sim.obstacle_positions(o, sim.time());
            x.insert(x.end(), s.begin(), s.end());
        }
        return x;
    };
    REQUIRE(intersecting_pairs(everything(), all, cloth.triangles.size()) == 0);
    const double closest_at_start = closest_defended_pair(cloth, sim.cloth_state(0).x, thickness);
    if (close_start) {
        REQUIRE(closest_at_start < eta);
        REQUIRE(closest_at_start > 0);
    } else {
        REQUIRE(closest_at_start >= eta);
    }
    double closest = closest_at_start;
    int quits = 0;
    int64_t impulses = 0, carried = 0;
    double first_energy = 0, largest_energy = -INFINITY;
    for (int step = 0; step < steps; ++step) {
        const StepStats& s = sim.step();
        if (step == 0) first_energy = s.energy.total();
        largest_energy = std::max(largest_energy, s.energy.total());
        quits += s.collision.administrative_quit;
        carried += s.collision.carried_vertices;
        impulses += s.collision.proximity_impulses + s.collision.collision_impulses;
        CAPTURE(step);
        REQUIRE(s.collision.unresolved_pairs == 0);
        REQUIRE(intersecting_pairs(everything(), all, cloth.triangles.size()) == 0);
        const double now = closest_defended_pair(cloth, sim.cloth_state(0).x, thickness);
        closest = std::min(closest, now);
        if (close_start) REQUIRE(now > 0);
        else REQUIRE(now >= eta * (1 - 1e-9));
    }
    if (close_start) MESSAGE("closest defended pair: " << closest_at_start << " m at the start, " << closest << " m at the least");
    MESSAGE(scene_file.string() << ": " << steps << " steps, " << impulses << " impulses, administrative quits: " << quits
                                << ", total energy " << first_energy << " J after the first step, at most " << largest_energy << " J");
    CHECK(impulses > 0);  // it did land on something
    return {sim.cloth_state(0).x, quits, carried, first_energy, largest_energy};
}

} // namespace

TEST_CASE("collision: a folded handkerchief dropped on a sphere stays intersection-free, pairs apart")
{
    const std::filesystem::path dir = test::temp_dir("collision-sphere");
    write_obj(dir / "sphere.obj", generate_uv_sphere(0.12, 12, 24, Vec3(0, -0.15, 0)));
    write_obj(dir / "folded.obj", folded_handkerchief(3, 4, 0.01, 0.0));
    std::ofstream(dir / "scene.json") << R"({"cloths": [{"mesh": "folded.obj"}],
        "obstacles": [{"mesh": "sphere.obj", "thickness": 0.004}],
        "collision": {"thickness": 0.004}})";
    drop_and_check(dir / "scene.json", 300);
}

TEST_CASE("collision: a handkerchief dropped on the body's shoulder stays intersection-free" *
          doctest::test_suite("external"))
{
    FINESSE_REQUIRE_SHARED_DATA(data);
    const std::filesystem::path dir = test::temp_dir("collision-body");
    Mesh sheet = folded_handkerchief(2, 5, 0.01, 1.50);
    for (Vec3& p : sheet.x) p.x() += 0.2;  // over the right shoulder
    write_obj(dir / "sheet.obj", sheet);
    std::ofstream(dir / "scene.json") << R"({"cloths": [{"mesh": "sheet.obj"}],
        "obstacles": [{"mesh": ")" << (data / "bodies" / "garmentcode-mean_all.obj").string() << R"(", "thickness": 0.004}],
        "collision": {"thickness": 0.004}})";
    drop_and_check(dir / "scene.json", 300);
}

TEST_CASE("collision: the example T-shirt dropped onto the body's shoulders stays intersection-free for 50 steps" *
          doctest::test_suite("external"))
{
    // examples/tshirt-on-body.json: the Berkeley tshirt-iso (3,546 vertices)
    // just above the GarmentCode body's shoulders, head inside; it falls onto
    // the shoulders and bunches up there, in contact with itself and the body.
    FINESSE_REQUIRE_SHARED_DATA(data);
    ::setenv("FINESSE_DATA", data.string().c_str(), 1);
    const std::filesystem::path dir = test::temp_dir("collision-tshirt");
    std::ifstream in(std::filesystem::path(FINESSE_SOURCE_DIR) / "examples" / "tshirt-on-body.json");
    std::ostringstream text;
    text << in.rdbuf();
    // The meshes are found through FINESSE_DATA; only the output folder moves.
    std::string scene = text.str();
    const std::string out = "\"tshirt-on-body-out\"";
    REQUIRE(scene.find(out) != std::string::npos);
    scene.replace(scene.find(out), out.size(), "\"" + (dir / "out").string() + "\"");
    std::ofstream(dir / "scene.json") << scene;
    const DropResult r = drop_and_check(dir / "scene.json", 50, /*close_start=*/true);
    // Landing on the body pumps no energy into the shirt: the solve's contact
    // planes move the cloth around the vertices the body holds (measured:
    // 1.85 J after the first step, at most 1.98 J; 70 J without the planes,
    // when collision handling stopped landing vertices and their neighbours
    // kept moving).
    CHECK(r.largest_energy <= 1.25 * r.first_energy);
}

TEST_CASE("collision: the same bytes with 1 and 2 threads while in contact")
{
    const std::filesystem::path dir = test::temp_dir("collision-threads");
    write_obj(dir / "sphere.obj", generate_uv_sphere(0.12, 12, 24, Vec3(0, -0.13, 0)));
    write_obj(dir / "folded.obj", folded_handkerchief(2, 4, 0.01, 0.0));
    std::ofstream(dir / "scene.json") << R"({"cloths": [{"mesh": "folded.obj"}],
        "obstacles": [{"mesh": "sphere.obj", "thickness": 0.004}], "collision": {"thickness": 0.004}})";
    auto run = [&](int threads) {
        Simulation sim(load_scene(read_scene(dir / "scene.json")), SimulationOptions{threads});
        int64_t impulses = 0;
        for (int i = 0; i < 40; ++i) {
            const StepStats& s = sim.step();
            impulses += s.collision.collision_impulses + s.collision.proximity_impulses;
        }
        std::ostringstream out;
        write_obj(out, sim.cloth_mesh(0), sim.cloth_state(0).x);
        return std::make_pair(out.str(), impulses);
    };
    const auto one = run(1), two = run(2);
    CHECK(one.second > 0);  // it was in contact
    CHECK(one.first == two.first);
}

TEST_CASE("obstacle poses: keyframes interpolated linearly, held outside their span")
{
    ObstacleSpec o;
    o.keyframes = {Keyframe{1.0, Vec3(0, 0, 0), Vec3(0, 0, 0)}, Keyframe{3.0, Vec3(2, 0, 0), Vec3(0, 90, 0)}};
    CHECK(obstacle_pose(o, 0.0).translation == Vec3(0, 0, 0));
    CHECK(obstacle_pose(o, 2.0).translation.isApprox(Vec3(1, 0, 0)));
    CHECK(obstacle_pose(o, 2.0).rotation.isApprox(Vec3(0, 45, 0)));
    CHECK(obstacle_pose(o, 9.0).translation == Vec3(2, 0, 0));
    // 90 degrees about y takes +x to -z.
    CHECK(apply_pose(Keyframe{0, Vec3::Zero(), Vec3(0, 90, 0)}, Vec3(1, 0, 0)).isApprox(Vec3(0, 0, -1), 1e-12));
    CHECK(obstacle_pose(ObstacleSpec{}, 5.0).translation == Vec3::Zero());
}

TEST_CASE("collision: a keyframed sphere rising into a free sheet carries it, intersection-free")
{
    const std::filesystem::path dir = test::temp_dir("collision-keyframes");
    write_obj(dir / "sphere.obj", generate_uv_sphere(0.1, 10, 20, Vec3(0, -0.3, 0)));
    HandkerchiefOptions sheet;
    sheet.n = 10;
    sheet.size = 0.5;
    Mesh cloth = generate_handkerchief(sheet);
    for (Vec3& p : cloth.x) p = Vec3(p.x(), 0.0, p.y());  // horizontal at y = 0
    write_obj(dir / "sheet.obj", cloth);
    std::ofstream(dir / "scene.json") << R"({"cloths": [{"mesh": "sheet.obj"}],
        "gravity": [0, 0, 0],
        "obstacles": [{"mesh": "sphere.obj", "thickness": 0.004,
                       "keyframes": [{"time": 0, "translation": [0, 0, 0]}, {"time": 1, "translation": [0, 0.4, 0]}]}],
        "collision": {"thickness": 0.004}})";
    const std::vector<Vec3> x = drop_and_check(dir / "scene.json", 60).x;
    double highest = -INFINITY;
    for (const Vec3& p : x) highest = std::max(highest, p.y());
    CHECK(highest > 0.15);  // carried up with the sphere (its top ends at y = 0.2)
}

TEST_CASE("collision: the last resort carries cloth with a moving obstacle instead of holding it in its way")
{
    // No impulse passes and no impact zones (inelastic or rigid): every collision the proximity
    // impulses leave goes straight to the last resort. Holding that cloth
    // at its start of step would let the rising sphere run into it. No
    // contact planes either: since they see a moving obstacle coming, the
    // solve moves this cloth out of the sphere's way and nothing reaches
    // the last resort.
    const std::filesystem::path dir = test::temp_dir("collision-carry");
    write_obj(dir / "sphere.obj", generate_uv_sphere(0.1, 10, 20, Vec3(0, -0.3, 0)));
    write_obj(dir / "folded.obj", folded_handkerchief(2, 5, 0.01, 0.0));
    std::ofstream(dir / "scene.json") << R"({"cloths": [{"mesh": "folded.obj"}],
        "gravity": [0, 0, 0],
        "obstacles": [{"mesh": "sphere.obj", "thickness": 0.004,
                       "keyframes": [{"time": 0, "translation": [0, 0, 0]},
                                     {"time": 1, "translation": [0, 0.6, 0], "rotation": [0, 90, 0]}]}],
        "collision": {"thickness": 0.004, "impulse_iterations": 0, "inelastic_iterations": 0, "zone_iterations": 0,
                      "contact_stiffness": 0}})";
    const DropResult r = drop_and_check(dir / "scene.json", 60);
    MESSAGE("administrative quits: " << r.quits << ", carried vertex-steps: " << r.carried);
    CHECK(r.quits > 0);
    CHECK(r.carried > 0);
}
