#include "calibration/intrinsics.h"

#include <algorithm>
#include <cmath>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/stats.h"

namespace depthgrasp::calibration {

std::vector<cv::Point3f> BoardSpec::ObjectPoints() const {
  std::vector<cv::Point3f> p;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      p.emplace_back(static_cast<float>(c * square_m), static_cast<float>(r * square_m), 0.f);
  return p;
}

bool BoardSpec::Check(std::string* error) const {
  if (cols < 3 || rows < 3) {
    if (error)
      *error = "board = " + std::to_string(cols) + "x" + std::to_string(rows) +
               ": needs at least 3x3 inner corners";
    return false;
  }
  if (!(square_m > 0)) {
    if (error) *error = "square = " + std::to_string(square_m) + ": must be > 0";
    return false;
  }
  return true;
}

std::vector<cv::Point2f> DetectChessboard(const cv::Mat& image, const BoardSpec& board) {
  cv::Mat gray;
  if (image.channels() == 3)
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  else
    gray = image;
  std::vector<cv::Point2f> corners;
  // Found by the sector-based detector (robust to blur and perspective), else by
  // the classic one; then refined on the image gradients by cornerSubPix, which
  // on rendered boards with known corners is unbiased where the sector
  // detector's own estimate is off by ~0.1 px in a pattern that moves fx by 0.5 %.
  // The sector detector's own upsampled refinement (CALIB_CB_ACCURACY) is left
  // out: cornerSubPix replaces it, and without it the detector is 4-7x faster
  // and finds more of the steeply tilted boards (57 of 60 against 54).
  const bool found =
      cv::findChessboardCornersSB(gray, {board.cols, board.rows}, corners,
                                  cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_EXHAUSTIVE) ||
      cv::findChessboardCorners(gray, {board.cols, board.rows}, corners,
                                cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
  if (!found) return {};
  // The refinement window must stay inside the squares around a corner, or it
  // converges on the neighbouring corners' edges: less than half the spacing.
  double spacing = 1e9;
  for (int r = 0; r < board.rows; ++r)
    for (int c = 0; c < board.cols; ++c) {
      const cv::Point2f& p = corners[static_cast<size_t>(r * board.cols + c)];
      if (c + 1 < board.cols)
        spacing =
            std::min(spacing, cv::norm(corners[static_cast<size_t>(r * board.cols + c + 1)] - p));
      if (r + 1 < board.rows)
        spacing =
            std::min(spacing, cv::norm(corners[static_cast<size_t>((r + 1) * board.cols + c)] - p));
    }
  const int half = std::clamp(static_cast<int>(0.4 * spacing), 2, 11);
  cv::cornerSubPix(gray, corners, {half, half}, {-1, -1},
                   {cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-6});
  return corners;
}

namespace {

// A point moved by an angle-axis + translation pose (6 values).
template <typename T>
void MovePoint(const T* pose, const T* X, T* out) {
  ceres::AngleAxisRotatePoint(pose, X, out);
  out[0] += pose[3];
  out[1] += pose[4];
  out[2] += pose[5];
}

// OpenCV's projection with k1 k2 p1 p2 k3 distortion, minus the observed corner.
// intr: fx fy cx cy k1 k2 p1 p2 k3.
template <typename T>
void ProjectionResidual(const T* intr, const T* Xc, const cv::Point2f& x, T* residual) {
  const T xn = Xc[0] / Xc[2], yn = Xc[1] / Xc[2];
  const T r2 = xn * xn + yn * yn;
  const T radial = T(1) + r2 * (intr[4] + r2 * (intr[5] + r2 * intr[8]));
  const T xd = xn * radial + T(2) * intr[6] * xn * yn + intr[7] * (r2 + T(2) * xn * xn);
  const T yd = yn * radial + intr[6] * (r2 + T(2) * yn * yn) + T(2) * intr[7] * xn * yn;
  residual[0] = intr[0] * xd + intr[2] - T(x.x);
  residual[1] = intr[1] * yd + intr[3] - T(x.y);
}

// A corner seen by a camera with the board at `pose` in that camera's frame.
struct ReprojectionError {
  ReprojectionError(const cv::Point3f& X, const cv::Point2f& x) : X_(X), x_(x) {}
  template <typename T>
  bool operator()(const T* intr, const T* pose, T* residual) const {
    const T Xw[3] = {T(X_.x), T(X_.y), T(X_.z)};
    T Xc[3];
    MovePoint(pose, Xw, Xc);
    ProjectionResidual(intr, Xc, x_, residual);
    return true;
  }
  cv::Point3f X_;
  cv::Point2f x_;
};

// A corner seen by the RGB camera of the pair: the board's pose in the depth
// camera, then the RGB camera's pose relative to it.
struct RgbCameraError {
  RgbCameraError(const cv::Point3f& X, const cv::Point2f& x) : X_(X), x_(x) {}
  template <typename T>
  bool operator()(const T* intr, const T* depth_from_board, const T* rgb_from_depth,
                  T* residual) const {
    const T Xw[3] = {T(X_.x), T(X_.y), T(X_.z)};
    T X1[3], X2[3];
    MovePoint(depth_from_board, Xw, X1);
    MovePoint(rgb_from_depth, X1, X2);
    ProjectionResidual(intr, X2, x_, residual);
    return true;
  }
  cv::Point3f X_;
  cv::Point2f x_;
};

std::array<double, 9> IntrinsicsArray(const PinholeCamera& c) {
  return {c.fx,
          c.fy,
          c.cx,
          c.cy,
          c.distortion[0],
          c.distortion[1],
          c.distortion[2],
          c.distortion[3],
          c.distortion[4]};
}

void SetIntrinsics(const double* intr, PinholeCamera* c) {
  c->fx = intr[0];
  c->fy = intr[1];
  c->cx = intr[2];
  c->cy = intr[3];
  c->distortion = {intr[4], intr[5], intr[6], intr[7], intr[8]};
}

cv::Matx33d RotationOf(const cv::Vec3d& rvec) {
  cv::Matx33d R;
  cv::Rodrigues(rvec, R);
  return R;
}

double RotationAngle(const cv::Matx33d& R) {
  cv::Vec3d r;
  cv::Rodrigues(R, r);
  return cv::norm(r);
}

double ViewRms(const double* intr, const double* pose, const std::vector<cv::Point3f>& obj,
               const std::vector<cv::Point2f>& img) {
  double sum = 0;
  for (size_t i = 0; i < obj.size(); ++i) {
    double r[2];
    ReprojectionError(obj[i], img[i])(intr, pose, r);
    sum += r[0] * r[0] + r[1] * r[1];
  }
  return std::sqrt(sum / obj.size());
}

// Board poses are Schur-eliminated; tight tolerances, one thread (the fits are
// small and their results must not depend on the machine).
ceres::Solver::Options SolverOptions(const IntrinsicsOptions& o) {
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.max_num_iterations = o.max_iterations;
  so.function_tolerance = 1e-12;
  so.parameter_tolerance = 1e-12;
  so.gradient_tolerance = 1e-14;
  so.num_threads = 1;
  return so;
}

// Pose-only views (boards too small for the intrinsics): their poses solved
// again through the result's camera, from their current poses.
// A board's pose through a fitted camera (from the view's current pose when
// `from_current`), with its reprojection RMS. False when PnP fails.
bool SolveViewPose(const PinholeCamera& camera, const std::vector<cv::Point3f>& obj,
                   const std::vector<cv::Point2f>& corners, bool from_current, ViewResult* vr) {
  cv::Vec3d rvec = vr->cam_from_board.AngleAxis(), tvec = vr->cam_from_board.t;
  if (!cv::solvePnP(obj, corners, cv::Mat(camera.K()), camera.DistortionMat(), rvec, tvec,
                    from_current))
    return false;
  const std::array<double, 9> intr = IntrinsicsArray(camera);
  vr->cam_from_board = Rigid3d::FromAngleAxis(rvec, tvec);
  const std::array<double, 6> pose = vr->cam_from_board.ToArray();
  vr->rms_px = ViewRms(intr.data(), pose.data(), obj, corners);
  return true;
}

void RefinePoseOnlyViews(const std::vector<View>& views, const std::vector<cv::Point3f>& obj,
                         IntrinsicsResult* res) {
  for (size_t i = 0; i < views.size(); ++i)
    if (res->views[i].pose_only)
      SolveViewPose(res->camera, obj, views[i].corners, true, &res->views[i]);
}

// Ceres' covariance block of the nine intrinsics scaled by the residual variance.
void SetCovariance(const double* c, double s2, IntrinsicsResult* r) {
  for (size_t k = 0; k < 81; ++k) r->covariance[k] = c[k] * s2;
  for (size_t k = 0; k < 9; ++k) r->stddev[k] = std::sqrt(std::max(0.0, r->covariance[k * 9 + k]));
}

}  // namespace

nlohmann::json IntrinsicsResult::ToJson() const {
  nlohmann::json v = nlohmann::json::array();
  for (const ViewResult& r : views)
    v.push_back({{"name", r.name},
                 {"rms_px", r.rms_px},
                 {"used", r.used},
                 {"rejected_because", r.rejected_because},
                 {"pose_only", r.pose_only}});
  nlohmann::json cov = nlohmann::json::array();
  for (size_t i = 0; i < 9; ++i)
    cov.push_back(
        std::vector<double>(covariance.begin() + 9 * i, covariance.begin() + 9 * (i + 1)));
  const auto& c = camera;
  return {{"rms_px", rms_px},
          {"iterations", iterations},
          {"termination", termination},
          {"values",
           {{"fx", c.fx},
            {"fy", c.fy},
            {"cx", c.cx},
            {"cy", c.cy},
            {"k1", c.distortion[0]},
            {"k2", c.distortion[1]},
            {"p1", c.distortion[2]},
            {"p2", c.distortion[3]},
            {"k3", c.distortion[4]}}},
          {"stddev",
           {{"fx", stddev[0]},
            {"fy", stddev[1]},
            {"cx", stddev[2]},
            {"cy", stddev[3]},
            {"k1", stddev[4]},
            {"k2", stddev[5]},
            {"p1", stddev[6]},
            {"p2", stddev[7]},
            {"k3", stddev[8]}}},
          {"covariance", cov},
          {"views", v}};
}

namespace {

// The views whose board was found whole and covers min_board_area of the
// image; the others get their reason in res->views.
std::vector<size_t> UsableViews(const std::vector<View>& all, const BoardSpec& board,
                                size_t corners, cv::Size size, const IntrinsicsOptions& o,
                                IntrinsicsResult* res) {
  std::vector<size_t> usable;
  for (size_t i = 0; i < all.size(); ++i) {
    ViewResult vr;
    vr.name = all[i].name;
    if (all[i].corners.size() != corners) {
      vr.used = false;
      vr.rejected_because = "no board found";
    } else {
      const double area = cv::contourArea(
          std::vector<cv::Point2f>{all[i].corners.front(), all[i].corners[board.cols - 1],
                                   all[i].corners.back(), all[i].corners[corners - board.cols]});
      if (area < o.min_board_area * size.area()) {
        vr.used = false;
        vr.rejected_because = "board too small in the image (" +
                              std::to_string(100.0 * area / size.area()) + " % of it)";
      } else {
        usable.push_back(i);
      }
    }
    res->views.push_back(vr);
  }
  if (usable.size() < 3)
    throw UsageError("only " + std::to_string(usable.size()) +
                     " views with a usable board: capture at least " +
                     std::to_string(3 - usable.size() + 5) +
                     " more, the board filling a quarter of the image and tilted 20-40 degrees in "
                     "different directions");
  return usable;
}

// The initial guess: OpenCV's closed form for K (into intr), each usable
// view's pose by PnP without distortion. Throws when every view shows the
// board at the same angle (the focal length is then not observable).
void InitialGuess(const std::vector<View>& all, const std::vector<size_t>& usable,
                  const std::vector<cv::Point3f>& obj, cv::Size size, double intr[9],
                  std::vector<std::array<double, 6>>* poses) {
  std::vector<std::vector<cv::Point3f>> objs;
  std::vector<std::vector<cv::Point2f>> imgs;
  for (size_t i : usable) objs.push_back(obj), imgs.push_back(all[i].corners);
  const cv::Mat K0 = cv::initCameraMatrix2D(objs, imgs, size, 0);
  const double k0[9] = {K0.at<double>(0, 0),
                        K0.at<double>(1, 1),
                        K0.at<double>(0, 2),
                        K0.at<double>(1, 2),
                        0,
                        0,
                        0,
                        0,
                        0};
  std::copy(k0, k0 + 9, intr);
  poses->assign(all.size(), {});
  std::vector<cv::Vec3d> normals;
  for (size_t i : usable) {
    cv::Vec3d rvec, tvec;
    cv::solvePnP(obj, all[i].corners, K0, cv::noArray(), rvec, tvec);
    (*poses)[i] = {rvec[0], rvec[1], rvec[2], tvec[0], tvec[1], tvec[2]};
    cv::Matx33d R;
    cv::Rodrigues(rvec, R);
    normals.emplace_back(R(0, 2), R(1, 2), R(2, 2));
  }
  double max_angle = 0;
  for (size_t a = 0; a < normals.size(); ++a)
    for (size_t b = a + 1; b < normals.size(); ++b)
      max_angle =
          std::max(max_angle, std::acos(std::min(1.0, std::abs(normals[a].dot(normals[b])))));
  if (max_angle < 5.0 * M_PI / 180)
    throw UsageError(
        "all " + std::to_string(usable.size()) +
        " views show the board at the same angle (within " +
        std::to_string(max_angle * 180 / M_PI) +
        " degrees): capture views with the board tilted 20-40 degrees left, right, up and down");
}

// Of the views `used`, with reprojection RMS `rms`, those within the median
// plus outlier_mad robust deviations (at least outlier_min_px); the others are
// marked rejected in res->views, as long as 3 views remain.
std::vector<size_t> InlierViews(const std::vector<size_t>& used, const std::vector<double>& rms,
                                const IntrinsicsOptions& o, IntrinsicsResult* res) {
  std::vector<double> sorted = rms;
  const double median = OrderStatistic(sorted, 0.5);
  std::vector<double> dev;
  for (double r : rms) dev.push_back(std::abs(r - median));
  const double mad = 1.4826 * OrderStatistic(dev, 0.5);
  const double limit = std::max(o.outlier_min_px, median + o.outlier_mad * mad);
  std::vector<size_t> keep;
  for (size_t k = 0; k < used.size(); ++k) {
    if (rms[k] > limit && used.size() - 1 >= 3) {
      ViewResult& vr = res->views[used[k]];
      vr.used = false;
      vr.rejected_because = "reprojection RMS " + std::to_string(rms[k]) +
                            " px is an outlier (limit " + std::to_string(limit) + " px)";
    } else {
      keep.push_back(used[k]);
    }
  }
  return keep;
}

}  // namespace

IntrinsicsResult CalibrateIntrinsics(const std::vector<View>& all, const BoardSpec& board,
                                     cv::Size size, const IntrinsicsOptions& o) {
  std::string why;
  if (!board.Check(&why)) throw UsageError(why);
  const std::vector<cv::Point3f> obj = board.ObjectPoints();
  IntrinsicsResult res;
  const std::vector<size_t> usable = UsableViews(all, board, obj.size(), size, o, &res);
  double intr[9];
  std::vector<std::array<double, 6>> poses;
  InitialGuess(all, usable, obj, size, intr, &poses);

  auto solve = [&](const std::vector<size_t>& views, ceres::Problem* problem) {
    for (size_t i : views)
      for (size_t k = 0; k < obj.size(); ++k)
        problem->AddResidualBlock(new ceres::AutoDiffCostFunction<ReprojectionError, 2, 9, 6>(
                                      new ReprojectionError(obj[k], all[i].corners[k])),
                                  o.robust_loss ? new ceres::HuberLoss(1.0) : nullptr, intr,
                                  poses[i].data());
    if (o.fix_k3) problem->SetManifold(intr, new ceres::SubsetManifold(9, {8}));
    ceres::Solver::Summary summary;
    ceres::Solve(SolverOptions(o), problem, &summary);
    res.termination = summary.BriefReport();
    res.iterations += static_cast<int>(summary.iterations.size());
  };
  // Solve, reject outlying views and solve again without them.
  std::vector<size_t> used = usable;
  std::unique_ptr<ceres::Problem> problem;
  for (int round = 0; round < 3; ++round) {
    problem = std::make_unique<ceres::Problem>();
    solve(used, problem.get());
    std::vector<double> rms;
    for (size_t i : used) rms.push_back(ViewRms(intr, poses[i].data(), obj, all[i].corners));
    std::vector<size_t> keep = InlierViews(used, rms, o, &res);
    if (keep.size() == used.size()) break;
    used = std::move(keep);
  }
  // Results and uncertainty.
  double sum = 0;
  size_t n = 0;
  for (size_t i = 0; i < all.size(); ++i) {
    ViewResult& vr = res.views[i];
    if (std::find(usable.begin(), usable.end(), i) == usable.end()) continue;
    vr.cam_from_board = Rigid3d::FromArray(poses[i].data());
    vr.rms_px = ViewRms(intr, poses[i].data(), obj, all[i].corners);
    if (vr.used) sum += vr.rms_px * vr.rms_px * obj.size(), n += obj.size();
  }
  res.rms_px = std::sqrt(sum / n);
  ceres::Covariance::Options co;
  ceres::Covariance cov(co);
  std::vector<std::pair<const double*, const double*>> blocks = {{intr, intr}};
  if (cov.Compute(blocks, problem.get())) {
    double c[81];
    cov.GetCovarianceBlock(intr, intr, c);
    // Scale by the residual variance (the corners' noise is not known in advance).
    const double dof = std::max<double>(1.0, 2.0 * n - 9.0 - 6.0 * used.size());
    const double s2 = res.rms_px * res.rms_px * 2.0 * n / dof / 2.0;
    SetCovariance(c, s2, &res);
  }
  res.camera.width = size.width;
  res.camera.height = size.height;
  SetIntrinsics(intr, &res.camera);
  // Boards too small for the intrinsics: their poses through the fitted camera.
  for (size_t i = 0; i < all.size(); ++i) {
    ViewResult& vr = res.views[i];
    if (vr.used || all[i].corners.size() != obj.size() ||
        std::find(usable.begin(), usable.end(), i) != usable.end())
      continue;
    if (!SolveViewPose(res.camera, obj, all[i].corners, false, &vr)) continue;
    vr.pose_only = vr.rms_px < std::max(o.outlier_min_px, 3 * res.rms_px);
  }
  return res;
}

nlohmann::json StereoResult::ToJson() const {
  const cv::Vec3d r = rgb_from_depth.AngleAxis();
  const cv::Vec3d& t = rgb_from_depth.t;
  return {{"depth", depth.ToJson()},
          {"rgb", rgb.ToJson()},
          {"rgb_from_depth",
           {{"rotation_rodrigues", {r[0], r[1], r[2]}},
            {"translation_m", {t[0], t[1], t[2]}},
            {"stddev",
             {{"rx", extrinsic_stddev[0]},
              {"ry", extrinsic_stddev[1]},
              {"rz", extrinsic_stddev[2]},
              {"tx_m", extrinsic_stddev[3]},
              {"ty_m", extrinsic_stddev[4]},
              {"tz_m", extrinsic_stddev[5]}}}}},
          {"shared_views", shared_views},
          {"inconsistent_views", inconsistent},
          {"rms_px", rms_px}};
}

namespace {

IntrinsicsResult IntrinsicsOf(const std::vector<View>& views, cv::Size size, const BoardSpec& board,
                              const IntrinsicsOptions& o, const std::string& name) {
  try {
    return CalibrateIntrinsics(views, board, size, o);
  } catch (const UsageError& e) {
    throw UsageError(name + ": " + e.what());
  }
}

// One view's estimate of the RGB camera's pose, from the RGB corners as found
// or reversed.
struct PoseCandidate {
  size_t view;
  bool reversed;
  Rigid3d rgb_from_depth;
};

// Within 3 cm and 3 degrees of each other is <= 1.
double CandidateDistance(const PoseCandidate& a, const PoseCandidate& b) {
  return std::max(cv::norm(a.rgb_from_depth.t - b.rgb_from_depth.t) / 0.03,
                  RotationAngle(a.rgb_from_depth.R * b.rgb_from_depth.R.t()) / (3 * M_PI / 180));
}

// Each view both cameras used gives the relative pose twice: with the RGB
// corners as found and reversed (a board that looks the same after a half turn
// may be numbered from either end).
std::vector<PoseCandidate> RelativePoseCandidates(const StereoResult& res,
                                                  const std::vector<View>& rgb_views,
                                                  const std::vector<cv::Point3f>& obj) {
  std::vector<PoseCandidate> candidates;
  for (size_t i = 0; i < rgb_views.size(); ++i) {
    if (!res.depth.views[i].used || !res.rgb.views[i].used) continue;
    const Rigid3d board_from_depth = res.depth.views[i].cam_from_board.Inverse();
    for (bool reversed : {false, true}) {
      Rigid3d rgb_from_board = res.rgb.views[i].cam_from_board;
      if (reversed) {
        const std::vector<cv::Point2f> c(rgb_views[i].corners.rbegin(),
                                         rgb_views[i].corners.rend());
        cv::Vec3d rvec = rgb_from_board.AngleAxis(), tvec = rgb_from_board.t;
        if (!cv::solvePnP(obj, c, cv::Mat(res.rgb.camera.K()), res.rgb.camera.DistortionMat(), rvec,
                          tvec))
          continue;
        rgb_from_board = Rigid3d::FromAngleAxis(rvec, tvec);
      }
      candidates.push_back({i, reversed, rgb_from_board * board_from_depth});
    }
  }
  return candidates;
}

// The candidate most views agree with (the other numbering is a half turn away)
// fixes the numbering of every view; per view, the agreeing candidate nearest
// it. Views seen by both cameras with no agreeing candidate are `inconsistent`.
std::vector<PoseCandidate> ConsensusCandidates(const std::vector<PoseCandidate>& candidates,
                                               const StereoResult& res,
                                               const std::vector<View>& depth_views,
                                               std::vector<std::string>* inconsistent) {
  size_t best = 0, best_support = 0;
  for (size_t a = 0; a < candidates.size(); ++a) {
    std::vector<size_t> views;
    for (const PoseCandidate& b : candidates)
      if (CandidateDistance(candidates[a], b) <= 1) views.push_back(b.view);
    std::sort(views.begin(), views.end());
    const size_t support =
        static_cast<size_t>(std::unique(views.begin(), views.end()) - views.begin());
    if (support > best_support) best = a, best_support = support;
  }
  std::vector<PoseCandidate> shared;
  for (size_t i = 0; i < depth_views.size(); ++i) {
    const PoseCandidate* pick = nullptr;
    for (const PoseCandidate& c : candidates)
      if (c.view == i && CandidateDistance(c, candidates[best]) <= 1 &&
          (!pick ||
           CandidateDistance(c, candidates[best]) < CandidateDistance(*pick, candidates[best])))
        pick = &c;
    if (pick)
      shared.push_back(*pick);
    else if (res.depth.views[i].used && res.rgb.views[i].used)
      inconsistent->push_back(depth_views[i].name);
  }
  return shared;
}

// The mean of the agreeing relative poses (rotations averaged as small
// rotation vectors about the first one).
Rigid3d MeanPose(const std::vector<PoseCandidate>& shared) {
  const double n = static_cast<double>(shared.size());
  const Rigid3d& first = shared.front().rgb_from_depth;
  cv::Vec3d mean_r(0, 0, 0), mean_t(0, 0, 0);
  for (const PoseCandidate& c : shared) {
    mean_r += Rigid3d{c.rgb_from_depth.R * first.R.t(), {0, 0, 0}}.AngleAxis() / n;
    mean_t += c.rgb_from_depth.t / n;
  }
  return {RotationOf(mean_r) * first.R, mean_t};
}

// One Ceres problem over both cameras: both intrinsics, the depth camera's
// board poses (and the RGB camera's own pose for boards only it saw) and the
// RGB camera's pose relative to the depth camera.
class JointStereoProblem {
 public:
  JointStereoProblem(const StereoResult& res, const std::vector<View>& depth_views,
                     const std::vector<View>& rgb_views, const std::vector<PoseCandidate>& shared,
                     const std::vector<cv::Point3f>& obj, const IntrinsicsOptions& o)
      : depth_views_(depth_views),
        rgb_views_(rgb_views),
        obj_(obj),
        shared_(shared),
        intr_depth_(IntrinsicsArray(res.depth.camera)),
        intr_rgb_(IntrinsicsArray(res.rgb.camera)),
        rel_(MeanPose(shared).ToArray()),
        pose_depth_(depth_views.size()),
        pose_rgb_(depth_views.size()),
        shared_of_(depth_views.size(), -1) {
    for (size_t k = 0; k < shared.size(); ++k) shared_of_[shared[k].view] = static_cast<int>(k);
    // Each camera's corners weighted by its own noise (the RMS of its fit alone):
    // the cameras' images differ in resolution and sharpness, and one pooled
    // variance would overstate one camera's precision and understate the other's.
    w_depth_ = 1.0 / std::max(1e-3, res.depth.rms_px),
    w_rgb_ = 1.0 / std::max(1e-3, res.rgb.rms_px);
    SetUpProblem(res, o);
  }

  void Solve(const IntrinsicsOptions& o) { ceres::Solve(SolverOptions(o), &problem_, &summary_); }

  // Both cameras, the relative pose, every used view's pose and RMS in its own
  // camera; RGB views numbered inconsistently are rejected.
  void WriteBack(StereoResult* res) {
    SetIntrinsics(intr_depth_.data(), &res->depth.camera);
    SetIntrinsics(intr_rgb_.data(), &res->rgb.camera);
    res->rgb_from_depth = Rigid3d::FromArray(rel_.data());
    for (size_t i = 0; i < depth_views_.size(); ++i) {
      if (res->depth.views[i].used) {
        ViewResult& vr = res->depth.views[i];
        vr.cam_from_board = Rigid3d::FromArray(pose_depth_[i].data());
        vr.rms_px =
            ViewRms(intr_depth_.data(), pose_depth_[i].data(), obj_, depth_views_[i].corners);
        sum_sq_depth_ += vr.rms_px * vr.rms_px * obj_.size(), n_depth_ += obj_.size();
      }
      ViewResult& vr = res->rgb.views[i];
      if (vr.used && (shared_of_[i] >= 0 || !res->depth.views[i].used)) {
        vr.cam_from_board = shared_of_[i] >= 0
                                ? res->rgb_from_depth * res->depth.views[i].cam_from_board
                                : Rigid3d::FromArray(pose_rgb_[i].data());
        const std::array<double, 6> p = vr.cam_from_board.ToArray();
        vr.rms_px = ViewRms(intr_rgb_.data(), p.data(), obj_, RgbCorners(i));
        sum_sq_rgb_ += vr.rms_px * vr.rms_px * obj_.size(), n_rgb_ += obj_.size();
      } else if (vr.used) {
        vr.used = false;
        vr.rejected_because =
            "its board pose disagrees with the depth camera's by more than 3 cm or 3 degrees";
      }
    }
    res->depth.rms_px = std::sqrt(sum_sq_depth_ / std::max<int64_t>(1, n_depth_));
    res->rgb.rms_px = std::sqrt(sum_sq_rgb_ / std::max<int64_t>(1, n_rgb_));
    res->rms_px =
        std::sqrt((sum_sq_depth_ + sum_sq_rgb_) / std::max<int64_t>(1, n_depth_ + n_rgb_));
    res->depth.termination = res->rgb.termination = summary_.BriefReport();
    res->depth.iterations = res->rgb.iterations = static_cast<int>(summary_.iterations.size());
  }

  // Standard deviations of both intrinsics and the relative pose (after WriteBack).
  void SetCovariances(StereoResult* res) {
    ceres::Covariance cov({});
    const std::vector<std::pair<const double*, const double*>> blocks = {
        {intr_depth_.data(), intr_depth_.data()},
        {intr_rgb_.data(), intr_rgb_.data()},
        {rel_.data(), rel_.data()}};
    if (!cov.Compute(blocks, &problem_)) return;
    const double dof = std::max<double>(1.0, 2.0 * corners_ - problem_.NumParameters());
    // The weighted residuals' variance (about 1 when each camera's noise is its RMS).
    const double s2 = (sum_sq_depth_ * w_depth_ * w_depth_ + sum_sq_rgb_ * w_rgb_ * w_rgb_) / dof;
    double c9[81], c6[36];
    cov.GetCovarianceBlock(intr_depth_.data(), intr_depth_.data(), c9);
    SetCovariance(c9, s2, &res->depth);
    cov.GetCovarianceBlock(intr_rgb_.data(), intr_rgb_.data(), c9);
    SetCovariance(c9, s2, &res->rgb);
    cov.GetCovarianceBlock(rel_.data(), rel_.data(), c6);
    for (int k = 0; k < 6; ++k)
      res->extrinsic_stddev[static_cast<size_t>(k)] = std::sqrt(std::max(0.0, c6[k * 6 + k] * s2));
  }

 private:
  std::vector<cv::Point2f> RgbCorners(size_t i) const {
    std::vector<cv::Point2f> c = rgb_views_[i].corners;
    if (shared_of_[i] >= 0 && shared_[static_cast<size_t>(shared_of_[i])].reversed)
      std::reverse(c.begin(), c.end());
    return c;
  }
  ceres::LossFunction* Loss(double w, const IntrinsicsOptions& o) const {
    return new ceres::ScaledLoss(o.robust_loss ? new ceres::HuberLoss(1.0) : nullptr, w * w,
                                 ceres::TAKE_OWNERSHIP);
  }
  void SetUpProblem(const StereoResult& res, const IntrinsicsOptions& o) {
    for (size_t i = 0; i < depth_views_.size(); ++i) {
      if (res.depth.views[i].used) {
        pose_depth_[i] = res.depth.views[i].cam_from_board.ToArray();
        for (size_t k = 0; k < obj_.size(); ++k, ++corners_)
          problem_.AddResidualBlock(new ceres::AutoDiffCostFunction<ReprojectionError, 2, 9, 6>(
                                        new ReprojectionError(obj_[k], depth_views_[i].corners[k])),
                                    Loss(w_depth_, o), intr_depth_.data(), pose_depth_[i].data());
      }
      if (!res.rgb.views[i].used) continue;
      const std::vector<cv::Point2f> c = RgbCorners(i);
      if (shared_of_[i] >= 0) {
        for (size_t k = 0; k < obj_.size(); ++k, ++corners_)
          problem_.AddResidualBlock(new ceres::AutoDiffCostFunction<RgbCameraError, 2, 9, 6, 6>(
                                        new RgbCameraError(obj_[k], c[k])),
                                    Loss(w_rgb_, o), intr_rgb_.data(), pose_depth_[i].data(),
                                    rel_.data());
      } else if (!res.depth.views[i].used) {
        pose_rgb_[i] = res.rgb.views[i].cam_from_board.ToArray();
        for (size_t k = 0; k < obj_.size(); ++k, ++corners_)
          problem_.AddResidualBlock(new ceres::AutoDiffCostFunction<ReprojectionError, 2, 9, 6>(
                                        new ReprojectionError(obj_[k], c[k])),
                                    Loss(w_rgb_, o), intr_rgb_.data(), pose_rgb_[i].data());
      }
    }
    if (o.fix_k3) {
      problem_.SetManifold(intr_depth_.data(), new ceres::SubsetManifold(9, {8}));
      problem_.SetManifold(intr_rgb_.data(), new ceres::SubsetManifold(9, {8}));
    }
  }

  const std::vector<View>& depth_views_;
  const std::vector<View>& rgb_views_;
  const std::vector<cv::Point3f>& obj_;
  const std::vector<PoseCandidate>& shared_;
  std::array<double, 9> intr_depth_, intr_rgb_;
  std::array<double, 6> rel_;  // rgb_from_depth
  std::vector<std::array<double, 6>> pose_depth_, pose_rgb_;
  std::vector<int> shared_of_;
  double w_depth_ = 1, w_rgb_ = 1;
  ceres::Problem problem_;
  ceres::Solver::Summary summary_;
  int64_t corners_ = 0;
  double sum_sq_depth_ = 0, sum_sq_rgb_ = 0;
  int64_t n_depth_ = 0, n_rgb_ = 0;
};

}  // namespace

StereoResult CalibrateStereo(const std::vector<View>& depth_views, cv::Size depth_size,
                             const std::vector<View>& rgb_views, cv::Size rgb_size,
                             const BoardSpec& board, const IntrinsicsOptions& o,
                             const std::string& depth_name, const std::string& rgb_name) {
  if (depth_views.size() != rgb_views.size())
    throw UsageError("stereo calibration: " + std::to_string(depth_views.size()) +
                     " views of the " + depth_name + " but " + std::to_string(rgb_views.size()) +
                     " of the " + rgb_name + "; they must be the same views");
  StereoResult res;
  res.depth = IntrinsicsOf(depth_views, depth_size, board, o, depth_name);
  res.rgb = IntrinsicsOf(rgb_views, rgb_size, board, o, rgb_name);
  const std::vector<cv::Point3f> obj = board.ObjectPoints();
  const std::vector<PoseCandidate> shared = ConsensusCandidates(
      RelativePoseCandidates(res, rgb_views, obj), res, depth_views, &res.inconsistent);
  res.shared_views = static_cast<int>(shared.size());
  if (shared.size() < 3)
    throw UsageError("only " + std::to_string(shared.size()) +
                     " views show the board to both the " + depth_name + " and the " + rgb_name +
                     " consistently: capture at least " + std::to_string(3 - shared.size() + 5) +
                     " more with the whole board in both images");
  JointStereoProblem problem(res, depth_views, rgb_views, shared, obj, o);
  problem.Solve(o);
  problem.WriteBack(&res);
  RefinePoseOnlyViews(depth_views, obj, &res.depth);
  RefinePoseOnlyViews(rgb_views, obj, &res.rgb);
  problem.SetCovariances(&res);
  return res;
}

}  // namespace depthgrasp::calibration
