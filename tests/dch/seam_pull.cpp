#include "dch/seam_pull.hpp"

#include "dch/esef.hpp"
#include "dch/intersection_analysis.hpp"
#include "tests/dch/analysis_checks.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <map>
#include <numbers>

using namespace finesse;

namespace {

/// A rigid map of the plane (a rotation, optionally after a mirror, and a
/// translation): a panel's uv as a placement of the flat design.
struct Placement {
    double angle = 0;
    bool mirrored = false;
    Vec2 offset = Vec2::Zero();

    Vec2 linear(const Vec2& p) const
    {
        const Vec2 q = mirrored ? Vec2(-p.x(), p.y()) : p;
        const double c = std::cos(angle), s = std::sin(angle);
        return {c * q.x() - s * q.y(), s * q.x() + c * q.y()};
    }
    Vec2 operator()(const Vec2& p) const { return linear(p) + offset; }
};

/// A flat n x n grid of unit cells (z = 0, counter-clockwise seen from +z)
/// cut into panels by `panel_of(cell centre)`; panel p's uv is the design
/// (the world's x, y) placed by placements[p]. A world vertex on a cut has
/// one uv vertex per panel around it.
Mesh cut_grid(int n, const std::function<int(const Vec2&)>& panel_of, const std::vector<Placement>& placements)
{
    Mesh mesh;
    const auto id = [&](int i, int j) { return j * (n + 1) + i; };
    for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) mesh.x.emplace_back(i, j, 0);
    std::map<std::pair<int32_t, int>, int32_t> uv_of;  // (world vertex, panel) -> uv vertex
    const auto uv = [&](int32_t v, int panel) {
        const auto [it, fresh] = uv_of.try_emplace({v, panel}, mesh.uv_vertex_count());
        if (fresh) {
            const Vec2 p = placements[panel](Vec2(mesh.x[v].x(), mesh.x[v].y()));
            mesh.uv_original.push_back(p);
            mesh.uv_current.push_back(p);
        }
        return it->second;
    };
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const int panel = panel_of(Vec2(i + 0.5, j + 0.5));
            for (const Tri& t : {Tri{id(i, j), id(i + 1, j), id(i + 1, j + 1)}, Tri{id(i, j), id(i + 1, j + 1), id(i, j + 1)}}) {
                mesh.triangles.push_back(t);
                mesh.uv_triangles.push_back({uv(t[0], panel), uv(t[1], panel), uv(t[2], panel)});
            }
        }
    mesh.has_design_uv = true;
    return mesh;
}

int32_t uv_vertex(const Mesh& mesh, const Topology& topology, int32_t world, const Vec2& design_in_panel)
{
    for (int32_t k = topology.world_uv_vertices.offsets[world]; k < topology.world_uv_vertices.offsets[world + 1]; ++k) {
        const int32_t u = topology.world_uv_vertices.ids[k];
        if ((mesh.uv_original[u] - design_in_panel).norm() < 1e-12) return u;
    }
    FAIL("no uv vertex there");
    return -1;
}

/// The uv vertex at world vertex w's corner of its first triangle.
int32_t uv_at(const Mesh& mesh, int32_t w)
{
    for (int32_t t = 0; t < mesh.triangle_count(); ++t)
        for (int k = 0; k < 3; ++k)
            if (mesh.triangles[t][k] == w) return mesh.uv_triangles[t][k];
    return -1;
}

/// A 2 x 2 grid of unit cells whose top row is a dart: world vertex 7 (at
/// (1, 2)) has a second uv vertex for the top right cell, at (1, 2.5), so
/// the two legs from the centre (world 4) to it are sewn.
Mesh dart_grid(int32_t& centre, int32_t& leg, int32_t& other_leg);

double angle_between(const Vec2& a, const Vec2& b)
{
    return std::atan2(std::abs(a.x() * b.y() - a.y() * b.x()), a.dot(b));
}

} // namespace

TEST_CASE("seam pull: on a mesh cut into panels but flat, each copy moves as the uncut panel's point does")
{
    // Three panels meet at world vertex (2, 2): left (x < 2), bottom right
    // and top right; the second is rotated, the third mirrored and rotated.
    const std::vector<Placement> placements = {{}, {0.7, false, Vec2(5, 1)}, {2.1, true, Vec2(-3, 4)}};
    const auto panel_of = [](const Vec2& c) { return c.x() < 2 ? 0 : (c.y() < 2 ? 1 : 2); };
    const Mesh mesh = cut_grid(4, panel_of, placements);
    const Topology topology = Topology::build(mesh);
    const int32_t centre = 2 * 5 + 2, border = 0 * 5 + 2;  // world (2, 2) and (2, 0)

    struct Case {
        int32_t subject_world;
        int panel;
        Vec2 target_design;  // world x, y of the target (a neighbour in that panel)
    };
    for (const Case& c : {Case{centre, 0, {1, 2}}, Case{centre, 0, {1, 1}}, Case{centre, 1, {3, 1}}, Case{centre, 2, {2, 3}},
                          Case{centre, 2, {3, 3}}, Case{border, 0, {1, 1}}, Case{border, 1, {3, 0}}}) {
        CAPTURE(c.subject_world);
        CAPTURE(c.panel);
        const Vec2 s_design(mesh.x[c.subject_world].x(), mesh.x[c.subject_world].y());
        const int32_t subject = uv_vertex(mesh, topology, c.subject_world, placements[c.panel](s_design));
        const int32_t target_world = static_cast<int32_t>(c.target_design.y()) * 5 + static_cast<int32_t>(c.target_design.x());
        const int32_t target = uv_vertex(mesh, topology, target_world, placements[c.panel](c.target_design));
        const auto companions = seam_companions(mesh, topology, subject, target);
        REQUIRE(companions.has_value());
        const int expected_copies = c.subject_world == centre ? 2 : 1;
        REQUIRE(static_cast<int>(companions->size()) == expected_copies);
        // The uncut panel's pull: along the design's (target - subject).
        const Vec2 pull = c.target_design - s_design;
        for (const CompanionMove& m : *companions) {
            int panel = -1;
            for (int p = 0; p < 3; ++p)
                if ((mesh.uv_original[m.uv] - placements[p](s_design)).norm() < 1e-12) panel = p;
            REQUIRE(panel >= 0);
            CHECK(panel != c.panel);
            const Vec2 expected = placements[panel].linear(pull.normalized());
            CHECK((m.direction - expected).norm() < 1e-12);
            CHECK(std::abs(m.length - pull.norm()) < 1e-12);
        }
        // The seam stays welded: moved halfway (scale 0.5), every world edge
        // at the subject has one uv length in every panel that holds it.
        std::map<int32_t, Vec2> moved = {{subject, mesh.uv_original[subject] + 0.5 * pull.norm() * placements[c.panel].linear(pull.normalized())}};
        for (const CompanionMove& m : *companions) moved[m.uv] = mesh.uv_original[m.uv] + 0.5 * m.length * m.direction;
        std::map<int32_t, std::vector<double>> lengths;  // world neighbour -> the edge's uv length in each panel
        for (int32_t t = 0; t < mesh.triangle_count(); ++t)
            for (int k = 0; k < 3; ++k)
                if (mesh.triangles[t][k] == c.subject_world)
                    for (const int other : {1, 2}) {
                        const int32_t u = mesh.uv_triangles[t][k], w = mesh.uv_triangles[t][(k + other) % 3];
                        lengths[mesh.triangles[t][(k + other) % 3]].push_back((moved.at(u) - mesh.uv_original[w]).norm());
                    }
        for (const auto& [neighbour, seen] : lengths)
            for (const double l : seen) CHECK(std::abs(l - seen.front()) < 1e-12);
    }
}

TEST_CASE("seam pull: at a cube's corner the copies move as eqs. A.1-A.5 say")
{
    // Three square panels meet at the corner O, each fan spanning 90
    // degrees: k = 360 / 270. The pull runs along the first panel's
    // diagonal (theta_0 = 45 degrees), so A_R0 = A_L0 = 15 degrees and every
    // other sector gets 15 degrees on each side (eq. A.1). Eq. A.4: the
    // next panel clockwise moves at 15 + 15 + 45 = 75 degrees beyond its
    // left extreme edge, the one it shares with the pulled panel; eq. A.5:
    // the last at 15 + 15 + 90 + 75 = 195 degrees from its left edge, that
    // is 75 degrees beyond its right edge, which it shares with the pulled
    // panel too.
    Mesh mesh;
    mesh.x = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 0}, {0, 1, 1}, {1, 0, 1}};
    enum { O, X, Y, Z, XY, YZ, XZ };
    const std::array<std::array<int32_t, 4>, 3> faces = {{{O, X, XY, Y}, {O, Y, YZ, Z}, {O, Z, XZ, X}}};
    const std::array<Vec2, 4> square = {Vec2(0, 0), Vec2(1, 0), Vec2(1, 1), Vec2(0, 1)};
    for (const auto& f : faces) {
        const int32_t first = mesh.uv_vertex_count();
        for (const Vec2& p : square) {
            mesh.uv_original.push_back(p);
            mesh.uv_current.push_back(p);
        }
        mesh.triangles.push_back({f[0], f[1], f[2]});
        mesh.triangles.push_back({f[0], f[2], f[3]});
        mesh.uv_triangles.push_back({first, first + 1, first + 2});
        mesh.uv_triangles.push_back({first, first + 2, first + 3});
    }
    mesh.has_design_uv = true;
    const Topology topology = Topology::build(mesh);
    const auto companions = seam_companions(mesh, topology, /*subject*/ 0, /*target: XY in panel 0*/ 2);
    REQUIRE(companions.has_value());
    REQUIRE(companions->size() == 2);
    const double degree = std::numbers::pi / 180;
    for (const CompanionMove& m : *companions) {
        // Each companion's fan is its square's corner at O: edges along
        // (1, 0) and (0, 1) of its uv. One of them is the world edge it
        // shares with panel 0 (OX or OY): the direction is 75 degrees from
        // it and 165 from the other, outside the companion's own sector.
        const int panel = m.uv / 4;
        const int32_t shared_world = panel == 1 ? Y : X;  // panel 1 meets panel 0 along OY, panel 2 along OX
        const Vec2 shared = faces[panel][1] == shared_world ? Vec2(1, 0) : Vec2(0, 1);
        const Vec2 other = faces[panel][1] == shared_world ? Vec2(0, 1) : Vec2(1, 0);
        CAPTURE(panel);
        CHECK(std::abs(angle_between(m.direction, shared) - 75 * degree) < 1e-12);
        CHECK(std::abs(angle_between(m.direction, other) - 165 * degree) < 1e-12);
        CHECK(std::abs(m.length - std::sqrt(2.0)) < 1e-12);
    }
}

namespace {

Mesh dart_grid(int32_t& centre, int32_t& leg, int32_t& other_leg)
{
    Mesh dart = cut_grid(2, [](const Vec2&) { return 0; }, {Placement{}});
    centre = uv_at(dart, 4);
    leg = uv_at(dart, 7);
    dart.uv_original.push_back(dart.uv_original[leg] + Vec2(0, 0.5));
    dart.uv_current.push_back(dart.uv_original.back());
    other_leg = dart.uv_vertex_count() - 1;
    for (std::size_t t = 6; t < dart.uv_triangles.size(); ++t)  // the top right cell
        for (int32_t& u : dart.uv_triangles[t])
            if (u == leg) u = other_leg;
    return dart;
}

} // namespace

TEST_CASE("seam pull: one uv vertex has no companions; two copies in one panel pull together")
{
    const Mesh flat = cut_grid(2, [](const Vec2&) { return 0; }, {Placement{}});
    const Topology topology = Topology::build(flat);
    const auto none = seam_companions(flat, topology, uv_at(flat, 4), uv_at(flat, 1));
    REQUIRE(none.has_value());
    CHECK(none->empty());
    CHECK_FALSE(dart_companions(flat, topology, uv_at(flat, 4), uv_at(flat, 1)).has_value());

    int32_t centre = -1, leg = -1, other_leg = -1;
    const Mesh dart = dart_grid(centre, leg, other_leg);
    const Topology dart_topology = Topology::build(dart);
    REQUIRE(dart_topology.panel_of_uv_vertex[leg] == dart_topology.panel_of_uv_vertex[other_leg]);
    // The leg's end (on the world's border): the other copy, in the same
    // panel, moves along with it (k = 1).
    const auto together = seam_companions(dart, dart_topology, leg, centre);
    REQUIRE(together.has_value());
    REQUIRE(together->size() == 1);
    CHECK(together->front().uv == other_leg);
    CHECK(std::abs(together->front().direction.norm() - 1) < 1e-12);
}

TEST_CASE("dart pull: the centre stays and both legs move toward it by the same length (Appendix B)")
{
    int32_t centre = -1, leg = -1, other_leg = -1;
    const Mesh dart = dart_grid(centre, leg, other_leg);
    const Topology topology = Topology::build(dart);
    for (const int32_t target : {leg, other_leg}) {
        const auto legs = dart_companions(dart, topology, centre, target);
        REQUIRE(legs.has_value());
        REQUIRE(legs->size() == 2);
        const double length = (dart.uv_original[target] - dart.uv_original[centre]).norm();
        for (const CompanionMove& c : *legs) {
            CHECK((c.uv == leg || c.uv == other_leg));
            const Vec2 in = dart.uv_original[centre] - dart.uv_original[c.uv];
            CHECK((c.direction - in.normalized()).norm() < 1e-15);
            CHECK(c.length == std::min(length, in.norm()));  // never past the centre
        }
    }
    // A neighbour that is no leg: an ordinary pull.
    CHECK_FALSE(dart_companions(dart, topology, centre, uv_at(dart, 1)).has_value());

    // Through ESEF: with its other neighbours 1 away red, the red centre's
    // nearest green neighbour is the leg at (1, 2); the legs move by
    // gamma's share of that distance, the centre stays.
    Mesh mesh = dart;
    const IntersectionAnalysis analysis = test::colored(mesh, topology, {4, 1, 3, 5}, {4});
    EsefOptions options;
    options.max_lag = std::numeric_limits<double>::infinity();
    Esef esef(mesh, topology, options);
    EsefReport report;
    const auto edits = esef.update_uv(mesh, analysis, report);
    CHECK(report.pulls == 1);
    CHECK(report.dart_pulls == 1);
    CHECK(report.seam_skips == 0);
    std::map<int32_t, Vec2> moved(edits.begin(), edits.end());
    CHECK(moved.count(centre) == 0);
    REQUIRE(moved.count(leg) == 1);
    REQUIRE(moved.count(other_leg) == 1);
    const double step = (1 - options.gamma) * 1.0;
    CHECK(std::abs((moved[other_leg] - dart.uv_original[other_leg]).norm() - step) < 1e-15);
    CHECK(std::abs((moved[leg] - dart.uv_original[leg]).norm() - step) < 1e-15);
}

TEST_CASE("seam pull through ESEF: a red vertex on a seam moves with its copies, and the seam keeps one length")
{
    const std::vector<Placement> placements = {{}, {0.7, false, Vec2(5, 1)}, {2.1, true, Vec2(-3, 4)}};
    const auto panel_of = [](const Vec2& c) { return c.x() < 2 ? 0 : (c.y() < 2 ? 1 : 2); };
    Mesh mesh = cut_grid(4, panel_of, placements);
    const Topology topology = Topology::build(mesh);
    const int32_t centre = 2 * 5 + 2;
    const IntersectionAnalysis analysis = test::colored(mesh, topology, {centre}, {centre});
    EsefOptions options;
    options.max_lag = std::numeric_limits<double>::infinity();
    Esef esef(mesh, topology, options);
    for (int step = 0; step < 3; ++step) {
        EsefReport report;
        const auto edits = esef.update_uv(mesh, analysis, report);
        CHECK(report.pulls == 1);
        CHECK(report.seam_pulls == 1);
        CHECK(edits.size() == 3);  // the three copies of the red vertex
        for (const auto& [u, uv] : edits) {
            CHECK(topology.uv_vertex_world[u] == centre);
            mesh.uv_current[u] = uv;
        }
        // Every world edge at the red vertex has one uv length in the
        // panels that hold it (the seam stays welded in the rest shape).
        std::map<int32_t, std::vector<double>> lengths;
        for (int32_t t = 0; t < mesh.triangle_count(); ++t)
            for (int k = 0; k < 3; ++k)
                if (mesh.triangles[t][k] == centre)
                    for (const int other : {1, 2})
                        lengths[mesh.triangles[t][(k + other) % 3]].push_back(
                            (mesh.uv_current[mesh.uv_triangles[t][k]] - mesh.uv_current[mesh.uv_triangles[t][(k + other) % 3]]).norm());
        for (const auto& [neighbour, seen] : lengths)
            for (const double l : seen) CHECK(std::abs(l - seen.front()) < 1e-12);
    }
}
