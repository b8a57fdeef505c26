#include "dch/esef.hpp"

#include "dch/intersection_analysis.hpp"
#include "dch/m_cch_policy.hpp"
#include "geometry/generate.hpp"
#include "tests/dch/analysis_checks.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>

using namespace finesse;

namespace {

void apply_edits(Mesh& mesh, const std::vector<std::pair<int32_t, Vec2>>& edits)
{
    for (const auto& [u, uv] : edits)
        mesh.uv_current[u] = uv;
}

/// An analysis that finds nothing (every vertex green), sized for `mesh`.
IntersectionAnalysis clean(const Mesh& mesh, const Topology& topology)
{
    IntersectionAnalysis a;
    a.coloring.red_vertices.assign(mesh.x.size(), 0);
    a.coloring.red_edges.assign(topology.edges.size(), 0);
    a.coloring.red_triangles.assign(mesh.triangles.size(), 0);
    return a;
}

/// The m-CCH decision branches the oracle tells apart.
enum MCchBranch { GREEN, RED_GREEN, FAN_ONLY, FAN_AND_FOLD, FOLD, CROSSES, MCCH_BRANCHES };

/// Holds MCchPolicy's decision for every vertex-face pair and a dense sample
/// of edge-edge pairs of `a` against the brute-force model of the policy
/// (the test case below says it in words); counts the pairs per branch in
/// `vf` and `ee`, and the VT finesse pairs checked in `finesses`.
void check_m_cch_oracle(const test::Analyzed& a, int* vf, int* ee, int& finesses)
{
    const Mesh& mesh = a.mesh;
    const Topology& topology = a.topology;
    const IntersectionAnalysis& analysis = a.analysis;
    const Coloring& c = analysis.coloring;
    constexpr double THICKNESS = 0.002, EPS_RG = 0.003;
    MCchPolicy policy(topology, THICKNESS, EPS_RG);
    // Before any coloring: the conventional policy.
    CHECK(policy.vertex_face(0, 0).defended);
    CHECK(policy.vertex_face(0, 0).separation == THICKNESS);
    policy.set_coloring(c, analysis.paths.pairs);

    const std::set<IndexPair> intersecting(analysis.paths.pairs.begin(), analysis.paths.pairs.end());
    const auto intersect = [&](int32_t s, int32_t t) {
        return intersecting.count(IndexPair(std::min(s, t), std::max(s, t))) > 0;
    };
    const auto same_piece = [&](std::initializer_list<int32_t> p, const auto& q) {
        for (const int32_t u : p)
            for (const int32_t w : q)
                if (c.red_piece[u] >= 0 && c.red_piece[u] == c.red_piece[w]) return true;
        return false;
    };
    // Per vertex: its neighbours and its triangles, from the triangle list.
    std::vector<std::set<int32_t>> neighbours(mesh.x.size()), triangles_of(mesh.x.size());
    for (int32_t t = 0; t < mesh.triangle_count(); ++t)
        for (int i = 0; i < 3; ++i) {
            const int32_t v = mesh.triangles[t][i];
            triangles_of[v].insert(t);
            for (int k = 1; k < 3; ++k) neighbours[v].insert(mesh.triangles[t][(i + k) % 3]);
        }
    const auto corner = [&](int32_t t, int32_t v) {
        return std::find(mesh.triangles[t].begin(), mesh.triangles[t].end(), v) != mesh.triangles[t].end();
    };
    const auto green = [&](int32_t v) { return c.red_vertices[v] == 0; };
    const auto red_red = [](bool fan, bool fold) {
        return fan ? (fold ? FAN_AND_FOLD : FAN_ONLY) : fold ? FOLD : CROSSES;
    };
    const auto expect = [&](MCchBranch b, const PairDecision& d) {
        CHECK(d.defended == (b != CROSSES));
        if (b == GREEN || b == FAN_ONLY || b == FAN_AND_FOLD || b == FOLD) {
            CHECK(d.separation == THICKNESS);
            CHECK(d.barrier < 0);
        }
        if (b == RED_GREEN) {
            CHECK(d.separation == EPS_RG);
            CHECK(d.barrier == THICKNESS);
        }
    };

    for (int32_t v = 0; v < mesh.vertex_count(); ++v)
        for (int32_t t = 0; t < mesh.triangle_count(); ++t) {
            if (corner(t, v)) continue;  // collision handling never asks
            const bool red_v = !green(v), red_t = c.red_triangles[t] != 0;
            MCchBranch b = red_v != red_t ? RED_GREEN : red_v ? CROSSES : GREEN;
            if (b == CROSSES) {
                bool fan = false;  // a green corner of t with v for a neighbour
                for (const int32_t l : mesh.triangles[t]) fan |= green(l) && neighbours[l].count(v) > 0;
                bool finesse = false;  // a triangle of v intersects t
                for (const int32_t s : triangles_of[v]) finesse |= intersect(s, t);
                b = red_red(fan, same_piece({v}, mesh.triangles[t]) && !finesse);
            }
            CAPTURE(v);
            CAPTURE(t);
            expect(b, policy.vertex_face(v, t));
            ++vf[b];
        }
    // Every VT finesse pair that the fan rule does not hold may cross: the
    // red end of a piercing edge against the triangle it pierces.
    for (const IntersectionPoint& p : analysis.paths.points)
        for (const int32_t v : topology.edges[p.edge]) {
            bool fan = false;
            for (const int32_t l : mesh.triangles[p.triangle]) fan |= green(l) && neighbours[l].count(v) > 0;
            if (!green(v) && !fan) {
                CHECK_FALSE(policy.vertex_face(v, p.triangle).defended);
                ++finesses;
            }
        }

    // Edge-edge: red edges as the coloring says; the fan rule (a green
    // vertex that is a corner of a triangle of each edge); inside a piece
    // only at the intersection (a triangle of each intersect).
    const int32_t edges = topology.edge_count();
    for (int32_t i = 0; i < edges; i += 3)
        for (int32_t j = 1; j < edges; j += 2) {
            const EdgeKey& ea = topology.edges[i];
            const EdgeKey& eb = topology.edges[j];
            if (ea[0] == eb[0] || ea[0] == eb[1] || ea[1] == eb[0] || ea[1] == eb[1]) continue;
            const bool red_a = c.red_edges[i] != 0, red_b = c.red_edges[j] != 0;
            MCchBranch b = red_a != red_b ? RED_GREEN : red_a ? CROSSES : GREEN;
            if (b == CROSSES) {
                bool fan = false, finesse = false;
                for (const int32_t s : topology.edge_triangles[i])
                    for (const int32_t t : topology.edge_triangles[j]) {
                        finesse |= intersect(s, t);
                        for (const int32_t l : mesh.triangles[s]) fan |= green(l) && corner(t, l);
                    }
                b = red_red(fan, same_piece({ea[0], ea[1]}, eb) && !finesse);
            }
            CAPTURE(i);
            CAPTURE(j);
            // Either orientation of either edge gives the same decision.
            expect(b, policy.edge_edge(ea[0], ea[1], eb[1], eb[0]));
            expect(b, policy.edge_edge(eb[0], eb[1], ea[0], ea[1]));
            ++ee[b];
        }
}

} // namespace

TEST_SUITE("dch/esef")
{
    TEST_CASE("Algorithm 2 on a CLOSED tangle: what starts, what waits, and the scale per step")
    {
        test::Analyzed a = test::analyze(test::tangle(TangleKind::CLOSED, 16));
        Mesh& mesh = a.mesh;
        const Topology& topology = a.topology;
        const IntersectionAnalysis& analysis = a.analysis;
        const Coloring& coloring = analysis.coloring;
        Esef esef(mesh, topology, {0.8, 0.02});

        EsefReport report;
        const std::vector<std::pair<int32_t, Vec2>> edits = esef.update_uv(mesh, analysis, report);
        REQUIRE(!edits.empty());
        CHECK(report.pulls > 0);
        CHECK(report.waits > 0); // adjacent out-most red vertices wait their turn (Case 1)
        CHECK(report.revokes == 0);
        CHECK(report.displaced == static_cast<int64_t>(edits.size()));
        std::set<int32_t> subjects;
        for (const auto& [u, uv] : edits)
            subjects.insert(u); // one uv vertex per world vertex here: ids agree
        // Pull subjects are out-most red vertices or red* edge ends.
        std::set<int32_t> allowed(coloring.out_most_red_vertices.begin(), coloring.out_most_red_vertices.end());
        for (const int32_t t : coloring.red_star_triangles)
            for (const int32_t v : mesh.triangles[t])
                allowed.insert(v);
        for (const int32_t s : subjects)
            CHECK(allowed.count(s));
        // Case 1: no two subjects are neighbours (their fans would interfere).
        for (const auto& e : topology.edges)
            CHECK(!(subjects.count(e[0]) && subjects.count(e[1])));
        // Each subject moved to 0.8 of its design distance from some green
        // neighbour, along the segment to it.
        for (const auto& [u, uv] : edits) {
            CAPTURE(u);
            bool on_segment = false;
            for (const int32_t n : topology.uv_fans[u]) {
                if (coloring.red_vertices[n])
                    continue;
                const Vec2 expected = mesh.uv_original[n] + 0.8 * (mesh.uv_original[u] - mesh.uv_original[n]);
                on_segment |= (uv - expected).norm() < 1e-15;
            }
            CHECK(on_segment);
        }
        apply_edits(mesh, edits);

        // The same analysis again: the same subjects, on the same targets, at 0.64.
        EsefReport second;
        const std::vector<std::pair<int32_t, Vec2>> again = esef.update_uv(mesh, analysis, second);
        CHECK(second.pulls == report.pulls);
        REQUIRE(again.size() == edits.size());
        for (std::size_t k = 0; k < again.size(); ++k) {
            CHECK(again[k].first == edits[k].first);
            const int32_t u = again[k].first;
            // distance to the target shrank by 0.8 again
            const double before = (edits[k].second - mesh.uv_original[u]).norm();
            const double after = (again[k].second - mesh.uv_original[u]).norm();
            CHECK(after > before);
        }
        apply_edits(mesh, again);

        // Once nothing is tangled, revokes bring every uv vertex home, exactly.
        const IntersectionAnalysis none = clean(mesh, topology);
        int steps = 0;
        while (!esef.idle() && steps < 100) {
            EsefReport r;
            apply_edits(mesh, esef.update_uv(mesh, none, r));
            CHECK(r.pulls == 0);
            CHECK(r.revokes > 0);
            ++steps;
        }
        CHECK(esef.idle());
        CHECK(steps <= 3); // 0.64 -> 0.8 -> 1
        CHECK(mesh.uv_current == mesh.uv_original);
    }

    TEST_CASE("pulls stop at the scale floor")
    {
        test::Analyzed a = test::analyze(test::tangle(TangleKind::LL, 16));
        Mesh& mesh = a.mesh;
        const Topology& topology = a.topology;
        const IntersectionAnalysis& analysis = a.analysis;
        EsefOptions options{0.5, 0.1};
        options.max_lag = std::numeric_limits<double>::infinity(); // the world does not follow here
        Esef esef(mesh, topology, options);
        std::vector<std::pair<int32_t, Vec2>> edits;
        for (int k = 0; k < 10; ++k) {
            EsefReport r;
            edits = esef.update_uv(mesh, analysis, r);
            apply_edits(mesh, edits);
        }
        REQUIRE(!edits.empty());
        // 0.5^4 < 0.1: every subject sits at the floor, 0.1 of its design distance.
        for (const auto& [u, uv] : edits) {
            bool at_floor = false;
            for (const int32_t n : topology.uv_fans[u])
                at_floor |= (uv - (mesh.uv_original[n] + 0.1 * (mesh.uv_original[u] - mesh.uv_original[n]))).norm() < 1e-15;
            CHECK(at_floor);
        }
    }

    /// Gamma 0.5 and a floor of 0.1 (reached after 4 steps), 3 steps of
    /// patience there, 20 of rest, and a world that may lag without limit
    /// (the operations hold at the floor only).
    EsefOptions giving_way_quickly()
    {
        EsefOptions options{0.5, 0.1};
        options.patience = 3;
        options.rest_steps = 20;
        options.max_lag = std::numeric_limits<double>::infinity();
        return options;
    }

    TEST_CASE("a hindered operation gives way: revoked after patience steps at the floor then rested")
    {
        // The same analysis every step stands for a tangle that does not
        // move: every operation reaches the floor (0.5^4 < 0.1 after 4
        // steps), holds there 3 steps, gives up on the 8th and is revoked;
        // the operations that waited for its fan then get their turn, and
        // the given-up subjects start again only after resting 20 steps.
        test::Analyzed a = test::analyze(test::tangle(TangleKind::LL, 16));
        Mesh& mesh = a.mesh;
        const IntersectionAnalysis& analysis = a.analysis;
        const EsefOptions options = giving_way_quickly();
        Esef esef(mesh, a.topology, options);
        std::set<int32_t> first_subjects, given_up, later_subjects;
        int gave_up_at = -1;
        for (int step = 1; step <= 30; ++step) {
            CAPTURE(step);
            EsefReport r;
            const auto edits = esef.update_uv(mesh, analysis, r);
            for (const auto& [u, uv] : edits) {
                const double from_home = (uv - mesh.uv_original[u]).norm();
                const double before = (mesh.uv_current[u] - mesh.uv_original[u]).norm();
                if (step == 1)
                    first_subjects.insert(u);
                if (given_up.count(u) && step < gave_up_at + options.rest_steps)
                    CHECK(from_home <= before); // only revoked while resting
                if (gave_up_at > 0 && !first_subjects.count(u) && from_home > before)
                    later_subjects.insert(u);
            }
            if (r.gave_up > 0 && gave_up_at < 0) {
                gave_up_at = step;
                for (const auto& [u, uv] : edits)
                    if ((uv - mesh.uv_original[u]).norm() < (mesh.uv_current[u] - mesh.uv_original[u]).norm())
                        given_up.insert(u);
            }
            apply_edits(mesh, edits);
        }
        CHECK(gave_up_at == 8);
        CHECK(given_up == first_subjects);
        CHECK(!later_subjects.empty()); // the waiting operations got their turn
    }

    TEST_CASE("a subject whose pull gave way starts again toward its next target")
    {
        // As above: every operation gives way on step 8 and its subjects
        // rest 20 steps. A start moves its subject from its design uv to
        // target + gamma (design - target), so the target is 2 uv - design.
        test::Analyzed a = test::analyze(test::tangle(TangleKind::LL, 16));
        Mesh& mesh = a.mesh;
        const Topology& topology = a.topology;
        const IntersectionAnalysis& analysis = a.analysis;
        const EsefOptions options = giving_way_quickly();
        Esef esef(mesh, topology, options);
        std::map<int32_t, std::vector<int32_t>> targets;  // per subject, the target of each start
        for (int step = 1; step <= 32; ++step) {
            EsefReport r;
            const auto edits = esef.update_uv(mesh, analysis, r);
            for (const auto& [u, uv] : edits) {
                if (mesh.uv_current[u] != mesh.uv_original[u]) continue;  // not a start
                const Vec2 target = 2.0 * uv - mesh.uv_original[u];
                int32_t found = -1;
                for (const int32_t n : topology.uv_fans[u])
                    if ((mesh.uv_original[n] - target).norm() < 1e-12) found = n;
                CAPTURE(u);
                CHECK(found >= 0);  // a uv neighbour
                targets[u].push_back(found);
            }
            apply_edits(mesh, edits);
        }
        int restarted = 0, retargeted = 0;
        for (const auto& [u, list] : targets) {
            if (list.size() < 2) continue;
            ++restarted;
            retargeted += list[1] != list[0];
        }
        CHECK(restarted > 0);
        CHECK(retargeted > 0);
    }

    TEST_CASE("an operation holds while the world lags behind the uv, and the hold counts toward patience")
    {
        // The world does not move here, so each subject's world distance to
        // its target stays what it is while the uv shortens by gamma per
        // step. The stretch along the subject's edge is that distance over
        // the current uv distance; at the start, over the design distance.
        // With max_lag it stops growing past max_lag / gamma times the
        // start's (or 1, if the start's is below); without, it grows until
        // the floor.
        const auto largest_stretch = [](double max_lag, int patience, int64_t& lagging, int& gave_up_at) {
            test::Analyzed a = test::analyze(test::tangle(TangleKind::LL, 16));
            Mesh& mesh = a.mesh;
            const Topology& topology = a.topology;
            EsefOptions options{0.5, 0.001};
            options.max_lag = max_lag;
            options.patience = patience;
            Esef esef(mesh, topology, options);
            lagging = 0;
            gave_up_at = -1;
            double largest = 0;
            for (int step = 1; step <= 12; ++step) {
                EsefReport r;
                apply_edits(mesh, esef.update_uv(mesh, a.analysis, r));
                lagging += r.lagging;
                if (r.gave_up > 0 && gave_up_at < 0)
                    gave_up_at = step;
                for (int32_t s = 0; s < mesh.vertex_count(); ++s) {
                    if (mesh.uv_current[s] == mesh.uv_original[s])
                        continue;
                    // The target: the neighbour on whose segment to s the subject sits.
                    for (const int32_t t : topology.uv_fans[s]) {
                        const Vec2 design = mesh.uv_original[s] - mesh.uv_original[t];
                        const Vec2 now = mesh.uv_current[s] - mesh.uv_original[t];
                        if (std::abs(design.x() * now.y() - design.y() * now.x()) > 1e-12 * design.squaredNorm() ||
                            now.dot(design) <= 0)
                            continue;
                        const double world = (mesh.x[s] - mesh.x[t]).norm();
                        largest = std::max(largest, world / now.norm() / std::max(1.0, world / design.norm()));
                    }
                }
            }
            return largest;
        };
        int64_t lagging = 0;
        int gave_up_at = 0;
        const double bounded = largest_stretch(2.0, 100, lagging, gave_up_at);
        CHECK(bounded <= 2.0 / 0.5 * (1 + 1e-12));
        CHECK(bounded > 1.0);
        CHECK(lagging > 0);
        CHECK(gave_up_at < 0);
        const double unbounded = largest_stretch(std::numeric_limits<double>::infinity(), 100, lagging, gave_up_at);
        CHECK(unbounded > 4 * bounded);
        CHECK(lagging == 0);
        // A lagging hold counts toward patience: the operations give way
        // long before the floor (0.5^10 ~ 0.001) could be reached.
        largest_stretch(2.0, 2, lagging, gave_up_at);
        CHECK(gave_up_at > 0);
        CHECK(gave_up_at < 8);
    }

    TEST_CASE("a BLI gives ESEF nothing to do but report it")
    {
        test::Analyzed a = test::analyze(test::tangle(TangleKind::BLI, 16));
        Mesh& mesh = a.mesh;
        const Topology& topology = a.topology;
        const IntersectionAnalysis& analysis = a.analysis;
        Esef esef(mesh, topology, {0.8, 0.02});
        EsefReport r;
        esef.update_uv(mesh, analysis, r);
        CHECK(r.bli_paths == 1);
        CHECK(r.pulls == 0);
    }

    TEST_CASE("bad options are refused")
    {
        const Mesh mesh = generate_handkerchief();
        const Topology topology = Topology::build(mesh);
        CHECK_THROWS(Esef(mesh, topology, {1.0, 0.02}));
        CHECK_THROWS(Esef(mesh, topology, {0.8, 0.0}));
        EsefOptions below_one{0.8, 0.02};
        below_one.max_lag = 0.5;
        CHECK_THROWS(Esef(mesh, topology, below_one));
    }

    TEST_CASE("m-CCH: every vertex-face and a dense sample of edge-edge pairs decided as the current policy says")
    {
        // The oracle models the whole policy of dch/m_cch_policy.hpp and
        // docs/scene-format.md#dch from the coloring alone, by brute force:
        //  - no vertex red: every pair defended at the thickness;
        //  - one primitive red, one green: defended, eps_RG apart over the
        //    conventional barrier;
        //  - both red: defended at the thickness when both lie in the fan of
        //    one green vertex (the fan rule), or when they are in one red
        //    piece away from the intersection (the same-piece rule: not a
        //    VT / EE finesse pair); otherwise they may cross;
        //  - both green: defended at the thickness.
        // Over the rudimentary tangles and an exploded handkerchief every
        // branch is required to occur, the fan rule also where it alone
        // defends a pair (one that the same-piece rule would let cross), so
        // that a policy which lost a rule, or gained one, fails here.
        std::vector<std::pair<std::string, Mesh>> corpus;
        for (const TangleKind kind : {TangleKind::CLOSED, TangleKind::CROSS, TangleKind::EIGHT, TangleKind::LL,
                                      TangleKind::BIBI, TangleKind::BBII})
            corpus.emplace_back(to_string(kind), test::tangle(kind, 16));
        corpus.emplace_back("exploded", generate_exploded_handkerchief());
        int vf[MCCH_BRANCHES] = {}, ee[MCCH_BRANCHES] = {}, finesses = 0;
        for (const auto& [name, mesh] : corpus) {
            CAPTURE(name);
            check_m_cch_oracle(test::analyze(mesh), vf, ee, finesses);
        }
        for (int b = 0; b < MCCH_BRANCHES; ++b) {
            CAPTURE(b);
            CHECK(vf[b] > 0);
            CHECK(ee[b] > 0);
        }
        CHECK(finesses > 0);
    }

    TEST_CASE("m-CCH guard: the red-red pairs at guarded vertices are defended until the next coloring")
    {
        test::Analyzed a = test::analyze(test::tangle(TangleKind::CLOSED, 16));
        const Mesh& mesh = a.mesh;
        const Topology& topology = a.topology;
        const Coloring& c = a.analysis.coloring;
        MCchPolicy policy(topology, 0.002, 0.003);
        policy.set_coloring(c, a.analysis.paths.pairs);
        // The VT finesse pairs (a red end of a piercing edge against the
        // triangle it pierces) all cross before the guard.
        std::vector<std::pair<int32_t, int32_t>> finesses;
        for (const IntersectionPoint& p : a.analysis.paths.points)
            for (const int32_t v : topology.edges[p.edge])
                if (c.red_vertices[v]) finesses.emplace_back(v, p.triangle);
        REQUIRE(finesses.size() > 4);
        for (const auto& [v, t] : finesses) CHECK_FALSE(policy.vertex_face(v, t).defended);

        // Guarding one vertex (no rings) defends exactly the pairs that have
        // it as the vertex or as a corner of the triangle; guarding the
        // other one-ring too adds the pairs of its neighbours.
        const int32_t subject = finesses.front().first;
        CHECK(policy.guard(std::vector<int32_t>{subject}, 0) == 1);
        std::set<int32_t> ring = {subject};
        for (const int32_t t : topology.vertex_triangles[subject])
            for (const int32_t w : mesh.triangles[t]) ring.insert(w);
        const auto touches = [&](int32_t v, int32_t t, const std::set<int32_t>& set) {
            if (set.count(v)) return true;
            return std::any_of(mesh.triangles[t].begin(), mesh.triangles[t].end(),
                               [&](int32_t w) { return set.count(w) > 0; });
        };
        int defended = 0, crossing = 0;
        for (const auto& [v, t] : finesses) {
            const PairDecision d = policy.vertex_face(v, t);
            CHECK(d.defended == touches(v, t, {subject}));
            if (d.defended) CHECK(d.separation == 0.002);
            defended += d.defended;
            crossing += !d.defended;
        }
        CHECK(defended > 0);
        CHECK(crossing > 0);
        CHECK(policy.guard(std::vector<int32_t>{subject}, 1) == static_cast<int64_t>(ring.size()));
        for (const auto& [v, t] : finesses) CHECK(policy.vertex_face(v, t).defended == touches(v, t, ring));
        // Edge-edge pairs: every red-red pair with a guarded end is
        // defended; those of red edges at the subject, against every red edge.
        int edge_pairs = 0;
        for (std::size_t i = 0; i < topology.edges.size(); ++i) {
            const auto& ea = topology.edges[i];
            if (!c.red_edges[i] || (ea[0] != subject && ea[1] != subject)) continue;
            for (std::size_t j = 0; j < topology.edges.size(); ++j) {
                const auto& eb = topology.edges[j];
                if (!c.red_edges[j] || eb[0] == ea[0] || eb[0] == ea[1] || eb[1] == ea[0] || eb[1] == ea[1]) continue;
                CHECK(policy.edge_edge(ea[0], ea[1], eb[0], eb[1]).defended);
                ++edge_pairs;
            }
        }
        CHECK(edge_pairs > 0);
        // Guarding everything defends every red-red pair, and a new
        // coloring lifts every guard.
        CHECK(policy.guard({}, -1) == mesh.vertex_count());
        for (const auto& [v, t] : finesses) CHECK(policy.vertex_face(v, t).defended);
        policy.set_coloring(c, a.analysis.paths.pairs);
        for (const auto& [v, t] : finesses) CHECK_FALSE(policy.vertex_face(v, t).defended);
    }
    TEST_CASE("m-CCH fan rule: red-red pairs in the fan of a green vertex are defended, and only those")
    {
        // A flat 6 x 6 sheet colored by hand: every vertex red but three
        // green ones (the centre, a corner and a boundary vertex), each red
        // vertex a piece of its own (so the inside-one-piece rule does not
        // apply). Brute force over every pair: a red vertex against a
        // triangle is defended exactly when a green corner of the triangle
        // has the vertex for a neighbour; two red edges exactly when both are
        // edges of one green vertex's triangles.
        HandkerchiefOptions o;
        o.n = 6;
        const Mesh mesh = generate_handkerchief(o);
        const Topology topology = Topology::build(mesh);
        const std::vector<int32_t> green = {3 * 7 + 3, 0, 3};
        Coloring c;
        c.red_vertices.assign(mesh.x.size(), 1);
        c.red_piece.resize(mesh.x.size());
        for (std::size_t v = 0; v < mesh.x.size(); ++v) c.red_piece[v] = static_cast<int32_t>(v);
        for (const int32_t g : green) c.red_vertices[g] = 0, c.red_piece[g] = -1;
        for (const EdgeKey& e : topology.edges) c.red_edges.push_back(c.red_vertices[e[0]] || c.red_vertices[e[1]]);
        c.red_triangles.assign(mesh.triangles.size(), 1);
        MCchPolicy policy(topology, 0.002, 0.003);
        policy.set_coloring(c);

        std::vector<std::set<int32_t>> neighbours(green.size());
        std::vector<std::set<std::pair<int32_t, int32_t>>> fan_edges(green.size());
        for (std::size_t k = 0; k < green.size(); ++k)
            for (const int32_t t : topology.vertex_triangles[green[k]])
                for (int i = 0; i < 3; ++i) {
                    const int32_t a = mesh.triangles[t][i], b = mesh.triangles[t][(i + 1) % 3];
                    fan_edges[k].insert({std::min(a, b), std::max(a, b)});
                    if (a != green[k]) neighbours[k].insert(a);
                }
        int defended = 0, crossing = 0;
        for (int32_t v = 0; v < mesh.vertex_count(); ++v) {
            if (!c.red_vertices[v]) continue;
            for (int32_t t = 0; t < mesh.triangle_count(); ++t) {
                const auto& tri = mesh.triangles[t];
                if (std::find(tri.begin(), tri.end(), v) != tri.end()) continue;
                bool in_fan = false;
                for (std::size_t k = 0; k < green.size(); ++k)
                    in_fan |= std::find(tri.begin(), tri.end(), green[k]) != tri.end() && neighbours[k].count(v) > 0;
                const PairDecision d = policy.vertex_face(v, t);
                CAPTURE(v);
                CAPTURE(t);
                CHECK(d.defended == in_fan);
                if (d.defended) CHECK(d.separation == 0.002);
                defended += d.defended;
                crossing += !d.defended;
            }
        }
        CHECK(defended > 0);
        CHECK(crossing > defended);
        int edge_defended = 0;
        for (int32_t i = 0; i < topology.edge_count(); ++i)
            for (int32_t j = 0; j < topology.edge_count(); ++j) {
                const EdgeKey& a = topology.edges[i];
                const EdgeKey& b = topology.edges[j];
                if (a[0] == b[0] || a[0] == b[1] || a[1] == b[0] || a[1] == b[1]) continue;
                if (!c.red_edges[i] || !c.red_edges[j]) continue;  // a green edge is defended anyway
                bool in_fan = false;
                for (std::size_t k = 0; k < green.size(); ++k)
                    in_fan |= fan_edges[k].count({a[0], a[1]}) && fan_edges[k].count({b[0], b[1]});
                CAPTURE(a[0]);
                CAPTURE(a[1]);
                CAPTURE(b[0]);
                CAPTURE(b[1]);
                CHECK(policy.edge_edge(a[0], a[1], b[0], b[1]).defended == in_fan);
                edge_defended += in_fan;
            }
        CHECK(edge_defended > 0);
    }
}

TEST_CASE("m-CCH's predicted fan rule: a finesse pair in a green vertex's fan crosses unless the end positions make the vertex a loop vertex")
{
    // Green vertex g = 0 with two triangles: t = (g, a, b) in the plane
    // z = 0 and s = (g, v, w). v (red) against t (red) is in g's fan, and s
    // intersects t (the analysis says so): a finesse pair.
    Mesh mesh;
    mesh.x = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0.3, 0.3, -0.5), Vec3(-0.2, 0.6, 0.2)};
    mesh.triangles = {{0, 1, 2}, {0, 3, 4}};
    mesh.uv_original = {Vec2(0, 0), Vec2(1, 0), Vec2(0, 1), Vec2(-1, 0), Vec2(0, -1)};
    mesh.uv_current = mesh.uv_original;
    mesh.uv_triangles = mesh.triangles;
    const Topology topology = Topology::build(mesh);
    Coloring coloring;
    coloring.red_vertices = {0, 1, 1, 1, 1};
    coloring.red_piece = {-1, -1, -1, -1, -1};
    coloring.red_edges.assign(topology.edge_count(), 1);
    coloring.red_triangles = {1, 1};
    const std::vector<IndexPair> intersecting = {{0, 1}};
    const int32_t v = 3, t = 0;

    MCchPolicy strict(topology, 0.002, 0.003);
    strict.set_coloring(coloring, intersecting);
    CHECK(strict.vertex_face(v, t).defended);

    MCchPolicy predicted(topology, 0.002, 0.003, FanRule::PREDICTED);
    predicted.set_coloring(coloring, intersecting);
    CHECK(predicted.vertex_face(v, t).defended);  // no end positions yet: as strict
    // At the end positions v and w are both above t's plane: s meets t only
    // at g, so the crossing undoes the intersection without a loop at g.
    std::vector<Vec3> end = mesh.x;
    end[3] = Vec3(0.3, 0.3, 0.5);
    predicted.set_end_positions(end);
    CHECK_FALSE(predicted.vertex_face(v, t).defended);
    CHECK(strict.vertex_face(v, t).defended);
    // The same for an edge pair of the fan: edge (g, v) of s against edge
    // (a, b) of t.
    CHECK_FALSE(predicted.edge_edge(0, 3, 1, 2).defended);
    CHECK(strict.edge_edge(0, 3, 1, 2).defended);
    // At end positions where s still crosses t's plane inside t's corner at
    // g (v below, w above, the crossing ray at g inside t), g would be a
    // loop vertex: defended.
    end[3] = Vec3(0.3, 0.3, -0.5);
    end[4] = Vec3(0.3, 0.3, 0.5);
    predicted.set_end_positions(end);
    CHECK(predicted.vertex_face(v, t).defended);
    CHECK(predicted.edge_edge(0, 3, 1, 2).defended);
    // A pair that is not at an intersection stays defended whatever the end positions.
    MCchPolicy apart(topology, 0.002, 0.003, FanRule::PREDICTED);
    apart.set_coloring(coloring, {});
    end[4] = mesh.x[4];
    end[3] = Vec3(0.3, 0.3, 0.5);
    apart.set_end_positions(end);
    CHECK(apart.vertex_face(v, t).defended);
    CHECK_THROWS_AS(predicted.set_end_positions(std::vector<Vec3>(2)), std::logic_error);
}
