#include "synth/geometry.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace depthgrasp::synth {
namespace {

inline cv::Vec3d Facing(const cv::Vec3d& n, const cv::Vec3d& dir) {
  return n.dot(dir) > 0 ? -n : n;
}

// |oc + t d|^2 = r^2, nearest root in (t_min, t_max).
bool SphereRoot(const cv::Vec3d& oc, const cv::Vec3d& d, double r, double t_min, double t_max,
                double* t) {
  const double a = d.dot(d), b = oc.dot(d), c = oc.dot(oc) - r * r;
  const double h = b * b - a * c;
  if (h < 0) return false;
  const double sq = std::sqrt(h);
  double root = (-b - sq) / a;
  if (root <= t_min) root = (-b + sq) / a;
  if (root <= t_min || root >= t_max) return false;
  *t = root;
  return true;
}

}  // namespace

Shape Shape::Sphere(const cv::Vec3d& c, double r) {
  Shape s;
  s.type = ShapeType::kSphere;
  s.a = c;
  s.radius = r;
  return s;
}
Shape Shape::Capsule(const cv::Vec3d& a, const cv::Vec3d& b, double r) {
  Shape s;
  s.type = ShapeType::kCapsule;
  s.a = a;
  s.b = b;
  s.radius = r;
  return s;
}
Shape Shape::Ellipsoid(const cv::Vec3d& c, const cv::Matx33d& R, const cv::Vec3d& semi) {
  Shape s;
  s.type = ShapeType::kEllipsoid;
  s.a = c;
  s.R = R;
  s.half = semi;
  return s;
}
Shape Shape::Box(const cv::Vec3d& c, const cv::Matx33d& R, const cv::Vec3d& half) {
  Shape s;
  s.type = ShapeType::kBox;
  s.a = c;
  s.R = R;
  s.half = half;
  return s;
}
Shape Shape::Plane(const cv::Vec3d& p, const cv::Vec3d& n) {
  Shape s;
  s.type = ShapeType::kPlane;
  s.a = p;
  s.b = cv::normalize(n);
  return s;
}
Shape Shape::Quad(const cv::Vec3d& c, const cv::Matx33d& R, double hx, double hy) {
  Shape s;
  s.type = ShapeType::kQuad;
  s.a = c;
  s.R = R;
  s.half = {hx, hy, 0};
  return s;
}

namespace {

// A capsule: the infinite cylinder about a-b, clipped to the segment, then the end spheres.
bool CapsuleHit(const Shape& s, const cv::Vec3d& o, const cv::Vec3d& d, double t_min, double t_max,
                double* t, cv::Vec3d* n) {
  const cv::Vec3d ba = s.b - s.a, oa = o - s.a;
  const double baba = ba.dot(ba), bard = ba.dot(d), baoa = ba.dot(oa), rdoa = d.dot(oa),
               oaoa = oa.dot(oa), rdrd = d.dot(d);
  const double qa = baba * rdrd - bard * bard, qb = baba * rdoa - baoa * bard,
               qc = baba * oaoa - baoa * baoa - s.radius * s.radius * baba;
  const double h = qb * qb - qa * qc;
  if (h < 0) return false;
  bool found = false;
  if (qa > 1e-18) {
    const double tc = (-qb - std::sqrt(h)) / qa;
    const double y = baoa + tc * bard;
    if (tc > t_min && tc < t_max && y > 0 && y < baba) {
      *t = tc;
      *n = (oa + tc * d - ba * (y / baba)) / s.radius;
      found = true;
    }
  }
  if (!found) {
    double best = t_max;
    for (const cv::Vec3d& c : {s.a, s.b}) {
      double tc;
      if (SphereRoot(o - c, d, s.radius, t_min, best, &tc)) {
        best = tc;
        *t = tc;
        *n = (o + tc * d - c) / s.radius;
        found = true;
      }
    }
  }
  return found;
}

// An oriented box: the slabs of its three axes in its own frame.
bool BoxHit(const Shape& s, const cv::Vec3d& o, const cv::Vec3d& d, double t_min, double t_max,
            double* t, cv::Vec3d* n) {
  const cv::Matx33d Rt = s.R.t();
  const cv::Vec3d ol = Rt * (o - s.a), dl = Rt * d;
  double t0 = -std::numeric_limits<double>::infinity(),
         t1 = std::numeric_limits<double>::infinity();
  int axis0 = -1, axis1 = -1;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(dl[k]) < 1e-15) {
      if (ol[k] < -s.half[k] || ol[k] > s.half[k]) return false;
      continue;
    }
    double a = (-s.half[k] - ol[k]) / dl[k], b = (s.half[k] - ol[k]) / dl[k];
    if (a > b) std::swap(a, b);
    if (a > t0) t0 = a, axis0 = k;
    if (b < t1) t1 = b, axis1 = k;
    if (t0 > t1) return false;
  }
  int axis;
  if (t0 > t_min)
    *t = t0, axis = axis0;
  else if (t1 > t_min)
    *t = t1, axis = axis1;
  else
    return false;
  if (*t >= t_max || axis < 0) return false;
  cv::Vec3d nl(0, 0, 0);
  nl[axis] = 1;
  *n = s.R * nl;
  return true;
}

}  // namespace

bool Intersect(const Shape& s, const cv::Vec3d& o, const cv::Vec3d& d, double t_min, double t_max,
               Hit* hit) {
  double t = 0;
  cv::Vec3d n;
  switch (s.type) {
    case ShapeType::kSphere: {
      if (!SphereRoot(o - s.a, d, s.radius, t_min, t_max, &t)) return false;
      n = (o + t * d - s.a) / s.radius;
      break;
    }
    case ShapeType::kCapsule:
      if (!CapsuleHit(s, o, d, t_min, t_max, &t, &n)) return false;
      break;
    case ShapeType::kEllipsoid: {
      const cv::Matx33d Rt = s.R.t();
      const cv::Vec3d ol = Rt * (o - s.a), dl = Rt * d;
      const cv::Vec3d os(ol[0] / s.half[0], ol[1] / s.half[1], ol[2] / s.half[2]);
      const cv::Vec3d ds(dl[0] / s.half[0], dl[1] / s.half[1], dl[2] / s.half[2]);
      if (!SphereRoot(os, ds, 1.0, t_min, t_max, &t)) return false;
      const cv::Vec3d pl = ol + t * dl;
      n = cv::normalize(s.R * cv::Vec3d(pl[0] / (s.half[0] * s.half[0]),
                                        pl[1] / (s.half[1] * s.half[1]),
                                        pl[2] / (s.half[2] * s.half[2])));
      break;
    }
    case ShapeType::kBox:
      if (!BoxHit(s, o, d, t_min, t_max, &t, &n)) return false;
      break;
    case ShapeType::kPlane: {
      const double denom = s.b.dot(d);
      if (std::abs(denom) < 1e-15) return false;
      t = s.b.dot(s.a - o) / denom;
      if (t <= t_min || t >= t_max) return false;
      n = s.b;
      break;
    }
    case ShapeType::kQuad: {
      const cv::Vec3d nq(s.R(0, 2), s.R(1, 2), s.R(2, 2));
      const double denom = nq.dot(d);
      if (std::abs(denom) < 1e-15) return false;
      t = nq.dot(s.a - o) / denom;
      if (t <= t_min || t >= t_max) return false;
      const cv::Vec3d pl = s.R.t() * (o + t * d - s.a);
      if (std::abs(pl[0]) > s.half[0] || std::abs(pl[1]) > s.half[1]) return false;
      n = nq;
      break;
    }
  }
  hit->t = t;
  hit->normal = Facing(n, d);
  return true;
}

bool BoundingSphere(const Shape& s, cv::Vec3d* c, double* r) {
  switch (s.type) {
    case ShapeType::kSphere:
      *c = s.a;
      *r = s.radius;
      return true;
    case ShapeType::kCapsule:
      *c = 0.5 * (s.a + s.b);
      *r = 0.5 * cv::norm(s.b - s.a) + s.radius;
      return true;
    case ShapeType::kEllipsoid:
      *c = s.a;
      *r = std::max({s.half[0], s.half[1], s.half[2]});
      return true;
    case ShapeType::kBox:
      *c = s.a;
      *r = cv::norm(s.half);
      return true;
    case ShapeType::kQuad:
      *c = s.a;
      *r = std::hypot(s.half[0], s.half[1]);
      return true;
    case ShapeType::kPlane:
      return false;
  }
  return false;
}

float Scene::Albedo(int i, const cv::Vec3d& p) const {
  const Shape& s = shapes[static_cast<size_t>(i)];
  if (s.material.board < 0 || s.type != ShapeType::kQuad) return s.material.albedo;
  const BoardTexture& b = boards[static_cast<size_t>(s.material.board)];
  const cv::Vec3d pl = s.R.t() * (p - s.a);
  // Squares span corners -1..cols in x and -1..rows in y (the outer ring of squares).
  const double gx = (pl[0] - b.origin_x) / b.square_m, gy = (pl[1] - b.origin_y) / b.square_m;
  if (gx < -1 || gy < -1 || gx > b.cols || gy > b.rows) return s.material.albedo;
  const int ix = static_cast<int>(std::floor(gx)), iy = static_cast<int>(std::floor(gy));
  return ((ix + iy) & 1) == 0 ? b.dark : b.light;
}

cv::Vec3b Scene::Colour(int i, const cv::Vec3d& p) const {
  const Shape& s = shapes[static_cast<size_t>(i)];
  if (s.material.board < 0) return s.material.rgb;
  const auto g = static_cast<uchar>(std::lround(255 * Albedo(i, p)));
  return {g, g, g};
}

bool Scene::IntersectAll(const cv::Vec3d& o, const cv::Vec3d& d, double t_min, double t_max,
                         Hit* hit) const {
  bool any = false;
  for (size_t i = 0; i < shapes.size(); ++i) {
    Hit h;
    if (Intersect(shapes[i], o, d, t_min, t_max, &h)) {
      t_max = h.t;
      h.shape = static_cast<int>(i);
      *hit = h;
      any = true;
    }
  }
  return any;
}

cv::Matx33d RotX(double a) {
  const double c = std::cos(a), s = std::sin(a);
  return {1, 0, 0, 0, c, -s, 0, s, c};
}
cv::Matx33d RotY(double a) {
  const double c = std::cos(a), s = std::sin(a);
  return {c, 0, s, 0, 1, 0, -s, 0, c};
}
cv::Matx33d RotZ(double a) {
  const double c = std::cos(a), s = std::sin(a);
  return {c, -s, 0, s, c, 0, 0, 0, 1};
}

}  // namespace depthgrasp::synth
