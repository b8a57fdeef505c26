#include "solver/rest_state.hpp"

#include "geometry/error.hpp"

#include <algorithm>

namespace finesse {
namespace {

TriangleRest rest_of(const Mesh& mesh, int32_t t)
{
    const Tri& u = mesh.uv_triangles[t];
    try {
        return triangle_rest(mesh.uv_current[u[0]], mesh.uv_current[u[1]], mesh.uv_current[u[2]]);
    } catch (const Error&) {
        throw Error("triangle " + std::to_string(t) + ": degenerate uv rest shape");
    }
}

/// uv length of world edge (a, b) in triangle t.
double uv_edge_length(const Mesh& mesh, int32_t t, int32_t a, int32_t b)
{
    Vec2 pa = Vec2::Zero(), pb = Vec2::Zero();
    for (int k = 0; k < 3; ++k) {
        if (mesh.triangles[t][k] == a) pa = mesh.uv_current[mesh.uv_triangles[t][k]];
        if (mesh.triangles[t][k] == b) pb = mesh.uv_current[mesh.uv_triangles[t][k]];
    }
    return (pa - pb).norm();
}

HingeRest hinge_rest_of(const Mesh& mesh, const Topology& topo, const RestState& rest, const Hinge& h)
{
    HingeRest r;
    // Across a seam the two sides may differ in uv length: take their mean.
    r.edge_length = 0.5 * (uv_edge_length(mesh, h.t0, h.v[0], h.v[1]) + uv_edge_length(mesh, h.t1, h.v[0], h.v[1]));
    r.area_sum = rest.triangles[h.t0].area + rest.triangles[h.t1].area;
    r.rest_angle = topo.edge_rest_angle[h.edge];
    r.stiffness_scale = hinge_stiffness_scale(rest.triangles[h.t0].area, rest.triangles[h.t1].area, r.edge_length);
    return r;
}

/// Lumped mass of vertex v: a third of each incident triangle's rest mass,
/// summed in triangle order (so a refresh gives the same bits as a build).
double vertex_mass_of(const RestState& rest, const Topology& topo, const Material& material, int32_t v)
{
    double mass = 0.0;
    for (int32_t t : topo.vertex_triangles[v]) mass += material.density * rest.triangles[t].area / 3.0;
    return mass;
}

} // namespace

RestState build_rest_state(const Mesh& mesh, const Topology& topo, const Material& material)
{
    RestState rest;
    rest.triangles.reserve(mesh.triangles.size());
    for (int32_t t = 0; t < mesh.triangle_count(); ++t) rest.triangles.push_back(rest_of(mesh, t));

    rest.triangle_hinges.resize(mesh.triangles.size());
    for (int32_t e = 0; e < topo.edge_count(); ++e) {
        const auto tris = topo.edge_triangles[e];
        if (tris.size() != 2) continue;
        Hinge h;
        h.edge = e;
        h.t0 = tris[0];
        h.t1 = tris[1];
        // Orient by t0: the edge as t0 traverses it, t0's third corner is v[2].
        const Tri& c0 = mesh.triangles[h.t0];
        for (int k = 0; k < 3; ++k) {
            const EdgeKey key = edge_key(c0[k], c0[(k + 1) % 3]);
            if (key == topo.edges[e]) {
                h.v[0] = c0[k];
                h.v[1] = c0[(k + 1) % 3];
                h.v[2] = c0[(k + 2) % 3];
            }
        }
        for (int32_t w : mesh.triangles[h.t1])
            if (w != h.v[0] && w != h.v[1]) h.v[3] = w;
        rest.triangle_hinges[h.t0].push_back(static_cast<int32_t>(rest.hinges.size()));
        rest.triangle_hinges[h.t1].push_back(static_cast<int32_t>(rest.hinges.size()));
        rest.hinges.push_back(h);
    }
    for (const Hinge& h : rest.hinges) rest.hinge_rest.push_back(hinge_rest_of(mesh, topo, rest, h));

    rest.vertex_mass.resize(mesh.x.size());
    for (int32_t v = 0; v < mesh.vertex_count(); ++v) rest.vertex_mass[v] = vertex_mass_of(rest, topo, material, v);
    return rest;
}

RestRefresh refresh_rest_state(RestState& rest, const Mesh& mesh, const Topology& topo, const Material& material,
                               std::span<const int32_t> touched)
{
    RestRefresh counts;
    std::vector<int32_t> hinges, vertices;
    for (int32_t t : touched) {
        rest.triangles[t] = rest_of(mesh, t);
        ++counts.triangles;
        hinges.insert(hinges.end(), rest.triangle_hinges[t].begin(), rest.triangle_hinges[t].end());
        vertices.insert(vertices.end(), mesh.triangles[t].begin(), mesh.triangles[t].end());
    }
    for (int32_t v : vertices) rest.vertex_mass[v] = vertex_mass_of(rest, topo, material, v);
    std::sort(hinges.begin(), hinges.end());
    hinges.erase(std::unique(hinges.begin(), hinges.end()), hinges.end());
    for (int32_t h : hinges) rest.hinge_rest[h] = hinge_rest_of(mesh, topo, rest, rest.hinges[h]);
    counts.hinges = static_cast<int32_t>(hinges.size());
    return counts;
}

} // namespace finesse
