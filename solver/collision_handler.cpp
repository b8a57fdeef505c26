#include "solver/collision_handler.hpp"

#include "geometry/ccd.hpp"
#include "geometry/distance.hpp"
#include "geometry/disjoint_sets.hpp"
#include "geometry/error.hpp"
#include "solver/collision_contact.hpp"
#include "solver/collision_filters.hpp"
#include "solver/inelastic_projection.hpp"

#include <Eigen/Geometry>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_sort.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <optional>

namespace finesse {
namespace {

using Candidate = CollisionHandler::Candidate;

/// CCD distance tolerance as a fraction of a pair's minimum separation.
constexpr double CCD_TOLERANCE_FRACTION = 0.01;
/// CCD parameter boxes per pair before it is (conservatively) taken as a hit.
constexpr int64_t CCD_MAX_BOXES = 100'000;
/// A pair that starts a step closer than its CCD separation eta (a tangled
/// start, or a separation raised for it, as m-CCH raises red-green pairs to
/// eps_RG) would be a hit at t = 0 whatever its motion, so nothing could
/// resolve it. It is defended this step at this fraction of its start
/// distance instead: it may not come closer than that, and in particular may
/// not cross, while the proximity impulses move it back toward its
/// separation.
constexpr double CLOSE_START_FRACTION = 0.5;
/// A proximity pass after the first leaves a pair alone whose predicted end
/// distance falls short of its separation by less than this fraction of it:
/// the earlier pass left it at the separation up to rounding.
constexpr double PROXIMITY_SLACK = 1e-6;

/// A unit normal for a contact whose gap has (nearly) vanished: the gap at
/// the start of the step, else the triangle's or the two edges' normal.
Vec3 fallback_normal(const Candidate& c, const Contact& at_t0, const std::vector<Vec3>& x0)
{
    if (at_t0.gap.squaredNorm() > 0) return at_t0.gap.normalized();
    const Vec3 n = c.vertex_face ? Vec3((x0[c.v[2]] - x0[c.v[1]]).cross(x0[c.v[3]] - x0[c.v[1]]))
                                 : Vec3((x0[c.v[1]] - x0[c.v[0]]).cross(x0[c.v[3]] - x0[c.v[2]]));
    return n.squaredNorm() > 0 ? n.normalized() : Vec3::UnitX();
}

/// Changes the velocities of a candidate's vertices so that the gap's
/// normal velocity becomes at least `target_normal_velocity`, with Coulomb
/// friction on the tangential part (Bridson et al. 2002, section 7.2).
/// Returns false if no vertex can move.
bool apply_impulse(const Candidate& c, const Contact& contact, const Vec3& n, double target_normal_velocity,
                   std::vector<Vec3>& v, const std::vector<double>& inverse_mass, double friction)
{
    double denominator = 0, normal_velocity = 0;
    Vec3 relative = Vec3::Zero();
    for (int i = 0; i < 4; ++i) {
        denominator += contact.w[i] * contact.w[i] * inverse_mass[c.v[i]];
        relative += contact.w[i] * v[c.v[i]];
    }
    if (!(denominator > 0)) return false;
    normal_velocity = relative.dot(n);
    const double dn = target_normal_velocity - normal_velocity;
    if (dn <= 0) return true;
    const Vec3 tangential = relative - normal_velocity * n;
    const double t_norm = tangential.norm();
    Vec3 change = dn * n;
    if (t_norm > 0) change -= std::min(friction * dn, t_norm) / t_norm * tangential;
    for (int i = 0; i < 4; ++i) v[c.v[i]] += (contact.w[i] * inverse_mass[c.v[i]] / denominator) * change;
    return true;
}

/// The rigid motion taking the points `from` onto `to` in the least-squares
/// sense (Kabsch; Umeyama 1991 without scaling): exact, up to rounding, for
/// a rigid obstacle's keyframed step. Fewer than three points: a translation.
RigidMotion fit_rigid_motion(std::span<const Vec3> from, std::span<const Vec3> to)
{
    RigidMotion m;
    const auto n = static_cast<Eigen::Index>(from.size());
    if (n == 0) return m;
    Vec3 a = Vec3::Zero(), b = Vec3::Zero();
    for (Eigen::Index i = 0; i < n; ++i) {
        a += from[i];
        b += to[i];
    }
    a /= static_cast<double>(n);
    b /= static_cast<double>(n);
    if (n >= 3) {
        Eigen::Matrix3Xd p(3, n), q(3, n);
        for (Eigen::Index i = 0; i < n; ++i) {
            p.col(i) = from[i];
            q.col(i) = to[i];
        }
        const Eigen::Matrix4d t = Eigen::umeyama(p, q, false);
        m.rotation = t.topLeftCorner<3, 3>();
        m.translation = t.topRightCorner<3, 1>();
    } else {
        m.translation = b - a;
    }
    return m;
}

} // namespace

/// The arrays a resolution fills, kept by the handler so that their memory
/// (tens of MB for a garment in folds) is not allocated and faulted in
/// again every step.
struct CollisionHandler::Workspace {
    std::vector<Vec3> v;
    std::vector<uint8_t> dirty, hit, close_start, near;
    std::vector<double> toi, eta;
    std::vector<Contact> start;
    std::vector<uint8_t> moved_flag;
    std::vector<int32_t> moved;
};

CollisionHandler::CollisionHandler(std::vector<Tri> triangles, int32_t cloth_triangles, int32_t cloth_vertices,
                                   double obstacle_thickness, const CollisionOptions& options,
                                   std::vector<int32_t> obstacle_vertex_counts)
    : triangles_(std::move(triangles)), cloth_triangles_(cloth_triangles), cloth_vertices_(cloth_vertices),
      obstacle_thickness_(obstacle_thickness), options_(options),
      broad_phase_(triangles_, cloth_triangles, cloth_vertices, options.thickness, obstacle_thickness,
                   options.reach_allowance),
      workspace_(std::make_unique<Workspace>())
{
    if (!obstacle_vertex_counts.empty()) {
        obstacle_start_.push_back(cloth_vertices);
        for (const int32_t count : obstacle_vertex_counts) {
            if (count < 0) throw Error("collision: an obstacle's vertex count must be >= 0");
            obstacle_start_.push_back(obstacle_start_.back() + count);
        }
    }
    if (!(options.thickness > 0) || !(obstacle_thickness >= 0))
        throw Error("collision: thickness must be > 0 and obstacle thickness >= 0");
    if (!(options.min_separation_fraction > 0 && options.min_separation_fraction <= 1))
        throw Error("collision: min_separation_fraction must be in (0, 1]");
    if (options.proximity_iterations < 0 || options.impulse_iterations < 0 || options.inelastic_iterations < 0 ||
        options.zone_iterations < 0)
        throw Error("collision: iteration counts must be >= 0");
}

CollisionHandler::~CollisionHandler() = default;
CollisionHandler::CollisionHandler(CollisionHandler&&) noexcept = default;
CollisionHandler& CollisionHandler::operator=(CollisionHandler&&) noexcept = default;

std::vector<Candidate> CollisionHandler::candidates(const std::vector<Vec3>& x0, const std::vector<Vec3>& x1,
                                                    const std::vector<double>& inverse_mass,
                                                    const PairPolicy& policy) const
{
    CollisionCandidates broad_phase(triangles_, cloth_triangles_, cloth_vertices_, options_.thickness,
                                    obstacle_thickness_);
    broad_phase.start_step(x0, x1, inverse_mass, policy);
    return broad_phase.candidates();
}

void move_rigidly(std::span<const int32_t> zone, const std::vector<Vec3>& x0, const std::vector<double>& inverse_mass,
                  double dt, std::vector<Vec3>& v, const RigidMotion& anchor)
{
    bool anchored = false;
    double mass = 0;
    Vec3 centre = Vec3::Zero(), momentum = Vec3::Zero();
    for (const int32_t i : zone) {
        if (!(inverse_mass[i] > 0)) {
            anchored = true;
            continue;
        }
        const double m = 1.0 / inverse_mass[i];
        mass += m;
        centre += m * x0[i];
        momentum += m * v[i];
    }
    if (anchored || !(mass > 0)) {
        // A zone touching a pinned or obstacle vertex moves with it.
        for (const int32_t i : zone)
            if (inverse_mass[i] > 0) v[i] = (anchor(x0[i]) - x0[i]) / dt;
        return;
    }
    centre /= mass;
    const Vec3 v_centre = momentum / mass;
    Vec3 angular = Vec3::Zero();
    Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
    for (const int32_t i : zone) {
        const double m = 1.0 / inverse_mass[i];
        const Vec3 r = x0[i] - centre;
        angular += m * r.cross(v[i] - v_centre);
        inertia += m * (r.squaredNorm() * Eigen::Matrix3d::Identity() - r * r.transpose());
    }
    // A (near) singular inertia (collinear zone): the pseudo-inverse's spin.
    const Vec3 omega = inertia.completeOrthogonalDecomposition().solve(angular);
    // A true rotation by |omega| dt, not the linearised x0 + dt omega x r,
    // which stretches every edge of the zone by sqrt(1 + (|omega| dt)^2)
    // and, step after step, pumps energy into a big spinning zone.
    const double angle = omega.norm() * dt;
    const Eigen::Matrix3d turn =
        angle > 0 ? Eigen::AngleAxisd(angle, omega / omega.norm()).toRotationMatrix() : Eigen::Matrix3d::Identity();
    for (const int32_t i : zone)
        v[i] = v_centre + (turn * (x0[i] - centre) - (x0[i] - centre)) / dt;
}

/// One call of resolve(): the step's motion, the velocities the impulses
/// change, the candidates' narrow-phase results, and the stages of Bridson,
/// Fedkiw and Anderson 2002 (section 7) as named functions.
class CollisionHandler::Resolution {
public:
    Resolution(CollisionHandler& handler, const std::vector<Vec3>& x0, std::vector<Vec3>& x1,
               const std::vector<double>& inverse_mass, const PairPolicy& policy, double dt)
        : h_(handler), x0_(x0), x1_(x1), inverse_mass_(inverse_mass), policy_(policy), dt_(dt),
          v_(handler.workspace_->v), dirty_(handler.workspace_->dirty), hit_(handler.workspace_->hit),
          close_start_(handler.workspace_->close_start), near_(handler.workspace_->near),
          toi_(handler.workspace_->toi), eta_(handler.workspace_->eta), start_(handler.workspace_->start),
          moved_flag_(handler.workspace_->moved_flag), moved_(handler.workspace_->moved)
    {
        for (auto* per_candidate : {&dirty_, &hit_, &close_start_, &near_}) per_candidate->clear();
        toi_.clear();
        eta_.clear();
        start_.clear();
        moved_.clear();
        moved_flag_.assign(x0.size(), 0);
        v_.resize(x0.size());
        for (std::size_t i = 0; i < x0.size(); ++i) v_[i] = (x1[i] - x0[i]) / dt;
    }

    CollisionReport run()
    {
        const Clock::time_point start = Clock::now();
        timed(report_.broad_phase_ms, [&] { h_.broad_phase_.start_step(x0_, x1_, inverse_mass_, policy_); });
        proximity_impulses();
        if (!collision_impulses() && !inelastic_zones()) {
            rigid_zones();
            last_resort();
        }
        const CandidateReport& b = h_.broad_phase_.report();
        report_.broad_phase = b;
        report_.vertex_face_candidates = b.vertex_face;
        report_.edge_edge_candidates = b.edge_edge;
        report_.close_start_pairs = std::count(close_start_.begin(), close_start_.end(), 1);
        report_.response_ms =
            std::max(0.0, ms_since(start) - report_.broad_phase_ms - report_.narrow_phase_ms);
        return report_;
    }

private:
    using Clock = std::chrono::steady_clock;
    static double ms_since(Clock::time_point start)
    {
        return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
    }
    template <class F>
    static void timed(double& total, F&& f)
    {
        const Clock::time_point start = Clock::now();
        f();
        total += ms_since(start);
    }
    const std::vector<Candidate>& candidates() const { return h_.broad_phase_.candidates(); }

    /// x1 = x0 + dt v for the candidate's free vertices; records which moved.
    void sync(const Candidate& c)
    {
        for (const int32_t i : c.v)
            if (inverse_mass_[i] > 0) set_end(i, x0_[i] + dt_ * v_[i]);
    }
    void set_end(int32_t i, const Vec3& p)
    {
        if (p == x1_[i]) return;
        x1_[i] = p;
        if (!moved_flag_[i]) {
            moved_flag_[i] = 1;
            moved_.push_back(i);
        }
    }

    /// After a pass changed end positions: the candidates of the moved
    /// vertices are tested again, and boxes that no longer hold their
    /// primitive's motion grow (and may bring new candidates).
    void after_moves()
    {
        if (moved_.empty()) return;
        std::sort(moved_.begin(), moved_.end());
        for (const int32_t i : moved_) {
            moved_flag_[i] = 0;
            h_.broad_phase_.for_each_of_vertex(i, [&](int32_t k) { dirty_[k] = 1; });
        }
        timed(report_.broad_phase_ms, [&] { h_.broad_phase_.update(moved_, x0_, x1_, inverse_mass_, policy_); });
        moved_.clear();
        resize_results();
    }

    /// New candidates start untested; their contacts at x0, which no pass
    /// changes, are found once (in parallel) for the proximity impulses, the
    /// filters and the close-start rule.
    void resize_results()
    {
        const std::vector<Candidate>& cands = candidates();
        const std::size_t n = cands.size(), known = start_.size();
        dirty_.resize(n, 1);
        hit_.resize(n, 0);
        eta_.resize(n, 0.0);
        toi_.resize(n, 1.0);
        close_start_.resize(n, 0);
        if (known == n) return;
        timed(report_.narrow_phase_ms, [&] {
            start_.resize(n);
            tbb::parallel_for(tbb::blocked_range<std::size_t>(known, n, 512), [&](const auto& range) {
                for (std::size_t k = range.begin(); k != range.end(); ++k) start_[k] = contact_at_t0(cands[k], x0_);
            });
        });
    }

    /// 1. Proximity (Bridson et al. 2002, section 7.1), predictive: a pair
    ///    whose distance at the start of the step, carried by its normal
    ///    velocity there, would fall below its separation by the end gets the
    ///    normal velocity that ends it at the separation. Resting contact is
    ///    settled here, before any CCD. Only pairs that the motion can bring
    ///    within their separation take part (by the motion bound of their
    ///    contact at x0, which no pass changes, among the pairs of the
    ///    broad phase's base boxes, so never by how far its boxes reached;
    ///    found in parallel); then Gauss-Seidel in pair order.
    void proximity_impulses()
    {
        resize_results();
        const std::vector<Candidate>& cands = candidates();
        near_.resize(cands.size());
        timed(report_.narrow_phase_ms, [&] {
            tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cands.size(), 512), [&](const auto& range) {
                for (std::size_t k = range.begin(); k != range.end(); ++k) {
                    const Candidate& c = cands[k];
                    const double d = start_[k].gap.norm();
                    near_[k] = d > 0 && d - gap_motion_bound(c, x0_, x1_) < c.separation &&
                               h_.broad_phase_.base_boxes_overlap(static_cast<int32_t>(k), x0_, x1_);
                }
            });
        });
        std::vector<int32_t> active;
        for (std::size_t k = 0; k < cands.size(); ++k)
            if (near_[k]) active.push_back(static_cast<int32_t>(k));
        h_.broad_phase_.sort_in_pair_order(active);
        for (int32_t pass = 0; pass < h_.options_.proximity_iterations; ++pass) {
            ++report_.proximity_passes;
            int32_t applied = 0;
            for (const int32_t k : active) {
                const Candidate& c = cands[k];
                const Contact& contact = start_[k];
                const double d = contact.gap.norm();
                const Vec3 normal = contact.gap / d;
                double normal_velocity = 0;
                for (int i = 0; i < 4; ++i) normal_velocity += contact.w[i] * v_[c.v[i]].dot(normal);
                // A later pass leaves pairs alone that an earlier one left at the
                // separation up to rounding.
                const double slack = pass == 0 ? 0.0 : PROXIMITY_SLACK * c.separation;
                if (d + dt_ * normal_velocity >= c.separation - slack) continue;
                if (apply_impulse(c, contact, normal, (c.separation - d) / dt_, v_, inverse_mass_, h_.options_.friction)) {
                    ++applied;
                    sync(c);
                }
            }
            report_.proximity_impulses += applied;
            if (applied == 0) break;
        }
        after_moves();
    }

    /// The narrow phase: filters, then CCD, of every candidate not tested
    /// since its vertices last moved (in parallel, each result in its slot);
    /// returns every candidate whose last result is a hit, in pair order.
    std::vector<int32_t> find_hits()
    {
        const Clock::time_point start = Clock::now();
        const std::vector<Candidate>& cands = candidates();
        std::vector<int32_t> test;
        for (std::size_t k = 0; k < cands.size(); ++k)
            if (dirty_[k]) test.push_back(static_cast<int32_t>(k));
        report_.results_kept += static_cast<int64_t>(cands.size() - test.size());
        report_.tests += static_cast<int64_t>(test.size());
        std::vector<FilterVerdict> verdicts(test.size());
        std::vector<int64_t> boxes(test.size(), 0);
        std::vector<uint8_t> exhausted(test.size(), 0);
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, test.size(), 64), [&](const auto& range) {
            for (std::size_t j = range.begin(); j != range.end(); ++j) {
                const int32_t k = test[j];
                const Candidate& c = cands[k];
                dirty_[k] = 0;
                hit_[k] = 0;
                toi_[k] = 1.0;
                double eta = h_.options_.min_separation_fraction * c.barrier;
                verdicts[j] = filter_candidate(c, start_[k].gap, x0_, x1_, eta);
                if (verdicts[j] != FilterVerdict::MAY_COME_CLOSE) continue;
                const double start_distance = start_[k].gap.norm();
                close_start_[k] = start_distance < eta;
                if (close_start_[k]) eta = CLOSE_START_FRACTION * start_distance;
                eta_[k] = eta;
                CcdOptions o;
                o.eta = eta;
                // Resolving contacts finer than a small part of the separation only
                // trades false positives (harmless: an extra impulse) for time.
                o.distance_tolerance = std::max(o.distance_tolerance, CCD_TOLERANCE_FRACTION * o.eta);
                o.max_boxes = CCD_MAX_BOXES;
                const auto& a = c.v;
                const CcdResult r =
                    c.vertex_face ? vertex_face_ccd(x0_[a[0]], x0_[a[1]], x0_[a[2]], x0_[a[3]], x1_[a[0]], x1_[a[1]],
                                                    x1_[a[2]], x1_[a[3]], o)
                                  : edge_edge_ccd(x0_[a[0]], x0_[a[1]], x0_[a[2]], x0_[a[3]], x1_[a[0]], x1_[a[1]],
                                                  x1_[a[2]], x1_[a[3]], o);
                hit_[k] = r.hit;
                toi_[k] = r.toi;
                boxes[j] = r.boxes;
                exhausted[j] = r.budget_exhausted;
            }
        });
        for (const FilterVerdict f : verdicts) {
            report_.apart_by_motion += f == FilterVerdict::APART_BY_MOTION;
            report_.apart_by_plane += f == FilterVerdict::APART_BY_PLANE;
            report_.ccd_queries += f == FilterVerdict::MAY_COME_CLOSE;
        }
        for (std::size_t j = 0; j < test.size(); ++j) {
            report_.ccd_boxes += boxes[j];
            report_.ccd_budget_exhausted += exhausted[j];
        }
        std::vector<int32_t> hits;
        for (std::size_t k = 0; k < cands.size(); ++k)
            if (hit_[k]) hits.push_back(static_cast<int32_t>(k));
        h_.broad_phase_.sort_in_pair_order(hits);
        report_.narrow_phase_ms += ms_since(start);
        return hits;
    }

    /// 2. Collision impulses, Gauss-Seidel in pair order (section 7.2).
    ///    Returns true when no pair collides any more.
    bool collision_impulses()
    {
        for (int32_t pass = 0; pass < h_.options_.impulse_iterations; ++pass) {
            const std::vector<int32_t> hits = find_hits();
            ++report_.impulse_passes;
            if (hits.empty()) return true;
            for (const int32_t k : hits) {
                const Candidate& c = candidates()[k];
                const auto [contact, normal] = impact_of(k);
                // End the step at the full separation along the normal. The
                // new velocity moves the pair over the whole step, from x0:
                // with the weights at impact its gap along the normal goes
                // from n . g_w(x0) to n . g_w(x0) + dt v_n.
                double start_along_normal = 0;
                for (int i = 0; i < 4; ++i) start_along_normal += contact.w[i] * normal.dot(x0_[c.v[i]]);
                if (apply_impulse(c, contact, normal, (c.separation - start_along_normal) / dt_, v_, inverse_mass_,
                                  h_.options_.friction)) {
                    ++report_.collision_impulses;
                    sync(c);
                }
            }
            after_moves();
        }
        return false;
    }

    /// 3. Inelastic impact zones (Harmon et al. 2008, section 4): the pairs
    ///    still colliding join zones (merged through shared movable
    ///    vertices), each collision becomes a constraint that its pair end
    ///    the step separated along its normal at the time of impact, halfway
    ///    from its CCD separation to its full separation, and each zone's end
    ///    positions are projected onto all its constraints so far (in
    ///    parallel: zones share no movable vertex). Returns true when no pair
    ///    collides any more.
    bool inelastic_zones()
    {
        const std::size_t n = x0_.size();
        std::vector<SeparationConstraint> constraints;
        for (int32_t pass = 0; pass < h_.options_.inelastic_iterations; ++pass) {
            const std::vector<int32_t> hits = find_hits();
            if (hits.empty()) return true;
            ++report_.inelastic_passes;
            for (const int32_t k : hits) constraints.push_back(constraint_of(k));
            const std::vector<std::vector<SeparationConstraint>> of_zone = impact_zones(constraints, inverse_mass_);
            std::vector<Vec3> before = x1_;
            std::vector<ProjectionResult> results(of_zone.size());
            tbb::parallel_for(std::size_t(0), of_zone.size(), [&](std::size_t z) {
                results[z] = project_inelastic(of_zone[z], x1_, inverse_mass_);
            });
            report_.inelastic_zones = static_cast<int32_t>(of_zone.size());
            for (const ProjectionResult& r : results) {
                report_.inelastic_sweeps += r.sweeps;
                report_.inelastic_unconverged += !r.converged;
            }
            // The projected ends, taken as the step's velocities too.
            for (std::size_t i = 0; i < n; ++i)
                if (x1_[i] != before[i]) {
                    const Vec3 moved = x1_[i];
                    x1_[i] = before[i];
                    set_end(static_cast<int32_t>(i), moved);
                    v_[i] = (moved - x0_[i]) / dt_;
                }
            after_moves();
        }
        return false;
    }

    /// Hit k's contact at its time of impact and the unit normal of its gap
    /// there (the fallback where the gap has vanished).
    std::pair<Contact, Vec3> impact_of(int32_t k) const
    {
        const Candidate& c = candidates()[k];
        const double toi = toi_[k];
        const auto at_toi = [&](int32_t i) { return Vec3(x0_[i] + toi * (x1_[i] - x0_[i])); };
        const Contact contact = contact_at(c, at_toi);
        const double d = contact.gap.norm();
        return {contact, d > 1e-300 ? Vec3(contact.gap / d) : fallback_normal(c, start_[k], x0_)};
    }

    /// The constraint of hit k: its contact at the time of impact, to end
    /// the step halfway from its CCD separation to its full separation.
    SeparationConstraint constraint_of(int32_t k) const
    {
        const Candidate& c = candidates()[k];
        const auto [contact, normal] = impact_of(k);
        SeparationConstraint out;
        out.v = c.v;
        out.w = contact.w;
        out.normal = normal;
        const double eta = eta_[k], span = std::max(c.separation - eta, 0.0);
        out.target = eta + 0.5 * span;
        out.tolerance = 0.25 * span;
        return out;
    }

    /// Which obstacle vertex i belongs to (cloth: -1).
    int32_t obstacle_of(int32_t i) const
    {
        if (i < h_.cloth_vertices_) return -1;
        const std::vector<int32_t>& start = h_.obstacle_start_;
        if (start.empty()) return 0;
        return static_cast<int32_t>(std::upper_bound(start.begin(), start.end(), i) - start.begin()) - 1;
    }

    /// Each obstacle's motion over the step, fitted the first time it is needed.
    const RigidMotion& motion_of(int32_t o)
    {
        const std::vector<int32_t>& start = h_.obstacle_start_;
        motions_.resize(start.empty() ? 1 : start.size() - 1);
        if (!motions_[o]) {
            const std::size_t n = x0_.size();
            const std::size_t begin = start.empty() ? static_cast<std::size_t>(h_.cloth_vertices_) : start[o];
            const std::size_t end = start.empty() ? n : static_cast<std::size_t>(start[o + 1]);
            motions_[o] = fit_rigid_motion(std::span(x0_).subspan(begin, end - begin),
                                           std::span<const Vec3>(x1_).subspan(begin, end - begin));
        }
        return *motions_[o];
    }

    /// 4. Rigid impact zones (Bridson et al. 2002, section 7.4), merged
    ///    until no pair collides.
    void rigid_zones()
    {
        const std::size_t n = x0_.size();
        DisjointSets zones(n);
        std::vector<uint8_t> in_zone(n, 0);
        for (int32_t pass = 0; pass < h_.options_.zone_iterations; ++pass) {
            const std::vector<int32_t> hits = find_hits();
            if (hits.empty()) break;
            ++report_.zone_passes;
            for (const int32_t k : hits) {
                const Candidate& c = candidates()[k];
                for (const int32_t i : c.v) in_zone[i] = 1;
                for (int j = 1; j < 4; ++j) zones.unite(c.v[0], c.v[j]);
            }
            std::vector<std::vector<int32_t>> members(n);
            for (std::size_t i = 0; i < n; ++i)
                if (in_zone[i]) members[zones.find(static_cast<int32_t>(i))].push_back(static_cast<int32_t>(i));
            report_.zones = 0;
            report_.zone_vertices = 0;
            for (const auto& zone : members) {
                if (zone.empty()) continue;
                ++report_.zones;
                report_.zone_vertices += static_cast<int32_t>(zone.size());
                // Infinite mass: a pinned cloth vertex holds the zone still, else
                // an obstacle vertex (the lowest obstacle's) carries it along.
                RigidMotion anchor;
                const bool pinned = std::any_of(zone.begin(), zone.end(), [&](int32_t i) {
                    return i < h_.cloth_vertices_ && !(inverse_mass_[i] > 0);
                });
                const auto body =
                    std::find_if(zone.begin(), zone.end(), [&](int32_t i) { return i >= h_.cloth_vertices_; });
                if (!pinned && body != zone.end()) anchor = motion_of(obstacle_of(*body));
                move_rigidly(zone, x0_, inverse_mass_, dt_, v_, anchor);
                for (const int32_t i : zone)
                    if (inverse_mass_[i] > 0) set_end(i, x0_[i] + dt_ * v_[i]);
            }
            after_moves();
        }
    }

    /// 5. Last resort: stop the cloth vertices of every pair still colliding,
    ///    until none is left. A pair with an obstacle vertex, or with a cloth
    ///    vertex an obstacle already carries, has its free cloth vertices
    ///    carried rigidly with that obstacle; any other pair's are held at x0.
    ///    Either keeps their distances to what stops them (the hold alone
    ///    would let a moving obstacle run into held cloth). A vertex only goes
    ///    from free to held to carried, so this ends; what is still colliding
    ///    then is caught between bodies that move differently.
    void last_resort()
    {
        constexpr int32_t FREE = -2, STILL = -1;
        const int32_t cloth = h_.cloth_vertices_;
        std::vector<int32_t> stop(static_cast<std::size_t>(cloth), FREE);  // FREE, STILL or the carrying obstacle
        for (std::vector<int32_t> hits = find_hits(); !hits.empty(); hits = find_hits()) {
            report_.administrative_quit = true;
            int32_t changed = 0;
            for (const int32_t k : hits) {
                const Candidate& c = candidates()[k];
                int32_t by = STILL;
                for (const int32_t i : c.v) {
                    const int32_t o = i < cloth ? stop[i] : obstacle_of(i);
                    if (o >= 0) {
                        by = o;
                        break;
                    }
                }
                for (const int32_t i : c.v) {
                    if (i >= cloth || !(inverse_mass_[i] > 0)) continue;
                    if (stop[i] >= 0 || stop[i] == by) continue;  // carried already (by this or another body), or held
                    stop[i] = by;
                    set_end(i, by == STILL ? x0_[i] : motion_of(by)(x0_[i]));
                    ++changed;
                }
            }
            if (changed == 0) {
                // Every vertex of these pairs is stopped: they were closer than
                // their minimum separation at the start of the step, or are
                // caught between bodies moving differently.
                report_.unresolved_pairs = static_cast<int32_t>(hits.size());
                break;
            }
            after_moves();
        }
        report_.frozen_vertices = static_cast<int32_t>(std::count(stop.begin(), stop.end(), STILL));
        report_.carried_vertices =
            static_cast<int32_t>(std::count_if(stop.begin(), stop.end(), [](int32_t s) { return s >= 0; }));
    }

    CollisionHandler& h_;
    const std::vector<Vec3>& x0_;
    std::vector<Vec3>& x1_;
    const std::vector<double>& inverse_mass_;
    const PairPolicy& policy_;
    double dt_;
    CollisionReport report_;
    // In the handler's workspace:
    std::vector<Vec3>& v_;                                    ///< per vertex: the step's velocity
    std::vector<uint8_t>&dirty_, &hit_, &close_start_, &near_; ///< per candidate
    std::vector<double>& toi_;                                ///< per candidate, if hit
    std::vector<double>& eta_;                                ///< per candidate: the CCD separation of its last test
    std::vector<Contact>& start_;                             ///< per candidate: its contact at x0
    std::vector<uint8_t>& moved_flag_;                        ///< per vertex: x1 changed since the last after_moves()
    std::vector<int32_t>& moved_;
    std::vector<std::optional<RigidMotion>> motions_;
};

void CollisionHandler::prepare_obstacles(std::span<const Vec3> x0, std::span<const Vec3> x1)
{
    broad_phase_.prepare_obstacles(x0, x1);
}

CollisionReport CollisionHandler::resolve(const std::vector<Vec3>& x0, std::vector<Vec3>& x1,
                                          const std::vector<double>& inverse_mass, const PairPolicy& policy,
                                          double dt)
{
    if (!(dt > 0)) throw Error("collision: dt must be > 0");
    const std::size_t n = x0.size();
    if (x1.size() != n || inverse_mass.size() != n || n < static_cast<std::size_t>(cloth_vertices_) ||
        (!obstacle_start_.empty() && static_cast<std::size_t>(obstacle_start_.back()) != n))
        throw Error("collision: x0, x1 and inverse_mass must have one entry per cloth and obstacle vertex");
    return Resolution(*this, x0, x1, inverse_mass, policy, dt).run();
}

} // namespace finesse
