#include "calibration/plane_fit.h"

#include "core/stats.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "camera/back_projector.h"
#include "core/error.h"
#include "core/frame.h"
#include "core/interrupt.h"

namespace depthgrasp::calibration {
namespace {

// D's decay is fitted as exp(-alpha1 (d - kReferenceCode)), so that the node
// values are the distortion at this code (about 0.9 m on a Kinect); Herrera's
// alpha0 is then alpha1 kReferenceCode.
constexpr double kReferenceCode = 700.0;
constexpr double kInitialAlpha1 = 0.0028;  // halving every 250 codes

struct Sample {
  // u, v: the pixel with the depth camera's distortion removed (fixed at the
  // initial's); pu, pv the pixel itself, where D is read.
  double u, v, raw;
  int pu, pv;
  cv::Vec3d n;  // board views: the view's board plane in the RGB frame, n . x = d
  double d;
  size_t view;
  int plane = -1;  // depth-only views: index of the view's own plane
  DisparityDistortion::Weights w;
};

// D's correction of a sample's code: the four nodes around the pixel
// interpolated (`dist`), decaying with alpha1 away from the reference code
// (`decay`). The corrected code is raw + dist * decay.
struct CodeCorrection {
  double dist, decay;
  double Code(const Sample& s) const { return s.raw + dist * decay; }
};
CodeCorrection CorrectionOf(const Sample& s, double alpha1, const double* const* nodes) {
  return {s.w.w00 * *nodes[0] + s.w.w01 * *nodes[1] + s.w.w10 * *nodes[2] + s.w.w11 * *nodes[3],
          std::exp(-alpha1 * (s.raw - kReferenceCode))};
}
// The code as the fit sees it: corrected when D is fitted (nodes given).
double CodeOf(const Sample& s, const double* alpha, const double* const* nodes) {
  return nodes ? CorrectionOf(s, alpha[0], nodes).Code(s) : s.raw;
}

// The depth along the ray of a (corrected) code.
template <typename T>
T DepthOfCode(const T* model, const T& code) {
  return T(1) / (model[1] * code + model[0]);
}

// Signed distance of a depth pixel, back-projected with its (corrected) code
// and moved into the RGB frame, from its view's board plane. Parameters:
// intrinsics, rgb_from_depth, model.
struct BoardResidual {
  explicit BoardResidual(const Sample& s) : s_(s) {}
  template <typename T>
  T AtCode(const T* intr, const T* pose, const T* model, const T& code) const {
    const T z = DepthOfCode(model, code);
    const T xd[3] = {(T(s_.u) - intr[2]) / intr[0] * z, (T(s_.v) - intr[3]) / intr[1] * z, z};
    T xc[3];
    ceres::AngleAxisRotatePoint(pose, xd, xc);
    for (int k = 0; k < 3; ++k) xc[k] += pose[3 + k];
    return T(s_.n[0]) * xc[0] + T(s_.n[1]) * xc[1] + T(s_.n[2]) * xc[2] - T(s_.d);
  }
  Sample s_;
};

// Distance of a depth pixel, back-projected with its (corrected) code, from
// its view's own plane z = a x + b y + c in the depth camera's frame.
// Parameters: intrinsics, model, plane.
struct FreePlaneResidual {
  explicit FreePlaneResidual(const Sample& s) : s_(s) {}
  template <typename T>
  T AtCode(const T* intr, const T* model, const T* plane, const T& code) const {
    const T z = DepthOfCode(model, code);
    const T x = (T(s_.u) - intr[2]) / intr[0] * z, y = (T(s_.v) - intr[3]) / intr[1] * z;
    return (plane[0] * x + plane[1] * y + plane[2] - z) /
           sqrt(plane[0] * plane[0] + plane[1] * plane[1] + T(1));
  }
  Sample s_;
};

// Without D: a residual's three parameter blocks as fixed-size automatic
// differentiation takes them (one pass of Jets, no allocation per call).
template <typename Residual>
struct ThreeBlocks {
  explicit ThreeBlocks(const Residual& r) : r_(r) {}
  template <typename T>
  bool operator()(const T* a, const T* b, const T* c, T* out) const {
    out[0] = r_.AtCode(a, b, c, T(r_.s_.raw));
    return true;
  }
  Residual r_;
};

// With D: the derivatives by the chain rule through the corrected code. One
// pass of automatic differentiation over the three blocks and the code (at
// most 16 lanes: whole SIMD packets, where 17 parameters would not be), then
// alpha1's and the nodes' from the code's. Parameters: the three blocks (A, B
// and C long), alpha1, the four nodes around the pixel.
template <typename Residual, int A, int B, int C>
class DistortedCost : public ceres::SizedCostFunction<1, A, B, C, 1, 1, 1, 1, 1> {
 public:
  static_assert(A + B + C + 1 <= 16);
  explicit DistortedCost(const Residual& r) : r_(r) {}
  bool Evaluate(double const* const* p, double* residual, double** jacobians) const override {
    const Sample& s = r_.s_;
    const CodeCorrection cc = CorrectionOf(s, p[3][0], p + 4);
    const double code = cc.Code(s);
    if (!jacobians) {
      residual[0] = r_.AtCode(p[0], p[1], p[2], code);
      return true;
    }
    using J = ceres::Jet<double, 16>;
    J a[A], b[B], c[C];
    for (int i = 0; i < A; ++i) a[i] = J(p[0][i], i);
    for (int i = 0; i < B; ++i) b[i] = J(p[1][i], A + i);
    for (int i = 0; i < C; ++i) c[i] = J(p[2][i], A + B + i);
    const J r = r_.AtCode(a, b, c, J(code, A + B + C));
    residual[0] = r.a;
    const int first[3] = {0, A, A + B}, size[3] = {A, B, C};
    for (int block = 0; block < 3; ++block)
      if (jacobians[block])
        for (int i = 0; i < size[block]; ++i) jacobians[block][i] = r.v[first[block] + i];
    const double dr_dcode = r.v[A + B + C];
    if (jacobians[3]) jacobians[3][0] = -dr_dcode * cc.dist * cc.decay * (s.raw - kReferenceCode);
    const double w[4] = {s.w.w00, s.w.w01, s.w.w10, s.w.w11};
    for (int k = 0; k < 4; ++k)
      if (jacobians[4 + k]) jacobians[4 + k][0] = dr_dcode * w[k] * cc.decay;
    return true;
  }

 private:
  Residual r_;
};

// Second difference of three neighbouring nodes, in metres per code.
struct SmoothResidual {
  explicit SmoothResidual(double weight) : w_(weight) {}
  template <typename T>
  bool operator()(const T* a, const T* b, const T* c, T* r) const {
    r[0] = T(w_) * (a[0] - T(2) * b[0] + c[0]);
    return true;
  }
  double w_;
};

// D's mean and its tilt across the image held at zero: a constant or a ramp in
// D is what c0 and the extrinsics already express.
class GaugeResidual : public ceres::CostFunction {
 public:
  GaugeResidual(const cv::Size& grid, double weight) : grid_(grid), w_(weight) {
    set_num_residuals(3);
    for (int k = 0; k < grid.area(); ++k) mutable_parameter_block_sizes()->push_back(1);
  }
  bool Evaluate(double const* const* p, double* r, double** jac) const override {
    const int n = grid_.area();
    r[0] = r[1] = r[2] = 0;
    for (int k = 0; k < n; ++k) {
      const double c[3] = {1.0, X(k), Y(k)};
      for (int i = 0; i < 3; ++i) {
        r[i] += w_ * c[i] * p[k][0] / n;
        if (jac && jac[k]) jac[k][i] = w_ * c[i] / n;
      }
    }
    return true;
  }

 private:
  double X(int k) const { return 2.0 * (k % grid_.width) / (grid_.width - 1) - 1.0; }
  double Y(int k) const { return 2.0 * (k / grid_.width) / (grid_.height - 1) - 1.0; }
  cv::Size grid_;
  double w_;
};

// Robust loss scale on the plane distances: about three times the Kinect's
// axial noise at 2 m, so that the panel's edges and mixed pixels weigh less.
constexpr double kHuberM = 0.01;
// Pixels sampled per view: the fit's cost grows with them, its precision
// barely past a few hundred (neighbouring pixels share their noise). A
// depth-only view fills the image and is what pins D between the boards.
constexpr int kSamplesPerView = 600;
constexpr int kSamplesPerWallView = 1500;
// A second difference of one code between neighbouring nodes costs as much as
// this plane distance.
constexpr double kSmoothWeightM = 0.004;
constexpr double kGaugeWeightM = 1.0;

struct State {
  double intr[4];
  double pose[6];   // rgb_from_depth: angle-axis, translation
  double model[2];  // c0, c1
  double alpha[1] = {kInitialAlpha1};
  std::vector<double> nodes;                  // row-major grid, raw codes at kReferenceCode
  std::vector<std::array<double, 3>> planes;  // depth-only views: z = a x + b y + c
  std::vector<int> plane_of_view;             // view index -> plane index (-1: board view)
  cv::Size grid;
  bool with_d = false;
  double* Node(int i, int j) { return &nodes[static_cast<size_t>(i * grid.width + j)]; }
};

const double* const* NodePointers(const Sample& s, const State& st, const double* out[4]) {
  if (!st.with_d) return nullptr;
  const int gw = st.grid.width;
  out[0] = &st.nodes[static_cast<size_t>(s.w.i * gw + s.w.j)];
  out[1] = &st.nodes[static_cast<size_t>(s.w.i * gw + s.w.j + 1)];
  out[2] = &st.nodes[static_cast<size_t>((s.w.i + 1) * gw + s.w.j)];
  out[3] = &st.nodes[static_cast<size_t>((s.w.i + 1) * gw + s.w.j + 1)];
  return out;
}

double Residual(const Sample& s, const State& st) {
  const double* nodes[4];
  const double* const* np = NodePointers(s, st, nodes);
  const double code = CodeOf(s, st.alpha, np);
  if (s.plane < 0) return BoardResidual(s).AtCode(st.intr, st.pose, st.model, code);
  return FreePlaneResidual(s).AtCode(st.intr, st.model,
                                     st.planes[static_cast<size_t>(s.plane)].data(), code);
}

// A residual's cost function: fixed-size automatic differentiation over its
// three blocks (A, B, C long) without D, DistortedCost with it.
template <typename Residual, int A, int B, int C>
ceres::CostFunction* CostOf(const Residual& r, bool distorted) {
  if (distorted) return new DistortedCost<Residual, A, B, C>(r);
  return new ceres::AutoDiffCostFunction<ThreeBlocks<Residual>, 1, A, B, C>(
      new ThreeBlocks<Residual>(r));
}

// The sample's cost function in the fit and its parameter blocks: the
// residual's three, then (with D) alpha1 and the four nodes around the pixel.
ceres::CostFunction* SampleCost(const Sample& s, State& st, std::vector<double*>* blocks) {
  const double* nodes[4];
  const double* const* np = NodePointers(s, st, nodes);
  ceres::CostFunction* cost;
  if (s.plane < 0) {
    *blocks = {st.intr, st.pose, st.model};
    cost = CostOf<BoardResidual, 4, 6, 2>(BoardResidual(s), np != nullptr);
  } else {
    *blocks = {st.intr, st.model, st.planes[static_cast<size_t>(s.plane)].data()};
    cost = CostOf<FreePlaneResidual, 4, 2, 3>(FreePlaneResidual(s), np != nullptr);
  }
  if (np) {
    blocks->push_back(st.alpha);
    for (int k = 0; k < 4; ++k) blocks->push_back(const_cast<double*>(np[k]));
  }
  return cost;
}

double DepthAt(const Sample& s, const State& st) {
  const double* nodes[4];
  return DepthOfCode(st.model, CodeOf(s, st.alpha, NodePointers(s, st, nodes)));
}

DisparityDistortion::Weights NodeWeights(const State& st, int u, int v, cv::Size image) {
  DisparityDistortion d;
  d.image_size = image;
  d.grid = st.grid;
  return d.WeightsAt(u, v);
}

// The pixels of a depth-only view: all with a depth reading, every n-th.
std::vector<Sample> WallSamples(const PlaneView& view, size_t index, int plane, int want,
                                const State& st, const BackProjector& undistort) {
  std::vector<cv::Point> px;
  for (int v = 0; v < view.raw.rows; ++v)
    for (int u = 0; u < view.raw.cols; ++u)
      if (view.raw(v, u) < kRawNoDepth) px.emplace_back(u, v);
  std::vector<Sample> out;
  const double step = std::max(1.0, static_cast<double>(px.size()) / want);
  const PinholeCamera& c = undistort.camera();
  for (double k = 0; k < px.size(); k += step) {
    const cv::Point p = px[static_cast<size_t>(k)];
    const cv::Vec2f r = undistort.rays()(p.y, p.x);
    Sample s{r[0] * c.fx + c.cx,
             r[1] * c.fy + c.cy,
             double(view.raw(p.y, p.x)),
             p.x,
             p.y,
             {},
             0,
             index,
             plane,
             NodeWeights(st, p.x, p.y, view.raw.size())};
    out.push_back(s);
  }
  return out;
}

// The panel's pixels in one view, through the current estimate: inside the
// board's outer corners, pulled in by `shrink` (a share of the board) for the
// estimate's error, with a depth reading; every n-th to keep about `want`.
std::vector<Sample> ViewSamples(const PlaneView& view, size_t index, const BoardSpec& board,
                                const State& st, double shrink, int want,
                                const BackProjector& undistort) {
  const Rigid3d& rgb_from_board = *view.rgb_from_board;
  const cv::Vec3d n(rgb_from_board.R(0, 2), rgb_from_board.R(1, 2), rgb_from_board.R(2, 2));
  const double d = n.dot(rgb_from_board.t);
  // The board through the current estimate into the depth camera.
  const Rigid3d depth_from_board = Rigid3d::FromArray(st.pose).Inverse() * rgb_from_board;
  const double w = (board.cols - 1) * board.square_m, h = (board.rows - 1) * board.square_m;
  std::vector<cv::Point> quad;
  for (const auto& c : {cv::Vec3d(-board.square_m, -board.square_m, 0),
                        cv::Vec3d(w + board.square_m, -board.square_m, 0),
                        cv::Vec3d(w + board.square_m, h + board.square_m, 0),
                        cv::Vec3d(-board.square_m, h + board.square_m, 0)}) {
    const cv::Vec3d centre(0.5 * w, 0.5 * h, 0);
    const cv::Vec3d b = centre + (1.0 - shrink) * (c - centre);
    const cv::Vec3d pd = depth_from_board * b;
    if (pd[2] <= 0.05) return {};
    quad.emplace_back(static_cast<int>(std::lround(st.intr[0] * pd[0] / pd[2] + st.intr[2])),
                      static_cast<int>(std::lround(st.intr[1] * pd[1] / pd[2] + st.intr[3])));
  }
  cv::Mat1b mask(view.raw.size(), uchar(0));
  cv::fillConvexPoly(mask, quad, 255);
  std::vector<Sample> all;
  for (int v = 0; v < view.raw.rows; ++v)
    for (int u = 0; u < view.raw.cols; ++u)
      if (mask(v, u) && view.raw(v, u) < kRawNoDepth) {
        // Distortion removed once, through the initial intrinsics: the fit moves
        // fx fy cx cy, the distortion stays the initial calibration's.
        const cv::Vec2f r = undistort.rays()(v, u);
        const PinholeCamera& c = undistort.camera();
        all.push_back({r[0] * c.fx + c.cx, r[1] * c.fy + c.cy, double(view.raw(v, u)), u, v, n, d,
                       index, -1, NodeWeights(st, u, v, view.raw.size())});
      }
  if (all.size() <= static_cast<size_t>(want)) return all;
  std::vector<Sample> out;
  const double step = static_cast<double>(all.size()) / want;
  for (double k = 0; k < all.size(); k += step) out.push_back(all[static_cast<size_t>(k)]);
  return out;
}

// A plane z = a x + b y + c through a wall view's points under the current
// estimate, by least squares with outliers (beyond 3 robust sigmas) dropped
// twice. Returns the inlier share.
double FitWallPlane(const std::vector<Sample>& s, State* st, int plane) {
  std::vector<char> in(s.size(), 1);
  double share = 0;
  for (int pass = 0; pass < 3; ++pass) {
    cv::Matx33d A = cv::Matx33d::zeros();
    cv::Vec3d b(0, 0, 0);
    int n = 0;
    for (size_t k = 0; k < s.size(); ++k) {
      if (!in[k]) continue;
      const double z = DepthAt(s[k], *st);
      if (!std::isfinite(z)) continue;
      const cv::Vec3d x((s[k].u - st->intr[2]) / st->intr[0] * z,
                        (s[k].v - st->intr[3]) / st->intr[1] * z, 1.0);
      A += x * x.t();
      b += x * z;
      ++n;
    }
    if (n < 30) return 0.0;
    const cv::Vec3d p = A.solve(b, cv::DECOMP_SVD);
    st->planes[static_cast<size_t>(plane)] = {p[0], p[1], p[2]};
    std::vector<double> a;
    for (const Sample& x : s) a.push_back(std::abs(Residual(x, *st)));
    std::vector<double> sorted = a;
    const double limit = std::max(0.003, 3.0 * 1.4826 * OrderStatistic(sorted, 0.5));
    int kept = 0;
    for (size_t k = 0; k < s.size(); ++k) kept += (in[k] = a[k] <= limit) ? 1 : 0;
    share = static_cast<double>(kept) / s.size();
  }
  return share;
}

// Drops the samples whose residual is an outlier of their view's (beyond four
// robust sigmas, and at least 1 cm).
std::vector<Sample> WithoutOutliers(std::vector<Sample> s, const State& st) {
  std::vector<double> a;
  for (const Sample& x : s) a.push_back(std::abs(Residual(x, st)));
  if (a.empty()) return s;
  std::vector<double> sorted = a;
  const double limit = std::max(0.01, 4.0 * 1.4826 * OrderStatistic(sorted, 0.5));
  std::vector<Sample> kept;
  for (size_t k = 0; k < s.size(); ++k)
    if (a[k] <= limit) kept.push_back(s[k]);
  return kept;
}

PlaneResiduals Summarise(const std::vector<Sample>& samples, const State& st) {
  PlaneResiduals out;
  DistanceBins bins(kRmsBinWidthM);
  double sum = 0;
  for (const Sample& s : samples) {
    const double r = Residual(s, st);
    sum += r * r;
    bins.Add(DepthAt(s, st), r);
  }
  out.samples = static_cast<int64_t>(samples.size());
  out.rms_m = samples.empty() ? 0.0 : std::sqrt(sum / samples.size());
  out.rms_by_distance = bins.Rms();
  return out;
}

struct Problem {
  State st;
  std::vector<Sample> samples;
  std::unique_ptr<ceres::Problem> problem;
  std::vector<ceres::ResidualBlockId> sample_ids;  // one per sample, in order
  std::vector<std::string> notes;
};

State InitialState(const std::vector<PlaneView>& views, const Calibration& init, bool with_d,
                   cv::Size grid) {
  const auto* idm = dynamic_cast<const InverseDisparityDepthModel*>(init.depth_model.get());
  if (!idm)
    throw UsageError("rgb layout: the initial calibration needs an inverse_disparity depth model");
  State st{};
  const PinholeCamera& d0 = init.depth_camera;
  const double sx = static_cast<double>(views[0].raw.cols) / d0.width,
               sy = static_cast<double>(views[0].raw.rows) / d0.height;
  st.intr[0] = d0.fx * sx, st.intr[1] = d0.fy * sy, st.intr[2] = d0.cx * sx,
  st.intr[3] = d0.cy * sy;
  const std::array<double, 6> rgb_from_depth = init.depth_from_rgb.Inverse().ToArray();
  std::copy(rgb_from_depth.begin(), rgb_from_depth.end(), st.pose);
  st.model[0] = idm->c0_per_m, st.model[1] = idm->c1_per_m;
  st.alpha[0] = kInitialAlpha1;
  st.with_d = with_d;
  st.grid = grid;
  st.nodes.assign(static_cast<size_t>(grid.area()), 0.0);
  st.plane_of_view.assign(views.size(), -1);
  for (size_t i = 0; i < views.size(); ++i)
    if (!views[i].rgb_from_board) {
      st.plane_of_view[i] = static_cast<int>(st.planes.size());
      st.planes.push_back({0.0, 0.0, 1.0});
    }
  return st;
}

// The joint fit over the views whose `use` flag is set; with `fixed_intr`, the
// depth intrinsics held there.
// On the heap: the Ceres problem points into its State.
std::unique_ptr<Problem> Fit(const std::vector<PlaneView>& views, const std::vector<char>& use,
                             const BoardSpec& board, const Calibration& init, bool with_d,
                             cv::Size grid, const BackProjector& undistort,
                             const double* fixed_intr = nullptr) {
  auto owner = std::make_unique<Problem>();
  Problem& P = *owner;
  State& st = P.st;
  st = InitialState(views, init, with_d, grid);
  if (fixed_intr) std::copy(fixed_intr, fixed_intr + 4, st.intr);
  std::vector<char> wall_ok(views.size(), 1);
  // Rounds: the panel region through the estimate (wide margin first), outliers
  // against the estimate dropped, then the joint fit.
  const double shrinks[] = {0.35, 0.15, 0.1};
  for (int round = 0; round < 3; ++round) {
    ThrowIfInterrupted();  // each round's solve takes seconds
    std::vector<Sample>& samples = P.samples;
    samples.clear();
    int boards = 0;
    for (size_t i = 0; i < views.size(); ++i) {
      if (!use[i]) continue;
      std::vector<Sample> s;
      if (views[i].rgb_from_board) {
        s = ViewSamples(views[i], i, board, st, shrinks[round], kSamplesPerView, undistort);
        if (round > 0) s = WithoutOutliers(std::move(s), st);
        boards += s.empty() ? 0 : 1;
      } else {
        if (!wall_ok[i]) continue;
        const int plane = st.plane_of_view[i];
        s = WallSamples(views[i], i, plane, kSamplesPerWallView, st, undistort);
        // The wall's plane under the current estimate; a view that is not one
        // flat surface (under 60 % of its pixels on the plane) is left out.
        const double share = FitWallPlane(s, &st, plane);
        if (share < 0.6) {
          wall_ok[i] = 0;
          if (round == 0)
            P.notes.push_back("depth-only view " + views[i].name + " left out: only " +
                              std::to_string(static_cast<int>(100 * share)) +
                              " % of its pixels lie on one plane");
          continue;
        }
        s = WithoutOutliers(std::move(s), st);
      }
      samples.insert(samples.end(), s.begin(), s.end());
    }
    if (boards < 3 || samples.size() < 300)
      throw UsageError(
          "rgb layout: only " + std::to_string(samples.size()) + " panel pixels with depth in " +
          std::to_string(boards) +
          " board views; the depth images must show the board's panel from 0.5 to 2 m in at "
          "least 3 views");
    P.problem = std::make_unique<ceres::Problem>();
    P.sample_ids.clear();
    ceres::Problem& pr = *P.problem;
    for (const Sample& s : samples) {
      std::vector<double*> blocks;
      ceres::CostFunction* cost = SampleCost(s, st, &blocks);
      P.sample_ids.push_back(pr.AddResidualBlock(cost, new ceres::HuberLoss(kHuberM), blocks));
    }
    if (with_d) {
      const cv::Size g = st.grid;
      for (int i = 0; i < g.height; ++i)
        for (int j = 0; j < g.width; ++j) {
          if (j + 2 < g.width)
            pr.AddResidualBlock(new ceres::AutoDiffCostFunction<SmoothResidual, 1, 1, 1, 1>(
                                    new SmoothResidual(kSmoothWeightM)),
                                nullptr, st.Node(i, j), st.Node(i, j + 1), st.Node(i, j + 2));
          if (i + 2 < g.height)
            pr.AddResidualBlock(new ceres::AutoDiffCostFunction<SmoothResidual, 1, 1, 1, 1>(
                                    new SmoothResidual(kSmoothWeightM)),
                                nullptr, st.Node(i, j), st.Node(i + 1, j), st.Node(i + 2, j));
        }
      std::vector<double*> all;
      for (double& n : st.nodes) all.push_back(&n);
      pr.AddResidualBlock(new GaugeResidual(g, kGaugeWeightM), nullptr, all);
      pr.SetParameterLowerBound(st.alpha, 0, -0.01);
      pr.SetParameterUpperBound(st.alpha, 0, 0.02);
    }
    if (fixed_intr) pr.SetParameterBlockConstant(st.intr);
    ceres::Solver::Options so;
    so.linear_solver_type =
        ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE) ||
                ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE)
            ? ceres::SPARSE_NORMAL_CHOLESKY
            : ceres::DENSE_QR;
    so.max_num_iterations = 100;
    so.function_tolerance = 1e-12;
    so.parameter_tolerance = 1e-12;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &pr, &summary);
  }
  return owner;
}

// The covariance of every free parameter, robust to the errors a view's
// pixels share (its board pose from the RGB fit, its panel's flatness): the
// sandwich H^-1 M H^-1 with H = J^T J over all residuals and M the sum over
// views of (J_v^T r_v)(J_v^T r_v)^T, so a view counts as one observation of
// its systematic error, not as 600 independent pixels. Returns the covariance
// of the blocks in `wanted` (flattened, in order), empty if H is singular.
cv::Mat1d ViewRobustCovariance(const Problem& P, const std::vector<double*>& wanted) {
  ceres::Problem& pr = *P.problem;
  std::vector<double*> blocks;
  pr.GetParameterBlocks(&blocks);
  std::vector<double*> free;
  for (double* b : blocks)
    if (!pr.IsParameterBlockConstant(b)) free.push_back(b);
  std::map<const double*, int> offset;
  int n = 0;
  for (double* b : free) offset[b] = n, n += pr.ParameterBlockSize(b);
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = free;
  std::vector<ceres::ResidualBlockId> all;
  pr.GetResidualBlocks(&all);
  // The samples first (in order), then the regularisation.
  std::set<ceres::ResidualBlockId> is_sample(P.sample_ids.begin(), P.sample_ids.end());
  eo.residual_blocks = P.sample_ids;
  for (ceres::ResidualBlockId id : all)
    if (!is_sample.count(id)) eo.residual_blocks.push_back(id);
  eo.apply_loss_function = true;
  double cost = 0;
  std::vector<double> r;
  ceres::CRSMatrix J;
  if (!pr.Evaluate(eo, &cost, &r, nullptr, &J)) return {};
  cv::Mat1d H(n, n, 0.0), M(n, n, 0.0);
  std::map<size_t, cv::Mat1d> g;  // per view: J_v^T r_v
  for (int row = 0; row < J.num_rows; ++row) {
    const int b = J.rows[row], e = J.rows[row + 1];
    for (int i = b; i < e; ++i)
      for (int k = b; k < e; ++k) H(J.cols[i], J.cols[k]) += J.values[i] * J.values[k];
    if (row < static_cast<int>(P.samples.size())) {
      cv::Mat1d& gv = g[P.samples[static_cast<size_t>(row)].view];
      if (gv.empty()) gv = cv::Mat1d(n, 1, 0.0);
      for (int i = b; i < e; ++i) gv(J.cols[i]) += J.values[i] * r[static_cast<size_t>(row)];
    }
  }
  for (const auto& [v, gv] : g) M += gv * gv.t();
  const double views = static_cast<double>(g.size());
  if (views > 1) M *= views / (views - 1);
  cv::Mat1d Hi;
  if (cv::invert(H, Hi, cv::DECOMP_CHOLESKY) == 0) return {};
  const cv::Mat1d C = Hi * M * Hi;
  std::vector<int> index;  // -1: a constant block (no variance)
  for (double* block : wanted) {
    const auto it = offset.find(block);
    for (int k = 0; k < pr.ParameterBlockSize(block); ++k)
      index.push_back(it == offset.end() ? -1 : it->second + k);
  }
  cv::Mat1d out(static_cast<int>(index.size()), static_cast<int>(index.size()), 0.0);
  for (size_t i = 0; i < index.size(); ++i)
    for (size_t k = 0; k < index.size(); ++k)
      if (index[i] >= 0 && index[k] >= 0)
        out(static_cast<int>(i), static_cast<int>(k)) = C(index[i], index[k]);
  return out;
}

// The held-out views' residuals under a fit: board views against their known
// planes, depth-only views against a plane fitted to them with the fit's model.
PlaneResiduals HeldOut(const std::vector<PlaneView>& views, const std::vector<char>& held,
                       const BoardSpec& board, State st, const BackProjector& undistort) {
  std::vector<Sample> samples;
  for (size_t i = 0; i < views.size(); ++i) {
    if (!held[i]) continue;
    std::vector<Sample> s;
    if (views[i].rgb_from_board) {
      s = ViewSamples(views[i], i, board, st, 0.1, kSamplesPerView, undistort);
    } else {
      const int plane = st.plane_of_view[i];
      s = WallSamples(views[i], i, plane, kSamplesPerWallView, st, undistort);
      if (FitWallPlane(s, &st, plane) < 0.6) continue;
    }
    s = WithoutOutliers(std::move(s), st);
    samples.insert(samples.end(), s.begin(), s.end());
  }
  return Summarise(samples, st);
}

}  // namespace

nlohmann::json PlaneResiduals::ToJson() const {
  return {{"rms_m", rms_m},
          {"samples", samples},
          {"rms_by_distance", RmsByDistanceJson(rms_by_distance)}};
}

nlohmann::json PlaneFit::ToJson() const {
  const cv::Vec3d rv = depth_from_rgb.AngleAxis();
  nlohmann::json views = nlohmann::json::array();
  for (const auto& [n, r] : view_rms_m) views.push_back({{"name", n}, {"rms_m", r}});
  static const char* names[] = {"fx",   "fy",   "cx",   "cy",       "rx",       "ry",    "rz",
                                "tx_m", "ty_m", "tz_m", "c0_per_m", "c1_per_m", "alpha1"};
  nlohmann::json sd = nlohmann::json::object();
  for (size_t i = 0; i < stddev.size() && i < 13; ++i) sd[names[i]] = stddev[i];
  nlohmann::json j = {
      {"depth_camera",
       {{"fx", depth_camera.fx},
        {"fy", depth_camera.fy},
        {"cx", depth_camera.cx},
        {"cy", depth_camera.cy}}},
      {"depth_from_rgb",
       {{"rotation_rodrigues", {rv[0], rv[1], rv[2]}},
        {"translation_m", {depth_from_rgb.t[0], depth_from_rgb.t[1], depth_from_rgb.t[2]}}}},
      {"depth_model",
       {{"type", "inverse_disparity"}, {"c0_per_m", c0_per_m}, {"c1_per_m", c1_per_m}}},
      {"stddev", sd},
      {"stddev_note",
       "view-robust: the pixels of one view share its board pose's error, so each view counts "
       "as one observation of it"},
      {"stddev_pixels_independent",
       [&] {
         nlohmann::json p = nlohmann::json::object();
         for (size_t i = 0; i < stddev_pixels_independent.size() && i < 4; ++i)
           p[names[i]] = stddev_pixels_independent[i];
         return p;
       }()},
      {"intrinsics_from_prior", intrinsics_from_prior},
      {"type", "inverse_disparity"},
      {"rms_m", rms_m},
      {"samples", samples},
      {"views", views},
      {"depth_only_views", depth_only_views},
      {"notes", notes},
      {"rms_by_distance", RmsByDistanceJson(rms_by_distance)}};
  if (distortion) {
    std::vector<std::vector<double>> rows;
    for (int i = 0; i < distortion->nodes.rows; ++i)
      rows.emplace_back(distortion->nodes[i], distortion->nodes[i] + distortion->nodes.cols);
    double lo = 0, hi = 0;
    cv::minMaxLoc(distortion->nodes, &lo, &hi);
    j["disparity_distortion"] = {
        {"grid", {distortion->grid.width, distortion->grid.height}},
        {"image_size", {distortion->image_size.width, distortion->image_size.height}},
        {"alpha0", distortion->alpha0},
        {"alpha1", distortion->alpha1},
        {"reference_code", kReferenceCode},
        {"min_codes", lo},
        {"max_codes", hi},
        {"nodes", rows}};
  }
  if (!validation.is_null()) j["validation"] = validation;
  return j;
}

namespace {

// Plain words when the planes leave the depth focal length weak: a standard
// deviation over 1 % of it, or, for a Kinect v1's 640x480 depth image, a value
// outside the 570-590 px such cameras measure (with 10 px of slack).
void DepthFocalWarnings(const PlaneFit& fit, const PlaneFitOptions& o,
                        std::vector<std::string>* notes) {
  if (fit.stddev.size() < 2 || fit.intrinsics_from_prior) return;
  const PinholeCamera& c = fit.depth_camera;
  const double f = 0.5 * (c.fx + c.fy), sd = std::max(fit.stddev[0], fit.stddev[1]);
  const bool kinect = c.width == 640 && c.height == 480;
  char buf[420];
  if (sd > 0.01 * f || (kinect && (f < 560 || f > 600))) {
    std::snprintf(buf, sizeof buf,
                  "the depth camera's focal length is weakly determined by these views (fx %.1f "
                  "+/- %.1f px, fy %.1f +/- %.1f px)%s: capture the panel tilted 30-45 degrees "
                  "at 0.6-1.5 m, or pass --depth-prior preset:rgbdemo (%.0f px standard "
                  "deviation, --depth-prior-sigma-px) to hold it near a nominal Kinect",
                  c.fx, fit.stddev[0], c.fy, fit.stddev[1],
                  kinect && (f < 560 || f > 600)
                      ? "; Kinect v1 depth cameras measure 570-590 px at 640x480"
                      : "",
                  o.depth_prior_sigma_px);
    notes->push_back(buf);
  }
}

// Whether D is kept: fitted with and without it on the training views, both
// scored on the held-out ones (`auto`), or as asked (`on`); the verdict in
// `notes`, the residuals in `validation`.
bool DecideDistortion(const std::vector<PlaneView>& views, const std::vector<char>& train,
                      const std::vector<char>& held, const BoardSpec& board,
                      const PlaneFitOptions& o, const BackProjector& undistort, int boards,
                      int held_boards, nlohmann::json* validation,
                      std::vector<std::string>* notes) {
  bool keep = o.disparity_distortion == "on";
  const Calibration& init = o.initial;
  const int train_boards = boards - held_boards;
  if (o.disparity_distortion != "off" && train_boards >= 3 && held_boards >= 1) {
    const std::unique_ptr<Problem> pa =
        Fit(views, train, board, init, false, o.distortion_grid, undistort);
    const std::unique_ptr<Problem> pb =
        Fit(views, train, board, init, true, o.distortion_grid, undistort);
    const Problem &a = *pa, &b = *pb;
    const PlaneResiduals ha = HeldOut(views, held, board, a.st, undistort);
    const PlaneResiduals hb = HeldOut(views, held, board, b.st, undistort);
    const PlaneResiduals ta = Summarise(a.samples, a.st), tb = Summarise(b.samples, b.st);
    nlohmann::json train_names = nlohmann::json::array(), held_names = nlohmann::json::array();
    for (size_t i = 0; i < views.size(); ++i)
      (train[i] ? train_names : held_names).push_back(views[i].name);
    // D is kept when it lowers the held-out residual by at least 3 %.
    const bool helps = hb.rms_m < 0.97 * ha.rms_m;
    if (o.disparity_distortion == "auto") keep = helps;
    std::string verdict;
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "disparity distortion: held-out plane residual %.2f mm without, %.2f mm with "
                  "(training %.2f mm, %.2f mm)",
                  1e3 * ha.rms_m, 1e3 * hb.rms_m, 1e3 * ta.rms_m, 1e3 * tb.rms_m);
    verdict = buf;
    verdict += helps  ? "; kept"
               : keep ? "; kept as asked, though it does not help held-out views (overfitting)"
                      : "; left out: it lowers the training residual but not "
                        "the held-out one (overfitting)";
    notes->push_back(verdict);
    *validation = {
        {"training_views", train_names},
        {"held_out_views", held_names},
        {"training", {{"without_distortion", ta.ToJson()}, {"with_distortion", tb.ToJson()}}},
        {"held_out", {{"without_distortion", ha.ToJson()}, {"with_distortion", hb.ToJson()}}},
        {"distortion_kept", keep},
        {"verdict", verdict}};
  } else if (o.disparity_distortion == "auto") {
    notes->push_back("disparity distortion not fitted: too few board views to hold some out (" +
                     std::to_string(boards) + ")");
  }

  return keep;
}

// Checks the views and the options; the search's start: the initial depth
// camera scaled to the views' image size.
PinholeCamera StartCamera(const std::vector<PlaneView>& views, const PlaneFitOptions& o,
                          int boards) {
  if (boards < 3)
    throw UsageError("rgb layout: " + std::to_string(boards) +
                     " views with the board seen in RGB and a depth image; capture at least 3 "
                     "(better 10+) at different "
                     "distances and tilts");
  if (o.disparity_distortion != "auto" && o.disparity_distortion != "on" &&
      o.disparity_distortion != "off")
    throw UsageError("--disparity-distortion " + o.disparity_distortion +
                     ": expected auto, on or off");
  const PinholeCamera& d0 = o.initial.depth_camera;
  PinholeCamera start = d0;
  start.width = views[0].raw.cols, start.height = views[0].raw.rows;
  const double sx = static_cast<double>(views[0].raw.cols) / d0.width,
               sy = static_cast<double>(views[0].raw.rows) / d0.height;
  start.fx = d0.fx * sx, start.fy = d0.fy * sy, start.cx = d0.cx * sx, start.cy = d0.cy * sy;
  const cv::Size image = views[0].raw.size();
  for (const PlaneView& v : views)
    if (v.raw.size() != image)
      throw DataError({v.name}, "depth image " + std::to_string(v.raw.cols) + "x" +
                                    std::to_string(v.raw.rows) + ", expected " +
                                    std::to_string(image.width) + "x" +
                                    std::to_string(image.height) + " as the first view's");
  return start;
}

// A prior on the depth intrinsics: fused with the fit's own view-robust
// estimate (information form), the rest refitted with the intrinsics held at
// the fusion; `intr_cov`, the fusion's covariance.
std::unique_ptr<Problem> RefitWithDepthPrior(const std::vector<PlaneView>& views,
                                             const BoardSpec& board, const PlaneFitOptions& o,
                                             bool keep, const BackProjector& undistort,
                                             Problem& fitted, cv::Mat1d* intr_cov) {
  const std::vector<char> all(views.size(), 1);
  const cv::Size image = views[0].raw.size();
  const cv::Mat1d C = ViewRobustCovariance(fitted, {fitted.st.intr});
  const PinholeCamera& pc = *o.depth_prior;
  const double sx = static_cast<double>(image.width) / pc.width,
               sy = static_cast<double>(image.height) / pc.height;
  const cv::Mat1d x0 = (cv::Mat1d(4, 1) << pc.fx * sx, pc.fy * sy, pc.cx * sx, pc.cy * sy);
  const cv::Mat1d x(4, 1, fitted.st.intr);
  const cv::Mat1d Pi = cv::Mat1d::eye(4, 4) / (o.depth_prior_sigma_px * o.depth_prior_sigma_px);
  cv::Mat1d Ci;
  if (C.empty() || cv::invert(C, Ci, cv::DECOMP_SVD) == 0) Ci = cv::Mat1d::zeros(4, 4);
  cv::invert(Ci + Pi, *intr_cov, cv::DECOMP_SVD);
  const cv::Mat1d fused = *intr_cov * (Ci * x + Pi * x0);
  const double held[4] = {fused(0), fused(1), fused(2), fused(3)};
  return Fit(views, all, board, o.initial, keep, o.distortion_grid, undistort, held);
}

// The fit's standard deviations: view-robust (see ViewRobustCovariance);
// beside them, what they would be if every pixel's error were independent,
// which the pixels of one view are not. With a prior, the intrinsics' are the
// fusion's (`intr_cov`).
void SetUncertainty(Problem& P, bool keep, const cv::Mat1d& intr_cov, const PlaneResiduals& sum,
                    PlaneFit* fit) {
  State& st = P.st;
  std::vector<double*> wanted = {st.intr, st.pose, st.model};
  if (keep) wanted.push_back(st.alpha);
  const cv::Mat1d C = ViewRobustCovariance(P, wanted);
  for (int k = 0; k < C.rows; ++k) fit->stddev.push_back(std::sqrt(std::max(0.0, C(k, k))));
  if (!intr_cov.empty())
    for (int k = 0; k < 4; ++k) fit->stddev[static_cast<size_t>(k)] = std::sqrt(intr_cov(k, k));
  ceres::Covariance::Options co;
  ceres::Covariance cov(co);
  std::vector<std::pair<const double*, const double*>> blocks = {{st.intr, st.intr}};
  if (intr_cov.empty() && cov.Compute(blocks, P.problem.get())) {
    const double params = 12.0 + (keep ? 1.0 + st.nodes.size() : 0.0) + 3.0 * st.planes.size();
    const double s2 = sum.rms_m * sum.rms_m * P.samples.size() /
                      std::max<double>(1.0, static_cast<double>(P.samples.size()) - params);
    double ci[16];
    cov.GetCovarianceBlock(st.intr, st.intr, ci);
    for (int k = 0; k < 4; ++k)
      fit->stddev_pixels_independent.push_back(std::sqrt(std::max(0.0, ci[k * 5] * s2)));
  }
  fit->intrinsics_from_prior = !intr_cov.empty();
}

}  // namespace

PlaneFit FitDepthFromPlanes(const std::vector<PlaneView>& views, const BoardSpec& board,
                            const PlaneFitOptions& o) {
  int boards = 0;
  for (const PlaneView& v : views) boards += v.rgb_from_board ? 1 : 0;
  const BackProjector undistort(StartCamera(views, o, boards));
  const Calibration& init = o.initial;
  const cv::Size image = views[0].raw.size();

  // Validation: every n-th view held out, both fits on the rest.
  std::vector<char> all(views.size(), 1), train(views.size(), 1), held(views.size(), 0);
  int held_boards = 0;
  for (size_t i = 0; i < views.size(); ++i)
    if (o.holdout_every > 1 && static_cast<int>(i % o.holdout_every) == o.holdout_every - 1)
      train[i] = 0, held[i] = 1, held_boards += views[i].rgb_from_board ? 1 : 0;
  nlohmann::json validation;
  std::vector<std::string> notes;
  const bool keep = DecideDistortion(views, train, held, board, o, undistort, boards, held_boards,
                                     &validation, &notes);
  std::unique_ptr<Problem> owner = Fit(views, all, board, init, keep, o.distortion_grid, undistort);
  cv::Mat1d intr_cov;
  if (o.depth_prior)
    owner = RefitWithDepthPrior(views, board, o, keep, undistort, *owner, &intr_cov);
  Problem& P = *owner;
  const State& st = P.st;
  const std::vector<Sample>& samples = P.samples;
  PlaneFit fit;
  fit.notes = P.notes;
  fit.notes.insert(fit.notes.end(), notes.begin(), notes.end());
  fit.validation = validation;
  fit.depth_camera = init.depth_camera;
  fit.depth_camera.width = image.width, fit.depth_camera.height = image.height;
  fit.depth_camera.fx = st.intr[0], fit.depth_camera.fy = st.intr[1],
  fit.depth_camera.cx = st.intr[2], fit.depth_camera.cy = st.intr[3];
  fit.depth_from_rgb = Rigid3d::FromArray(st.pose).Inverse();
  fit.c0_per_m = st.model[0], fit.c1_per_m = st.model[1];
  if (keep) {
    DisparityDistortion d = DisparityDistortion::Zero(image, st.grid);
    for (int i = 0; i < st.grid.height; ++i)
      for (int j = 0; j < st.grid.width; ++j)
        d.nodes(i, j) = st.nodes[static_cast<size_t>(i * st.grid.width + j)];
    d.alpha1 = st.alpha[0];
    d.alpha0 = st.alpha[0] * kReferenceCode;
    fit.distortion = d;
  }
  for (size_t i = 0; i < views.size(); ++i)
    if (!views[i].rgb_from_board && st.plane_of_view[i] >= 0 &&
        std::any_of(samples.begin(), samples.end(), [&](const Sample& s) { return s.view == i; }))
      fit.depth_only_views.push_back(views[i].name);
  const PlaneResiduals sum = Summarise(samples, st);
  fit.samples = sum.samples;
  fit.rms_m = sum.rms_m;
  fit.rms_by_distance = sum.rms_by_distance;
  std::map<size_t, std::pair<double, int64_t>> per_view;
  for (const Sample& s : samples) {
    const double r = Residual(s, st);
    per_view[s.view].first += r * r, ++per_view[s.view].second;
  }
  for (const auto& [v, b] : per_view)
    fit.view_rms_m.emplace_back(views[v].name, std::sqrt(b.first / b.second));
  SetUncertainty(P, keep, intr_cov, sum, &fit);
  DepthFocalWarnings(fit, o, &fit.notes);
  return fit;
}

}  // namespace depthgrasp::calibration
