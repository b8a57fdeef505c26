#include "solver/collision_candidates.hpp"

#include "geometry/error.hpp"
#include "geometry/radix_sort.hpp"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <iterator>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>
#include <unordered_map>

namespace finesse {
namespace {

/// The five pairings of primitive sets that give candidates.
enum Kind : int {
    CLOTH_VERTEX_CLOTH_TRIANGLE = 0,
    CLOTH_VERTEX_OBSTACLE_TRIANGLE = 1,
    OBSTACLE_VERTEX_CLOTH_TRIANGLE = 2,
    CLOTH_EDGE_CLOTH_EDGE = 3,
    CLOTH_EDGE_OBSTACLE_EDGE = 4,
};

/// The six primitive sets.
enum Set : int { CV = 0, CE = 1, CT = 2, OV = 3, OE = 4, OT = 5, SETS = 6 };

/// Which sets each kind pairs.
constexpr std::array<std::array<Set, 2>, 5> PAIRING = {{{CV, CT}, {CV, OT}, {OV, CT}, {CE, CE}, {CE, OE}}};

/// A box that has to grow grows by this many times the cloth inflation
/// beyond what its primitive's motion needs now, so that the next small
/// move of the same vertex does not grow it again.
constexpr double GROWTH_SLACK = 1.0;

/// When at least one in this many of the cloth's primitives grew in one
/// update (a dense tangle, where a box overlaps most others), the step's
/// cloth trees are rebuilt of the current boxes and queried whole, which
/// then costs less than querying each grown box.
constexpr std::size_t REQUERY_SHARE = 8;

/// Below this many box tests a grown set is paired with the boxes grown so
/// far by testing every pair; above it, through trees.
constexpr std::size_t BRUTE_FORCE_TESTS = 4096;

Aabb unite(const Aabb& a, const Aabb& b) { return {a.lo.cwiseMin(b.lo), a.hi.cwiseMax(b.hi)}; }

bool contains(const Aabb& outer, const Aabb& inner)
{
    return (outer.lo.array() <= inner.lo.array()).all() && (inner.hi.array() <= outer.hi.array()).all();
}

/// A pair of primitive slots as one sortable number: the kind in the top
/// bits, then the two slots (each below 2^30). The step's candidates are in
/// the order of their keys, whatever order the threads found them in.
using PairKey = uint64_t;
constexpr int SLOT_BITS = 30;
constexpr int32_t MAX_SLOTS = int32_t{1} << SLOT_BITS;
PairKey key_of(int kind, const IndexPair& slots)
{
    return (static_cast<uint64_t>(kind) << (2 * SLOT_BITS)) | (static_cast<uint64_t>(slots.first) << SLOT_BITS) |
           static_cast<uint64_t>(slots.second);
}
int kind_of(PairKey key) { return static_cast<int>(key >> (2 * SLOT_BITS)); }
IndexPair slots_of(PairKey key)
{
    constexpr uint64_t mask = (uint64_t{1} << SLOT_BITS) - 1;
    return {static_cast<int32_t>((key >> SLOT_BITS) & mask), static_cast<int32_t>(key & mask)};
}

} // namespace

/// The meshes' primitives and their adjacency, fixed for the handler's life.
struct CollisionCandidates::Primitives {
    std::vector<Tri> triangles;
    std::vector<EdgeKey> cloth_edges, obstacle_edges;        ///< unique, sorted
    std::vector<std::vector<int32_t>> edge_triangles;        ///< cloth edge -> its cloth triangles
    std::vector<std::vector<int32_t>> vertex_edges;          ///< cloth vertex -> its cloth edges
    std::vector<std::vector<int32_t>> vertex_triangles;      ///< cloth vertex -> its cloth triangles
    int32_t vertices_used = 0;                               ///< 1 + the largest vertex id of any triangle
};

/// One primitive set in one step: which primitives take part, their boxes
/// (grown as the step goes) and the tree of the boxes it started with.
struct PrimitiveSet {
    std::vector<int32_t> ids;        ///< vertex, edge or triangle id of each slot
    std::vector<Aabb> boxes;         ///< current box of each slot
    std::unique_ptr<BoxTree> tree;   ///< of the boxes at the step's start (or the scene's, for static obstacles)
    std::vector<int32_t> slot;       ///< id -> slot, -1 if it takes no part (cloth sets only)
    std::vector<uint8_t> grown;      ///< per slot: grown this step
    std::vector<int32_t> grown_slots;
};

struct CollisionCandidates::Step {
    std::array<PrimitiveSet, SETS> sets;
    std::vector<Vec3> obstacle_x0, obstacle_x1;  ///< the obstacle motion the obstacle trees are of
    bool have_obstacle_trees = false;
    int32_t obstacle_trees_built = 0;            ///< by prepare_obstacles since the last start_step
    std::vector<PairKey> keys;        ///< the start's pairs that can make candidates, sorted (defended or not)
    std::vector<uint8_t> defended;    ///< per key: the policy defends it (it is a candidate)
    std::vector<PairKey> added;       ///< pairs updates considered this step (candidates, and with a requery also not defended), sorted
    tbb::enumerable_thread_specific<std::vector<PairKey>> found;  ///< per thread: the start's candidates as found
    std::vector<PairKey> sort_scratch;                            ///< radix_sort's
};

CollisionCandidates::CollisionCandidates(const std::vector<Tri>& triangles, int32_t cloth_triangles,
                                         int32_t cloth_vertices, double thickness, double obstacle_thickness,
                                         double reach_allowance)
    : cloth_triangles_(cloth_triangles), cloth_vertices_(cloth_vertices), thickness_(thickness),
      obstacle_thickness_(obstacle_thickness), reach_allowance_(reach_allowance),
      primitives_(std::make_unique<Primitives>()), step_(std::make_unique<Step>())
{
    if (!(thickness > 0) || !(obstacle_thickness >= 0))
        throw Error("collision candidates: thickness must be > 0 and obstacle thickness >= 0");
    if (!(reach_allowance >= BASE_REACH_ALLOWANCE))
        throw Error("collision candidates: the reach allowance must be >= " + std::to_string(BASE_REACH_ALLOWANCE));
    // Fixed, so that a static obstacle's trees can be kept: the cloth's
    // inflation is never below half the thickness.
    obstacle_inflation_ = std::max(0.0, obstacle_thickness - 0.5 * thickness);
    Primitives& p = *primitives_;
    p.triangles = triangles;
    for (const Tri& t : triangles) p.vertices_used = std::max({p.vertices_used, t[0] + 1, t[1] + 1, t[2] + 1});
    std::vector<std::pair<EdgeKey, int32_t>> cloth_edge_triangles;
    for (int32_t t = 0; t < static_cast<int32_t>(triangles.size()); ++t)
        for (int k = 0; k < 3; ++k) {
            const EdgeKey e = edge_key(triangles[t][k], triangles[t][(k + 1) % 3]);
            if (t < cloth_triangles) cloth_edge_triangles.emplace_back(e, t);
            else p.obstacle_edges.push_back(e);
        }
    std::sort(cloth_edge_triangles.begin(), cloth_edge_triangles.end());
    for (const auto& [e, t] : cloth_edge_triangles) {
        if (p.cloth_edges.empty() || p.cloth_edges.back() != e) {
            p.cloth_edges.push_back(e);
            p.edge_triangles.emplace_back();
        }
        p.edge_triangles.back().push_back(t);
    }
    std::sort(p.obstacle_edges.begin(), p.obstacle_edges.end());
    p.obstacle_edges.erase(std::unique(p.obstacle_edges.begin(), p.obstacle_edges.end()), p.obstacle_edges.end());
    p.vertex_edges.resize(cloth_vertices);
    p.vertex_triangles.resize(cloth_vertices);
    for (int32_t e = 0; e < static_cast<int32_t>(p.cloth_edges.size()); ++e)
        for (const int32_t v : p.cloth_edges[e]) p.vertex_edges[v].push_back(e);
    for (int32_t t = 0; t < cloth_triangles; ++t)
        for (const int32_t v : triangles[t]) p.vertex_triangles[v].push_back(t);
}

CollisionCandidates::~CollisionCandidates() = default;
CollisionCandidates::CollisionCandidates(CollisionCandidates&&) noexcept = default;
CollisionCandidates& CollisionCandidates::operator=(CollisionCandidates&&) noexcept = default;

namespace {

/// The box of primitive `id` of set `set` over x0 -> x1, grown by `inflation`.
Aabb primitive_box(int set, int32_t id, const std::vector<Tri>& triangles, const std::vector<EdgeKey>& cloth_edges,
                   const std::vector<EdgeKey>& obstacle_edges, std::span<const Vec3> x0, std::span<const Vec3> x1,
                   double inflation, int32_t first_vertex = 0)
{
    // x0 and x1 hold the positions of vertices first_vertex, first_vertex + 1, ...
    const auto at = [first_vertex](std::span<const Vec3> x, int32_t v) -> const Vec3& { return x[v - first_vertex]; };
    if (set == CV || set == OV) {
        const std::array<Vec3, 2> p{at(x0, id), at(x1, id)};
        return bounding_box(p, inflation);
    }
    if (set == CE || set == OE) {
        const EdgeKey& e = set == CE ? cloth_edges[id] : obstacle_edges[id];
        const std::array<Vec3, 4> p{at(x0, e[0]), at(x0, e[1]), at(x1, e[0]), at(x1, e[1])};
        return bounding_box(p, inflation);
    }
    const Tri& t = triangles[id];
    return swept_triangle_box(at(x0, t[0]), at(x0, t[1]), at(x0, t[2]), at(x1, t[0]), at(x1, t[1]), at(x1, t[2]),
                              inflation);
}

/// The box of cloth primitive `id` of set `set` (CV, CE or CT): its
/// vertices' reaches, grown by `inflation` (and one ulp outward).
template <class Primitives>
Aabb reach_box(int set, int32_t id, const Primitives& prim, const std::vector<Aabb>& reach, double inflation)
{
    Aabb box;
    if (set == CV) {
        box = reach[id];
    } else if (set == CE) {
        const EdgeKey& e = prim.cloth_edges[id];
        box = unite(reach[e[0]], reach[e[1]]);
    } else {
        const Tri& t = prim.triangles[id];
        box = unite(unite(reach[t[0]], reach[t[1]]), reach[t[2]]);
    }
    const std::array<Vec3, 2> corners{box.lo, box.hi};
    return bounding_box(corners, inflation);
}

/// Pairs (i, j) of slots of two small box lists that overlap (every pair tested).
std::vector<IndexPair> brute_force_pairs(std::span<const int32_t> a_slots, const std::vector<Aabb>& a_boxes,
                                         std::span<const int32_t> b_slots, const std::vector<Aabb>& b_boxes)
{
    std::vector<IndexPair> out;
    for (const int32_t i : a_slots)
        for (const int32_t j : b_slots)
            if (a_boxes[i].overlaps(b_boxes[j])) out.emplace_back(i, j);
    return out;
}

/// Pairs of slots of `a_slots` (a subset of set a) against every slot of
/// `b`'s tree, through a tree of the subset's current boxes.
std::vector<IndexPair> subset_against_tree(std::span<const int32_t> a_slots, const PrimitiveSet& a,
                                           const PrimitiveSet& b, bool subset_first)
{
    if (a_slots.empty() || !b.tree || b.tree->size() == 0) return {};
    std::vector<Aabb> boxes;
    for (const int32_t s : a_slots) boxes.push_back(a.boxes[s]);
    const BoxTree subset(std::move(boxes));
    std::vector<IndexPair> out = subset_first ? overlapping_pairs(subset, *b.tree, PairOrder::ANY)
                                              : overlapping_pairs(*b.tree, subset, PairOrder::ANY);
    for (IndexPair& p : out) (subset_first ? p.first : p.second) = a_slots[subset_first ? p.first : p.second];
    return out;
}

/// Pairs of slots of two subsets, by their current boxes.
std::vector<IndexPair> subset_pairs(std::span<const int32_t> a_slots, const PrimitiveSet& a,
                                    std::span<const int32_t> b_slots, const PrimitiveSet& b)
{
    if (a_slots.empty() || b_slots.empty()) return {};
    if (a_slots.size() * b_slots.size() <= BRUTE_FORCE_TESTS) return brute_force_pairs(a_slots, a.boxes, b_slots, b.boxes);
    std::vector<Aabb> a_boxes, b_boxes;
    for (const int32_t s : a_slots) a_boxes.push_back(a.boxes[s]);
    for (const int32_t s : b_slots) b_boxes.push_back(b.boxes[s]);
    std::vector<IndexPair> out = overlapping_pairs(a_boxes, b_boxes);
    for (IndexPair& p : out) p = {a_slots[p.first], b_slots[p.second]};
    return out;
}

} // namespace

bool CollisionCandidates::make_candidate(int kind, const IndexPair& slots, const std::vector<double>& inverse_mass,
                                         const PairPolicy* policy, CollisionCandidate& c) const
{
    const Primitives& prim = *primitives_;
    const auto& [set_a, set_b] = PAIRING[kind];
    const int32_t ia = step_->sets[set_a].ids[slots.first], ib = step_->sets[set_b].ids[slots.second];
    const auto movable = [&](const std::array<int32_t, 4>& v) {
        return inverse_mass[v[0]] + inverse_mass[v[1]] + inverse_mass[v[2]] + inverse_mass[v[3]] > 0;
    };
    bool cloth_cloth = false;
    PairDecision decision;
    if (kind == CLOTH_EDGE_CLOTH_EDGE || kind == CLOTH_EDGE_OBSTACLE_EDGE) {
        const EdgeKey& ea = prim.cloth_edges[ia];
        const EdgeKey& eb = kind == CLOTH_EDGE_CLOTH_EDGE ? prim.cloth_edges[ib] : prim.obstacle_edges[ib];
        if (ea == eb || ea[0] == eb[0] || ea[0] == eb[1] || ea[1] == eb[0] || ea[1] == eb[1]) return false;
        const EdgeKey& e0 = ea < eb ? ea : eb;
        const EdgeKey& e1 = ea < eb ? eb : ea;
        c.v = {e0[0], e0[1], e1[0], e1[1]};
        c.vertex_face = false;
        if (!movable(c.v)) return false;
        cloth_cloth = kind == CLOTH_EDGE_CLOTH_EDGE;
        if (!policy) return true;
        if (cloth_cloth) decision = policy->edge_edge(c.v[0], c.v[1], c.v[2], c.v[3]);
    } else {
        const Tri& t = prim.triangles[ib];
        if (ia == t[0] || ia == t[1] || ia == t[2]) return false;
        c.v = {ia, t[0], t[1], t[2]};
        c.vertex_face = true;
        if (!movable(c.v)) return false;
        cloth_cloth = kind == CLOTH_VERTEX_CLOTH_TRIANGLE;
        if (!policy) return true;
        if (cloth_cloth) decision = policy->vertex_face(ia, ib);
    }
    if (cloth_cloth) {
        if (!decision.defended) return false;
        c.separation = decision.separation;
        c.barrier = decision.barrier < 0 ? decision.separation : decision.barrier;
    } else {
        c.separation = c.barrier = obstacle_thickness_;
    }
    return true;
}

Aabb CollisionCandidates::reach(const Vec3& x0, const Vec3& x1, double allowance) const
{
    const std::array<Vec3, 2> motion{x0, x1};
    return bounding_box(motion, allowance * cloth_inflation_);
}

bool CollisionCandidates::base_boxes_overlap(int32_t k, const std::vector<Vec3>& x0, const std::vector<Vec3>& x1) const
{
    // At the base allowance the step's boxes are the base boxes, and its
    // trees reported exactly the pairs whose boxes overlap.
    if (k < static_cast<int32_t>(start_candidates_) && reach_allowance_ == BASE_REACH_ALLOWANCE) return true;
    const CollisionCandidate& c = candidates_[k];
    const int split = c.vertex_face ? 1 : 2;
    // A side's box as the step's boxes are made (reach_box, primitive_box),
    // the same bits: the union of its vertices' base reaches (cloth) or
    // motions (obstacle), grown by its inflation.
    const auto side_box = [&](int first, int end) {
        Vec3 lo = Vec3::Constant(INFINITY), hi = Vec3::Constant(-INFINITY);
        for (int j = first; j < end; ++j) {
            const int32_t i = c.v[j];
            const Aabb box = i < cloth_vertices_ ? base_reach_[i] : Aabb{x0[i].cwiseMin(x1[i]), x0[i].cwiseMax(x1[i])};
            lo = lo.cwiseMin(box.lo);
            hi = hi.cwiseMax(box.hi);
        }
        const std::array<Vec3, 2> corners{lo, hi};
        return bounding_box(corners, c.v[first] < cloth_vertices_ ? cloth_inflation_ : obstacle_inflation_);
    };
    return side_box(0, split).overlaps(side_box(split, 4));
}

void CollisionCandidates::prepare_obstacles(std::span<const Vec3> x0, std::span<const Vec3> x1)
{
    const Primitives& prim = *primitives_;
    Step& s = *step_;
    if (x0.size() != x1.size() || static_cast<int64_t>(x0.size()) + cloth_vertices_ < prim.vertices_used)
        throw std::logic_error("collision candidates: obstacle positions for " + std::to_string(x0.size()) + " and " +
                               std::to_string(x1.size()) + " vertices, the obstacle triangles use " +
                               std::to_string(prim.vertices_used - cloth_vertices_));
    // Trees of boxes swept over a motion serve every step with that motion:
    // a static obstacle's for the whole run.
    if (s.have_obstacle_trees && std::equal(x0.begin(), x0.end(), s.obstacle_x0.begin(), s.obstacle_x0.end()) &&
        std::equal(x1.begin(), x1.end(), s.obstacle_x1.begin(), s.obstacle_x1.end()))
        return;
    PrimitiveSet &ov = s.sets[OV], &oe = s.sets[OE], &ot = s.sets[OT];
    ov.ids.resize(x0.size());
    std::iota(ov.ids.begin(), ov.ids.end(), cloth_vertices_);
    oe.ids.resize(prim.obstacle_edges.size());
    std::iota(oe.ids.begin(), oe.ids.end(), 0);
    ot.ids.resize(prim.triangles.size() - static_cast<std::size_t>(cloth_triangles_));
    std::iota(ot.ids.begin(), ot.ids.end(), cloth_triangles_);
    for (const Set o : {OV, OE, OT}) {
        PrimitiveSet& set = s.sets[o];
        set.boxes.resize(set.ids.size());
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, set.ids.size(), 512), [&](const auto& range) {
            for (std::size_t k = range.begin(); k != range.end(); ++k)
                set.boxes[k] = primitive_box(o, set.ids[k], prim.triangles, prim.cloth_edges, prim.obstacle_edges, x0, x1,
                                             obstacle_inflation_, cloth_vertices_);
        });
        set.grown.assign(set.ids.size(), 0);
        set.grown_slots.clear();
        set.tree = std::make_unique<BoxTree>(set.boxes);
    }
    s.obstacle_trees_built += 3;
    s.have_obstacle_trees = true;
    s.obstacle_x0.assign(x0.begin(), x0.end());
    s.obstacle_x1.assign(x1.begin(), x1.end());
}

void CollisionCandidates::start_step(const std::vector<Vec3>& x0, const std::vector<Vec3>& x1,
                                     const std::vector<double>& inverse_mass, const PairPolicy& policy)
{
    const Primitives& prim = *primitives_;
    Step& s = *step_;
    report_ = {};
    s.added.clear();
    cloth_inflation_ = 0.5 * std::max(thickness_, policy.max_separation());
    const auto n = static_cast<int32_t>(x0.size());
    vertex_count_ = n;

    // Which cloth primitives take part: a triangle the policy keeps, and the
    // vertices and edges of at least one such triangle.
    std::vector<uint8_t> triangle_in(cloth_triangles_);
    for (int32_t t = 0; t < cloth_triangles_; ++t) triangle_in[t] = policy.triangle_collides(t) ? 1 : 0;
    const auto any_in = [&](const std::vector<int32_t>& ts) {
        return std::any_of(ts.begin(), ts.end(), [&](int32_t t) { return triangle_in[t] != 0; });
    };
    const auto fill = [&](PrimitiveSet& set, int32_t count, const auto& takes_part) {
        set.ids.clear();
        set.slot.assign(count, -1);
        for (int32_t i = 0; i < count; ++i)
            if (takes_part(i)) {
                set.slot[i] = static_cast<int32_t>(set.ids.size());
                set.ids.push_back(i);
            }
    };
    fill(s.sets[CV], cloth_vertices_, [&](int32_t v) { return any_in(prim.vertex_triangles[v]); });
    fill(s.sets[CE], static_cast<int32_t>(prim.cloth_edges.size()), [&](int32_t e) { return any_in(prim.edge_triangles[e]); });
    fill(s.sets[CT], cloth_triangles_, [&](int32_t t) { return triangle_in[t] != 0; });

    const auto boxes_of = [&](PrimitiveSet& set, int which, const auto& box_of) {
        set.boxes.resize(set.ids.size());
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, set.ids.size(), 512), [&](const auto& range) {
            for (std::size_t k = range.begin(); k != range.end(); ++k) set.boxes[k] = box_of(which, set.ids[k]);
        });
        set.grown.assign(set.ids.size(), 0);
        set.grown_slots.clear();
    };
    // The cloth's boxes start as its vertices' reaches: the base allowance,
    // or the larger one the handler was made with.
    reach_.resize(cloth_vertices_);
    base_reach_.resize(cloth_vertices_);
    tbb::parallel_for(tbb::blocked_range<int32_t>(0, cloth_vertices_, 1024), [&](const auto& range) {
        for (int32_t v = range.begin(); v != range.end(); ++v) {
            const bool free = inverse_mass[v] > 0;
            base_reach_[v] = reach(x0[v], x1[v], free ? BASE_REACH_ALLOWANCE : 0.0);
            reach_[v] = free && reach_allowance_ > BASE_REACH_ALLOWANCE ? reach(x0[v], x1[v], reach_allowance_)
                                                                        : base_reach_[v];
        }
    });
    const auto cloth_box = [&](int which, int32_t id) { return reach_box(which, id, prim, reach_, cloth_inflation_); };
    // The three trees side by side (each tree's build runs on one thread).
    const auto cloth_tree = [&](Set c) {
        boxes_of(s.sets[c], c, cloth_box);
        s.sets[c].tree = std::make_unique<BoxTree>(s.sets[c].boxes);
    };
    tbb::parallel_invoke([&] { cloth_tree(CV); }, [&] { cloth_tree(CE); }, [&] { cloth_tree(CT); });
    prepare_obstacles(std::span(x0).subspan(cloth_vertices_), std::span(x1).subspan(cloth_vertices_));
    report_.obstacle_trees_built = std::exchange(s.obstacle_trees_built, 0);

    // Each overlapping pair that can make a candidate (no shared vertex,
    // something movable) is kept as its key as the trees' collision reports
    // it, in the threads' lists (which keep their memory from step to step).
    // Sorted and unique, the keys do not depend on how the threads found
    // them; each then asks the policy once, and the pairs it defends become
    // the candidates, in key order.
    for (const PrimitiveSet& set : s.sets)
        if (static_cast<int64_t>(set.ids.size()) >= MAX_SLOTS)
            throw Error("collision candidates: more than 2^30 primitives of one kind");
    overlapping_keys(inverse_mass, false, s.keys);
    candidates_.resize(s.keys.size());
    s.defended.resize(s.keys.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, s.keys.size(), 1024), [&](const auto& range) {
        for (std::size_t k = range.begin(); k != range.end(); ++k)
            s.defended[k] = make_candidate(kind_of(s.keys[k]), slots_of(s.keys[k]), inverse_mass, &policy, candidates_[k]);
    });
    std::size_t kept = 0;
    candidate_keys_.resize(s.keys.size());
    for (std::size_t k = 0; k < candidates_.size(); ++k)
        if (s.defended[k]) {
            candidate_keys_[kept] = s.keys[k];
            candidates_[kept++] = candidates_[k];
        }
    candidates_.resize(kept);
    candidate_keys_.resize(kept);
    start_candidates_ = kept;
    report_.vertex_face = std::count_if(candidates_.begin(), candidates_.end(), [](const auto& c) { return c.vertex_face; });
    report_.edge_edge = static_cast<int64_t>(candidates_.size()) - report_.vertex_face;
    index_vertices();
}

std::size_t CollisionCandidates::update(std::span<const int32_t> moved, const std::vector<Vec3>& x0,
                                        const std::vector<Vec3>& x1, const std::vector<double>& inverse_mass,
                                        const PairPolicy& policy)
{
    const Primitives& prim = *primitives_;
    Step& s = *step_;
    // 1. Grow the boxes of the moved vertices' primitives that no longer
    //    hold their motion; those are this update's new slots.
    std::array<std::vector<int32_t>, SETS> fresh;
    std::array<std::unordered_map<int32_t, Aabb>, SETS> before;  ///< fresh slots' boxes before this update
    const auto touch = [&](Set which, int32_t id) {
        PrimitiveSet& set = s.sets[which];
        const int32_t slot = set.slot[id];
        if (slot < 0) return;
        const Aabb box =
            primitive_box(which, id, prim.triangles, prim.cloth_edges, prim.obstacle_edges, x0, x1, cloth_inflation_);
        if (contains(set.boxes[slot], box)) return;
        const Vec3 slack = Vec3::Constant(GROWTH_SLACK * cloth_inflation_);
        before[which].emplace(slot, set.boxes[slot]);
        set.boxes[slot] = unite(set.boxes[slot], Aabb{box.lo - slack, box.hi + slack});
        if (!set.grown[slot]) {
            set.grown[slot] = 1;
            set.grown_slots.push_back(slot);
        }
        fresh[which].push_back(slot);
    };
    for (const int32_t v : moved) {
        if (v >= cloth_vertices_) continue;
        touch(CV, v);
        for (const int32_t e : prim.vertex_edges[v]) touch(CE, e);
        for (const int32_t t : prim.vertex_triangles[v]) touch(CT, t);
    }
    std::size_t grown = 0;
    for (const Set c : {CV, CE, CT}) {
        std::sort(fresh[c].begin(), fresh[c].end());
        fresh[c].erase(std::unique(fresh[c].begin(), fresh[c].end()), fresh[c].end());
        grown += fresh[c].size();
    }
    if (grown == 0) return 0;
    report_.grown_primitives += static_cast<int64_t>(grown);
    const std::size_t cloth_primitives = s.sets[CV].ids.size() + s.sets[CE].ids.size() + s.sets[CT].ids.size();
    if (grown * REQUERY_SHARE >= cloth_primitives) return requery(inverse_mass, policy);

    // 2. The pairs the grown boxes may now reach: a grown slot against the
    //    step's tree (boxes as they started) and against every slot grown
    //    so far (whose boxes the tree no longer shows as they are).
    std::vector<std::pair<PairKey, CollisionCandidate>> added;
    for (int kind = 0; kind < static_cast<int>(PAIRING.size()); ++kind) {
        const auto& [a, b] = PAIRING[kind];
        const PrimitiveSet &set_a = s.sets[a], &set_b = s.sets[b];
        std::vector<IndexPair> pairs = subset_against_tree(fresh[a], set_a, set_b, true);
        if (b <= CT) {  // the second set can grow too (a cloth set)
            const std::vector<IndexPair> more = subset_against_tree(fresh[b], set_b, set_a, false);
            pairs.insert(pairs.end(), more.begin(), more.end());
            const std::vector<IndexPair> ab = subset_pairs(fresh[a], set_a, set_b.grown_slots, set_b);
            const std::vector<IndexPair> ba = subset_pairs(set_a.grown_slots, set_a, fresh[b], set_b);
            pairs.insert(pairs.end(), ab.begin(), ab.end());
            pairs.insert(pairs.end(), ba.begin(), ba.end());
        }
        if (a == b) {
            for (IndexPair& p : pairs) p = {std::min(p.first, p.second), std::max(p.first, p.second)};
            std::erase_if(pairs, [](const IndexPair& p) { return p.first == p.second; });
        }
        // A pair whose boxes overlapped before this update is in the list
        // already (or was left out for good: shared vertices, immovable,
        // not defended): only the pairs the growth brought together are new.
        const auto previous = [&](Set which, int32_t slot) -> const Aabb& {
            const auto found = before[which].find(slot);
            return found == before[which].end() ? s.sets[which].boxes[slot] : found->second;
        };
        std::erase_if(pairs, [&](const IndexPair& p) { return previous(a, p.first).overlaps(previous(b, p.second)); });
        CollisionCandidate c;
        for (const IndexPair& p : pairs) {
            const PairKey key = key_of(kind, p);
            if (!known(key) && make_candidate(kind, p, inverse_mass, &policy, c)) added.emplace_back(key, c);
        }
    }
    std::sort(added.begin(), added.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
    added.erase(std::unique(added.begin(), added.end(), [](const auto& x, const auto& y) { return x.first == y.first; }),
                added.end());
    const auto middle = static_cast<std::ptrdiff_t>(s.added.size());
    for (const auto& [key, c] : added) {
        s.added.push_back(key);
        append(c, key);
    }
    std::inplace_merge(s.added.begin(), s.added.begin() + middle, s.added.end());
    return added.size();
}

std::size_t CollisionCandidates::requery(const std::vector<double>& inverse_mass, const PairPolicy& policy)
{
    Step& s = *step_;
    // The cloth's trees again, of the boxes as they are now: none of them
    // counts as grown any more.
    for (const Set c : {CV, CE, CT}) {
        PrimitiveSet& set = s.sets[c];
        set.tree = std::make_unique<BoxTree>(set.boxes);
        for (const int32_t slot : set.grown_slots) set.grown[slot] = 0;
        set.grown_slots.clear();
    }
    ++report_.requeries;
    // Every pair whose boxes overlap now and that this step has not yet
    // considered, as in start_step.
    std::vector<PairKey> keys;
    overlapping_keys(inverse_mass, true, keys);
    std::size_t count = 0;
    CollisionCandidate c;
    const auto middle = static_cast<std::ptrdiff_t>(s.added.size());
    s.added.insert(s.added.end(), keys.begin(), keys.end());  // considered, defended or not
    std::inplace_merge(s.added.begin(), s.added.begin() + middle, s.added.end());
    for (const PairKey key : keys) {
        if (!make_candidate(kind_of(key), slots_of(key), inverse_mass, &policy, c)) continue;
        append(c, key);
        ++count;
    }
    return count;
}

void CollisionCandidates::overlapping_keys(const std::vector<double>& inverse_mass, bool unknown_only,
                                           std::vector<PairKey>& keys)
{
    Step& s = *step_;
    for (std::vector<PairKey>& local : s.found) local.clear();
    for (int kind = 0; kind < static_cast<int>(PAIRING.size()); ++kind) {
        const auto& [a, b] = PAIRING[kind];
        const PairVisitor visit = [&, kind](std::span<const IndexPair> batch) {
            std::vector<PairKey>& local = s.found.local();
            CollisionCandidate c;
            for (const IndexPair& p : batch) {
                const PairKey key = key_of(kind, p);
                if (make_candidate(kind, p, inverse_mass, nullptr, c)) local.push_back(key);
            }
        };
        if (a == b) visit_overlapping_pairs(*s.sets[a].tree, visit);
        else visit_overlapping_pairs(*s.sets[a].tree, *s.sets[b].tree, visit);
    }
    std::size_t total = 0;
    for (const std::vector<PairKey>& local : s.found) total += local.size();
    keys.clear();
    keys.reserve(total);
    for (const std::vector<PairKey>& local : s.found) keys.insert(keys.end(), local.begin(), local.end());
    radix_sort(keys, s.sort_scratch);  // unique already: each query reports each pair once
    if (!unknown_only) return;
    // The known pairs out, by walking the sorted lists side by side (a
    // lookup per pair as the trees report them cost more than the query).
    std::vector<PairKey> unknown;
    std::set_difference(keys.begin(), keys.end(), s.keys.begin(), s.keys.end(), std::back_inserter(unknown));
    keys.clear();
    std::set_difference(unknown.begin(), unknown.end(), s.added.begin(), s.added.end(), std::back_inserter(keys));
}

void CollisionCandidates::append(const CollisionCandidate& c, uint64_t key)
{
    if (added_of_vertex_.empty()) added_of_vertex_.resize(static_cast<std::size_t>(vertex_count_));
    const auto k = static_cast<int32_t>(candidates_.size());
    candidates_.push_back(c);
    candidate_keys_.push_back(key);
    for (const int32_t v : c.v) added_of_vertex_[v].push_back(k);
    ++(c.vertex_face ? report_.vertex_face : report_.edge_edge);
    ++report_.added;
}

void CollisionCandidates::sort_in_pair_order(std::vector<int32_t>& indices) const
{
    // The start's candidates are in key order already, and so is a list of
    // them only; the additions fall in between.
    if (candidates_.size() == start_candidates_) return;
    std::sort(indices.begin(), indices.end(),
              [&](int32_t a, int32_t b) { return candidate_keys_[a] < candidate_keys_[b]; });
}

bool CollisionCandidates::known(uint64_t key) const
{
    return std::binary_search(step_->keys.begin(), step_->keys.end(), key) ||
           std::binary_search(step_->added.begin(), step_->added.end(), key);
}

void CollisionCandidates::index_vertices()
{
    added_of_vertex_.clear();
    vertex_offsets_.assign(static_cast<std::size_t>(vertex_count_) + 1, 0);
    for (const CollisionCandidate& c : candidates_)
        for (const int32_t v : c.v) ++vertex_offsets_[v + 1];
    for (std::size_t i = 1; i < vertex_offsets_.size(); ++i) vertex_offsets_[i] += vertex_offsets_[i - 1];
    vertex_candidates_.resize(vertex_offsets_.back());
    std::vector<int32_t> next(vertex_offsets_.begin(), vertex_offsets_.end() - 1);
    for (int32_t k = 0; k < static_cast<int32_t>(candidates_.size()); ++k)
        for (const int32_t v : candidates_[k].v) vertex_candidates_[next[v]++] = k;
}

} // namespace finesse
