#pragma once
// Exact orientation predicates: the sign of a 2 x 2 or 3 x 3 determinant of
// point differences, correct for every finite double input.
//
// Each is evaluated in floating point first and accepted when its magnitude
// exceeds a forward error bound (a semi-static filter: the bound is a fixed
// multiple of the "permanent", the same expression with every term replaced
// by its absolute value; Shewchuk, "Adaptive Precision Floating-Point
// Arithmetic and Fast Robust Geometric Predicates", 1997, section 4.3 and
// the errboundA constants of section 6; Devillers and Pion, "Efficient
// Exact Geometric Predicates for Delaunay Triangulations", 2003, on
// semi-static filters). Otherwise the determinant is recomputed in exact
// rationals (GMP mpq_class; every double is a rational, so this is exact).
// Overflow (an infinite or NaN intermediate) and underflow (products below
// the normal range) also send the evaluation to the exact path, so the
// result never depends on the magnitude of the input.

#include "geometry/types.hpp"

#include <cstdint>

namespace finesse {

enum class Sign { NEGATIVE = -1, ZERO = 0, POSITIVE = 1 };

/// Sign of det[b - a, c - a, d - a] (rows or columns, the same): positive
/// when d lies on the side of the plane (a, b, c) that (b - a) x (c - a)
/// points to, zero when the four points are coplanar (including any
/// coincident or collinear triple). Exact for all finite inputs;
/// non-finite input gives an unspecified sign.
Sign orient3d(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d);

/// Sign of det[b - a, c - a]: positive when (a, b, c) turn counter-clockwise,
/// zero when collinear (or coincident). Exact for all finite inputs.
Sign orient2d(const Vec2& a, const Vec2& b, const Vec2& c);

/// How many orient3d calls so far, in all threads, were not decided by the
/// floating-point filter and fell back to exact arithmetic (points in one
/// axis plane, or for orient2d on one axis-parallel line, are recognised as
/// exactly degenerate without it and not counted). orient3d's fallback is
/// rationals; orient2d's is floating-point expansions, with rationals only
/// near underflow and overflow. For tests and benchmarks (a relaxed atomic
/// counter; monotone, never reset).
int64_t orient3d_exact_fallbacks();

/// The same for orient2d.
int64_t orient2d_exact_fallbacks();

} // namespace finesse
