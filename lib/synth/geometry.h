// Solids for the synthetic sensor: spheres, capsules, ellipsoids, boxes, planes
// and textured quads (chessboards), with ray intersection and surface normals.
// All in one world frame (the depth camera's: x right, y down, z forward, metres).
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace depthgrasp::synth {

// A printed chessboard on a quad: `cols` x `rows` inner corners, squares of
// `square_m`; the board's corner (0, 0) sits at quad-local (origin_x, origin_y).
struct BoardTexture {
  int cols = 0, rows = 0;
  double square_m = 0.04;
  double origin_x = 0, origin_y = 0;  // quad-local position of inner corner (0, 0)
  float dark = 0.08f, light = 0.9f;   // IR/grey albedo of the squares
};

struct Material {
  float albedo = 0.6f;           // IR and grey reflectance, 0..1
  cv::Vec3b rgb{180, 180, 180};  // colour in the RGB camera (RGB order)
  int board = -1;                // index into Scene::boards, -1 = plain
};

enum class ShapeType : uint8_t { kSphere, kCapsule, kEllipsoid, kBox, kPlane, kQuad };

struct Shape {
  ShapeType type = ShapeType::kSphere;
  cv::Vec3d a{0, 0,
              0};  // centre (sphere, ellipsoid, box, quad), segment start (capsule), point (plane)
  cv::Vec3d b{0, 0, 1};  // segment end (capsule), unit normal (plane)
  double radius = 0;     // sphere, capsule
  cv::Matx33d R =
      cv::Matx33d::eye();   // local axes as columns (ellipsoid, box, quad; quad normal = column 2)
  cv::Vec3d half{0, 0, 0};  // semi-axes (ellipsoid), half extents (box), half sizes x, y (quad)
  Material material;
  int part = -1;  // label chosen by the scene (e.g. hand part), for ground truth

  static Shape Sphere(const cv::Vec3d& c, double r);
  static Shape Capsule(const cv::Vec3d& a, const cv::Vec3d& b, double r);
  static Shape Ellipsoid(const cv::Vec3d& c, const cv::Matx33d& R, const cv::Vec3d& semi_axes);
  static Shape Box(const cv::Vec3d& c, const cv::Matx33d& R, const cv::Vec3d& half_extents);
  static Shape Plane(const cv::Vec3d& point, const cv::Vec3d& normal);
  static Shape Quad(const cv::Vec3d& c, const cv::Matx33d& R, double half_x, double half_y);
};

struct Hit {
  double t = 0;               // ray parameter: point = origin + t dir
  cv::Vec3d normal{0, 0, 0};  // unit, facing the ray
  int shape = -1;
};

// Nearest intersection with t in (t_min, t_max); false if none.
bool Intersect(const Shape& s, const cv::Vec3d& origin, const cv::Vec3d& dir, double t_min,
               double t_max, Hit* hit);
// A sphere containing the shape; false for unbounded shapes (planes).
bool BoundingSphere(const Shape& s, cv::Vec3d* centre, double* radius);

struct Scene {
  std::vector<Shape> shapes;
  std::vector<BoardTexture> boards;
  // Albedo of shape `i` at world point p (the board texture where there is one).
  float Albedo(int shape, const cv::Vec3d& p) const;
  cv::Vec3b Colour(int shape, const cv::Vec3d& p) const;
  // Nearest hit over all shapes (no acceleration; the renderer uses tiles).
  bool IntersectAll(const cv::Vec3d& origin, const cv::Vec3d& dir, double t_min, double t_max,
                    Hit* hit) const;
};

// Rotation matrices (right-handed, radians).
cv::Matx33d RotX(double a);
cv::Matx33d RotY(double a);
cv::Matx33d RotZ(double a);

}  // namespace depthgrasp::synth
