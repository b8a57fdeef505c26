#include "tools/bench_family.hpp"
#include "tools/bench_statistics.hpp"

#include "dch/intersection_analysis.hpp"
#include "engine/simulation.hpp"
#include "engine/tangle_family.hpp"
#include "geometry/disjoint_sets.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <exception>
#include <map>
#include <string>

namespace finesse::bench {
namespace {

/// One tangle's run.
struct FamilyRun {
    TangleFamilyDraw draw;
    int64_t first_pairs = 0, first_red = 0;
    int32_t steps = 0;        ///< steps taken
    int32_t clean_at = -1;    ///< steps after which no pair intersected; -1: not within the limit
    int64_t last_pairs = 0;   ///< pairs of the last analysis
    std::string left;         ///< the last analysis's intersections by type ("LL 1, CROSS 1")
    int64_t red_growth_steps = 0, green_turned_steps = 0, either_steps = 0, turned_vertices = 0;
    int64_t zone_steps = 0, quits = 0, unresolved_steps = 0, gave_up = 0;
    double wall_s = 0;
    std::string error;        ///< a step that could not be taken
    bool cut = false;         ///< stopped at FamilyOptions::run_seconds
    /// The start meets the theorem's green-piece condition: in every mesh
    /// component the green vertices are more than half (thesis 4.4; no BLI
    /// holds by construction).
    bool green_majority = false;
};

/// Does every mesh component of `mesh` have more green than red vertices?
bool green_majority(const Mesh& mesh, const std::vector<uint8_t>& red)
{
    DisjointSets sets(mesh.x.size());
    for (const auto& t : mesh.triangles) sets.unite(t[0], t[1]), sets.unite(t[1], t[2]);
    std::map<int32_t, std::pair<int64_t, int64_t>> counts;  // root -> (green, all)
    for (int32_t v = 0; v < mesh.vertex_count(); ++v) {
        auto& [green, all] = counts[sets.find(v)];
        green += red[v] == 0;
        ++all;
    }
    return std::all_of(counts.begin(), counts.end(), [](const auto& c) { return 2 * c.second.first > c.second.second; });
}

FamilyRun run_one(uint64_t seed, const FamilyOptions& options)
{
    FamilyRun r;
    r.draw = draw_tangle_family(seed);
    options.esef.apply(r.draw.scene);
    const int32_t limit = options.steps;
    Simulation sim(load_scene(r.draw.scene), SimulationOptions{options.threads});
    int64_t previous_red = -1;
    const auto start = std::chrono::steady_clock::now();
    try {
        for (int32_t step = 1; step <= limit && r.clean_at < 0; ++step) {
            const StepStats& s = sim.step();
            r.steps = step;
            if (step == 1) {
                r.first_pairs = s.dch.intersecting_pairs, r.first_red = s.dch.red_vertices;
                r.green_majority = green_majority(sim.cloth_mesh(0), sim.last_analysis()->coloring.red_vertices);
            }
            // The red count of this step's analysis against the last one's
            // (a step that skipped it at a proven clean start has none red).
            const bool grew = previous_red >= 0 && s.dch.red_vertices > previous_red;
            const bool turned = s.dch.green_check.turned_red > 0;
            previous_red = s.dch.red_vertices;
            r.red_growth_steps += grew;
            r.green_turned_steps += turned;
            r.either_steps += grew || turned;
            r.turned_vertices += s.dch.green_check.turned_red;
            r.zone_steps += s.collision.zones > 0;
            r.quits += s.collision.administrative_quit;
            r.unresolved_steps += s.collision.unresolved_pairs > 0;
            for (const auto& [name, value] : s.dch.counters.values)
                if (name == "gave_up") r.gave_up += value;
            // This step's analysis is of the positions the steps before it left.
            if (s.dch.intersecting_pairs == 0) r.clean_at = step - 1;
            if (r.clean_at < 0 && options.run_seconds > 0 &&
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() > options.run_seconds) {
                r.cut = true;
                break;
            }
        }
    } catch (const std::exception& e) {
        r.error = e.what();
    }
    r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (const IntersectionAnalysis* a = sim.last_analysis(); a && r.clean_at < 0) {
        r.last_pairs = static_cast<int64_t>(a->paths.pairs.size());
        std::map<std::string, int> types;
        for (const Intersection& i : a->paths.intersections) ++types[std::string(to_string(i.type))];
        for (const auto& [type, count] : types) r.left += (r.left.empty() ? "" : ", ") + type + " " + std::to_string(count);
    }
    return r;
}


std::string percent(int64_t count, int64_t total)
{
    char text[64];
    std::snprintf(text, sizeof text, "%lld of %lld (%.1f%%)", static_cast<long long>(count),
                  static_cast<long long>(total), total > 0 ? 100.0 * double(count) / double(total) : 0.0);
    return text;
}

/// Prints the resolved share of `runs` per value of a parameter (`key` gives a draw's value as text).
template <class Key>
void print_split(const std::vector<FamilyRun>& runs, const char* name, Key key)
{
    std::map<std::string, std::pair<int64_t, int64_t>> split;  // value -> (resolved, runs)
    for (const FamilyRun& r : runs) {
        auto& [resolved, total] = split[key(r.draw)];
        resolved += r.clean_at >= 0;
        ++total;
    }
    std::printf("- %s:", name);
    bool first = true;
    for (const auto& [value, counts] : split) {
        std::printf("%s %s: %s", first ? "" : ";", value.c_str(), percent(counts.first, counts.second).c_str());
        first = false;
    }
    std::printf("\n");
}

} // namespace

void untangle_family(const FamilyOptions& options)
{
    std::printf("\n## ESEF on the tangle family, %zu tangles, at most %d steps%s, %d thread(s), %s\n\n",
                options.seeds.size(), options.steps,
                options.run_seconds > 0 ? (" or " + std::to_string(static_cast<int>(options.run_seconds)) + " s").c_str() : "",
                options.threads, options.esef.describe().c_str());
    std::printf("| seed | tangle | pairs at start | red at start | green majority at start | steps to clean | wall s | ms / step | steps the "
                "red count grew | steps a green vertex turned red (vertices) | impact-zone steps | administrative "
                "quits | gave up | left |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    std::fflush(stdout);
    std::vector<FamilyRun> runs;
    for (const uint64_t seed : options.seeds) {
        FamilyRun r;
        try {
            r = run_one(seed, options);
        } catch (const std::exception& e) {  // no usable draw: counted as not resolved
            r.draw.seed = seed;
            r.error = e.what();
        }
        const std::string clean = r.clean_at >= 0    ? std::to_string(r.clean_at)
                                  : !r.error.empty() ? "error: " + r.error
                                  : r.cut            ? "cut at step " + std::to_string(r.steps)
                                                     : "not after " + std::to_string(options.steps);
        const std::string tangle = describe(r.draw);
        std::printf("| %llu | %s | %lld | %lld | %s | %s | %.1f | %.0f | %lld | %lld (%lld) | %lld | %lld | %lld | %s |\n",
                    static_cast<unsigned long long>(seed), tangle.substr(tangle.find(':') + 2).c_str(),
                    static_cast<long long>(r.first_pairs), static_cast<long long>(r.first_red),
                    r.green_majority ? "yes" : "no", clean.c_str(),
                    r.wall_s, r.steps ? 1000 * r.wall_s / r.steps : 0.0, static_cast<long long>(r.red_growth_steps),
                    static_cast<long long>(r.green_turned_steps), static_cast<long long>(r.turned_vertices),
                    static_cast<long long>(r.zone_steps), static_cast<long long>(r.quits),
                    static_cast<long long>(r.gave_up),
                    r.clean_at >= 0 ? "" : (std::to_string(r.last_pairs) + " pairs" + (r.left.empty() ? "" : ": " + r.left)).c_str());
        std::fflush(stdout);
        runs.push_back(std::move(r));
    }

    std::vector<int32_t> clean_steps;
    int64_t steps = 0, grew = 0, turned = 0, either = 0, stalled_ll = 0, stalled_collision = 0, errors = 0, cut = 0;
    double wall = 0;
    for (const FamilyRun& r : runs) {
        if (r.clean_at >= 0) clean_steps.push_back(r.clean_at);
        steps += r.steps, grew += r.red_growth_steps, turned += r.green_turned_steps, either += r.either_steps;
        wall += r.wall_s;
        errors += !r.error.empty();
        cut += r.cut;
        if (r.clean_at < 0 && r.error.empty() && !r.cut) {
            // Collision-bound: administrative quits in at least half the steps.
            if (2 * r.quits >= r.steps) ++stalled_collision;
            else if (r.left.find("LL") != std::string::npos) ++stalled_ll;
        }
    }
    const int64_t total = static_cast<int64_t>(runs.size());
    std::printf("\nResolved within %d steps: %s; steps to clean: median %.1f, max %d (of the resolved)\n", options.steps,
                percent(static_cast<int64_t>(clean_steps.size()), total).c_str(), median(clean_steps),
                clean_steps.empty() ? 0 : *std::max_element(clean_steps.begin(), clean_steps.end()));
    int64_t majority = 0, majority_clean = 0;
    for (const FamilyRun& r : runs) majority += r.green_majority, majority_clean += r.green_majority && r.clean_at >= 0;
    std::printf("Of the tangles whose start meets the theorem's green-piece condition (green vertices more than half "
                "of every component): %s resolved; of the others: %s\n",
                percent(majority_clean, majority).c_str(),
                percent(static_cast<int64_t>(clean_steps.size()) - majority_clean, total - majority).c_str());
    std::printf("Wall time per step: %.1f ms (all %lld steps of all runs)\n", steps ? 1000 * wall / static_cast<double>(steps) : 0.0,
                static_cast<long long>(steps));
    std::printf("Steps in which the red count grew: %s; a green vertex turned red: %s; either: %s\n",
                percent(grew, steps).c_str(), percent(turned, steps).c_str(), percent(either, steps).c_str());
    std::printf("Not resolved: %lld collision-bound (administrative quits in half the steps or more), %lld others "
                "with an LL left, %lld cut by the wall-time limit, %lld errors, %lld others\n",
                static_cast<long long>(stalled_collision), static_cast<long long>(stalled_ll),
                static_cast<long long>(cut), static_cast<long long>(errors),
                static_cast<long long>(total - static_cast<int64_t>(clean_steps.size()) - stalled_collision -
                                       stalled_ll - cut - errors));
    std::printf("Resolved by parameter:\n");
    print_split(runs, "sheets", [](const TangleFamilyDraw& d) { return std::to_string(d.sheets); });
    print_split(runs, "explosion", [](const TangleFamilyDraw& d) { return std::string(to_string(d.explosion)); });
    print_split(runs, "mesh", [](const TangleFamilyDraw& d) { return std::string(d.jittered ? "jittered" : "regular"); });
    print_split(runs, "held corners", [](const TangleFamilyDraw& d) { return std::to_string(d.held_corners); });
    print_split(runs, "gravity", [](const TangleFamilyDraw& d) { return std::string(d.gravity ? "on" : "off"); });
    print_split(runs, "cells", [](const TangleFamilyDraw& d) {
        return std::string(d.cells <= 16 ? "10-16" : d.cells <= 23 ? "17-23" : "24-30");
    });
    print_split(runs, "dt", [](const TangleFamilyDraw& d) {
        return std::string(d.dt < 0.02 ? "0.01-0.02" : d.dt < 0.03 ? "0.02-0.03" : "0.03-0.04");
    });
    std::fflush(stdout);
}

} // namespace finesse::bench
