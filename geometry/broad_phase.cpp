#include "geometry/broad_phase.hpp"

#include "geometry/error.hpp"

#include <embree3/rtcore.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <memory>

namespace finesse {
namespace {

/// One Embree device for the process, created on first use.
RTCDevice device()
{
    static const std::unique_ptr<RTCDeviceTy, void (*)(RTCDevice)> instance(rtcNewDevice(nullptr), rtcReleaseDevice);
    if (!instance) throw Error("broad phase: cannot create an Embree device");
    return instance.get();
}

float down(double v) { return std::nextafter(static_cast<float>(v), -std::numeric_limits<float>::infinity()); }
float up(double v) { return std::nextafter(static_cast<float>(v), std::numeric_limits<float>::infinity()); }

void bounds_callback(const RTCBoundsFunctionArguments* args)
{
    const Aabb& box = static_cast<const Aabb*>(args->geometryUserPtr)[args->primID];
    // float(v) may round either way: one more float step outward keeps the box conservative.
    *args->bounds_o = RTCBounds{down(box.lo.x()), down(box.lo.y()), down(box.lo.z()), 0.f,
                                up(box.hi.x()),   up(box.hi.y()),   up(box.hi.z()),   0.f};
}

/// A scene of one user geometry whose primitives are `boxes`.
RTCScene build_scene(const std::vector<Aabb>& boxes)
{
    RTCScene scene = rtcNewScene(device());
    RTCGeometry geometry = rtcNewGeometry(device(), RTC_GEOMETRY_TYPE_USER);
    // Embree's build for dynamic scenes: a two-level BVH whose geometry
    // level is built by its refitting builder. Measured on cloth boxes
    // against the default (medium) build: 1.5-2x faster to build and 1.5-3x
    // faster to collide, self and tree against tree (docs/benchmarks.md).
    // (Refitting it in place, rather than building anew, costs as much as
    // the build for user geometry, so trees are rebuilt.)
    rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_LOW);
    rtcSetGeometryBuildQuality(geometry, RTC_BUILD_QUALITY_REFIT);
    rtcSetGeometryUserPrimitiveCount(geometry, static_cast<unsigned>(boxes.size()));
    rtcSetGeometryUserData(geometry, const_cast<Aabb*>(boxes.data()));
    rtcSetGeometryBoundsFunction(geometry, bounds_callback, nullptr);
    rtcCommitGeometry(geometry);
    rtcAttachGeometry(scene, geometry);
    rtcReleaseGeometry(geometry);
    rtcCommitScene(scene);
    if (rtcGetDeviceError(device()) != RTC_ERROR_NONE) {
        rtcReleaseScene(scene);
        throw Error("broad phase: Embree could not build the BVH");
    }
    return scene;
}

/// A thread's kept pairs of one query, handed on when full.
struct Batch {
    static constexpr std::size_t CAPACITY = 256;
    std::array<IndexPair, CAPACITY> pairs;
    std::size_t size = 0;
};

/// What one rtcCollide call reports to: the two trees (the same one for a
/// self query), the caller's visitor and each thread's batch. Embree calls
/// back once per pair of leaves, with a handful of pairs each time: handing
/// each call's pairs on would cost a visitor call (and the visitor's own
/// per-thread lookup) per handful, so they are gathered per thread first.
struct Visit {
    const BoxTree& a;
    const BoxTree& b;
    bool self;
    const PairVisitor& visit;
    uint64_t id;  ///< unique per query: which Visit a thread's cached batch belongs to
    tbb::enumerable_thread_specific<Batch> batches;

    Visit(const BoxTree& a, const BoxTree& b, bool self, const PairVisitor& visit)
        : a(a), b(b), self(self), visit(visit), id(next_id++)
    {
    }
    /// The calling thread's batch (found in the per-thread table once per
    /// run of calls of one query on a thread).
    Batch& batch()
    {
        thread_local uint64_t cached_id = 0;
        thread_local Batch* cached = nullptr;
        if (cached_id != id) {
            cached = &batches.local();
            cached_id = id;
        }
        return *cached;
    }
    /// After the query: what the threads' batches still hold.
    void flush()
    {
        for (Batch& batch : batches)
            if (batch.size > 0) visit(std::span<const IndexPair>(batch.pairs.data(), batch.size));
    }

private:
    static inline std::atomic<uint64_t> next_id{1};
};

/// Embree's reports, kept when the double boxes overlap, handed on in
/// batches. A self query keeps (i, j) with i < j only: its traversal is that
/// of two trees that happen to be the same, and a two-tree traversal reaches
/// every pair of leaves whose boxes overlap (their ancestors' boxes hold
/// theirs, so no overlap test on the way can fail), so it reports every
/// overlapping pair in both orders (and some box with itself).
void visit_callback(void* user, RTCCollision* collisions, unsigned int count)
{
    Visit& v = *static_cast<Visit*>(user);
    Batch& batch = v.batch();
    for (unsigned int i = 0; i < count; ++i) {
        const auto p = IndexPair(static_cast<int32_t>(collisions[i].primID0), static_cast<int32_t>(collisions[i].primID1));
        if (v.self && p.first >= p.second) continue;
        if (!v.a.boxes()[p.first].overlaps(v.b.boxes()[p.second])) continue;
        batch.pairs[batch.size++] = p;
        if (batch.size == Batch::CAPACITY) {
            v.visit(std::span<const IndexPair>(batch.pairs.data(), batch.size));
            batch.size = 0;
        }
    }
}

/// The pairs of a visit that `keep` keeps, joined: sorted and unique (the
/// sort is parallel: at 100k triangles a flat sheet gives over a million
/// pairs), or as they came.
template <class Query, class Keep>
std::vector<IndexPair> collect(Query query, const Keep& keep, PairOrder order)
{
    tbb::enumerable_thread_specific<std::vector<IndexPair>> found;
    query([&](std::span<const IndexPair> batch) {
        std::vector<IndexPair>& local = found.local();
        for (const IndexPair& p : batch)
            if (keep(p)) local.push_back(p);
    });
    std::size_t total = 0;
    for (const std::vector<IndexPair>& local : found) total += local.size();
    std::vector<IndexPair> out;
    out.reserve(total);
    for (const std::vector<IndexPair>& local : found) out.insert(out.end(), local.begin(), local.end());
    if (order == PairOrder::ANY) return out;
    tbb::parallel_sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
}

} // namespace

Aabb bounding_box(std::span<const Vec3> points, double inflation)
{
    if (points.empty()) throw Error("bounding_box: no points");
    if (!(inflation >= 0)) throw Error("bounding_box: inflation must be >= 0");
    Aabb box{points.front(), points.front()};
    for (const Vec3& p : points) {
        box.lo = box.lo.cwiseMin(p);
        box.hi = box.hi.cwiseMax(p);
    }
    for (int k = 0; k < 3; ++k) {
        box.lo[k] = std::nextafter(box.lo[k] - inflation, -std::numeric_limits<double>::infinity());
        box.hi[k] = std::nextafter(box.hi[k] + inflation, std::numeric_limits<double>::infinity());
    }
    return box;
}

Aabb swept_triangle_box(const Vec3& a_t0, const Vec3& b_t0, const Vec3& c_t0, const Vec3& a_t1, const Vec3& b_t1,
                        const Vec3& c_t1, double inflation)
{
    const std::array<Vec3, 6> corners{a_t0, b_t0, c_t0, a_t1, b_t1, c_t1};
    return bounding_box(corners, inflation);
}

BoxTree::BoxTree(std::vector<Aabb> boxes) : boxes_(std::move(boxes))
{
    if (!boxes_.empty()) scene_ = build_scene(boxes_);
}

BoxTree::~BoxTree()
{
    if (scene_) rtcReleaseScene(static_cast<RTCScene>(scene_));
}

void visit_overlapping_pairs(const BoxTree& tree, const PairVisitor& visit)
{
    if (tree.size() < 2) return;
    Visit v(tree, tree, true, visit);
    const auto scene = static_cast<RTCScene>(tree.scene_);
    rtcCollide(scene, scene, visit_callback, &v);
    v.flush();
}

void visit_overlapping_pairs(const BoxTree& a, const BoxTree& b, const PairVisitor& visit)
{
    if (a.size() == 0 || b.size() == 0) return;
    Visit v(a, b, false, visit);
    rtcCollide(static_cast<RTCScene>(a.scene_), static_cast<RTCScene>(b.scene_), visit_callback, &v);
    v.flush();
}

std::vector<IndexPair> overlapping_pairs(const BoxTree& tree, PairOrder order)
{
    return overlapping_pairs_if(tree, [](const IndexPair&) { return true; }, order);
}

std::vector<IndexPair> overlapping_pairs_if(const BoxTree& tree, const std::function<bool(const IndexPair&)>& keep,
                                            PairOrder order)
{
    return collect([&](const PairVisitor& visit) { visit_overlapping_pairs(tree, visit); }, keep, order);
}

std::vector<IndexPair> overlapping_pairs(const BoxTree& a, const BoxTree& b, PairOrder order)
{
    return collect([&](const PairVisitor& visit) { visit_overlapping_pairs(a, b, visit); },
                   [](const IndexPair&) { return true; }, order);
}

std::vector<IndexPair> overlapping_pairs(std::span<const Aabb> boxes)
{
    return overlapping_pairs(BoxTree(std::vector<Aabb>(boxes.begin(), boxes.end())));
}

std::vector<IndexPair> overlapping_pairs(std::span<const Aabb> boxes_a, std::span<const Aabb> boxes_b)
{
    return overlapping_pairs(BoxTree(std::vector<Aabb>(boxes_a.begin(), boxes_a.end())),
                             BoxTree(std::vector<Aabb>(boxes_b.begin(), boxes_b.end())));
}

std::vector<IndexPair> overlapping_pairs_brute_force(std::span<const Aabb> boxes)
{
    std::vector<IndexPair> out;
    for (std::size_t i = 0; i < boxes.size(); ++i)
        for (std::size_t j = i + 1; j < boxes.size(); ++j)
            if (boxes[i].overlaps(boxes[j])) out.emplace_back(static_cast<int32_t>(i), static_cast<int32_t>(j));
    return out;
}

std::vector<IndexPair> overlapping_pairs_brute_force(std::span<const Aabb> boxes_a, std::span<const Aabb> boxes_b)
{
    std::vector<IndexPair> out;
    for (std::size_t i = 0; i < boxes_a.size(); ++i)
        for (std::size_t j = 0; j < boxes_b.size(); ++j)
            if (boxes_a[i].overlaps(boxes_b[j])) out.emplace_back(static_cast<int32_t>(i), static_cast<int32_t>(j));
    return out;
}

} // namespace finesse
