#include "geometry/validate.hpp"

#include "geometry/error.hpp"
#include "geometry/topology.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace finesse {
namespace {

std::string str(double v)
{
    std::ostringstream os;
    os.precision(6);
    os << v;
    return os.str();
}

struct Checker {
    const Mesh& mesh;
    const ValidateOptions& options;
    ValidationReport report;

    void add(Severity s, IssueCode c, Element e, int32_t i, std::string msg, int32_t i2 = -1)
    {
        report.issues.push_back({s, c, e, i, i2, std::move(msg)});
    }

    bool indices()
    {
        bool ok = true;
        if (mesh.uv_triangles.size() != mesh.triangles.size()) {
            add(Severity::ERROR, IssueCode::INDEX_OUT_OF_RANGE, Element::TRIANGLE, 0,
                "mesh has " + std::to_string(mesh.triangles.size()) + " triangles but " +
                    std::to_string(mesh.uv_triangles.size()) + " uv triangles");
            return false;
        }
        for (int32_t t = 0; t < mesh.triangle_count(); ++t)
            for (int k = 0; k < 3; ++k) {
                const int32_t v = mesh.triangles[t][k], u = mesh.uv_triangles[t][k];
                if (v < 0 || v >= mesh.vertex_count()) {
                    add(Severity::ERROR, IssueCode::INDEX_OUT_OF_RANGE, Element::TRIANGLE, t,
                        "triangle " + std::to_string(t) + ": vertex index " + std::to_string(v) +
                            " out of range (" + std::to_string(mesh.vertex_count()) + " vertices)");
                    ok = false;
                }
                if (u < 0 || u >= mesh.uv_vertex_count()) {
                    add(Severity::ERROR, IssueCode::INDEX_OUT_OF_RANGE, Element::TRIANGLE, t,
                        "triangle " + std::to_string(t) + ": uv vertex index " + std::to_string(u) +
                            " out of range (" + std::to_string(mesh.uv_vertex_count()) + " uv vertices)");
                    ok = false;
                }
            }
        for (int32_t t = 0; t < static_cast<int32_t>(mesh.triangle_group.size()); ++t)
            if (mesh.triangle_group[t] < -1 || mesh.triangle_group[t] >= static_cast<int32_t>(mesh.groups.size())) {
                add(Severity::ERROR, IssueCode::INDEX_OUT_OF_RANGE, Element::TRIANGLE, t,
                    "triangle " + std::to_string(t) + ": group index " + std::to_string(mesh.triangle_group[t]) +
                        " out of range (" + std::to_string(mesh.groups.size()) + " groups)");
                ok = false;
            }
        if (mesh.uv_current.size() != mesh.uv_original.size()) {
            add(Severity::ERROR, IssueCode::INDEX_OUT_OF_RANGE, Element::UV_VERTEX, 0,
                "mesh has " + std::to_string(mesh.uv_original.size()) + " original but " +
                    std::to_string(mesh.uv_current.size()) + " current uv vertices");
            ok = false;
        }
        return ok;
    }

    void finite()
    {
        for (int32_t v = 0; v < mesh.vertex_count(); ++v)
            if (!mesh.x[v].allFinite())
                add(Severity::ERROR, IssueCode::NOT_FINITE, Element::VERTEX, v,
                    "vertex " + std::to_string(v) + ": position is not finite");
        for (int32_t u = 0; u < mesh.uv_vertex_count(); ++u)
            if (!mesh.uv_original[u].allFinite() || !mesh.uv_current[u].allFinite())
                add(Severity::ERROR, IssueCode::NOT_FINITE, Element::UV_VERTEX, u,
                    "uv vertex " + std::to_string(u) + ": uv is not finite");
    }

    /// area / (longest edge)^2 of a triangle with finite corners.
    template <class V>
    static double area_ratio(const V& a, const V& b, const V& c, double twice_area)
    {
        const double longest = std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
        return longest > 0.0 ? 0.5 * twice_area / longest : 0.0;
    }

    void degenerate()
    {
        for (int32_t t = 0; t < mesh.triangle_count(); ++t) {
            const Tri& w = mesh.triangles[t];
            const Tri& u = mesh.uv_triangles[t];
            if (w[0] == w[1] || w[1] == w[2] || w[2] == w[0]) {
                add(Severity::ERROR, IssueCode::DEGENERATE_TRIANGLE, Element::TRIANGLE, t,
                    "triangle " + std::to_string(t) + ": repeated vertex");
            } else {
                const Vec3 &a = mesh.x[w[0]], &b = mesh.x[w[1]], &c = mesh.x[w[2]];
                // A corner that is not finite is reported as NOT_FINITE instead.
                const bool finite = a.allFinite() && b.allFinite() && c.allFinite();
                const double r = finite ? area_ratio(a, b, c, (b - a).cross(c - a).norm()) : 1.0;
                if (r <= options.degenerate_area_ratio)
                    add(Severity::ERROR, IssueCode::DEGENERATE_TRIANGLE, Element::TRIANGLE, t,
                        "triangle " + std::to_string(t) + ": degenerate world triangle (area/edge^2 " + str(r) + ")");
            }
            if (!mesh.has_design_uv) continue;  // a derived projection has no design to check
            if (u[0] == u[1] || u[1] == u[2] || u[2] == u[0]) {
                add(Severity::ERROR, IssueCode::DEGENERATE_UV_TRIANGLE, Element::TRIANGLE, t,
                    "triangle " + std::to_string(t) + ": repeated uv vertex");
            } else {
                const Vec2 &a = mesh.uv_original[u[0]], &b = mesh.uv_original[u[1]], &c = mesh.uv_original[u[2]];
                const bool finite = a.allFinite() && b.allFinite() && c.allFinite();
                const Vec2 ab = b - a, ac = c - a;
                const double r = finite ? area_ratio(a, b, c, std::abs(cross2d(ab, ac))) : 1.0;
                if (r <= options.degenerate_area_ratio)
                    add(Severity::ERROR, IssueCode::DEGENERATE_UV_TRIANGLE, Element::TRIANGLE, t,
                        "triangle " + std::to_string(t) + ": degenerate uv triangle (area/edge^2 " + str(r) + ")");
            }
        }
    }

    void duplicates()
    {
        std::vector<std::pair<Tri, int32_t>> sorted;
        sorted.reserve(mesh.triangles.size());
        for (int32_t t = 0; t < mesh.triangle_count(); ++t) {
            Tri c = mesh.triangles[t];
            std::sort(c.begin(), c.end());
            sorted.emplace_back(c, t);
        }
        std::sort(sorted.begin(), sorted.end());
        for (std::size_t i = 1; i < sorted.size(); ++i)
            if (sorted[i].first == sorted[i - 1].first)
                add(Severity::ERROR, IssueCode::DUPLICATE_TRIANGLE, Element::TRIANGLE, sorted[i].second,
                    "triangle " + std::to_string(sorted[i].second) + ": same vertices as triangle " +
                        std::to_string(sorted[i - 1].second));
    }

    bool uv_ownership()
    {
        std::vector<int32_t> owner(mesh.uv_vertex_count(), -1);
        std::vector<uint8_t> reported(mesh.uv_vertex_count(), 0);
        bool ok = true;
        for (int32_t t = 0; t < mesh.triangle_count(); ++t)
            for (int k = 0; k < 3; ++k) {
                const int32_t u = mesh.uv_triangles[t][k], w = mesh.triangles[t][k];
                if (owner[u] < 0) owner[u] = w;
                if (owner[u] != w && !reported[u]) {
                    reported[u] = 1;
                    ok = false;
                    add(Severity::ERROR, IssueCode::UV_VERTEX_SHARED, Element::UV_VERTEX, u,
                        "uv vertex " + std::to_string(u) + ": used by world vertices " + std::to_string(owner[u]) +
                            " and " + std::to_string(w));
                }
            }
        return ok;
    }

    void topological()
    {
        Topology topo;
        try {
            topo = Topology::build(mesh);
        } catch (const Error& e) {  // a crease on a pair of vertices that is no edge
            add(Severity::ERROR, IssueCode::INDEX_OUT_OF_RANGE, Element::EDGE, 0, e.what());
            return;
        }
        for (int32_t e : topo.non_manifold_edges) {
            const auto [a, b] = topo.edges[e];
            add(Severity::ERROR, IssueCode::NON_MANIFOLD_EDGE, Element::EDGE, a,
                "edge (" + std::to_string(a) + ", " + std::to_string(b) + "): non-manifold, " +
                    std::to_string(topo.edge_triangles[e].size()) + " triangles",
                b);
        }

        // uv orientation: the panel's majority sign wins (ties: counter-clockwise).
        std::vector<int> sign(mesh.triangles.size(), 0);
        if (!mesh.has_design_uv) sign.clear();
        std::vector<int64_t> balance(topo.panel_count, 0);
        for (int32_t t = 0; t < static_cast<int32_t>(sign.size()); ++t) {
            const Tri& u = mesh.uv_triangles[t];
            const Vec2 ab = mesh.uv_original[u[1]] - mesh.uv_original[u[0]];
            const Vec2 ac = mesh.uv_original[u[2]] - mesh.uv_original[u[0]];
            const double cross = cross2d(ab, ac);
            sign[t] = cross > 0 ? 1 : cross < 0 ? -1 : 0;
            balance[topo.panel_of_triangle[t]] += sign[t];
        }
        for (int32_t t = 0; t < static_cast<int32_t>(sign.size()); ++t) {
            const int majority = balance[topo.panel_of_triangle[t]] >= 0 ? 1 : -1;
            if (sign[t] == -majority)
                add(Severity::ERROR, IssueCode::INCONSISTENT_UV_ORIENTATION, Element::TRIANGLE, t,
                    "triangle " + std::to_string(t) + ": uv orientation opposite to the rest of panel " +
                        std::to_string(topo.panel_of_triangle[t]));
        }

        // Winding and seam lengths, per edge with two triangles.
        auto corner_of = [&](int32_t t, int32_t w) {
            for (int k = 0; k < 3; ++k)
                if (mesh.triangles[t][k] == w) return k;
            return -1;
        };
        for (int32_t e = 0; e < topo.edge_count(); ++e) {
            const auto tris = topo.edge_triangles[e];
            if (tris.size() != 2) continue;
            const auto [a, b] = topo.edges[e];
            const int a0 = corner_of(tris[0], a), b0 = corner_of(tris[0], b);
            const int a1 = corner_of(tris[1], a), b1 = corner_of(tris[1], b);
            if (a0 < 0 || b0 < 0 || a1 < 0 || b1 < 0) continue;
            const bool forward0 = (a0 + 1) % 3 == b0, forward1 = (a1 + 1) % 3 == b1;
            if (forward0 == forward1)
                add(Severity::WARNING, IssueCode::INCONSISTENT_WINDING, Element::EDGE, a,
                    "edge (" + std::to_string(a) + ", " + std::to_string(b) + "): triangles " +
                        std::to_string(tris[0]) + " and " + std::to_string(tris[1]) +
                        " traverse it in the same direction",
                    b);
            const Tri &u0 = mesh.uv_triangles[tris[0]], &u1 = mesh.uv_triangles[tris[1]];
            if (u0[a0] == u1[a1] && u0[b0] == u1[b1]) continue;  // not a seam edge
            const double l0 = (mesh.uv_original[u0[a0]] - mesh.uv_original[u0[b0]]).norm();
            const double l1 = (mesh.uv_original[u1[a1]] - mesh.uv_original[u1[b1]]).norm();
            const double longer = std::max(l0, l1);
            if (longer > 0 && std::abs(l0 - l1) > options.seam_length_tolerance * longer)
                add(Severity::WARNING, IssueCode::SEAM_LENGTH_MISMATCH, Element::EDGE, a,
                    "edge (" + std::to_string(a) + ", " + std::to_string(b) + "): seam uv lengths " + str(l0) +
                        " and " + str(l1) + " differ by more than " + str(100 * options.seam_length_tolerance) + "%",
                    b);
        }

        for (int32_t v = 0; v < mesh.vertex_count(); ++v)
            if (topo.vertex_triangles[v].empty())
                add(Severity::WARNING, IssueCode::ISOLATED_VERTEX, Element::VERTEX, v,
                    "vertex " + std::to_string(v) + ": used by no triangle");
    }
};

} // namespace

bool ValidationReport::ok() const { return error_count() == 0; }

int32_t ValidationReport::error_count() const
{
    return static_cast<int32_t>(
        std::count_if(issues.begin(), issues.end(), [](const Issue& i) { return i.severity == Severity::ERROR; }));
}

int32_t ValidationReport::warning_count() const { return static_cast<int32_t>(issues.size()) - error_count(); }

int32_t ValidationReport::count(IssueCode code) const
{
    return static_cast<int32_t>(
        std::count_if(issues.begin(), issues.end(), [&](const Issue& i) { return i.code == code; }));
}

ValidationReport validate(const Mesh& mesh, const ValidateOptions& options)
{
    Checker checker{mesh, options, {}};
    if (!checker.indices()) return std::move(checker.report);
    checker.finite();
    checker.degenerate();
    checker.duplicates();
    if (checker.uv_ownership()) checker.topological();
    return std::move(checker.report);
}

const char* to_string(IssueCode code)
{
    switch (code) {
    case IssueCode::INDEX_OUT_OF_RANGE: return "index_out_of_range";
    case IssueCode::NOT_FINITE: return "not_finite";
    case IssueCode::DEGENERATE_TRIANGLE: return "degenerate_triangle";
    case IssueCode::DEGENERATE_UV_TRIANGLE: return "degenerate_uv_triangle";
    case IssueCode::NON_MANIFOLD_EDGE: return "non_manifold_edge";
    case IssueCode::INCONSISTENT_UV_ORIENTATION: return "inconsistent_uv_orientation";
    case IssueCode::DUPLICATE_TRIANGLE: return "duplicate_triangle";
    case IssueCode::UV_VERTEX_SHARED: return "uv_vertex_shared";
    case IssueCode::SEAM_LENGTH_MISMATCH: return "seam_length_mismatch";
    case IssueCode::INCONSISTENT_WINDING: return "inconsistent_winding";
    case IssueCode::ISOLATED_VERTEX: return "isolated_vertex";
    }
    return "unknown";
}

const char* to_string(Severity severity) { return severity == Severity::ERROR ? "error" : "warning"; }

} // namespace finesse
