// The scaled Jacobian of a quad, one definition for the quality report (quad_quality.cpp)
// and the relaxation's inversion guard (quad_ops.cpp).
//
// Corner k: (e_next x e_prev) . n / (|e_next| |e_prev|), with n the quad's principal-axes
// normal X1 x X2 (X1 = (p1 - p0) + (p2 - p3), X2 = (p3 - p0) + (p2 - p1), as in Verdict): 1 for
// a square, <= 0 at a reflex or folded corner. A quad whose axes are (nearly) parallel, such as
// a bowtie or a degenerate quad, gets -1 at every corner: the average of the corner normals,
// the other common choice of n, cancels out on a symmetric bowtie and would call it flat.
#pragma once

#include <array>
#include <cmath>
#include <limits>

#include "detail/triangle_grid.hpp"

namespace eigenquad::detail {

struct QuadShape {
  std::array<double, 4> sj{-1, -1, -1, -1};
  double sjMin = -1;
  Vec3 normal{0, 0, 0};  // X1 x X2, not normalized; zero when degenerate
};

inline QuadShape quadShape(const std::array<Vec3, 4>& p) {
  QuadShape s;
  const Vec3 x1 = add(sub(p[1], p[0]), sub(p[2], p[3])), x2 = add(sub(p[3], p[0]), sub(p[2], p[1]));
  const Vec3 n = cross(x1, x2);
  const double nlen = norm(n);
  if (!(nlen > 1e-6 * (dot(x1, x1) + dot(x2, x2)))) return s;
  s.normal = n;
  s.sjMin = 1;
  // Edge k runs from corner k to k + 1; at corner k, e_next is edge k and e_prev minus edge k - 1.
  std::array<Vec3, 4> e;
  std::array<double, 4> len;
  for (int k = 0; k < 4; ++k) e[k] = sub(p[(k + 1) % 4], p[k]), len[k] = norm(e[k]);
  for (int k = 0; k < 4; ++k) {
    const Vec3& eNext = e[k];
    const Vec3 ePrev = scale(e[(k + 3) % 4], -1.0);
    const double lenProduct = len[k] * len[(k + 3) % 4];
    s.sj[k] = lenProduct > 0 ? dot(cross(eNext, ePrev), n) / (nlen * lenProduct) : -1.0;
    s.sjMin = std::min(s.sjMin, s.sj[k]);
  }
  return s;
}

// quadShape for a guard that only asks whether a quad is inverted and, if it is, how badly:
// the same normal, and the same sjMin when some corner is <= 0 (or the quad is degenerate);
// when every corner is positive, sjMin = 1 without the corner values (sj left at -1), found
// from the signs of the corners' triple products (no square root, no division).
inline QuadShape quadSignShape(const std::array<Vec3, 4>& p) {
  const Vec3 x1 = add(sub(p[1], p[0]), sub(p[2], p[3])), x2 = add(sub(p[3], p[0]), sub(p[2], p[1]));
  const Vec3 n = cross(x1, x2);
  const double scale2 = dot(x1, x1) + dot(x2, x2), n2 = dot(n, n);
  // Degenerate, too near to tell, or beyond doubles' range when squared (where quadShape's
  // norm overflows): quadShape's answer.
  if (!(n2 > 1.000001e-12 * scale2 * scale2) || !std::isfinite(n2) || !std::isfinite(scale2 * scale2)) return quadShape(p);
  std::array<Vec3, 4> e;
  for (int k = 0; k < 4; ++k) {
    e[k] = sub(p[(k + 1) % 4], p[k]);
    if (!(dot(e[k], e[k]) > 0) || !std::isfinite(dot(e[k], e[k]))) return quadShape(p);
  }
  for (int k = 0; k < 4; ++k)
    if (!(dot(cross(e[k], scale(e[(k + 3) % 4], -1.0)), n) > 0)) return quadShape(p);
  QuadShape s;
  s.normal = n;
  s.sjMin = 1;
  return s;
}

// The quads around a vertex v for the relaxation's orthogonality steps: each quad (v, a, o, b)
// in winding order, with its two edges away from v (fixed while v moves) and their inverse
// lengths.
struct StarQuad {
  Vec3 a, o, b;
  Vec3 ao, ob;      // o - a, b - o
  double iao, iob;  // 1 / |ao|, 1 / |ob|
};

// Sum over the quads of `star` of cos^2 of the three corner angles that v's position p
// changes (at v, at a, at b); with `grad`, its gradient in p. Infinite when p sits on a or b.
template <class Star>
double cornerCosineEnergy(const Star& star, const Vec3& p, Vec3* grad) {
  double e = 0;
  Vec3 g{0, 0, 0};
  for (const StarQuad& s : star) {
    const Vec3 va = sub(s.a, p), vb = sub(s.b, p);  // edge v -> a; minus edge b -> v
    const double la = dot(va, va), lb = dot(vb, vb);
    if (!(la > 0 && lb > 0)) return std::numeric_limits<double>::infinity();
    const double ia = 1 / std::sqrt(la), ib = 1 / std::sqrt(lb);
    const double cv = dot(va, vb) * ia * ib;        // at v, between v -> a and v -> b
    const double ca = -dot(s.ao, va) * s.iao * ia;  // at a, between a -> o and a -> v
    const double cb = dot(vb, s.ob) * ib * s.iob;   // at b, between b -> v and b -> o
    e += cv * cv + ca * ca + cb * cb;
    if (!grad) continue;
    // d cos / d p of each corner: its derivatives in its two edges, with the sign p has in them.
    const Vec3 dv = scale(add(sub(scale(vb, ia * ib), scale(va, cv * ia * ia)), sub(scale(va, ia * ib), scale(vb, cv * ib * ib))), -1.0);
    const Vec3 da = add(scale(s.ao, s.iao * ia), scale(va, ca * ia * ia));   // a -> v = p - a
    const Vec3 db = add(scale(s.ob, -ib * s.iob), scale(vb, cb * ib * ib));  // b -> v = p - b
    g = add(g, add(scale(dv, 2 * cv), add(scale(da, 2 * ca), scale(db, 2 * cb))));
  }
  if (grad) *grad = g;
  return e;
}

// The smallest corner scaled Jacobian of face f of a quad mesh.
inline double smallestScaledJacobian(const Mesh& m, std::size_t f) {
  std::array<Vec3, 4> p;
  for (int k = 0; k < 4; ++k) p[k] = m.position(static_cast<std::size_t>(m.corner(f, k)));
  return quadShape(p).sjMin;
}

}  // namespace eigenquad::detail
