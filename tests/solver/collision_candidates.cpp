#include "geometry/distance.hpp"
#include "geometry/generate.hpp"
#include "geometry/random.hpp"
#include "solver/collision_candidates.hpp"
#include "tests/support.hpp"

#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <set>

using namespace finesse;

namespace {

/// A crumpled sheet (a handkerchief with every vertex thrown a little) over
/// a sphere, in the collision numbering: cloth vertices and triangles first.
struct Fixture {
    std::vector<Tri> triangles;
    int32_t cloth_triangles = 0, cloth_vertices = 0;
    std::vector<Vec3> x0;
    std::vector<double> inverse_mass;
};

Fixture crumpled_sheet_over_sphere(uint64_t seed)
{
    Random random(seed);
    HandkerchiefOptions o;
    o.n = 10;
    o.size = 0.2;
    const Mesh sheet = generate_handkerchief(o);
    const Mesh sphere = generate_uv_sphere(0.05, 6, 10, Vec3(0.1, 0.1, -0.052));
    Fixture f;
    f.triangles = sheet.triangles;
    f.cloth_triangles = sheet.triangle_count();
    f.cloth_vertices = sheet.vertex_count();
    for (const Vec3& p : sheet.x) f.x0.push_back(Vec3(p.x(), p.y(), 0.0) + random.vec3(-0.004, 0.004));
    for (Tri t : sphere.triangles) {
        for (int32_t& v : t) v += f.cloth_vertices;
        f.triangles.push_back(t);
    }
    f.x0.insert(f.x0.end(), sphere.x.begin(), sphere.x.end());
    f.inverse_mass.assign(f.x0.size(), 1.0);
    std::fill(f.inverse_mass.begin() + f.cloth_vertices, f.inverse_mass.end(), 0.0);
    f.inverse_mass[0] = 0.0;  // a pinned corner
    return f;
}

std::vector<Vec3> moved(const Fixture& f, Random& random, double step)
{
    std::vector<Vec3> x1 = f.x0;
    for (int32_t i = 0; i < f.cloth_vertices; ++i)
        if (f.inverse_mass[i] > 0) x1[i] += random.vec3(-step, step);
    return x1;
}

/// Where a vertex's end position may go without the list growing: a free
/// cloth vertex's motion box grown by the allowance, anything else's motion.
Aabb reach(int32_t i, const Fixture& f, const std::vector<Vec3>& x1, double cloth_inflation, bool motion_only)
{
    const std::array<Vec3, 2> motion{f.x0[i], x1[i]};
    if (motion_only || i >= f.cloth_vertices || !(f.inverse_mass[i] > 0)) return bounding_box(motion);
    return bounding_box(motion, CollisionCandidates::BASE_REACH_ALLOWANCE * cloth_inflation);
}

/// A primitive's box: its cloth vertices' reaches (cloth primitives), or
/// its motion (obstacle primitives, and any primitive if `motion_only`),
/// grown by `inflation`.
Aabb primitive_box(std::initializer_list<int32_t> ids, const Fixture& f, const std::vector<Vec3>& x1,
                   double cloth_inflation, double inflation, bool motion_only)
{
    if (motion_only || *ids.begin() >= f.cloth_vertices) {
        std::vector<Vec3> p;
        for (const int32_t i : ids) {
            p.push_back(f.x0[i]);
            p.push_back(x1[i]);
        }
        return bounding_box(p, inflation);
    }
    Aabb box = reach(*ids.begin(), f, x1, cloth_inflation, false);
    for (const int32_t i : ids) {
        const Aabb r = reach(i, f, x1, cloth_inflation, false);
        box = {box.lo.cwiseMin(r.lo), box.hi.cwiseMax(r.hi)};
    }
    const std::array<Vec3, 2> corners{box.lo, box.hi};
    return bounding_box(corners, inflation);
}

/// Every vertex-face and edge-edge pair, tested one by one: a candidate if
/// its two primitives' boxes overlap (cloth boxes their vertices' reaches
/// grown by half the thickness, obstacle boxes their motion grown by the
/// rest of the obstacle thickness), as CollisionCandidates promises, with
/// the same exclusions. With `motion_only`, cloth boxes hold just the
/// motion x0 -> x1: the pairs the list must hold whatever the reaches.
std::set<std::pair<bool, std::array<int32_t, 4>>> brute_force(const Fixture& f, const std::vector<Vec3>& x1,
                                                              double thickness, double obstacle_thickness,
                                                              bool motion_only = false)
{
    const double cloth = 0.5 * thickness, obstacle = std::max(0.0, obstacle_thickness - cloth);
    const auto is_cloth = [&](int32_t v) { return v < f.cloth_vertices; };
    std::set<std::pair<bool, std::array<int32_t, 4>>> out;
    const auto n = static_cast<int32_t>(f.x0.size());
    for (int32_t p = 0; p < n; ++p)
        for (int32_t t = 0; t < static_cast<int32_t>(f.triangles.size()); ++t) {
            const Tri& tri = f.triangles[t];
            const bool cloth_t = t < f.cloth_triangles;
            if (!is_cloth(p) && !cloth_t) continue;
            if (p == tri[0] || p == tri[1] || p == tri[2]) continue;
            const std::array<int32_t, 4> v{p, tri[0], tri[1], tri[2]};
            if (f.inverse_mass[v[0]] + f.inverse_mass[v[1]] + f.inverse_mass[v[2]] + f.inverse_mass[v[3]] == 0) continue;
            const Aabb a = primitive_box({p}, f, x1, cloth, is_cloth(p) ? cloth : obstacle, motion_only);
            const Aabb b = primitive_box({tri[0], tri[1], tri[2]}, f, x1, cloth, cloth_t ? cloth : obstacle, motion_only);
            if (a.overlaps(b)) out.insert({true, v});
        }
    std::set<EdgeKey> edges;
    for (const Tri& t : f.triangles)
        for (int k = 0; k < 3; ++k) edges.insert(edge_key(t[k], t[(k + 1) % 3]));
    for (auto i = edges.begin(); i != edges.end(); ++i)
        for (auto j = std::next(i); j != edges.end(); ++j) {
            const EdgeKey &a = *i, &b = *j;
            const bool cloth_a = is_cloth(a[0]), cloth_b = is_cloth(b[0]);
            if (!cloth_a && !cloth_b) continue;
            if (a[0] == b[0] || a[0] == b[1] || a[1] == b[0] || a[1] == b[1]) continue;
            const std::array<int32_t, 4> v{a[0], a[1], b[0], b[1]};
            if (f.inverse_mass[v[0]] + f.inverse_mass[v[1]] + f.inverse_mass[v[2]] + f.inverse_mass[v[3]] == 0) continue;
            const Aabb ba = primitive_box({a[0], a[1]}, f, x1, cloth, cloth_a ? cloth : obstacle, motion_only);
            const Aabb bb = primitive_box({b[0], b[1]}, f, x1, cloth, cloth_b ? cloth : obstacle, motion_only);
            if (ba.overlaps(bb)) out.insert({false, v});
        }
    return out;
}

std::set<std::pair<bool, std::array<int32_t, 4>>> as_set(const std::vector<CollisionCandidate>& candidates)
{
    std::set<std::pair<bool, std::array<int32_t, 4>>> out;
    for (const CollisionCandidate& c : candidates) out.insert({c.vertex_face, c.v});
    return out;
}

constexpr double THICKNESS = 0.004, OBSTACLE_THICKNESS = 0.003;

/// The fixture's broad phase, started on the motion x0 -> x1.
/// Moves the ends of `count` random free cloth vertices by up to 3 cm
/// (beyond their boxes), as impulses and zones do; returns them sorted.
std::vector<int32_t> move_far(const Fixture& f, Random& random, int32_t count, std::vector<Vec3>& x1)
{
    std::vector<int32_t> out;
    for (int k = 0; k < count; ++k) {
        const auto i = static_cast<int32_t>(1 + random.next() % (f.cloth_vertices - 1));
        x1[i] += random.vec3(-0.03, 0.03);
        out.push_back(i);
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
}

CollisionCandidates started(const Fixture& f, const std::vector<Vec3>& x1, const PairPolicy& policy)
{
    CollisionCandidates broad_phase(f.triangles, f.cloth_triangles, f.cloth_vertices, THICKNESS, OBSTACLE_THICKNESS);
    broad_phase.start_step(f.x0, x1, f.inverse_mass, policy);
    return broad_phase;
}

} // namespace

TEST_CASE("collision candidates: the step's pairs equal brute force over primitive boxes, each once")
{
    for (uint64_t seed = 1; seed <= 4; ++seed) {
        CAPTURE(seed);
        const Fixture f = crumpled_sheet_over_sphere(seed);
        Random random(100 + seed);
        const std::vector<Vec3> x1 = moved(f, random, 0.01);
        CollisionCandidates broad_phase(f.triangles, f.cloth_triangles, f.cloth_vertices, THICKNESS, OBSTACLE_THICKNESS);
        broad_phase.start_step(f.x0, x1, f.inverse_mass, DefaultPairPolicy(THICKNESS));
        const std::vector<CollisionCandidate>& c = broad_phase.candidates();
        CHECK(as_set(c).size() == c.size());  // no pair twice
        const auto expected = brute_force(f, x1, THICKNESS, OBSTACLE_THICKNESS);
        CHECK(as_set(c) == expected);
        CHECK(expected.size() > 100);
        for (const CollisionCandidate& k : c) {
            const bool body = *std::max_element(k.v.begin(), k.v.end()) >= f.cloth_vertices;
            CHECK(k.separation == (body ? OBSTACLE_THICKNESS : THICKNESS));
        }
    }
}

TEST_CASE("collision candidates: ends moved within the allowance of their motion's box grow nothing and lose no pair")
{
    const Fixture f = crumpled_sheet_over_sphere(5);
    Random random(50);
    std::vector<Vec3> x1 = moved(f, random, 0.02);
    const DefaultPairPolicy policy(THICKNESS);
    CollisionCandidates broad_phase = started(f, x1, policy);
    const double allowance = 0.99 * CollisionCandidates::BASE_REACH_ALLOWANCE * 0.5 * THICKNESS;
    std::vector<int32_t> all;
    for (int32_t i = 0; i < f.cloth_vertices; ++i) {
        if (!(f.inverse_mass[i] > 0)) continue;
        const Vec3 lo = f.x0[i].cwiseMin(x1[i]) - Vec3::Constant(allowance);
        const Vec3 hi = f.x0[i].cwiseMax(x1[i]) + Vec3::Constant(allowance);
        for (int k = 0; k < 3; ++k) x1[i][k] = random.uniform(lo[k], hi[k]);
        all.push_back(i);
    }
    CHECK(broad_phase.update(all, f.x0, x1, f.inverse_mass, policy) == 0);
    CHECK(broad_phase.report().grown_primitives == 0);
    const auto have = as_set(broad_phase.candidates());
    const auto need = brute_force(f, x1, THICKNESS, OBSTACLE_THICKNESS, true);
    CHECK(std::includes(have.begin(), have.end(), need.begin(), need.end()));
}

TEST_CASE("collision candidates: pair order puts the updates' additions where a start with them has them")
{
    // The response works through pairs in pair order so that its result does
    // not depend on when the broad phase found a pair. Additions come after
    // the start's candidates in the list; in pair order each must sit where
    // a step started with the final ends lists it, relative to every pair
    // the two lists share.
    const Fixture f = crumpled_sheet_over_sphere(9);
    Random random(90);
    std::vector<Vec3> x1 = moved(f, random, 0.005);
    const DefaultPairPolicy policy(THICKNESS);
    CollisionCandidates broad_phase = started(f, x1, policy);
    const std::size_t start_count = broad_phase.candidates().size();
    for (int pass = 0; pass < 3; ++pass) broad_phase.update(move_far(f, random, 12, x1), f.x0, x1, f.inverse_mass, policy);
    const std::vector<CollisionCandidate>& list = broad_phase.candidates();
    REQUIRE(list.size() > start_count);
    std::vector<int32_t> order(list.size());
    std::iota(order.begin(), order.end(), 0);
    broad_phase.sort_in_pair_order(order);
    CHECK(!std::is_sorted(order.begin(), order.end()));  // some addition moved forward

    const CollisionCandidates fresh = started(f, x1, policy);
    const auto key = [](const CollisionCandidate& c) { return std::make_pair(c.vertex_face, c.v); };
    std::map<std::pair<bool, std::array<int32_t, 4>>, std::size_t> rank;
    for (std::size_t k = 0; k < fresh.candidates().size(); ++k) rank[key(fresh.candidates()[k])] = k;
    std::vector<std::size_t> ranks;
    std::size_t shared_additions = 0;
    for (const int32_t k : order) {
        const auto found = rank.find(key(list[k]));
        if (found == rank.end()) continue;
        ranks.push_back(found->second);
        shared_additions += static_cast<std::size_t>(k) >= start_count;
    }
    CHECK(shared_additions > 0);
    CHECK(ranks.size() > start_count / 2);
    CHECK(std::is_sorted(ranks.begin(), ranks.end()));
}

TEST_CASE("collision candidates: after the response moves end positions, the list holds every pair brute force finds")
{
    const Fixture f = crumpled_sheet_over_sphere(7);
    Random random(70);
    std::vector<Vec3> x1 = moved(f, random, 0.005);
    const DefaultPairPolicy policy(THICKNESS);
    CollisionCandidates broad_phase = started(f, x1, policy);
    std::size_t added = 0;
    int32_t requeries = 0;
    for (int pass = 0; pass < 6; ++pass) {
        CAPTURE(pass);
        // Move a few vertices far (beyond their boxes), as impulses and zones
        // do; every third pass a third of them, as in a dense tangle, where
        // the update queries the rebuilt trees whole.
        const int32_t count = pass % 3 == 2 ? f.cloth_vertices / 3 : 6;
        const std::vector<int32_t> moved_vertices = move_far(f, random, count, x1);
        added += broad_phase.update(moved_vertices, f.x0, x1, f.inverse_mass, policy);
        CHECK(broad_phase.report().requeries == requeries + (count > 6 ? 1 : 0));
        requeries = broad_phase.report().requeries;
        const auto have = as_set(broad_phase.candidates());
        CHECK(have.size() == broad_phase.candidates().size());  // no pair twice
        const auto need = brute_force(f, x1, THICKNESS, OBSTACLE_THICKNESS, true);
        CHECK(std::includes(have.begin(), have.end(), need.begin(), need.end()));
        // Every candidate of a vertex is listed under it.
        for (const int32_t v : moved_vertices) {
            std::size_t listed = 0, holding = 0;
            broad_phase.for_each_of_vertex(v, [&](int32_t) { ++listed; });
            for (const CollisionCandidate& c : broad_phase.candidates())
                holding += std::count(c.v.begin(), c.v.end(), v) > 0;
            CHECK(listed == holding);
        }
    }
    CHECK(added > 0);
    CHECK(broad_phase.report().grown_primitives > 0);
    CHECK(requeries == 2);
}

TEST_CASE("collision candidates: obstacle trees prepared before the step give the step's own candidates")
{
    // The step graph builds a moving obstacle's trees beside the cloth's
    // solve; the candidates must be those start_step finds by itself, and
    // the build is counted once, in the step it serves.
    const Fixture f = crumpled_sheet_over_sphere(3);
    Random random(31);
    const std::vector<Vec3> x1 = moved(f, random, 0.01);
    std::vector<Vec3> lifted = x1;
    for (std::size_t i = f.cloth_vertices; i < lifted.size(); ++i) lifted[i].z() += 0.002;
    const DefaultPairPolicy policy(THICKNESS);
    CollisionCandidates alone(f.triangles, f.cloth_triangles, f.cloth_vertices, THICKNESS, OBSTACLE_THICKNESS);
    CollisionCandidates prepared(f.triangles, f.cloth_triangles, f.cloth_vertices, THICKNESS, OBSTACLE_THICKNESS);
    const auto obstacles = [&](const std::vector<Vec3>& x) { return std::span(x).subspan(f.cloth_vertices); };
    for (const std::vector<Vec3>* end : std::array<const std::vector<Vec3>*, 3>{&x1, &lifted, &x1}) {
        alone.start_step(f.x0, *end, f.inverse_mass, policy);
        prepared.prepare_obstacles(obstacles(f.x0), obstacles(*end));
        prepared.start_step(f.x0, *end, f.inverse_mass, policy);
        CHECK(prepared.candidates() == alone.candidates());
        CHECK(prepared.report().obstacle_trees_built == 3);
        CHECK(alone.report().obstacle_trees_built == 3);
    }
    // Too few obstacle positions for the obstacle triangles: a broken contract.
    CHECK_THROWS_AS(prepared.prepare_obstacles(obstacles(f.x0).first(3), obstacles(x1).first(3)), std::logic_error);
}

TEST_CASE("collision candidates: a static obstacle's trees are kept, a moving one's rebuilt; the same pairs with 1 and 2 threads")
{
    const Fixture f = crumpled_sheet_over_sphere(3);
    Random random(30);
    const std::vector<Vec3> x1 = moved(f, random, 0.01);
    CollisionCandidates broad_phase(f.triangles, f.cloth_triangles, f.cloth_vertices, THICKNESS, OBSTACLE_THICKNESS);
    const DefaultPairPolicy policy(THICKNESS);
    broad_phase.start_step(f.x0, x1, f.inverse_mass, policy);
    CHECK(broad_phase.report().obstacle_trees_built == 3);
    const std::vector<CollisionCandidate> first = broad_phase.candidates();
    broad_phase.start_step(f.x0, x1, f.inverse_mass, policy);
    CHECK(broad_phase.report().obstacle_trees_built == 0);
    CHECK(broad_phase.candidates() == first);
    std::vector<Vec3> lifted = x1;
    for (std::size_t i = f.cloth_vertices; i < lifted.size(); ++i) lifted[i].z() += 0.001;
    broad_phase.start_step(f.x0, lifted, f.inverse_mass, policy);
    CHECK(broad_phase.report().obstacle_trees_built == 3);
    CHECK(as_set(broad_phase.candidates()) == brute_force(f, lifted, THICKNESS, OBSTACLE_THICKNESS));
    for (const int threads : {1, 2}) {
        const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
        CollisionCandidates fresh(f.triangles, f.cloth_triangles, f.cloth_vertices, THICKNESS, OBSTACLE_THICKNESS);
        fresh.start_step(f.x0, x1, f.inverse_mass, policy);
        CHECK(fresh.candidates() == first);
    }
}
