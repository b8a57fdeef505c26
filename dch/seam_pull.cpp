#include "dch/seam_pull.hpp"

#include "geometry/predicates.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <span>

namespace finesse {
namespace {

/// A copy's uv fan as a sector form (thesis Appendix A, step 1).
struct Sector {
    int32_t uv = -1;
    Vec2 right, left;         ///< unit vectors along the extreme edges, design uv
    double span = 0;          ///< radians from the right to the left extreme edge
    double sense = 1;         ///< +1 if the panel's uv keeps the triangles' winding counter-clockwise, -1 if mirrored
    int32_t right_world = -1; ///< world vertex at the far end of the right extreme edge
    int32_t left_world = -1;  ///< and of the left one
};

Vec2 rotated(const Vec2& v, double angle)
{
    const double c = std::cos(angle), s = std::sin(angle);
    return {c * v.x() - s * v.y(), s * v.x() + c * v.y()};
}

/// The sector form of uv vertex u's fan: an open chain of its neighbours
/// (topology.uv_fans lists them counter-clockwise in the triangles'
/// winding, from the right extreme to the left). None for a closed fan,
/// a bow tie, or a fan whose design uv is degenerate.
std::optional<Sector> sector_of(const Mesh& mesh, const Topology& topology, int32_t u)
{
    if (!topology.uv_fan_simple[u] || topology.uv_fan_closed[u]) return std::nullopt;
    const std::span<const int32_t> fan = topology.uv_fans[u];
    if (fan.size() < 2) return std::nullopt;
    const Vec2& centre = mesh.uv_original[u];
    const Sign sense = orient2d(centre, mesh.uv_original[fan[0]], mesh.uv_original[fan[1]]);
    if (sense == Sign::ZERO) return std::nullopt;
    Sector s;
    s.uv = u;
    s.sense = sense == Sign::POSITIVE ? 1.0 : -1.0;
    for (std::size_t k = 0; k + 1 < fan.size(); ++k) {
        const Vec2 a = mesh.uv_original[fan[k]] - centre, b = mesh.uv_original[fan[k + 1]] - centre;
        s.span += std::atan2(std::abs(cross2d(a, b)), a.dot(b));
    }
    s.right = (mesh.uv_original[fan.front()] - centre).normalized();
    s.left = (mesh.uv_original[fan.back()] - centre).normalized();
    s.right_world = topology.uv_vertex_world[fan.front()];
    s.left_world = topology.uv_vertex_world[fan.back()];
    return s;
}

/// The copy of `sectors` whose `side` extreme edge ends at world vertex w,
/// other than `self`; -1 if none.
template <class Side>
int find_across(const std::vector<Sector>& sectors, int self, int32_t w, Side side)
{
    for (int i = 0; i < static_cast<int>(sectors.size()); ++i)
        if (i != self && side(sectors[i]) == w) return i;
    return -1;
}

} // namespace

std::optional<std::vector<CompanionMove>> seam_companions(const Mesh& mesh, const Topology& topology,
                                                          int32_t subject, int32_t target)
{
    const int32_t vertex = topology.uv_vertex_world[subject];
    const std::span<const int32_t> copies = topology.world_uv_vertices[vertex];
    if (copies.size() < 2) return std::vector<CompanionMove>{};

    // Step 1: the sector forms, the subject's first. Two copies may lie in
    // one panel (a sleeve sewn into a tube, a dart's legs): their fans are
    // sectors all the same, each in that panel's uv.
    std::vector<Sector> sectors;
    for (const int32_t u : copies) {
        const std::optional<Sector> s = sector_of(mesh, topology, u);
        if (!s) return std::nullopt;
        if (u == subject)
            sectors.insert(sectors.begin(), *s);
        else
            sectors.push_back(*s);
    }
    if (sectors.front().uv != subject) return std::nullopt;

    // The order the panels meet in 3D: across each sector's right extreme
    // edge lies the next sector clockwise, whose left extreme edge is the
    // same world edge; the walk closes when the vertex is inside the
    // garment. On its border the chain also runs counter-clockwise.
    std::vector<int> clockwise, counter_clockwise;
    std::vector<uint8_t> seen(sectors.size(), 0);
    seen[0] = 1;
    bool closed = false;
    for (int at = 0;;) {
        const int next = find_across(sectors, at, sectors[at].right_world, [](const Sector& s) { return s.left_world; });
        if (next == 0) {
            closed = true;
            break;
        }
        if (next < 0 || seen[next]) break;
        seen[next] = 1;
        clockwise.push_back(next);
        at = next;
    }
    if (!closed)
        for (int at = 0;;) {
            const int next = find_across(sectors, at, sectors[at].left_world, [](const Sector& s) { return s.right_world; });
            if (next < 0 || seen[next]) break;
            seen[next] = 1;
            counter_clockwise.push_back(next);
            at = next;
        }
    for (const uint8_t s : seen)
        if (!s) return std::nullopt;  // copies that do not meet the subject's fan around the vertex

    // Step 3: the scale that fills 360 degrees (1 on the border).
    double total = 0;
    for (const Sector& s : sectors) total += s.span;
    const double k = closed ? 2 * std::numbers::pi / total : 1.0;

    // theta_0: the pull's angle from the subject's right extreme edge,
    // counter-clockwise in the winding.
    const Sector& s0 = sectors.front();
    const Vec2 pull = mesh.uv_original[target] - mesh.uv_original[subject];
    const double length = pull.norm();
    if (!(length > 0)) return std::nullopt;
    const Vec2 y0 = pull / length;
    double theta0 = s0.sense * std::atan2(cross2d(s0.right, y0), s0.right.dot(y0));
    if (theta0 < 0) theta0 += 2 * std::numbers::pi;

    // Steps 4-6: in the expanded picture S'_0's right boundary is at angle
    // 0 and the pull at k theta_0 (eqs. A.2, A.3); each other sector sits in
    // its expanded one with equal allowances (eq. A.1). A copy moves at
    // theta_i = k theta_0 - lambda_i from its left extreme edge, lambda_i
    // being that edge's angle in the picture (eqs. A.4, A.5).
    std::vector<CompanionMove> companions;
    const auto place = [&](const Sector& s, double lambda) {
        const double theta = k * theta0 - lambda;
        companions.push_back({s.uv, rotated(s.left, s.sense * theta).normalized(), length});
    };
    double edge = 0;  // the expanded picture's angle reached so far, clockwise
    for (const int i : clockwise) {
        const Sector& s = sectors[i];
        const double allowance = 0.5 * s.span * (k - 1);
        place(s, -edge - allowance);
        edge += k * s.span;
    }
    edge = k * s0.span;  // counter-clockwise from S'_0's left boundary
    for (const int i : counter_clockwise) {
        const Sector& s = sectors[i];
        edge += k * s.span;
        place(s, edge - 0.5 * s.span * (k - 1));
    }
    return companions;
}

std::optional<std::vector<CompanionMove>> dart_companions(const Mesh& mesh, const Topology& topology, int32_t subject,
                                                          int32_t target)
{
    const int32_t panel = topology.panel_of_uv_vertex[subject];
    const std::span<const int32_t> fan = topology.uv_fans[subject];
    std::vector<int32_t> legs;  // the target's world vertex's copies in the subject's fan
    for (const int32_t c : topology.world_uv_vertices[topology.uv_vertex_world[target]])
        if (topology.panel_of_uv_vertex[c] == panel && std::find(fan.begin(), fan.end(), c) != fan.end())
            legs.push_back(c);
    if (legs.size() < 2) return std::nullopt;
    const Vec2& centre = mesh.uv_original[subject];
    const double length = (mesh.uv_original[target] - centre).norm();
    if (!(length > 0)) return std::nullopt;
    std::vector<CompanionMove> companions;
    for (const int32_t c : legs) {
        const Vec2 in = centre - mesh.uv_original[c];
        const double reach = in.norm();
        if (!(reach > 0)) return std::nullopt;
        companions.push_back({c, in / reach, std::min(length, reach)});
    }
    return companions;
}

} // namespace finesse
