#pragma once
// Continuous collision detection of a vertex and a triangle, and of two
// edges, moving linearly over one time step. Conservative: a contact (or an
// approach closer than the minimum separation) is never missed; a near miss
// may be reported (false positives allowed, false negatives never). The
// method and why it is conservative: docs/ccd.md.

#include "geometry/types.hpp"

#include <cstdint>

namespace finesse {

struct CcdOptions {
    /// Minimum separation, metres: report when the distance may come within
    /// eta during the step. 0 = actual contact.
    double eta = 0.0;
    /// Dimensionless, > 0. Inside a thin slab of time (see
    /// distance_tolerance), a parameter element narrower than this in both
    /// barycentric or edge parameters that may still hold a contact is
    /// reported as one. With distance_tolerance = 0 it is also the time
    /// tolerance. Smaller: fewer false positives, more work.
    double parameter_tolerance = 1e-6;
    /// Metres, >= 0. Sets the time tolerance: this over the gap's largest
    /// rate of change per unit time (Wang et al. 2021, section 5), so the gap
    /// moves by at most this over a thin slab, which is split in the
    /// parameters only. A hit is reported, at the earliest time not yet
    /// excluded, when the primitives are found within eta (this, if eta
    /// = 0) of each other there or at the end of a thin slab, or when an element's gap
    /// values span less than this in every coordinate: the positions are then
    /// known to within this, whatever the parameters. 1e-6 m is the thesis's
    /// eps_CCD.
    double distance_tolerance = 1e-6;
    /// Elements examined before giving up; then the step is reported as a hit
    /// at the earliest time not yet excluded (still conservative).
    int64_t max_boxes = 1'000'000;
};

struct CcdResult {
    bool hit = false;
    /// If hit: a lower bound on the first time in [0, 1] at which the
    /// distance may be <= eta (so moving everything to toi is safe). 1 if none.
    double toi = 1.0;
    int64_t boxes = 0;              ///< elements (boxes of time and parameters) examined
    bool budget_exhausted = false;  ///< hit reported because max_boxes ran out
};

/// Vertex p against triangle (a, b, c), each moving linearly from its _t0 to
/// its _t1 position. Degenerate triangles, coplanar motion, zero motion and
/// contact at t = 0 or t = 1 are all handled by the same test.
CcdResult vertex_face_ccd(const Vec3& p_t0, const Vec3& a_t0, const Vec3& b_t0, const Vec3& c_t0, const Vec3& p_t1,
                          const Vec3& a_t1, const Vec3& b_t1, const Vec3& c_t1, const CcdOptions& options = {});

/// Edge (a0, a1) against edge (b0, b1), moving linearly. Parallel and
/// collinear edges need no special case.
CcdResult edge_edge_ccd(const Vec3& a0_t0, const Vec3& a1_t0, const Vec3& b0_t0, const Vec3& b1_t0, const Vec3& a0_t1,
                        const Vec3& a1_t1, const Vec3& b0_t1, const Vec3& b1_t1, const CcdOptions& options = {});

} // namespace finesse
