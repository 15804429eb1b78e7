#include "camera/calibration.h"

#include <cmath>
#include <string_view>

#include "core/error.h"
#include "core/files.h"
#include "core/output.h"
#include "core/version.h"

namespace depthgrasp {
namespace {

void WriteCamera(cv::FileStorage& fs, const char* key, const PinholeCamera& c) {
  fs << key << "{";
  fs << "image_width" << c.width << "image_height" << c.height;
  fs << "camera_matrix" << cv::Mat(c.K());
  fs << "distortion_coefficients" << c.DistortionMat();
  fs << "}";
}

cv::Mat ReadMatrix(const cv::FileNode& node, const std::string& field, int rows, int cols,
                   const std::string& file) {
  if (node.empty()) throw DataError({file}, field + ": missing");
  // The declared shape first: OpenCV would allocate whatever rows x cols says.
  if (!node.isMap())
    throw DataError({file},
                    field + ": not a matrix (expected !!opencv-matrix with rows, cols, dt, data)");
  const cv::FileNode r = node["rows"], c = node["cols"];
  if (!r.isInt() || !c.isInt())
    throw DataError({file},
                    field + ": not a matrix (expected !!opencv-matrix with rows, cols, dt, data)");
  if (static_cast<int64_t>(static_cast<int>(r)) * static_cast<int>(c) !=
          static_cast<int64_t>(rows) * cols ||
      static_cast<int>(r) <= 0)
    throw DataError({file}, field + ": declares " + std::to_string(static_cast<int>(r)) + "x" +
                                std::to_string(static_cast<int>(c)) + " entries, expected " +
                                std::to_string(rows) + "x" + std::to_string(cols));
  cv::Mat m;
  try {
    node >> m;
  } catch (const cv::Exception&) {
    throw DataError({file}, field + ": not a matrix");
  }
  if (m.empty()) throw DataError({file}, field + ": not a matrix");
  if (m.total() != static_cast<size_t>(rows * cols))
    throw DataError({file}, field + ": has " + std::to_string(m.rows) + "x" +
                                std::to_string(m.cols) + " entries, expected " +
                                std::to_string(rows) + "x" + std::to_string(cols));
  m.convertTo(m, CV_64F);
  m = m.reshape(1, rows);
  for (int i = 0; i < rows * cols; ++i)
    if (!std::isfinite(m.at<double>(i)))
      throw DataError({file}, field + ": entry " + std::to_string(i) + " is not finite");
  return m;
}

int ReadInt(const cv::FileNode& node, const std::string& field, const std::string& file) {
  if (node.empty()) throw DataError({file}, field + ": missing");
  if (!node.isInt()) throw DataError({file}, field + ": not an integer");
  return static_cast<int>(node);
}

PinholeCamera ReadCamera(const cv::FileNode& node, const std::string& prefix,
                         const std::string& file) {
  if (node.empty() || !node.isMap()) throw DataError({file}, prefix + ": missing");
  PinholeCamera c;
  c.width = ReadInt(node["image_width"], prefix + ".image_width", file);
  c.height = ReadInt(node["image_height"], prefix + ".image_height", file);
  const cv::Mat K = ReadMatrix(node["camera_matrix"], prefix + ".camera_matrix", 3, 3, file);
  if (K.at<double>(0, 1) != 0 || K.at<double>(1, 0) != 0 || K.at<double>(2, 0) != 0 ||
      K.at<double>(2, 1) != 0 || K.at<double>(2, 2) != 1)
    throw DataError({file}, prefix + ".camera_matrix: expected [fx 0 cx; 0 fy cy; 0 0 1]");
  c.fx = K.at<double>(0, 0);
  c.fy = K.at<double>(1, 1);
  c.cx = K.at<double>(0, 2);
  c.cy = K.at<double>(1, 2);
  const cv::Mat D =
      ReadMatrix(node["distortion_coefficients"], prefix + ".distortion_coefficients", 1, 5, file);
  for (int i = 0; i < 5; ++i) c.distortion[i] = D.at<double>(i);
  std::string why;
  if (!c.Check(prefix, &why)) throw DataError({file}, why);
  return c;
}

}  // namespace

bool Calibration::Check(std::string* error) const {
  if (!depth_camera.Check("depth_camera", error)) return false;
  if (rgb_camera && !rgb_camera->Check("rgb_camera", error)) return false;
  const cv::Matx33d RtR = depth_from_rgb.R.t() * depth_from_rgb.R;
  const double dev = cv::norm(RtR - cv::Matx33d::eye(), cv::NORM_INF);
  const double det = cv::determinant(depth_from_rgb.R);
  if (!(dev < 1e-5) || !(std::abs(det - 1.0) < 1e-5)) {
    if (error)
      *error =
          "depth_from_rgb.rotation: not a rotation matrix (|R^T R - I| = " + std::to_string(dev) +
          ", det = " + std::to_string(det) + ")";
    return false;
  }
  for (int i = 0; i < 3; ++i)
    if (!std::isfinite(depth_from_rgb.t[i])) {
      if (error) *error = "depth_from_rgb.translation_m: not finite";
      return false;
    }
  if (!depth_model) {
    if (error) *error = "depth_model: missing";
    return false;
  }
  if (disparity_distortion) {
    if (!disparity_distortion->Check(error)) return false;
    if (disparity_distortion->image_size != cv::Size(depth_camera.width, depth_camera.height)) {
      if (error)
        *error = "disparity_distortion.image_size: " +
                 std::to_string(disparity_distortion->image_size.width) + " x " +
                 std::to_string(disparity_distortion->image_size.height) +
                 ", expected the depth camera's " + std::to_string(depth_camera.width) + " x " +
                 std::to_string(depth_camera.height);
      return false;
    }
  }
  return depth_model->Check(error);
}

DepthTable MakeDepthTable(const Calibration& c) {
  return c.disparity_distortion ? DepthTable(*c.depth_model, *c.disparity_distortion)
                                : DepthTable(*c.depth_model);
}

namespace {

// RGBDemo's (Burrus, nestk) kinect_calibration.yml: rgb_/depth_intrinsics and
// _distortion, R and T with P_rgb = R P_depth + T (metres), the image sizes,
// and depth_base_and_offset [b, d_off]: z = 8 b f / (d_off - raw) with f the
// depth camera's mean focal length, which is inverse disparity with
// c1 = -1 / (8 b f) and c0 = d_off / (8 b f).
Calibration ReadRgbdemoNodes(const cv::FileStorage& fs, const std::string& file) {
  auto camera = [&](const std::string& name) {
    PinholeCamera p;
    const cv::Mat K = ReadMatrix(fs[name + "_intrinsics"], name + "_intrinsics", 3, 3, file);
    if (K.at<double>(0, 1) != 0 || K.at<double>(1, 0) != 0 || K.at<double>(2, 0) != 0 ||
        K.at<double>(2, 1) != 0 || K.at<double>(2, 2) != 1)
      throw DataError({file}, name + "_intrinsics: expected [fx 0 cx; 0 fy cy; 0 0 1]");
    p.fx = K.at<double>(0, 0), p.fy = K.at<double>(1, 1);
    p.cx = K.at<double>(0, 2), p.cy = K.at<double>(1, 2);
    const cv::Mat D = ReadMatrix(fs[name + "_distortion"], name + "_distortion", 1, 5, file);
    for (int i = 0; i < 5; ++i) p.distortion[i] = D.at<double>(i);
    const cv::Mat size = ReadMatrix(fs[name + "_size"], name + "_size", 1, 2, file);
    const double w = size.at<double>(0), h = size.at<double>(1);
    if (!(w >= 1 && w <= 100000 && h >= 1 && h <= 100000) || w != std::floor(w) ||
        h != std::floor(h))
      throw DataError({file}, name + "_size: expected whole pixels [width, height]");
    p.width = static_cast<int>(w), p.height = static_cast<int>(h);
    std::string why;
    if (!p.Check(name + "_intrinsics", &why)) throw DataError({file}, why);
    return p;
  };
  Calibration c;
  c.depth_camera = camera("depth");
  c.rgb_camera = camera("rgb");
  const cv::Mat R = ReadMatrix(fs["R"], "R", 3, 3, file);
  const cv::Mat T = ReadMatrix(fs["T"], "T", 3, 1, file);
  // Published files round R to a few digits: re-orthonormalised when that is
  // all that separates it from a rotation.
  cv::Matx33d Rm(R.ptr<double>());
  const double dev = cv::norm(Rm.t() * Rm - cv::Matx33d::eye(), cv::NORM_INF);
  if (dev < 1e-3 && cv::determinant(Rm) > 0) {
    cv::SVD svd(R, cv::SVD::FULL_UV);
    Rm = cv::Matx33d(cv::Mat(svd.u * svd.vt));
  }
  c.depth_from_rgb = Rigid3d{Rm, cv::Vec3d(T.ptr<double>())}.Inverse();
  const cv::Mat bo = ReadMatrix(fs["depth_base_and_offset"], "depth_base_and_offset", 1, 2, file);
  const double b = bo.at<double>(0), d_off = bo.at<double>(1);
  if (!(b > 0) || !(b < 1))
    throw DataError({file}, "depth_base_and_offset: baseline " + std::to_string(b) +
                                " m, expected between 0 and 1 m (a Kinect's is 0.075)");
  const double f = 0.5 * (c.depth_camera.fx + c.depth_camera.fy);
  c.depth_model =
      std::make_shared<InverseDisparityDepthModel>(d_off / (8 * b * f), -1.0 / (8 * b * f));
  c.provenance["source"] = "RGBDemo calibration file " + file;
  std::string why;
  if (!c.Check(&why)) throw DataError({file}, why);
  return c;
}

Calibration ReadCalibrationNodes(const cv::FileStorage& fs, const std::string& file) {
  if (fs["format"].empty() && !fs["rgb_intrinsics"].empty() && !fs["depth_base_and_offset"].empty())
    return ReadRgbdemoNodes(fs, file);
  Calibration c;
  c.depth_camera = ReadCamera(fs["depth_camera"], "depth_camera", file);
  if (!fs["rgb_camera"].empty()) {
    c.rgb_camera = ReadCamera(fs["rgb_camera"], "rgb_camera", file);
    const cv::FileNode ext = fs["depth_from_rgb"];
    if (ext.empty()) throw DataError({file}, "depth_from_rgb: missing (required with rgb_camera)");
    const cv::Mat R = ReadMatrix(ext["rotation"], "depth_from_rgb.rotation", 3, 3, file);
    const cv::Mat t = ReadMatrix(ext["translation_m"], "depth_from_rgb.translation_m", 3, 1, file);
    c.depth_from_rgb.R = cv::Matx33d(R.ptr<double>());
    c.depth_from_rgb.t = cv::Vec3d(t.ptr<double>());
  }
  c.depth_model = ReadDepthModel(fs["depth_model"], file);
  if (!fs["disparity_distortion"].empty())
    c.disparity_distortion = std::make_shared<DisparityDistortion>(
        ReadDisparityDistortion(fs["disparity_distortion"], file));
  const cv::FileNode prov = fs["provenance"];
  if (prov.isMap())
    for (const auto& n : prov)
      if (n.isString()) c.provenance[n.name()] = n.string();
  std::string why;
  if (!c.Check(&why)) throw DataError({file}, why);
  return c;
}

}  // namespace

namespace {

// OpenCV 4.6's YAML reader never returns on some malformed text (found by the
// calibration fuzz target: a bad or repeated %YAML directive, a stray list
// item, a lone "-" as a value after a shallower key), so the text is checked against the layout
// OpenCV writes first: an optional %YAML:1.x directive on line 1 and "---", then "key: value" lines
// nested by indentation, values that are plain, quoted or [ flow ] lists of
// numbers (continued over lines), and comments; no control characters.
// The line patterns of CheckCalibrationText, matched by hand (std::regex
// took a sixth of a short command's start): whitespace as in a regex's \s.
bool IsSpace(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\v' || c == '\f' || c == '\r';
}
bool IsAlpha(char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '_'; }
bool IsDigit(char c) { return c >= '0' && c <= '9'; }
bool AllSpace(const std::string& s, size_t from) {
  for (size_t i = from; i < s.size(); ++i)
    if (!IsSpace(s[i])) return false;
  return true;
}
// %YAML[: ]1\.[0-9]+\s*
bool IsDirective(const std::string& l) {
  if (l.size() < 9 || l.compare(0, 5, "%YAML") != 0 || (l[5] != ':' && l[5] != ' ') ||
      l[6] != '1' || l[7] != '.' || !IsDigit(l[8]))
    return false;
  size_t i = 9;
  while (i < l.size() && IsDigit(l[i])) ++i;
  return AllSpace(l, i);
}
// \s*[A-Za-z_][A-Za-z0-9_]*:(\s.*)?  (the regex's '.' takes no line end)
bool IsKeyValue(const std::string& l) {
  size_t i = 0;
  while (i < l.size() && IsSpace(l[i])) ++i;
  if (i == l.size() || !IsAlpha(l[i])) return false;
  while (i < l.size() && (IsAlpha(l[i]) || IsDigit(l[i]))) ++i;
  if (i == l.size() || l[i] != ':') return false;
  if (++i == l.size()) return true;
  if (!IsSpace(l[i])) return false;
  return l.find_first_of("\r\n", i + 1) == std::string::npos;
}
// [-+0-9.eEaANnIiFf,\s]*\]?\s*
bool IsNumbers(const std::string& l, size_t from) {
  static constexpr std::string_view kNumberChars = "-+0123456789.eEaANnIiFf,";
  size_t i = from;
  while (i < l.size() && (kNumberChars.find(l[i]) != std::string_view::npos || IsSpace(l[i]))) ++i;
  if (i < l.size() && l[i] == ']') ++i;
  return AllSpace(l, i);
}

void CheckCalibrationText(const std::string& text, const std::string& file) {
  for (size_t i = 0; i < text.size(); ++i) {
    const unsigned char ch = static_cast<unsigned char>(text[i]);
    if (ch < 0x20 && ch != '\t' && ch != '\n' && ch != '\r')
      throw DataError({file, std::nullopt, static_cast<int64_t>(i)},
                      "control character " + std::to_string(ch) + ": expected YAML text");
  }
  bool in_flow = false;
  size_t at = 0;
  for (int line = 1; at <= text.size(); ++line) {
    const size_t eol = std::min(text.find('\n', at), text.size());
    std::string l = text.substr(at, eol - at);
    const int64_t offset = static_cast<int64_t>(at);
    at = eol + 1;
    if (!l.empty() && l.back() == '\r') l.pop_back();
    auto bad = [&](const std::string& why) {
      return DataError({file, std::nullopt, offset},
                       "line " + std::to_string(line) + ": '" + l.substr(0, 40) + "': " + why);
    };
    if (in_flow) {
      if (!IsNumbers(l, 0)) throw bad("expected numbers continuing a [ list ]");
      in_flow = l.find(']') == std::string::npos;
      continue;
    }
    const size_t first = l.find_first_not_of(" \t");
    if (first == std::string::npos || l[first] == '#') continue;
    if (l.rfind("%YAML", 0) == 0) {
      if (line != 1 || !IsDirective(l))
        throw bad("expected the directive %YAML:1.0, on line 1 only");
      continue;
    }
    if (l == "---" || l == "...") continue;
    if (!IsKeyValue(l)) throw bad("expected key: value");
    const size_t colon = l.find(':');
    const size_t v = l.find_first_not_of(" \t", colon + 1);
    if (v == std::string::npos) continue;
    const std::string value = l.substr(v);
    if (value[0] == '[') {
      if (!IsNumbers(value, 1)) throw bad("expected a [ list ] of numbers");
      in_flow = value.find(']') == std::string::npos;
    } else if (value[0] == '"') {
      if (value.size() < 2 || value.find('"', 1) != value.size() - 1)
        throw bad("expected a quoted string on one line");
    } else if (value[0] == '-' &&
               (value.size() == 1 ||
                (!std::isdigit(static_cast<unsigned char>(value[1])) && value[1] != '.'))) {
      throw bad("expected a value, not a list item");
    } else if (value[0] == '{' || value[0] == '%' || value[0] == '&' || value[0] == '*' ||
               value[0] == '|' || value[0] == '>') {
      throw bad("expected a plain, quoted or [ list ] value");
    }
  }
  if (in_flow) throw DataError({file}, "a [ list ] is not closed");
}

}  // namespace

Calibration ReadCalibration(const std::filesystem::path& path) {
  const std::string file = path.string();
  if (!std::filesystem::exists(path))
    throw NotFoundError({file}, "calibration file not found (no such file)");
  CheckCalibrationText(ReadFileBytes(path), file);
  // OpenCV's parser and FileNode throw on malformed text and on a node that is
  // not what the reader asks of it (a key looked up in a list, say): reported
  // as a bad file, like a missing field.
  cv::FileStorage fs;
  bool opened = false;
  try {
    opened = fs.open(file, cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    throw DataError({file}, std::string("not a readable FileStorage YAML file: ") + e.err);
  } catch (const std::exception& e) {
    throw DataError({file}, std::string("not a readable FileStorage YAML file: ") + e.what());
  }
  if (!opened) throw DataError({file}, "cannot open calibration file");
  try {
    return ReadCalibrationNodes(fs, file);
  } catch (const DataError&) {
    throw;
  } catch (const cv::Exception& e) {
    throw DataError({file}, std::string("not a calibration in the expected layout: ") + e.err);
  } catch (const std::exception& e) {
    throw DataError({file}, std::string("not a calibration in the expected layout: ") + e.what());
  }
}

void WriteCalibration(const std::filesystem::path& path, const Calibration& c) {
  std::string why;
  if (!c.Check(&why)) throw UsageError("refusing to write an invalid calibration: " + why);
  // FileStorage writes in place; write to a temporary name and rename.
  std::filesystem::path tmp = path;
  tmp += ".tmp.yaml";
  {
    cv::FileStorage fs(tmp.string(), cv::FileStorage::WRITE);
    if (!fs.isOpened()) throw IoError(path.string() + ": cannot open for writing");
    fs << "format"
       << "depthgrasp-calibration"
       << "format_version" << 1;
    WriteCamera(fs, "depth_camera", c.depth_camera);
    if (c.rgb_camera) {
      WriteCamera(fs, "rgb_camera", *c.rgb_camera);
      fs << "depth_from_rgb"
         << "{";
      fs << "rotation" << cv::Mat(c.depth_from_rgb.R);
      fs << "translation_m" << cv::Mat(c.depth_from_rgb.t);
      fs << "}";
    }
    fs << "depth_model";
    WriteDepthModel(fs, *c.depth_model);
    if (c.disparity_distortion) {
      fs << "disparity_distortion";
      WriteDisparityDistortion(fs, *c.disparity_distortion);
    }
    fs << "provenance"
       << "{";
    auto prov = c.provenance;
    if (!prov.count("software")) prov["software"] = std::string("depthgrasp ") + kVersion;
    for (const auto& [k, v] : prov) fs << k << v;
    fs << "}";
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw IoError(path.string() + ": cannot rename into place: " + ec.message());
}

namespace {

// RGBDemo's Kinect v1 calibration on the shared depth intrinsics `c`.
Calibration RgbdemoPreset(Calibration c) {
  c.depth_camera.distortion = {-2.6386489753128833e-01, 9.9966832163729757e-01,
                               -7.6275862143610667e-04, 5.0350940090814270e-03,
                               -1.3053628089976321e+00};
  PinholeCamera rgb;
  rgb.fx = 5.2921508098293293e+02;
  rgb.fy = 5.2556393630057437e+02;
  rgb.cx = 3.2894272028759258e+02;
  rgb.cy = 2.6748068171871557e+02;
  rgb.distortion = {2.6451622333009589e-01, -8.3990749424620825e-01, -1.9922302173693159e-03,
                    1.4371995932897616e-03, 9.1192465078713847e-01};
  c.rgb_camera = rgb;
  // RGBDemo publishes rgb_from_depth (P_rgb = R P_depth + T); store its inverse.
  const cv::Matx33d R(9.9984628826577793e-01, 1.2635359098409581e-03, -1.7487233004436643e-02,
                      -1.4779096108364480e-03, 9.9992385683542895e-01, -1.2251380107679535e-02,
                      1.7470421412464927e-02, 1.2275341476520762e-02, 9.9977202419716948e-01);
  const cv::Vec3d T(1.9985242312092553e-02, -7.4423738761617583e-04, -1.0916736334336222e-02);
  // Re-orthonormalise (the published matrix is rounded) before inverting.
  cv::SVD svd(cv::Mat(R), cv::SVD::FULL_UV);
  const cv::Matx33d Rn(cv::Mat(svd.u * svd.vt));
  c.depth_from_rgb = Rigid3d{Rn, T}.Inverse();
  c.depth_model = std::make_shared<InverseDisparityDepthModel>(3.3309495161, -0.0030711016);
  c.provenance["source"] =
      "RGBDemo (Nicolas Burrus) Kinect v1 calibration: intrinsics, distortion, R and T, "
      "depth = 1 / (-0.0030711016 raw + 3.3309495161)";
  return c;
}

std::optional<Calibration> TumPreset(const std::string& name) {
  // TUM RGB-D "File Formats", intrinsic camera calibration of the Kinect: the
  // colour camera of each sequence group; the published depth is registered to it.
  struct Tum {
    const char* name;
    double fx, fy, cx, cy;
    std::array<double, 5> d;
    const char* source;
  };
  static const Tum kTum[] = {
      {"tum-fr1",
       517.3,
       516.5,
       318.6,
       255.3,
       {0.2624, -0.9531, -0.0054, 0.0026, 1.1633},
       "TUM RGB-D benchmark, Freiburg 1 colour camera (the dataset's published calibration)"},
      {"tum-fr2",
       520.9,
       521.0,
       325.1,
       249.7,
       {0.2312, -0.7849, -0.0033, -0.0001, 0.9172},
       "TUM RGB-D benchmark, Freiburg 2 colour camera (the dataset's published calibration)"},
      {"tum-fr3",
       535.4,
       539.2,
       320.1,
       247.6,
       {0, 0, 0, 0, 0},
       "TUM RGB-D benchmark, Freiburg 3 colour camera (the dataset's published calibration; "
       "its images are undistorted)"},
      {"tum-ros-default",
       525.0,
       525.0,
       319.5,
       239.5,
       {0, 0, 0, 0, 0},
       "TUM RGB-D benchmark, ROS default intrinsics, with which its depth was registered"}};
  for (const Tum& t : kTum) {
    if (name != t.name) continue;
    SensorIntrinsics in;
    in.fx = t.fx, in.fy = t.fy, in.cx = t.cx, in.cy = t.cy, in.distortion = t.d;
    in.registered_to_rgb = true;
    in.source = t.source;
    return CalibrationFromIntrinsics(in);
  }
  return std::nullopt;
}

}  // namespace

Calibration PresetCalibration(const std::string& name) {
  Calibration c;
  // Depth intrinsics shared by both presets: RGBDemo's, which the source paper prints.
  c.depth_camera.fx = 594.21434211923247;
  c.depth_camera.fy = 591.04053696870778;
  c.depth_camera.cx = 339.30780975300314;
  c.depth_camera.cy = 242.73913761751615;
  if (name == "paper") {
    c.depth_model = std::make_shared<TangentDepthModel>(0.1236, 3.5e-4, 1.18, 0.037);
    c.provenance["source"] =
        "source paper: depth intrinsics fx, fy, cx, cy and tangent model K = 12.36 cm, H = 3.5e-4 "
        "rad, "
        "L = 1.18 rad, O = 3.7 cm; no distortion, no RGB camera";
    return c;
  }
  if (name == "rgbdemo") return RgbdemoPreset(c);
  if (name == "kinect-synth") {
    c = PresetCalibration("rgbdemo");
    const double c1 = -1.0 / (8.0 * c.depth_camera.fx * kKinectBaselineM);
    const double c0 = 1.0 - c1 * 759.0;  // raw 759 at 1 m, as RGBDemo's fit of a real Kinect
    c.depth_model = std::make_shared<InverseDisparityDepthModel>(c0, c1);
    c.provenance["source"] =
        "kinect-synth: RGBDemo intrinsics, distortion and extrinsics; inverse-disparity depth "
        "whose raw code "
        "is 1/8 px of disparity over a 7.5 cm baseline (c1 = -1 / (8 fx b)), raw 759 at 1 m";
    return c;
  }
  if (std::optional<Calibration> tum = TumPreset(name)) return *tum;
  if (name == "sr305") {
    SensorIntrinsics in;
    in.fx = in.fy = 476.007;
    in.cx = 313.683;
    in.cy = 242.755;
    in.source =
        "Intel RealSense SR305 depth camera of sr305-open-hand (LadaOndris/hand-recognition): "
        "f = 476.007 px, principal point (313.683, 242.755), no distortion";
    return CalibrationFromIntrinsics(in);
  }
  throw UsageError("calibration preset '" + name +
                   "': expected paper, rgbdemo, kinect-synth, tum-fr1, tum-fr2, tum-fr3, "
                   "tum-ros-default or sr305");
}

SensorIntrinsics IntrinsicsOf(const PinholeCamera& cam, bool registered_to_rgb) {
  SensorIntrinsics in;
  in.width = cam.width, in.height = cam.height;
  in.fx = cam.fx, in.fy = cam.fy, in.cx = cam.cx, in.cy = cam.cy;
  in.distortion = cam.distortion;
  in.registered_to_rgb = registered_to_rgb;
  return in;
}

Calibration CalibrationFromIntrinsics(const SensorIntrinsics& in) {
  Calibration c = PresetCalibration("kinect-synth");
  c.depth_camera = PinholeCamera{};
  c.depth_camera.width = in.width;
  c.depth_camera.height = in.height;
  c.depth_camera.fx = in.fx, c.depth_camera.fy = in.fy;
  c.depth_camera.cx = in.cx, c.depth_camera.cy = in.cy;
  c.depth_camera.distortion = in.distortion;
  c.rgb_camera.reset();
  c.depth_from_rgb = Rigid3d{};
  if (in.registered_to_rgb) c.rgb_camera = c.depth_camera;
  c.provenance.clear();
  c.provenance["source"] = in.source;
  c.provenance["notes"] =
      "metric depth sensor: the depth model (Kinect v1 default) applies to raw Kinect codes only";
  return c;
}

Calibration LoadCalibration(const std::string& spec) {
  const std::string prefix = "preset:";
  if (spec.rfind(prefix, 0) == 0) return PresetCalibration(spec.substr(prefix.size()));
  return ReadCalibration(spec);
}

}  // namespace depthgrasp
