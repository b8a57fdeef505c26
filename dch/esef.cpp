#include "dch/esef.hpp"

#include "dch/convexify.hpp"
#include "dch/uv_operations.hpp"
#include "geometry/error.hpp"

#include <algorithm>
#include <iterator>
#include <set>
#include <tuple>

namespace finesse {

Esef::Esef(const Mesh& mesh, const Topology& topology, const EsefOptions& options)
    : topology_(topology), options_(options), uv_vertex_triangles_(mesh.uv_original.size())
{
    if (!(options.gamma > 0 && options.gamma < 1))
        throw Error("esef: gamma must be in (0, 1), got " + std::to_string(options.gamma));
    if (!(options.min_scale > 0 && options.min_scale <= 1))
        throw Error("esef: min_scale must be in (0, 1]");
    if (!(options.max_lag >= 1))
        throw Error("esef: max_lag must be at least 1, got " + std::to_string(options.max_lag));
    for (int32_t t = 0; t < mesh.triangle_count(); ++t)
        for (const int32_t u : mesh.uv_triangles[t])
            uv_vertex_triangles_[u].push_back(t);
}

std::span<const int32_t> Esef::copies(int32_t v) const { return topology_.world_uv_vertices[v]; }

bool Esef::rested(int32_t subject) const
{
    for (const int32_t u : copies(topology_.uv_vertex_world[subject]))
        if (const auto it = resting_.find(u); it != resting_.end() && it->second > step_) return false;
    return true;
}

bool Esef::fan_displaced(std::initializer_list<int32_t> subjects) const
{
    const auto displaced = [&](int32_t u) { return active_.count(u) || companion_of_.count(u); };
    for (const int32_t s : subjects)
        for (const int32_t c : copies(topology_.uv_vertex_world[s])) {
            if (displaced(c))
                return true;
            for (const int32_t n : topology_.uv_fans[c])
                if (displaced(n))
                    return true;
        }
    return false;
}

std::optional<std::vector<CompanionMove>> Esef::companions_for(const Mesh& mesh, int32_t subject, int32_t target,
                                                               bool& seam_skip) const
{
    std::optional<std::vector<CompanionMove>> companions = seam_companions(mesh, topology_, subject, target);
    if (!companions) {
        seam_skip = true;
        return std::nullopt;
    }
    if (!companions_pass_tit(mesh, *companions)) return std::nullopt;
    return companions;
}

bool Esef::companions_pass_tit(const Mesh& mesh, const std::vector<CompanionMove>& companions,
                               int32_t collapsing_with) const
{
    return std::all_of(companions.begin(), companions.end(), [&](const CompanionMove& c) {
        return passes_tit_to(mesh, uv_vertex_triangles_, c.uv, c.at(mesh), collapsing_with);
    });
}

std::optional<Esef::Plan> Esef::pull_plan(const Mesh& mesh, int32_t subject, int32_t target, bool& seam_skip) const
{
    if (std::optional<std::vector<CompanionMove>> legs = dart_companions(mesh, topology_, subject, target)) {
        if (!companions_pass_tit(mesh, *legs, subject)) return std::nullopt;
        return Plan{std::move(*legs), true};
    }
    const int32_t one[] = {subject};
    if (!passes_tit(mesh, uv_vertex_triangles_, one, target)) return std::nullopt;
    std::optional<std::vector<CompanionMove>> companions = companions_for(mesh, subject, target, seam_skip);
    if (!companions) return std::nullopt;
    return Plan{std::move(*companions), false};
}

std::optional<std::pair<int32_t, Esef::Plan>> Esef::convexified_pull(const Mesh& mesh, int32_t subject,
                                                                      const std::function<bool(int32_t)>& green) const
{
    if (copies(topology_.uv_vertex_world[subject]).size() != 1) return std::nullopt;
    std::optional<std::vector<CompanionMove>> moves = convexify_fan(mesh, topology_, subject);
    if (!moves || moves->empty()) return std::nullopt;
    // The fan as the moves leave it: every triangle at a moved vertex keeps
    // its orientation (the thesis has no remedy when one inverts), and a
    // green neighbour passes the TIT.
    Mesh trial = mesh;
    for (const CompanionMove& m : *moves) trial.uv_current[m.uv] = m.at(mesh);
    if (!companions_pass_tit(trial, *moves)) return std::nullopt;
    std::vector<std::pair<double, int32_t>> candidates;
    for (const int32_t n : topology_.uv_fans[subject])
        if (green(n)) candidates.emplace_back((mesh.uv_original[n] - mesh.uv_original[subject]).squaredNorm(), n);
    std::sort(candidates.begin(), candidates.end());
    for (const auto& [distance, target] : candidates) {
        const int32_t one[] = {subject};
        if (passes_tit(trial, uv_vertex_triangles_, one, target)) return std::pair{target, Plan{std::move(*moves), false}};
    }
    return std::nullopt;
}

/// One step of Algorithm 2: the step's coloring, what it operated on, and
/// the operations' bookkeeping.
class Esef::Round {
public:
    Round(Esef& esef, const Mesh& mesh, const Coloring& coloring, EsefReport& report)
        : e_(esef), mesh_(mesh), coloring_(coloring), report_(report)
    {
    }

    bool green(int32_t u) const { return !coloring_.red_vertices[e_.topology_.uv_vertex_world[u]]; }
    const std::set<int32_t>& subjects() const { return subjects_; }

    /// Table 6.1's time to green: each operation counts once, the first
    /// time its subject is green.
    void count_greened()
    {
        for (auto& [subject, op] : e_.active_)
            if (!op.greened && green(subject)) {
                op.greened = true;
                ++report_.turned_green;
                report_.steps_to_green += e_.step_ - op.started;
            }
    }

    /// Lines 2-8: red* triangles first (Case 3), serially, so that a
    /// shrinkage started here makes its neighbours wait (Case 2).
    void shrink_red_star_triangles();

    /// Lines 9-15: out-most red vertices, serially (Cases 1 and 3). On a
    /// seam the vertex is one subject with a copy per panel: the copy whose
    /// operation is under way, or the one whose fan holds the chosen target.
    /// Returns the subjects with no TIT-passing target.
    std::vector<int32_t> pull_out_most_red_vertices();

    /// Appendix C: nothing under way and nothing could start, so waiting
    /// cannot help: make the first stuck subject's fan convex and pull it.
    void convexify_if_waiting_cannot_help(const std::vector<int32_t>& stuck)
    {
        if (!e_.active_.empty()) return;
        for (const int32_t s : stuck)
            if (auto pull = e_.convexified_pull(mesh_, s, [this](int32_t u) { return green(u); })) {
                start(s, pull->first, std::move(pull->second.companions));
                ++report_.convexifications;
                ++report_.pulls;
                return;
            }
    }

private:
    double world_distance(int32_t subject, int32_t target) const
    {
        const Topology& t = e_.topology_;
        return (mesh_.x[t.uv_vertex_world[subject]] - mesh_.x[t.uv_vertex_world[target]]).norm();
    }
    double design_distance(int32_t subject, int32_t target) const
    {
        return (mesh_.uv_original[subject] - mesh_.uv_original[target]).norm();
    }
    /// Does the world lag behind: is `subject`'s stretch to its target
    /// (world over rest distance) over max_lag times its stretch at the
    /// start (EsefOptions::max_lag)?
    bool lags(int32_t subject) const
    {
        const Operation& op = e_.active_.at(subject);
        const double stretch = world_distance(subject, op.target) / (op.scale * design_distance(subject, op.target));
        return stretch > e_.options_.max_lag * std::max(1.0, op.start_stretch);
    }
    /// One more shortening of the subjects' operations (both ends of a red*
    /// triangle's red edge together), or a hold if the world lags at either.
    void repeat(std::initializer_list<int32_t> group)
    {
        const bool lagging = std::any_of(group.begin(), group.end(), [this](int32_t s) { return lags(s); });
        report_.lagging += lagging;
        for (const int32_t subject : group) {
            Operation& op = e_.active_.at(subject);
            if (lagging || op.scale <= e_.options_.min_scale)
                ++op.held;
            if (!lagging)
                op.scale = std::max(e_.options_.min_scale, op.scale * e_.options_.gamma);
            subjects_.insert(subject);
        }
    }
    bool hindered(int32_t subject) const { return e_.active_.at(subject).held >= e_.options_.patience; }
    void give_up(int32_t subject)
    {
        e_.active_.at(subject).given_up = true; // not applied, so revoked below
        e_.resting_[subject] = e_.step_ + e_.options_.rest_steps;
        ++e_.give_ups_[subject];
    }
    void start(int32_t subject, int32_t target, std::vector<CompanionMove> companions, bool subject_stays = false)
    {
        for (const CompanionMove& c : companions) e_.companion_of_[c.uv] = subject;
        e_.active_[subject] = {target, std::max(e_.options_.min_scale, e_.options_.gamma), 0, false,
                               world_distance(subject, target) / design_distance(subject, target),
                               std::move(companions), subject_stays, e_.step_};
        subjects_.insert(subject);
    }
    bool on_seam(std::initializer_list<int32_t> group) const
    {
        return std::any_of(group.begin(), group.end(), [this](int32_t u) { return !e_.active_.at(u).companions.empty(); });
    }

    Esef& e_;
    const Mesh& mesh_;
    const Coloring& coloring_;
    EsefReport& report_;
    std::set<int32_t> subjects_; // uv vertices operated on this step
};

void Esef::Round::shrink_red_star_triangles()
{
    const Topology& topology = e_.topology_;
    for (const int32_t t : coloring_.red_star_triangles) {
        int red_edge = -1;
        for (int k = 0; k < 3; ++k)
            if (coloring_.red_edges[topology.triangle_edges[t][k]])
                red_edge = k; // edge k joins corners k and k + 1
        // The triangle's own uv corners: on a seam, its panel's copies.
        const Tri& uv_tri = mesh_.uv_triangles[t];
        const int32_t j = uv_tri[red_edge], k = uv_tri[(red_edge + 1) % 3], i = uv_tri[(red_edge + 2) % 3];
        const auto aj = e_.active_.find(j), ak = e_.active_.find(k);
        if (aj != e_.active_.end() && ak != e_.active_.end() && aj->second.target == i && ak->second.target == i) {
            if (aj->second.given_up || ak->second.given_up || subjects_.count(j) || subjects_.count(k))
                continue;
            if (hindered(j) || hindered(k)) {
                give_up(j);
                give_up(k);
                ++report_.gave_up;
            } else {
                repeat({j, k});
                ++report_.shrinks;
                report_.seam_pulls += on_seam({j, k});
            }
            continue;
        }
        if (e_.fan_displaced({j, k})) {
            ++report_.waits;
            continue;
        }
        if (!e_.rested(j) || !e_.rested(k)) {
            ++report_.resting;
            continue;
        }
        const int32_t pair[] = {j, k};
        bool seam_skip = false;
        std::optional<std::vector<CompanionMove>> with_j, with_k;
        if (passes_tit(mesh_, e_.uv_vertex_triangles_, pair, i)) {
            with_j = e_.companions_for(mesh_, j, i, seam_skip);
            if (with_j) with_k = e_.companions_for(mesh_, k, i, seam_skip);
        }
        if (!with_j || !with_k) {
            ++(seam_skip ? report_.seam_skips : report_.tit_rejections);
            continue;
        }
        report_.seam_pulls += !with_j->empty() || !with_k->empty();
        start(j, i, std::move(*with_j));
        start(k, i, std::move(*with_k));
        ++report_.shrinks;
    }
}

std::vector<int32_t> Esef::Round::pull_out_most_red_vertices()
{
    std::vector<int32_t> stuck;
    for (const int32_t v : coloring_.out_most_red_vertices) {
        const std::span<const int32_t> mine = e_.copies(v);
        if (std::any_of(mine.begin(), mine.end(), [&](int32_t c) { return subjects_.count(c) > 0; }))
            continue;
        int32_t s = mine.front();
        for (const int32_t c : mine)
            if (e_.active_.count(c))
                s = c;
        if (const auto it = e_.active_.find(s);
            it != e_.active_.end() && !it->second.given_up && green(it->second.target)) {
            if (hindered(s)) {
                give_up(s);
                ++report_.gave_up;
            } else {
                repeat({s}); // the same target until the subject turns green
                ++report_.pulls;
                (it->second.subject_stays ? report_.dart_pulls : report_.seam_pulls) += on_seam({s});
            }
            continue;
        }
        if (e_.fan_displaced({s})) {
            ++report_.waits;
            continue;
        }
        if (!e_.rested(s)) {
            ++report_.resting;
            continue;
        }
        // Candidate targets: green uv neighbours of every copy, nearest
        // first (design distance, then target and copy ids).
        std::vector<std::tuple<double, int32_t, int32_t>> candidates; // (squared distance, target, copy)
        for (const int32_t c : mine)
            for (const int32_t n : e_.topology_.uv_fans[c])
                if (green(n))
                    candidates.emplace_back((mesh_.uv_original[n] - mesh_.uv_original[c]).squaredNorm(), n, c);
        std::sort(candidates.begin(), candidates.end());
        candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
        // The thesis allows any of them. A subject whose pull gave way
        // (hindered at the scale floor or by a lagging world, `patience`
        // steps) takes the next one, in that order and round again: the
        // crossing the nearest target's pull needs may be one m-CCH defends
        // (the LL stall, docs/benchmarks.md), another target's may not.
        struct Passing {
            int32_t target, copy;
            Plan plan;
        };
        std::vector<Passing> passing;
        std::size_t wanted = 0;
        for (const int32_t c : mine)
            if (const auto gave_way = e_.give_ups_.find(c); gave_way != e_.give_ups_.end())
                wanted += static_cast<std::size_t>(gave_way->second);
        bool seam_skip = false;
        for (const auto& [distance, target, copy] : candidates) {
            std::optional<Plan> plan = e_.pull_plan(mesh_, copy, target, seam_skip);
            if (!plan) {
                ++report_.tit_rejections;
                continue;
            }
            passing.push_back({target, copy, std::move(*plan)});
            if (wanted == 0) break;  // the nearest: nothing gave way yet
        }
        if (!passing.empty()) {
            Passing& chosen = passing[wanted % passing.size()];
            (chosen.plan.subject_stays ? report_.dart_pulls : report_.seam_pulls) += !chosen.plan.companions.empty();
            start(chosen.copy, chosen.target, std::move(chosen.plan.companions), chosen.plan.subject_stays);
            ++report_.pulls;
        } else {
            ++(seam_skip ? report_.seam_skips : report_.no_target);
            if (!seam_skip) stuck.push_back(s);
        }
    }
    return stuck;
}

std::vector<std::pair<int32_t, Vec2>> Esef::revoke_and_place(const Mesh& mesh, const std::set<int32_t>& applied,
                                                              EsefReport& report)
{
    std::vector<std::pair<int32_t, Vec2>> edits;
    for (auto it = active_.begin(); it != active_.end();) {
        const int32_t subject = it->first;
        Operation& op = it->second;
        if (!applied.count(subject)) {
            op.scale = std::min(1.0, op.scale / options_.gamma);
            ++report.revokes;
        }
        if (!op.subject_stays) edits.emplace_back(subject, operation_uv(mesh, subject, op.target, op.scale));
        // The companions: a copy or a dart's leg the same length along its
        // own direction (exactly home at scale 1); a convexifying move is
        // whole from the start and eases home with the revokes, its share
        // (1 - scale) / (1 - gamma), at most 1.
        for (const CompanionMove& c : op.companions) {
            const double share = c.whole ? std::min(1.0, (1 - op.scale) / (1 - options_.gamma)) : 1 - op.scale;
            edits.emplace_back(c.uv, op.scale >= 1.0 ? mesh.uv_original[c.uv]
                                                     : c.at(mesh, share));
        }
        if (op.scale >= 1.0) {
            for (const CompanionMove& c : op.companions) companion_of_.erase(c.uv);
            it = active_.erase(it);
        } else {
            it = std::next(it);
        }
    }
    std::sort(edits.begin(), edits.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    report.displaced = static_cast<int64_t>(companion_of_.size());
    for (const auto& [subject, op] : active_) report.displaced += !op.subject_stays;
    return edits;
}

std::vector<std::pair<int32_t, Vec2>> Esef::update_uv(const Mesh& mesh, const IntersectionAnalysis& analysis,
                                                      EsefReport& report)
{
    ++step_;
    std::erase_if(resting_, [&](const auto& entry) { return entry.second <= step_; });
    Round round(*this, mesh, analysis.coloring, report);
    round.count_greened();
    round.shrink_red_star_triangles();
    round.convexify_if_waiting_cannot_help(round.pull_out_most_red_vertices());
    // Lines 16-22: revoke every operation not applied this step.
    std::vector<std::pair<int32_t, Vec2>> edits = revoke_and_place(mesh, round.subjects(), report);
    for (const IntersectionPath& path : analysis.paths.paths)
        report.bli_paths += path.type == IntersectionType::BLI;
    return edits;
}

EsefUntangler::EsefUntangler(const Mesh& mesh, const Topology& topology, const EsefOptions& options,
                             double green_separation, double red_green_separation)
    : esef_(mesh, topology, options), policy_(topology, green_separation, red_green_separation, options.fan_rule),
      green_guard_(options.green_guard)
{
}

UntanglerUpdate EsefUntangler::update(const UntanglerInput& input)
{
    report_ = {};
    policy_.set_coloring(input.analysis.coloring, input.analysis.paths.pairs);
    UntanglerUpdate update;
    // A clean mesh with every uv at rest has nothing to schedule.
    if (input.analysis.paths.pairs.empty() && esef_.idle()) {
        update.skipped = true;
        return update;
    }
    update.uv_edits = esef_.update_uv(input.mesh, input.analysis, report_);
    return update;
}

std::optional<int64_t> EsefUntangler::guard(std::span<const int32_t> turned_red, int64_t red_growth, int attempt)
{
    static constexpr int RINGS[] = {0, 1, -1};
    const bool asked = green_guard_ == GreenGuard::VERTICES || (green_guard_ == GreenGuard::COUNT && red_growth > 0);
    if (!asked || attempt < 0 || attempt >= static_cast<int>(std::size(RINGS))) return std::nullopt;
    return policy_.guard(turned_red, RINGS[attempt]);
}

UntanglerCounters EsefUntangler::counters() const
{
    const EsefReport& e = report_;
    return {"",
            {{"pulls", e.pulls},
             {"shrinks", e.shrinks},
             {"revokes", e.revokes},
             {"tit_rejections", e.tit_rejections},
             {"waits", e.waits},
             {"no_target", e.no_target},
             {"seam_pulls", e.seam_pulls},
             {"dart_pulls", e.dart_pulls},
             {"convexifications", e.convexifications},
             {"turned_green", e.turned_green},
             {"steps_to_green", e.steps_to_green},
             {"seam_skips", e.seam_skips},
             {"displaced_uv_vertices", e.displaced},
             {"bli_paths", e.bli_paths},
             {"gave_up", e.gave_up},
             {"resting", e.resting},
             {"lagging", e.lagging}}};
}

} // namespace finesse
