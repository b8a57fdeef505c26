#include "engine/tangle_family.hpp"

#include "dch/intersection_analysis.hpp"
#include "geometry/error.hpp"
#include "geometry/random.hpp"
#include "geometry/topology.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace finesse {
namespace {

/// Gravity of the draws that have it: the default scene's, in the sheet's
/// plane (the sheets lie in x-y; the held top corners are at the largest y).
const Vec3 GRAVITY(0.0, -9.81, 0.0);

double rounded(double value)
{
    const double scale = std::pow(10.0, TANGLE_FAMILY_DECIMALS);
    return std::round(value * scale) / scale;
}

/// A uniform integer in [lo, hi].
int32_t uniform_int(Random& random, int32_t lo, int32_t hi)
{
    return lo + static_cast<int32_t>(random.next() % static_cast<uint64_t>(hi - lo + 1));
}

bool coin(Random& random) { return (random.next() >> 63) != 0; }

/// Stage 1: the parameters, from the seed's stream (in a fixed order).
void draw_parameters(Random& random, const TangleFamilyRanges& r, TangleFamilyDraw& d)
{
    d.cells = uniform_int(random, r.min_cells, r.max_cells);
    d.jittered = coin(random);
    const double jitter = rounded(random.uniform(r.min_jitter, r.max_jitter));
    d.jitter = d.jittered ? jitter : 0.0;
    d.sheets = coin(random) ? 2 : 1;
    d.held_corners = coin(random) ? 4 : 2;
    d.explosion = coin(random) ? Explosion::WHOLE_SHEET : Explosion::CENTRAL;
    const double central = rounded(random.uniform(r.min_central, r.max_central));
    d.central_fraction = d.explosion == Explosion::CENTRAL ? central : 1.0;
    d.ball_fraction = rounded(random.uniform(r.min_ball, r.max_ball));
    d.dt = rounded(random.uniform(r.min_dt, r.max_dt));
    d.gravity = coin(random);
}

/// Stage 2: the scene of the parameters with the positions of `sheet_seed`.
Scene family_scene(const TangleFamilyDraw& d, const TangleFamilyRanges& r, uint64_t sheet_seed)
{
    Scene scene = default_scene();
    ExplodedHandkerchiefOptions o;
    o.sheet.n = d.cells;
    o.sheet.size = r.size;
    o.sheet.jitter = d.jitter;
    o.sheet.seed = sheet_seed;
    o.r0 = d.ball_fraction * r.size;
    o.central_fraction = d.central_fraction;
    o.sheets = d.sheets;
    o.gap = r.gap;
    ClothSpec& cloth = scene.cloths[0];
    cloth.generate = o;
    cloth.pinned.clear();
    const int32_t n = d.cells, per_sheet = (n + 1) * (n + 1);
    for (int32_t sheet = 0; sheet < d.sheets; ++sheet) {
        const int32_t base = sheet * per_sheet;
        if (d.held_corners == 4) cloth.pinned.insert(cloth.pinned.end(), {base, base + n});
        cloth.pinned.insert(cloth.pinned.end(), {base + handkerchief_top_left(n), base + handkerchief_top_right(n)});
    }
    scene.gravity = d.gravity ? GRAVITY : Vec3::Zero();
    scene.dt = d.dt;
    scene.steps = r.steps;
    scene.dch.method = DchMethod::ESEF;
    scene.output.directory = "out";
    return scene;
}

struct StartCheck {
    int64_t pairs = 0;
    bool bli = false;
};

/// Stage 3: the start's intersection analysis (all cloths are one mesh here).
StartCheck check_start(const Scene& scene)
{
    const LoadedScene loaded = load_scene(scene);
    const Mesh& mesh = loaded.cloths.at(0);
    const IntersectionAnalysis a = analyze_intersections(mesh, Topology::build(mesh));
    StartCheck c;
    c.pairs = static_cast<int64_t>(a.paths.pairs.size());
    c.bli = std::any_of(a.paths.intersections.begin(), a.paths.intersections.end(),
                        [](const Intersection& i) { return i.type == IntersectionType::BLI; });
    return c;
}

void check_ranges(const TangleFamilyRanges& r)
{
    const bool ok = r.min_cells >= 2 && r.min_cells <= r.max_cells && r.max_cells <= 4096 && r.min_jitter >= 0 &&
                    r.min_jitter <= r.max_jitter && r.max_jitter <= 0.24 && r.min_ball > 0 &&
                    r.min_ball <= r.max_ball && r.min_central > 0 && r.min_central <= r.max_central &&
                    r.max_central <= 1 && r.min_dt > 0 && r.min_dt <= r.max_dt && r.size > 0 && std::isfinite(r.gap) &&
                    r.steps >= 0 && r.max_attempts >= 1;
    if (!ok) throw Error("tangle-family: ranges out of order or out of the generators' bounds");
}

} // namespace

const char* to_string(Explosion explosion)
{
    return explosion == Explosion::CENTRAL ? "central" : "whole-sheet";
}

TangleFamilyDraw draw_tangle_family(uint64_t seed, const TangleFamilyRanges& ranges)
{
    check_ranges(ranges);
    TangleFamilyDraw d;
    d.seed = seed;
    Random random(seed ^ 0x74616e676c656661ull);  // "tanglefa": a stream apart from the generators'
    draw_parameters(random, ranges, d);
    for (d.attempts = 1; d.attempts <= ranges.max_attempts; ++d.attempts) {
        d.scene = family_scene(d, ranges, random.next());
        const StartCheck start = check_start(d.scene);
        d.bli_redraws += start.bli;
        if (!start.bli && start.pairs > 0) {
            d.intersecting_pairs = start.pairs;
            return d;
        }
    }
    throw Error("tangle-family: seed " + std::to_string(seed) + " (" + describe(d) + "): no draw of " +
                std::to_string(ranges.max_attempts) + " starts tangled without a BLI");
}

std::string tangle_family_scene_json(const TangleFamilyDraw& d)
{
    const Scene& s = d.scene;
    const auto& o = std::get<ExplodedHandkerchiefOptions>(*s.cloths.at(0).generate);
    nlohmann::ordered_json generate = {{"kind", "exploded-handkerchief"},
                                       {"n", o.sheet.n},
                                       {"size", o.sheet.size},
                                       {"jitter", o.sheet.jitter},
                                       {"seed", o.sheet.seed},
                                       {"r0", o.r0},
                                       {"central_fraction", o.central_fraction},
                                       {"sheets", o.sheets}};
    if (o.sheets == 2) generate["gap"] = o.gap;
    nlohmann::ordered_json cloth = {{"generate", generate}, {"pinned", s.cloths[0].pinned}};
    nlohmann::ordered_json scene = {{"cloths", nlohmann::ordered_json::array({cloth})},
                                    {"gravity", {s.gravity.x(), s.gravity.y(), s.gravity.z()}},
                                    {"dt", s.dt},
                                    {"steps", s.steps},
                                    {"dch", {{"method", "esef"}}},
                                    {"output", {{"directory", s.output.directory.string()}}}};
    return scene.dump(2) + "\n";
}

std::string describe(const TangleFamilyDraw& d)
{
    char central[32] = "";
    if (d.explosion == Explosion::CENTRAL) std::snprintf(central, sizeof central, " %g", d.central_fraction);
    char mesh[32] = "regular";
    if (d.jittered) std::snprintf(mesh, sizeof mesh, "jittered %g", d.jitter);
    char text[320];
    std::snprintf(text, sizeof text, "seed %llu: %d sheet%s, %d cells, %s, %d corners held, %s%s, ball %g of the side, dt %g s, %s",
                  static_cast<unsigned long long>(d.seed), d.sheets, d.sheets == 1 ? "" : "s", d.cells, mesh,
                  d.held_corners, to_string(d.explosion), central, d.ball_fraction, d.dt,
                  d.gravity ? "gravity" : "no gravity");
    return text;
}

} // namespace finesse
