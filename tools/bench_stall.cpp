#include "tools/bench_stall.hpp"

#include "dch/intersection_analysis.hpp"
#include "dch/m_cch_policy.hpp"
#include "engine/simulation.hpp"
#include "engine/tangle_family.hpp"

#include <algorithm>
#include <cstdio>
#include <map>
#include <set>
#include <string>

namespace finesse::bench {
namespace {

/// Why m-CCH decides an element pair as it does, and what the thesis's rule
/// says (red-red pairs cross; every other pair is defended).
struct Reason {
    std::string rule;       ///< "green-green", "red-green", "fan rule (green vertex 125)", "same piece", "crosses"
    bool thesis_crosses = false;
    bool defended = false;  ///< MCchPolicy's decision
};

class Explainer {
public:
    Explainer(const Mesh& mesh, const IntersectionAnalysis& a)
        : mesh_(mesh), topology_(Topology::build(mesh)), a_(a), policy_(topology_, 1.0, 2.0),
          intersecting_(a.paths.pairs.begin(), a.paths.pairs.end())
    {
        policy_.set_coloring(a.coloring, a.paths.pairs);
    }

    const Topology& topology() const { return topology_; }
    bool red(int32_t v) const { return a_.coloring.red_vertices[v] != 0; }

    Reason vertex_face(int32_t v, int32_t t) const
    {
        Reason r;
        r.defended = policy_.vertex_face(v, t).defended;
        const bool red_v = red(v), red_t = a_.coloring.red_triangles[t] != 0;
        r.thesis_crosses = red_v && red_t;
        if (!red_v && !red_t) r.rule = "green-green";
        else if (red_v != red_t) r.rule = red_v ? "red vertex, green triangle" : "green vertex, red triangle";
        else if (const int32_t l = fan_vertex_vf(v, t); l >= 0) r.rule = "fan rule (green vertex " + std::to_string(l) + ")";
        else if (same_piece({v}, mesh_.triangles[t]) && !vt_finesse(v, t)) r.rule = "same piece, off the intersection";
        else r.rule = "crosses";
        return r;
    }

    Reason edge_edge(int32_t e, int32_t f) const
    {
        const EdgeKey& a = topology_.edges[e];
        const EdgeKey& b = topology_.edges[f];
        Reason r;
        r.defended = policy_.edge_edge(a[0], a[1], b[0], b[1]).defended;
        const bool red_a = a_.coloring.red_edges[e] != 0, red_b = a_.coloring.red_edges[f] != 0;
        r.thesis_crosses = red_a && red_b;
        if (!red_a && !red_b) r.rule = "green-green";
        else if (red_a != red_b) r.rule = "red edge, green edge";
        else if (const int32_t l = fan_vertex_ee(e, f); l >= 0) r.rule = "fan rule (green vertex " + std::to_string(l) + ")";
        else if (same_piece({a[0], a[1]}, b) && !ee_finesse(e, f)) r.rule = "same piece, off the intersection";
        else r.rule = "crosses";
        return r;
    }

private:
    bool intersect(int32_t s, int32_t t) const { return intersecting_.count({std::min(s, t), std::max(s, t)}) > 0; }
    bool corner(int32_t t, int32_t v) const
    {
        const Tri& tri = mesh_.triangles[t];
        return tri[0] == v || tri[1] == v || tri[2] == v;
    }
    int32_t fan_vertex_vf(int32_t v, int32_t t) const
    {
        for (const int32_t l : mesh_.triangles[t])
            if (!red(l) && topology_.find_edge(l, v) >= 0) return l;
        return -1;
    }
    int32_t fan_vertex_ee(int32_t e, int32_t f) const
    {
        for (const int32_t s : topology_.edge_triangles[e])
            for (const int32_t l : mesh_.triangles[s])
                if (!red(l))
                    for (const int32_t t : topology_.edge_triangles[f])
                        if (corner(t, l)) return l;
        return -1;
    }
    template <class Q>
    bool same_piece(std::initializer_list<int32_t> p, const Q& q) const
    {
        for (const int32_t u : p)
            for (const int32_t w : q)
                if (a_.coloring.red_piece[u] >= 0 && a_.coloring.red_piece[u] == a_.coloring.red_piece[w]) return true;
        return false;
    }
    bool vt_finesse(int32_t v, int32_t t) const
    {
        for (const int32_t s : topology_.vertex_triangles[v])
            if (intersect(s, t)) return true;
        return false;
    }
    bool ee_finesse(int32_t e, int32_t f) const
    {
        for (const int32_t s : topology_.edge_triangles[e])
            for (const int32_t t : topology_.edge_triangles[f])
                if (intersect(s, t)) return true;
        return false;
    }

    const Mesh& mesh_;
    Topology topology_;
    const IntersectionAnalysis& a_;
    MCchPolicy policy_;
    std::set<IndexPair> intersecting_;
};

std::string list(const std::vector<int32_t>& ids, std::size_t most = 40)
{
    std::string out;
    for (std::size_t k = 0; k < ids.size() && k < most; ++k) out += (k ? ", " : "") + std::to_string(ids[k]);
    if (ids.size() > most) out += ", ... (" + std::to_string(ids.size()) + ")";
    return out.empty() ? "none" : out;
}

void explain(const std::string& title, Scene scene, const StallOptions& options)
{
    options.esef.apply(scene);
    Simulation sim(load_scene(scene), SimulationOptions{options.threads});
    std::map<std::string, int64_t> window;  // ESEF counters summed over the last `window` steps
    std::vector<std::map<std::string, int64_t>> per_step;
    int32_t steps = 0;
    int64_t zones = 0, quits = 0;
    for (; steps < options.steps; ++steps) {
        const StepStats& s = sim.step();
        if (s.dch.intersecting_pairs == 0) break;
        std::map<std::string, int64_t> c;
        for (const auto& [name, value] : s.dch.counters.values) c[name] = value;
        per_step.push_back(c);
        if (steps >= options.steps - options.window) zones += s.collision.zones > 0, quits += s.collision.administrative_quit;
    }
    std::printf("\n### %s\n\n", title.c_str());
    const IntersectionAnalysis* a = sim.last_analysis();
    if (!a || a->paths.pairs.empty()) {
        std::printf("Clean after %d steps: nothing to explain.\n", steps);
        return;
    }
    for (std::size_t k = per_step.size() > static_cast<std::size_t>(options.window) ? per_step.size() - options.window : 0;
         k < per_step.size(); ++k)
        for (const auto& [name, value] : per_step[k]) window[name] += value;
    std::printf("After %d steps (the analysis of the last step's start): %zu intersecting pairs, %zu paths, "
                "%lld red vertices, out-most red vertices: %s; red* triangles: %s.\n",
                steps, a->paths.pairs.size(), a->paths.paths.size(),
                static_cast<long long>(std::count(a->coloring.red_vertices.begin(), a->coloring.red_vertices.end(), 1)),
                list(a->coloring.out_most_red_vertices).c_str(), list(a->coloring.red_star_triangles).c_str());
    std::printf("ESEF over the last %d steps:", static_cast<int>(std::min<std::size_t>(per_step.size(), static_cast<std::size_t>(options.window))));
    for (const auto& [name, value] : window) std::printf(" %s %lld;", name.c_str(), static_cast<long long>(value));
    std::printf(" impact-zone steps %lld, administrative quits %lld.\n", static_cast<long long>(zones),
                static_cast<long long>(quits));

    const Mesh& mesh = sim.cloth_mesh(0);
    Mesh now = mesh;
    now.x = sim.cloth_state(0).x;
    const Explainer explainer(now, *a);
    const Topology& topology = explainer.topology();
    std::vector<int32_t> red;
    for (int32_t v = 0; v < now.vertex_count(); ++v)
        if (explainer.red(v)) red.push_back(v);
    std::printf("Red vertices: %s.\n", list(red).c_str());
    for (std::size_t i = 0; i < a->paths.intersections.size(); ++i) {
        const Intersection& in = a->paths.intersections[i];
        std::vector<int32_t> loops = in.loop_vertices;
        std::string colours;
        for (const int32_t l : loops) colours += std::string(colours.empty() ? "" : ", ") + std::to_string(l) + (explainer.red(l) ? " red" : " green");
        std::printf("\nIntersection %zu: %s, %zu path(s), loop vertices: %s.\n\n", i, std::string(to_string(in.type)).c_str(),
                    in.paths.size(), colours.empty() ? "none" : colours.c_str());
        std::printf("| point: edge (ends) x triangle (corners) | element pair | m-CCH | rule | thesis |\n|---|---|---|---|---|\n");
        std::map<std::string, int> tally;
        int blocked = 0, pairs = 0;
        for (const int32_t p : in.paths) {
            for (const PathNode& node : a->paths.paths[p].nodes) {
                if (node.kind != PathNode::Kind::CROSSING) continue;
                const IntersectionPoint& point = a->paths.points[node.id];
                const EdgeKey& e = topology.edges[point.edge];
                const Tri& t = now.triangles[point.triangle];
                char where[160];
                std::snprintf(where, sizeof where, "%d (%d%s, %d%s) x %d (%d%s, %d%s, %d%s)", point.edge, e[0],
                              explainer.red(e[0]) ? "r" : "g", e[1], explainer.red(e[1]) ? "r" : "g", point.triangle,
                              t[0], explainer.red(t[0]) ? "r" : "g", t[1], explainer.red(t[1]) ? "r" : "g", t[2],
                              explainer.red(t[2]) ? "r" : "g");
                auto row = [&](const std::string& pair, const Reason& r) {
                    ++pairs;
                    ++tally[r.rule + (r.defended ? ", defended" : ", crosses")];
                    if (r.defended && r.thesis_crosses) ++blocked;
                    std::printf("| %s | %s | %s | %s | %s |\n", where, pair.c_str(), r.defended ? "defended" : "crosses",
                                r.rule.c_str(), r.thesis_crosses ? "crosses" : "defended");
                };
                for (const int32_t v : e)
                    if (std::find(t.begin(), t.end(), v) == t.end())
                        row("vertex " + std::to_string(v) + " / triangle " + std::to_string(point.triangle),
                            explainer.vertex_face(v, point.triangle));
                for (const int32_t f : topology.triangle_edges[point.triangle]) {
                    const EdgeKey& g = topology.edges[f];
                    if (g[0] == e[0] || g[0] == e[1] || g[1] == e[0] || g[1] == e[1]) continue;
                    row("edge " + std::to_string(e[0]) + "-" + std::to_string(e[1]) + " / edge " + std::to_string(g[0]) +
                            "-" + std::to_string(g[1]),
                        explainer.edge_edge(point.edge, f));
                }
            }
        }
        std::printf("\n%d element pairs at its points; defended although the thesis lets them cross: %d. By rule:", pairs,
                    blocked);
        for (const auto& [rule, count] : tally) std::printf(" %s %d;", rule.c_str(), count);
        std::printf("\n");
    }
    std::fflush(stdout);
}

} // namespace

void explain_stalls(const StallOptions& options)
{
    std::printf("\n## What holds the untangling (ESEF, %d steps at most, %s)\n", options.steps,
                options.esef.describe().c_str());
    for (const uint64_t seed : options.demo_seeds)
        explain("demo seed " + std::to_string(seed), untangling_demo_scene(seed), options);
    for (const uint64_t seed : options.family_seeds) {
        const TangleFamilyDraw draw = draw_tangle_family(seed);
        explain("family " + describe(draw), draw.scene, options);
    }
}

} // namespace finesse::bench
