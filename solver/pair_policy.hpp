#pragma once
// The one seam through which untangling changes collision handling: for each
// vertex-face and edge-edge candidate of the cloth, is it defended, and with
// which separation; and which triangles take part at all. Collision code
// never knows why (red, green, torn).

#include <cstdint>

namespace finesse {

struct PairDecision {
    bool defended = true;
    double separation = 0.0;  ///< metres: defended pairs are kept at least this apart
    /// Metres, or < 0 for `separation`: the separation whose CCD fraction
    /// (CollisionOptions::min_separation_fraction) is the hard barrier the
    /// pair may never cross during a step. Below `separation` only the
    /// proximity and collision impulses push the pair back out; m-CCH keeps
    /// red-green pairs eps_RG apart that way over the conventional barrier.
    double barrier = -1.0;
};

class PairPolicy {
public:
    virtual ~PairPolicy() = default;
    /// Cloth vertex `vertex` against cloth triangle `triangle` (never one of its own).
    virtual PairDecision vertex_face(int32_t vertex, int32_t triangle) const = 0;
    /// Cloth edges (a0, a1) and (b0, b1) (sharing no vertex), as world vertex ids.
    virtual PairDecision edge_edge(int32_t a0, int32_t a1, int32_t b0, int32_t b1) const = 0;
    /// False to leave a cloth triangle out of collision handling altogether.
    virtual bool triangle_collides(int32_t /*triangle*/) const { return true; }
    /// The largest separation (and barrier) the policy ever returns,
    /// metres: the broad phase looks that far. 0, the default, promises
    /// nothing beyond the collision thickness.
    virtual double max_separation() const { return 0.0; }
};

/// The conventional simulator's policy: every pair defended at one separation.
class DefaultPairPolicy : public PairPolicy {
public:
    explicit DefaultPairPolicy(double separation) : separation_(separation) {}
    PairDecision vertex_face(int32_t, int32_t) const override { return {true, separation_}; }
    PairDecision edge_edge(int32_t, int32_t, int32_t, int32_t) const override { return {true, separation_}; }
    double max_separation() const override { return separation_; }

private:
    double separation_;
};

/// Every cloth-cloth pair passes through: collision handling keeps only the
/// bodies (thesis 6.4 makes its garment tangles so, "deliberately disabling
/// self-collision handling for a few time steps").
class PassThroughPolicy : public PairPolicy {
public:
    PairDecision vertex_face(int32_t, int32_t) const override { return {false, 0.0}; }
    PairDecision edge_edge(int32_t, int32_t, int32_t, int32_t) const override { return {false, 0.0}; }
};

} // namespace finesse
