#include "engine/simulation.hpp"

#include "dch/loop_bending.hpp"
#include "geometry/error.hpp"

#include <tbb/flow_graph.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <functional>
#include <optional>

namespace finesse {

namespace {

/// Wall time of `body()`, milliseconds.
template <class Body>
double timed_ms(Body&& body)
{
    const auto start = std::chrono::steady_clock::now();
    body();
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

/// Rethrows the exception being handled with `prefix` before its message,
/// keeping its type (NotPositiveDefinite, Error); other exceptions pass as
/// they are.
[[noreturn]] void rethrow_with(const std::string& prefix)
{
    try {
        throw;
    } catch (const NotPositiveDefinite& e) {
        throw NotPositiveDefinite(prefix + e.what(), e.column());
    } catch (const Error& e) {
        throw Error(prefix + e.what());
    }
}

/// How an analysis colors, after `before` (the last analysis; empty before
/// the first): LL corridors for ESEF, through vertices `before` found red.
ColoringOptions coloring_options(const DchSettings& dch, const IntersectionAnalysis& before)
{
    return {dch.method == DchMethod::ESEF && dch.ll_corridors, before.coloring.red_vertices};
}

} // namespace

/// The step graph. Built once; each step puts one message into the first
/// node and waits. Every node records its wall time.
struct Simulation::Graph {
    std::optional<tbb::global_control> threads;
    tbb::flow::graph graph;
    std::vector<std::unique_ptr<tbb::flow::continue_node<tbb::flow::continue_msg>>> nodes;
    std::vector<std::string> names;
    std::vector<double> ms;

    /// Adds a node that runs after the previous one.
    std::size_t add(const std::string& name, std::function<void()> body)
    {
        return add(name, std::move(body), {nodes.size() - 1});
    }

    /// Adds a node that runs after each of `after` (indices of nodes added
    /// before; none for the first node), concurrently with anything else.
    std::size_t add(const std::string& name, std::function<void()> body, std::initializer_list<std::size_t> after)
    {
        const std::size_t index = nodes.size();
        names.push_back(name);
        ms.push_back(0);
        nodes.push_back(std::make_unique<tbb::flow::continue_node<tbb::flow::continue_msg>>(
            graph, [this, index, body = std::move(body)](const tbb::flow::continue_msg&) {
                ms[index] = timed_ms(body);
            }));
        if (index > 0)
            for (const std::size_t before : after) tbb::flow::make_edge(*nodes[before], *nodes[index]);
        return index;
    }

    void run()
    {
        std::fill(ms.begin(), ms.end(), 0.0);
        nodes.front()->try_put(tbb::flow::continue_msg());
        try {
            graph.wait_for_all();
        } catch (...) {
            // A node threw: TBB cancelled the graph's tasks, and until the
            // graph is reset its context stays cancelled, so the parallel
            // loops inside the next step's nodes would skip their work.
            graph.reset();
            throw;
        }
    }
};

/// Untangling state: every cloth in one mesh (cloth 0's vertices, uv
/// vertices and triangles first), the method (which owns the pair policy
/// collision handling then uses), and the last analysis.
struct Simulation::Dch {
    Mesh mesh;
    Topology topology;
    std::vector<int32_t> uv_offset;  ///< per cloth, then the total
    std::unique_ptr<Untangler> method;
    IntersectionAnalysis analysis;
    std::vector<Vec3> v;              ///< scratch: start-of-step velocities, concatenated
    std::vector<double> inverse_mass; ///< scratch: 0 for pinned vertices

    // The green check: this step's collision handling inputs (for a redo)
    // and its analysis of the outcome, which the next step's analysis takes
    // over when the positions are still those.
    std::vector<Vec3> collision_x0, collision_x1;
    std::vector<double> collision_inverse_mass;
    IntersectionAnalysis checked;
    std::vector<Vec3> checked_x;  ///< the positions `checked` is of; empty: none

    // The clean start (thesis 2.4's premise): the last analysis that ran
    // found nothing, and every step since was defended pair by pair and ended
    // with its collision handling successful (no administrative quit, no
    // unresolved pair), with nothing from outside the step in between. The
    // next step then starts intersection-free and its analysis is skipped.
    bool proven_clean = false;
    bool edited = false;            ///< the host edited the cloth (set_uv) since the last step
    int32_t skipped_in_a_row = 0;   ///< analyses skipped since the last that ran

    std::optional<LoopBendingSchedule> loop_bending;  ///< ESEF with dch.loop_bending > 1
};

Simulation::Simulation(LoadedScene scene, const SimulationOptions& options)
    : scene_(std::move(scene)), graph_(std::make_unique<Graph>())
{
    if (options.threads < 0) throw Error("threads must be >= 0");
    if (options.threads > 0)
        graph_->threads.emplace(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(options.threads));
    const Scene& s = scene_.scene;
    for (std::size_t i = 0; i < scene_.cloths.size(); ++i) {
        const Mesh& mesh = scene_.cloths[i];
        Cloth cloth;
        // A drag's vertices are held as pinned ones are, and moved each step.
        std::vector<int32_t> held = s.cloths[i].pinned;
        for (const PinDrag& drag : s.cloths[i].drags) {
            held.insert(held.end(), drag.vertices.begin(), drag.vertices.end());
            Drag d{&drag, {}};
            for (const int32_t v : drag.vertices) d.start.push_back(mesh.x[v]);
            cloth.drags.push_back(std::move(d));
        }
        try {
            cloth.solver = std::make_unique<ImplicitSolver>(mesh, held, s.cloths[i].material, s.integrator);
        } catch (const Error& e) {
            throw Error((s.source.empty() ? std::string("scene") : s.source.string()) + ": /cloths/" + std::to_string(i) +
                        ": " + e.what());
        }
        cloth.state.x = mesh.x;
        cloth.state.v.assign(mesh.x.size(), Vec3::Zero());
        cloth.uv_vertex_triangles.resize(mesh.uv_original.size());
        for (int32_t t = 0; t < mesh.triangle_count(); ++t)
            for (int32_t u : mesh.uv_triangles[t]) cloth.uv_vertex_triangles[u].push_back(t);
        cloths_.push_back(std::move(cloth));
    }

    // One collision system over every cloth and obstacle.
    std::vector<Tri> triangles;
    cloth_vertex_offset_.push_back(0);
    for (const Mesh& mesh : scene_.cloths) {
        const int32_t offset = cloth_vertex_offset_.back();
        for (Tri t : mesh.triangles) {
            for (int32_t& v : t) v += offset;
            triangles.push_back(t);
        }
        cloth_vertex_offset_.push_back(offset + mesh.vertex_count());
    }
    const int32_t cloth_triangles = static_cast<int32_t>(triangles.size());
    int32_t vertices = cloth_vertex_offset_.back();
    double obstacle_thickness = 0;
    std::vector<int32_t> obstacle_vertex_counts;
    for (std::size_t o = 0; o < scene_.obstacles.size(); ++o) {
        obstacle_vertex_counts.push_back(scene_.obstacles[o].vertex_count());
        for (Tri t : scene_.obstacles[o].triangles) {
            for (int32_t& v : t) v += vertices;
            triangles.push_back(t);
        }
        vertices += scene_.obstacles[o].vertex_count();
        obstacle_thickness = std::max(obstacle_thickness, s.obstacles[o].thickness);
    }
    if (s.collision.enabled)
        collisions_ = std::make_unique<CollisionHandler>(std::move(triangles), cloth_triangles,
                                                         cloth_vertex_offset_.back(), obstacle_thickness,
                                                         s.collision.options, std::move(obstacle_vertex_counts));
    policy_ = std::make_unique<DefaultPairPolicy>(s.collision.options.thickness);
    if (s.collision.enabled && !scene_.obstacles.empty() && s.collision.contact_stiffness > 0) {
        std::vector<Tri> obstacle_triangles;
        int32_t first = 0;
        for (const Mesh& obstacle : scene_.obstacles) {
            for (Tri t : obstacle.triangles) {
                for (int32_t& v : t) v += first;
                obstacle_triangles.push_back(t);
            }
            first += obstacle.vertex_count();
        }
        contacts_ = std::make_unique<ObstacleContacts>(std::move(obstacle_triangles));
    }

    if (s.dch.method != DchMethod::NONE) {
        dch_ = std::make_unique<Dch>();
        if (s.dch.method == DchMethod::ESEF && s.dch.loop_bending > 1)
            dch_->loop_bending.emplace(s.dch.loop_bending, s.dch.loop_bending_growth, s.dch.loop_bending_patience,
                                       s.dch.loop_bending_max);
        Mesh& all = dch_->mesh;
        dch_->uv_offset.push_back(0);
        for (const Mesh& mesh : scene_.cloths) {
            const int32_t v0 = all.vertex_count(), u0 = all.uv_vertex_count();
            all.x.insert(all.x.end(), mesh.x.begin(), mesh.x.end());
            all.uv_original.insert(all.uv_original.end(), mesh.uv_original.begin(), mesh.uv_original.end());
            all.uv_current.insert(all.uv_current.end(), mesh.uv_current.begin(), mesh.uv_current.end());
            for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
                all.triangles.push_back({mesh.triangles[t][0] + v0, mesh.triangles[t][1] + v0, mesh.triangles[t][2] + v0});
                all.uv_triangles.push_back(
                    {mesh.uv_triangles[t][0] + u0, mesh.uv_triangles[t][1] + u0, mesh.uv_triangles[t][2] + u0});
                all.triangle_group.push_back(-1);
            }
            dch_->uv_offset.push_back(all.uv_vertex_count());
        }
        all.has_design_uv = true;
        dch_->topology = Topology::build(all);
        dch_->method = make_untangler(s.dch, {all, dch_->topology, s.collision.options.thickness, s.dt});
        graph_->add("intersection_analysis", [this] { analyze_intersections_node(); });
        graph_->add("dch_schedule", [this] { dch_schedule_node(); });
    }

    graph_->add("rest_refresh", [this] {
        bool any = false;
        for (std::size_t i = 0; i < cloths_.size(); ++i) {
            Cloth& c = cloths_[i];
            if (c.dirty_triangles.empty()) continue;
            any = true;
            std::sort(c.dirty_triangles.begin(), c.dirty_triangles.end());
            c.dirty_triangles.erase(std::unique(c.dirty_triangles.begin(), c.dirty_triangles.end()),
                                    c.dirty_triangles.end());
            RestRefresh r;
            try {
                r = c.solver->refresh_rest(scene_.cloths[i], c.dirty_triangles);
            } catch (...) {
                rethrow_with("/cloths/" + std::to_string(i) + ": ");
            }
            stats_.refreshed.triangles += r.triangles;
            stats_.refreshed.hinges += r.hinges;
            c.dirty_triangles.clear();
        }
        if (!any) ++stats_.skips["rest_refresh"];
    });
    const std::size_t contact_planes = graph_->add("contact_planes", [this] { find_contact_planes(); });
    graph_->add("assembly", [this] {
        for (std::size_t i = 0; i < cloths_.size(); ++i) try {
                move_drags(cloths_[i]);
                cloths_[i].solver->assemble(cloths_[i].state, scene_.scene.dt, scene_.scene.gravity);
            } catch (...) {
                rethrow_with("/cloths/" + std::to_string(i) + ": ");
            }
    });
    const std::size_t solve = graph_->add("solve", [this] {
        for (std::size_t i = 0; i < cloths_.size(); ++i) try {
                cloths_[i].solver->solve();
            } catch (...) {
                rethrow_with("/cloths/" + std::to_string(i) + ": ");
            }
    });
    if (collisions_ && !scene_.obstacles.empty()) {
        // The obstacles' broad-phase trees for the step's motion, beside the
        // cloth's assembly and solve (built only when the obstacles move).
        const std::size_t obstacle_trees = graph_->add(
            "obstacle_trees",
            [this] {
                const ObstacleMotion& m = obstacle_motion();
                collisions_->prepare_obstacles(m.x0, m.x1);
            },
            {contact_planes});
        graph_->add("collision", [this] { handle_collisions(); }, {solve, obstacle_trees});
    } else {
        graph_->add("collision", [this] { handle_collisions(); });
    }
    if (dch_) graph_->add("green_check", [this] { green_check_node(); });
    graph_->add("commit", [this] {
        for (Cloth& c : cloths_) c.solver->commit(c.state);
    });
}

Simulation::~Simulation() = default;

const char* to_string(AnalysisSource source)
{
    switch (source) {
    case AnalysisSource::RAN: return "ran";
    case AnalysisSource::GREEN_CHECK: return "green_check";
    case AnalysisSource::CLEAN_START: return "clean_start";
    }
    return "?";
}

void Simulation::set_pair_policy(std::unique_ptr<PairPolicy> policy)
{
    if (!policy) throw Error("set_pair_policy: no policy");
    if (dch_) throw Error("set_pair_policy: the scene's DCH method sets the pair policy");
    policy_ = std::move(policy);
}

const IntersectionAnalysis* Simulation::last_analysis() const { return dch_ ? &dch_->analysis : nullptr; }

const Untangler* Simulation::untangler() const { return dch_ ? dch_->method.get() : nullptr; }

std::span<const Vec2> Simulation::untangling_uv() const
{
    if (!dch_) return {};
    return dch_->mesh.uv_current;
}

void Simulation::analyze_intersections_node()
{
    Dch& d = *dch_;
    for (std::size_t i = 0; i < cloths_.size(); ++i)
        std::copy(cloths_[i].state.x.begin(), cloths_[i].state.x.end(), d.mesh.x.begin() + cloth_vertex_offset_[i]);
    DchStepReport& r = stats_.dch;
    r.enabled = true;
    if (!d.checked_x.empty() && d.checked_x == d.mesh.x) {
        // The last step's green check analyzed these very positions.
        d.analysis = std::move(d.checked);
        r.analysis_source = AnalysisSource::GREEN_CHECK;
        ++stats_.skips["intersection_analysis"];
    } else if (d.proven_clean && !d.edited && d.skipped_in_a_row + 1 < scene_.scene.dch.analysis_every) {
        // A clean start: the last analysis (which found nothing) stands.
        ++d.skipped_in_a_row;
        r.analysis_source = AnalysisSource::CLEAN_START;
        ++stats_.skips["intersection_analysis"];
    } else {
        d.analysis = analyze_intersections(d.mesh, d.topology, coloring_options(scene_.scene.dch, d.analysis));
        d.skipped_in_a_row = 0;
    }
    d.checked_x.clear();
    d.edited = false;
    if (r.analysis_source != AnalysisSource::CLEAN_START) r.analysis = d.analysis.timings;
    r.intersecting_pairs = static_cast<int64_t>(d.analysis.paths.pairs.size());
    r.paths = static_cast<int64_t>(d.analysis.paths.paths.size());
    for (const IntersectionType t : {IntersectionType::CLOSED, IntersectionType::CROSS, IntersectionType::EIGHT,
                                     IntersectionType::LL, IntersectionType::BIBI, IntersectionType::BBII,
                                     IntersectionType::BLI})
        r.intersections_by_type[std::string(to_string(t))] = 0;
    for (const Intersection& i : d.analysis.paths.intersections)
        ++r.intersections_by_type[std::string(to_string(i.type))];
    r.red_vertices = std::count(d.analysis.coloring.red_vertices.begin(), d.analysis.coloring.red_vertices.end(), 1);
    r.out_most_red_vertices = static_cast<int64_t>(d.analysis.coloring.out_most_red_vertices.size());
    r.red_star_triangles = static_cast<int64_t>(d.analysis.coloring.red_star_triangles.size());
    r.corridor_vertices = static_cast<int64_t>(d.analysis.coloring.corridor_vertices.size());
}

void Simulation::boost_loop_bending()
{
    Dch& d = *dch_;
    if (!d.loop_bending) return;
    const DchSettings& settings = scene_.scene.dch;
    const double factor = d.loop_bending->next(static_cast<int64_t>(d.analysis.paths.pairs.size()));
    const std::vector<uint8_t> core = loop_bending_core(d.analysis.paths, d.topology, settings.loop_bending_rings);
    int64_t boosted = 0;
    for (std::size_t c = 0; c < cloths_.size(); ++c) {
        ImplicitSolver& solver = *cloths_[c].solver;
        const std::vector<int32_t> hinges = loop_bending_hinges(solver.rest().hinges, core, cloth_vertex_offset_[c]);
        if (hinges.empty() && solver.boosted_hinges() == 0) continue;
        solver.set_bending_boost(hinges, factor);
        boosted += solver.boosted_hinges();
    }
    stats_.dch.boosted_hinges = boosted;
    stats_.dch.loop_bending_factor = boosted > 0 ? factor : 1;
}

void Simulation::dch_schedule_node()
{
    Dch& d = *dch_;
    if (making_tangles()) {  // the tangle maker's steps: nothing to untangle yet
        stats_.dch.counters = d.method->counters();  // all zero: the method has not run
        ++stats_.skips["dch_schedule"];
        return;
    }
    boost_loop_bending();
    d.v.clear();
    d.inverse_mass.clear();
    for (const Cloth& c : cloths_) {
        d.v.insert(d.v.end(), c.state.v.begin(), c.state.v.end());
        const auto& mass = c.solver->rest().vertex_mass;
        for (std::size_t v = 0; v < mass.size(); ++v)
            d.inverse_mass.push_back(c.solver->is_pinned()[v] || !(mass[v] > 0) ? 0.0 : 1.0 / mass[v]);
    }
    const UntanglerUpdate update =
        d.method->update({d.mesh, d.topology, d.analysis, d.v, d.inverse_mass, scene_.scene.dt});
    stats_.dch.counters = d.method->counters();
    if (update.skipped) {
        ++stats_.skips["dch_schedule"];
        return;
    }
    for (const auto& [uv_vertex, uv] : update.uv_edits) {
        const auto cloth = static_cast<int32_t>(
            std::upper_bound(d.uv_offset.begin(), d.uv_offset.end(), uv_vertex) - d.uv_offset.begin() - 1);
        edit_uv(cloth, uv_vertex - d.uv_offset[cloth], uv);
    }
    // The seam's velocity changes (dch/untangler.hpp), before assembly.
    for (const auto& [vertex, dv] : update.velocity_changes) {
        if (vertex < 0 || vertex >= cloth_vertex_offset_.back() || !(d.inverse_mass[vertex] > 0) || !dv.allFinite())
            throw Error("dch: velocity change of vertex " + std::to_string(vertex) +
                        " (out of range, pinned or not finite)");
        const auto cloth = static_cast<int32_t>(
            std::upper_bound(cloth_vertex_offset_.begin(), cloth_vertex_offset_.end(), vertex) -
            cloth_vertex_offset_.begin() - 1);
        cloths_[cloth].state.v[vertex - cloth_vertex_offset_[cloth]] += dv;
    }
}

const Simulation::ObstacleMotion& Simulation::obstacle_motion()
{
    ObstacleMotion& m = obstacle_motion_;
    if (m.step == stats_.step) return m;
    const double t0 = static_cast<double>(stats_.step - 1) * scene_.scene.dt, t1 = stats_.time;
    m.step = stats_.step;
    m.x0.clear();
    m.x1.clear();
    for (int32_t o = 0; o < static_cast<int32_t>(scene_.obstacles.size()); ++o) {
        const std::vector<Vec3> a = obstacle_positions(o, t0), b = obstacle_positions(o, t1);
        m.x0.insert(m.x0.end(), a.begin(), a.end());
        m.x1.insert(m.x1.end(), b.begin(), b.end());
    }
    return m;
}

std::vector<Vec3> Simulation::obstacle_positions(int32_t obstacle, double time) const
{
    const Keyframe pose = obstacle_pose(scene_.scene.obstacles.at(obstacle), time);
    std::vector<Vec3> x;
    for (const Vec3& p : scene_.obstacles.at(obstacle).x) x.push_back(apply_pose(pose, p));
    return x;
}

void Simulation::find_contact_planes()
{
    if (!contacts_) {
        ++stats_.skips["contact_planes"];
        return;
    }
    const ObstacleMotion& m = obstacle_motion();
    double thickness = 0;
    for (const auto& obstacle : scene_.scene.obstacles) thickness = std::max(thickness, obstacle.thickness);
    for (Cloth& c : cloths_) {
        const auto& mass = c.solver->rest().vertex_mass;
        std::vector<uint8_t> free(mass.size());
        for (std::size_t v = 0; v < mass.size(); ++v) free[v] = !c.solver->is_pinned()[v] && mass[v] > 0;
        std::vector<ContactPlane> planes = contacts_->find(c.state.x, c.state.v, free, m.x0, m.x1, scene_.scene.dt,
                                                           scene_.scene.gravity, thickness);
        stats_.contact_planes += static_cast<int64_t>(planes.size());
        c.solver->set_contact_planes(std::move(planes), scene_.scene.collision.contact_stiffness);
    }
}

void Simulation::move_drags(Cloth& cloth) const
{
    if (cloth.drags.empty()) return;
    std::vector<std::pair<int32_t, Vec3>> targets;
    for (const Drag& d : cloth.drags) {
        const Keyframe pose = keyframe_pose(d.spec->keyframes, stats_.time);  // the step's end
        for (std::size_t k = 0; k < d.start.size(); ++k) targets.emplace_back(d.spec->vertices[k], apply_pose(pose, d.start[k]));
    }
    cloth.solver->set_pin_targets(std::move(targets));
}

void Simulation::handle_collisions()
{
    if (!collisions_) {
        ++stats_.skips["collision"];
        return;
    }
    if (scene_.obstacles.empty()) ++stats_.skips["body_collision"];
    std::vector<Vec3> x0, x1;
    std::vector<double> inverse_mass;
    for (Cloth& c : cloths_) {
        const std::vector<Vec3>& proposed = c.solver->proposed_positions();
        x0.insert(x0.end(), c.state.x.begin(), c.state.x.end());
        x1.insert(x1.end(), proposed.begin(), proposed.end());
        const auto& mass = c.solver->rest().vertex_mass;
        for (std::size_t v = 0; v < mass.size(); ++v)
            inverse_mass.push_back(c.solver->is_pinned()[v] || !(mass[v] > 0) ? 0.0 : 1.0 / mass[v]);
    }
    const ObstacleMotion& m = obstacle_motion();
    x0.insert(x0.end(), m.x0.begin(), m.x0.end());
    x1.insert(x1.end(), m.x1.begin(), m.x1.end());
    inverse_mass.insert(inverse_mass.end(), m.x0.size(), 0.0);
    if (dch_ && dch_->method->checks_green() && !dch_->analysis.paths.pairs.empty()) {
        dch_->collision_x0 = x0;
        dch_->collision_x1 = x1;
        dch_->collision_inverse_mass = inverse_mass;
    }
    if (dch_) dch_->method->set_step_motion(x1);
    static const PassThroughPolicy pass_through;
    if (making_tangles()) ++stats_.skips["self_collision"];
    const PairPolicy& policy = making_tangles() ? pass_through : dch_ ? dch_->method->pair_policy() : *policy_;
    resolve_collisions(x0, std::move(x1), inverse_mass, policy);
}

void Simulation::resolve_collisions(const std::vector<Vec3>& x0, std::vector<Vec3> x1,
                                    const std::vector<double>& inverse_mass, const PairPolicy& policy)
{
    const CollisionSpec& spec = scene_.scene.collision;
    // The DCH at work: the stages that keep an untangling step stable.
    const bool tangled = dch_ && !dch_->analysis.paths.pairs.empty() && !making_tangles();
    const bool relax = spec.relaxes_response(scene_.scene.dch.method);
    const std::vector<Vec3> solved = tangled && relax ? x1 : std::vector<Vec3>{};
    stats_.relaxation = {};
    stats_.energy_guard = {};
    stats_.energy_guard_ms = 0;
    stats_.collision = collisions_->resolve(x0, x1, inverse_mass, policy, scene_.scene.dt);
    if (relax) {
        if (tangled)
            relax_after_response(x0, solved, x1, inverse_mass, policy);
        else
            ++stats_.skips["relaxation"];
    }
    if (spec.guards_energy(scene_.scene.dch.method)) {
        if (tangled) {
            stats_.energy_guard_ms = timed_ms([&] { guard_step_energy(x0, x1, inverse_mass); });
        } else
            ++stats_.skips["energy_guard"];
    }
    for (std::size_t i = 0; i < cloths_.size(); ++i) {
        std::vector<Vec3>& proposed = cloths_[i].solver->proposed_positions();
        std::copy(x1.begin() + cloth_vertex_offset_[i], x1.begin() + cloth_vertex_offset_[i + 1], proposed.begin());
    }
}

void Simulation::relax_after_response(const std::vector<Vec3>& x0, const std::vector<Vec3>& solved,
                                      std::vector<Vec3>& x1, const std::vector<double>& inverse_mass,
                                      const PairPolicy& policy)
{
    RelaxationReport& r = stats_.relaxation;
    r.ran = true;
    r.first_response_ms = stats_.collision.broad_phase_ms + stats_.collision.narrow_phase_ms + stats_.collision.response_ms;
    r.solve_ms = timed_ms([&] {
        for (std::size_t i = 0; i < cloths_.size(); ++i) {
            const int32_t first = cloth_vertex_offset_[i], end = cloth_vertex_offset_[i + 1];
            std::vector<Vec3>& proposed = cloths_[i].solver->proposed_positions();
            std::vector<Vec3> held(proposed.size(), Vec3::Zero());
            for (int32_t v = first; v < end; ++v) {
                const Vec3 correction = x1[v] - solved[v];
                proposed[v - first] = x1[v];
                if (correction.squaredNorm() > 0) {
                    held[v - first] = correction.normalized();
                    ++r.held_vertices;
                }
            }
            const ImplicitSolver::Relaxation step = cloths_[i].solver->relax(held);
            r.potential_drop += step.potential_before - step.potential_after;
            std::copy(proposed.begin(), proposed.end(), x1.begin() + first);
        }
    });
    // The relaxed motion is certified afresh.
    stats_.collision = collisions_->resolve(x0, x1, inverse_mass, policy, scene_.scene.dt);
}

void Simulation::guard_step_energy(const std::vector<Vec3>& x0, std::vector<Vec3>& x1,
                                   const std::vector<double>& inverse_mass)
{
    // The guard's argument needs the vertices the response may not move to
    // stay put over the step (solver/energy_guard.hpp).
    for (std::size_t v = 0; v < x0.size(); ++v)
        if (inverse_mass[v] == 0 && x1[v] != x0[v]) {
            ++stats_.skips["energy_guard"];
            return;
        }
    const Vec3& gravity = scene_.scene.gravity;
    double start = 0;
    for (const Cloth& c : cloths_) start += c.solver->energy(c.state, gravity).total();
    stats_.energy_guard = guard_energy(x0, x1, start, [&](std::span<const Vec3> x) {
        double e = 0;
        for (std::size_t i = 0; i < cloths_.size(); ++i) {
            const std::size_t first = cloth_vertex_offset_[i], count = cloth_vertex_offset_[i + 1] - first;
            e += cloths_[i].solver->committed_energy(x.subspan(first, count), cloths_[i].state, gravity).total();
        }
        return e;
    });
}

void Simulation::green_check_node()
{
    Dch& d = *dch_;
    GreenCheckReport& r = stats_.dch.green_check;
    // With nothing intersecting at the start every pair is green and
    // collision handling defends it, so nothing can turn red.
    if (!d.method->checks_green() || (collisions_ && d.analysis.paths.pairs.empty()) || making_tangles()) {
        ++stats_.skips["green_check"];
        return;
    }
    r.ran = true;
    const std::vector<uint8_t>& red_before = d.analysis.coloring.red_vertices;
    std::vector<int32_t> turned_red;
    for (;;) {
        for (std::size_t i = 0; i < cloths_.size(); ++i) {
            const std::vector<Vec3>& proposed = cloths_[i].solver->proposed_positions();
            std::copy(proposed.begin(), proposed.end(), d.mesh.x.begin() + cloth_vertex_offset_[i]);
        }
        d.checked = analyze_intersections(d.mesh, d.topology, coloring_options(scene_.scene.dch, d.analysis));
        turned_red.clear();
        for (int32_t v = 0; v < d.mesh.vertex_count(); ++v)
            if (d.checked.coloring.red_vertices[v] && !red_before[v]) turned_red.push_back(v);
        r.turned_red = static_cast<int64_t>(turned_red.size());
        if (turned_red.empty() || !collisions_) break;
        const int64_t growth =
            std::count(d.checked.coloring.red_vertices.begin(), d.checked.coloring.red_vertices.end(), 1) -
            std::count(red_before.begin(), red_before.end(), 1);
        const std::optional<int64_t> guarded = d.method->guard(turned_red, growth, static_cast<int>(r.redos));
        if (!guarded) break;
        ++r.redos;
        r.guarded_vertices = *guarded;
        // Collision handling again, from the solve's positions.
        resolve_collisions(d.collision_x0, d.collision_x1, d.collision_inverse_mass, d.method->pair_policy());
    }
    d.checked_x = d.mesh.x;
}

void Simulation::set_uv(int32_t cloth, int32_t uv_vertex, const Vec2& uv)
{
    edit_uv(cloth, uv_vertex, uv);
    // Not a motion the step's collision handling saw: the next step's
    // analysis runs.
    if (dch_) dch_->edited = true;
}

void Simulation::edit_uv(int32_t cloth, int32_t uv_vertex, const Vec2& uv)
{
    Mesh& mesh = scene_.cloths.at(cloth);
    if (uv_vertex < 0 || uv_vertex >= mesh.uv_vertex_count())
        throw Error("set_uv: uv vertex " + std::to_string(uv_vertex) + " out of range");
    if (!uv.allFinite()) throw Error("set_uv: uv is not finite");
    mesh.uv_current[uv_vertex] = uv;
    // The DCH method's copy (all cloths together) sees every edit: its TIT
    // and its pulls start from the uv as it is.
    if (dch_) dch_->mesh.uv_current[dch_->uv_offset[cloth] + uv_vertex] = uv;
    Cloth& c = cloths_[cloth];
    c.dirty_triangles.insert(c.dirty_triangles.end(), c.uv_vertex_triangles[uv_vertex].begin(),
                             c.uv_vertex_triangles[uv_vertex].end());
}

const StepStats& Simulation::step()
{
    const int64_t step = stats_.step + 1;
    StepStats before = std::move(stats_);
    stats_ = StepStats{};
    stats_.step = step;
    stats_.time = static_cast<double>(step) * scene_.scene.dt;
    try {
        graph_->run();
    } catch (...) {
        // Nothing was committed (commit is the last node): the cloths are
        // as before the step, and so are the stats and the step count. The
        // next step analyzes afresh.
        stats_ = std::move(before);
        if (dch_) dch_->proven_clean = false;
        rethrow_with("step " + std::to_string(step) + ": ");
    }
    if (dch_) {
        const CollisionReport& c = stats_.collision;
        dch_->proven_clean = collisions_ && !making_tangles() && dch_->analysis.paths.pairs.empty() &&
                             dch_->method->defends_every_pair() &&
                             !c.administrative_quit && c.unresolved_pairs == 0;
    }
    for (std::size_t n = 0; n < graph_->names.size(); ++n) stats_.node_ms.emplace_back(graph_->names[n], graph_->ms[n]);
    for (const Cloth& c : cloths_) {
        const EnergyReport e = c.solver->energy(c.state, scene_.scene.gravity);
        stats_.energy.membrane += e.membrane;
        stats_.energy.bending += e.bending;
        stats_.energy.gravity += e.gravity;
        stats_.energy.kinetic += e.kinetic;
        for (const Vec3& v : c.state.v) stats_.max_velocity = std::max(stats_.max_velocity, v.norm());
        stats_.newton_iterations += c.solver->newton_iterations_last_step();
        stats_.symbolic_analyses += c.solver->symbolic_analyses();
        stats_.factorizations += c.solver->linear_solve_last_step().factorizations;
        stats_.pcg_iterations += c.solver->linear_solve_last_step().pcg_iterations;
    }
    return stats_;
}

} // namespace finesse
