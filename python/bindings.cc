// depthgrasp from Python: the library's own objects behind pybind11, images as
// numpy arrays that share the C++ buffers where the layout allows.
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <algorithm>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <regex>
#include <string>
#include <vector>

#include "camera/back_projector.h"
#include "camera/calibration.h"
#include "camera/calibration_export.h"
#include "camera/depth_model.h"
#include "commands/flags.h"
#include "core/csv.h"
#include "core/error.h"
#include "core/files.h"
#include "core/interrupt.h"
#include "core/version.h"
#include "haptics/simulation.h"
#include "io/open_recording.h"
#include "io/tum.h"
#include "pipeline/calibrate.h"
#include "pipeline/recording_calibration.h"
#include "synth/recording.h"
#include "synth/sequences.h"
#include "tracking/evaluation.h"
#include "tracking/session.h"
#include "tracking/tracker.h"

namespace py = pybind11;
namespace fs = std::filesystem;
using namespace depthgrasp;

namespace {

// ---- conversions -------------------------------------------------------------

// A numpy view of a cv::Mat that keeps the Mat's buffer alive (no copy).
py::array MatToArray(const cv::Mat& m) {
  if (m.empty()) return py::array();
  auto* keep = new cv::Mat(m);
  py::capsule owner(keep, [](void* p) { delete static_cast<cv::Mat*>(p); });
  py::dtype dtype;
  switch (m.depth()) {
    case CV_8U:
      dtype = py::dtype::of<uint8_t>();
      break;
    case CV_16U:
      dtype = py::dtype::of<uint16_t>();
      break;
    case CV_32F:
      dtype = py::dtype::of<float>();
      break;
    case CV_64F:
      dtype = py::dtype::of<double>();
      break;
    default:
      throw std::logic_error("MatToArray: unsupported depth");
  }
  const auto elem = static_cast<py::ssize_t>(m.elemSize1());
  std::vector<py::ssize_t> shape = {m.rows, m.cols},
                           strides = {static_cast<py::ssize_t>(m.step[0]),
                                      static_cast<py::ssize_t>(m.step[1])};
  if (m.channels() > 1) {
    shape.push_back(m.channels());
    strides.push_back(elem);
  }
  return py::array(dtype, shape, strides, keep->data, owner);
}

// A 2-D uint16 numpy array as a cv::Mat1w: a header over its buffer where it is
// C-contiguous, else a copy. No casts: another dtype is an error naming `what`, as
// is a shape other than the camera's (when one is given).
cv::Mat1w RawArgument(const py::handle& obj, const char* what, const PinholeCamera* camera) {
  if (obj.is_none() || !py::isinstance<py::array>(obj))
    throw UsageError(std::string(what) + ": expected a numpy array of dtype uint16, got " +
                     py::str(py::type::of(obj).attr("__name__")).cast<std::string>());
  const auto a = py::reinterpret_borrow<py::array>(obj);
  if (!a.dtype().is(py::dtype::of<uint16_t>()))
    throw UsageError(std::string(what) +
                     ": expected dtype uint16 (raw codes or depth units), got " +
                     py::str(a.dtype()).cast<std::string>() + "; it is not converted");
  if (a.ndim() != 2)
    throw UsageError(std::string(what) + ": expected a 2-D uint16 array (rows, cols), got " +
                     std::to_string(a.ndim()) + " dimensions");
  if (a.shape(0) == 0 || a.shape(1) == 0 || a.shape(0) > 8192 || a.shape(1) > 8192)
    throw UsageError(std::string(what) + ": expected 1..8192 rows and columns, got " +
                     std::to_string(a.shape(0)) + "x" + std::to_string(a.shape(1)));
  if (camera && (a.shape(0) != camera->height || a.shape(1) != camera->width))
    throw UsageError(std::string(what) + ": shape (" + std::to_string(a.shape(0)) + ", " +
                     std::to_string(a.shape(1)) +
                     ") does not match the calibration's depth camera (" +
                     std::to_string(camera->height) + ", " + std::to_string(camera->width) + ")");
  const auto c = py::array_t<uint16_t, py::array::c_style>::ensure(a);
  if (!c) throw UsageError(std::string(what) + ": cannot read as a uint16 array");
  cv::Mat1w header(static_cast<int>(c.shape(0)), static_cast<int>(c.shape(1)),
                   const_cast<uint16_t*>(c.data()));
  // `ensure` may have made a copy that dies with `c`: keep the pixels.
  return c.ptr() == a.ptr() ? header : header.clone();
}

std::string DepthModelRepr(const DepthModel& d) {
  std::string out = "<depthgrasp.DepthModel " + d.Type();
  for (const auto& [k, v] : d.Parameters()) {
    char b[64];
    std::snprintf(b, sizeof b, " %s=%.6g", k.c_str(), v);
    out += b;
  }
  char b[64];
  std::snprintf(b, sizeof b, "; raw 800 -> %.4f m>", d.RawToMetres(800));
  return out + b;
}

void CheckFrameAgainst(const RawFrame& f, const PinholeCamera& camera, const char* what) {
  if (f.rows() != camera.height || f.cols() != camera.width)
    throw UsageError(std::string(what) + ": the frame is " + std::to_string(f.cols()) + "x" +
                     std::to_string(f.rows()) + " but the calibration's depth camera is " +
                     std::to_string(camera.width) + "x" + std::to_string(camera.height));
}

template <typename M>
py::array OwnedArray(M* m) {
  py::capsule owner(m, [](void* p) { delete static_cast<M*>(p); });
  std::vector<py::ssize_t> shape = {m->rows, m->cols};
  if (m->channels() > 1) shape.push_back(m->channels());
  return py::array_t<float>(shape, reinterpret_cast<float*>(m->data), owner);
}

py::array_t<double> Vec3(const cv::Vec3d& v) {
  py::array_t<double> out(3);
  auto r = out.mutable_unchecked<1>();
  for (int i = 0; i < 3; ++i) r(i) = v[i];
  return out;
}

std::optional<cv::Vec3d> Vec3From(const std::optional<py::array_t<double>>& a, const char* what) {
  if (!a) return std::nullopt;
  if (a->ndim() != 1 || a->size() != 3)
    throw UsageError(
        std::string(what) + ": expected 3 numbers [x, y, z] (m), got shape " +
        py::str(py::tuple(py::cast(std::vector<py::ssize_t>(a->shape(), a->shape() + a->ndim()))))
            .cast<std::string>());
  const auto c = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(*a);
  const double* d = c.data();
  for (int i = 0; i < 3; ++i)
    if (!std::isfinite(d[i]))
      throw UsageError(std::string(what) + ": expected 3 finite numbers [x, y, z] (m)");
  return cv::Vec3d(d[0], d[1], d[2]);
}

py::object JsonToPython(const nlohmann::json& j) {
  return py::module_::import("json").attr("loads")(j.dump());
}
nlohmann::json PythonToJson(const py::handle& o) {
  return nlohmann::json::parse(py::module_::import("json").attr("dumps")(o).cast<std::string>());
}

// Python keyword arguments as a command's long flags: near_m=0.5 -> --near-m 0.5,
// a True boolean -> the flag alone (False: left out). Parsed by the command's own
// flag definitions, so names, checks and messages are the command's.
std::vector<std::string> KwargsToArgs(const CLI::App& app, const std::string& what,
                                      const py::kwargs& kwargs) {
  std::vector<std::string> args;
  for (const auto& item : kwargs) {
    const std::string key = item.first.cast<std::string>();
    std::string name = key;
    for (char& c : name)
      if (c == '_') c = '-';
    if (app.get_option_no_throw("--" + name) == nullptr) {
      std::string known;
      for (const CLI::Option* o : app.get_options()) {
        std::string n = o->get_single_name();
        if (n.empty() || n == "help") continue;
        for (char& c : n)
          if (c == '-') c = '_';
        known += (known.empty() ? "" : ", ") + n;
      }
      throw UsageError(what + ": " + key + ": not an option (expected one of " + known + ")");
    }
    const py::handle value = item.second;
    if (py::isinstance<py::bool_>(value)) {
      if (value.cast<bool>()) args.push_back("--" + name);
      continue;
    }
    args.push_back("--" + name);
    args.push_back(py::str(value).cast<std::string>());
  }
  return args;
}

void ParseFlags(CLI::App* app, const std::string& what, std::vector<std::string> args) {
  std::reverse(args.begin(), args.end());  // CLI11 takes them last first
  try {
    app->parse(args);
  } catch (const CLI::ParseError& e) {
    std::string why = e.what();
    throw UsageError(what + ": " + why);
  }
}

// Runs a long call with the GIL released and Ctrl-C caught by the library's own
// flag (its loops stop cleanly, removing staged outputs); Python's handler is
// put back after, and an interrupted call raises KeyboardInterrupt.
template <class F>
auto Interruptible(F&& body) {
  struct Restore {
    struct sigaction int_old {
    }, term_old{};
    Restore() {
      sigaction(SIGINT, nullptr, &int_old);
      sigaction(SIGTERM, nullptr, &term_old);
      ClearInterruptRequest();
      InstallInterruptHandlers();
    }
    ~Restore() {
      sigaction(SIGINT, &int_old, nullptr);
      sigaction(SIGTERM, &term_old, nullptr);
      ClearInterruptRequest();
    }
  } restore;
  py::gil_scoped_release release;
  return body();
}

// ---- recordings --------------------------------------------------------------

struct Recording {
  std::unique_ptr<FrameSource> source;
  fs::path path;
  RecordingOptions options;
  int64_t size() const {
    const auto n = source->FrameCount();
    if (!n) throw UsageError(path.string() + ": this format has no frame count; iterate it");
    return *n;
  }
};

// Reads in order from its own reader, so that iterating twice reads twice.
struct RecordingIterator {
  std::unique_ptr<FrameSource> source;
  RawFrame Next() {
    RawFrame f;
    bool more = false;
    {
      py::gil_scoped_release release;
      more = source->Next(&f);
    }
    if (!more) throw py::stop_iteration();
    return f;
  }
};

py::object AccelToPython(const std::optional<AccelSample>& a) {
  if (!a) return py::none();
  py::dict d;
  d["x"] = a->x, d["y"] = a->y, d["z"] = a->z;
  d["tilt_angle"] = a->tilt_angle, d["tilt_status"] = a->tilt_status, d["host_s"] = a->host_s;
  d["counts_per_g"] = AccelSample::kCountsPerG;
  return std::move(d);
}

struct PyBackProjector {
  BackProjector projector;
  DepthTable table;  // the calibration's depth model and disparity distortion
  std::shared_ptr<const DisparityDistortion> distortion;
};

// ---- tracking ----------------------------------------------------------------

struct HandTracker {
  TrackerOptions options;
  Calibration calibration;
  std::optional<DepthTable> table;  // the calibration's, every frame read through it
  std::unique_ptr<Tracker> tracker;
  std::vector<std::string> names;
};

struct Observation {
  TrackFrame frame;
  std::string rejected;
  bool hand_found = false;
};

py::dict PointToPython(const TrackedPoint& p) {
  py::dict d;
  d["filtered"] = p.filtered ? py::object(Vec3(p.filtered->position_m)) : py::none();
  d["velocity"] = p.filtered ? py::object(Vec3(p.filtered->velocity_m_s)) : py::none();
  d["raw"] = p.raw_m ? py::object(Vec3(*p.raw_m)) : py::none();
  if (p.pixel) {
    py::array_t<double> px(2);
    px.mutable_at(0) = p.pixel->x, px.mutable_at(1) = p.pixel->y;
    d["pixel"] = px;
  } else {
    d["pixel"] = py::none();
  }
  return d;
}

py::dict SampleToPython(const haptics::ForceSample& s) {
  py::dict d;
  d["step"] = s.step, d["t_s"] = s.t_s;
  const char* names[2] = {"thumb", "index"};
  for (int i = 0; i < 2; ++i) {
    const auto& f = s.fingers[static_cast<size_t>(i)];
    py::dict fd;
    fd["contact"] = f.contact;
    fd["force_n"] = Vec3(f.force_n);
    fd["normal_n"] = f.normal_n, fd["tangent1_n"] = f.tangent1_n, fd["tangent2_n"] = f.tangent2_n;
    fd["device_m"] = Vec3(f.device_m), fd["proxy_m"] = Vec3(f.proxy_m);
    d[names[i]] = fd;
  }
  d["cube_m"] = Vec3(s.cube_m);
  py::array_t<double> q(4);
  for (int i = 0; i < 4; ++i) q.mutable_at(i) = s.cube_q[i];
  d["cube_q"] = q;
  d["cube_on_floor"] = s.cube_on_floor;
  d["compute_us"] = s.compute_us;
  return d;
}

// One frame of any recording.
void BindFrame(py::module_& m) {
  py::class_<RawFrame>(m, "Frame", "One depth frame as the recording holds it")
      .def(py::init([](const py::object& raw, uint32_t device_ts, double host_s, int64_t index,
                       bool millimetres, std::optional<double> depth_unit_mm) {
             RawFrame f;
             f.depth = RawArgument(raw, "Frame(raw)", nullptr).clone();
             f.device_ts = device_ts, f.host_s = host_s, f.index = index;
             if (depth_unit_mm && !(std::isfinite(*depth_unit_mm) && *depth_unit_mm > 0))
               throw UsageError("Frame(depth_unit_mm): expected a positive number of millimetres");
             f.encoding =
                 millimetres || depth_unit_mm ? DepthEncoding::kMetric : DepthEncoding::kRaw11;
             f.metres_per_unit = depth_unit_mm ? *depth_unit_mm * 1e-3 : 1e-3;
             return f;
           }),
           py::arg("raw"), py::arg("device_ts") = 0, py::arg("host_s") = 0.0, py::arg("index") = 0,
           py::arg("millimetres") = false, py::arg("depth_unit_mm") = py::none(),
           "A frame from a 2-D uint16 array: raw 11-bit codes, or metric depth in millimetres "
           "(millimetres=True) or in units of depth_unit_mm")
      .def_property_readonly(
          "raw",
          [](const RawFrame& f) -> py::object {
            if (f.encoding == DepthEncoding::kMetres) return py::none();
            return MatToArray(f.depth);
          },
          "uint16 (rows, cols) as stored: 11-bit codes (2047 = no depth) for Kinect recordings, "
          "metric units of depth_unit_m (0 = no depth) for PNG, TUM and 16-bit ROS depth; None "
          "for float depth (see metres())")
      .def_property_readonly("rgb",
                             [](const RawFrame& f) -> py::object {
                               if (f.rgb.empty()) return py::none();
                               return MatToArray(f.rgb);
                             })
      .def_property_readonly("accel", [](const RawFrame& f) { return AccelToPython(f.accel); })
      .def_readonly("index", &RawFrame::index)
      .def_readonly("device_ts", &RawFrame::device_ts)
      .def_readonly("host_s", &RawFrame::host_s)
      .def_readonly("depth_file", &RawFrame::depth_file)
      .def_property_readonly(
          "encoding",
          [](const RawFrame& f) {
            return f.encoding == DepthEncoding::kRaw11    ? "raw11"
                   : f.encoding == DepthEncoding::kMetric ? "metric"
                                                          : "metres";
          },
          "raw11 (Kinect codes), metric (uint16 x depth_unit_m) or metres (float32)")
      .def_property_readonly(
          "depth_unit_m",
          [](const RawFrame& f) -> py::object {
            if (f.encoding != DepthEncoding::kMetric) return py::none();
            return py::float_(f.metres_per_unit);
          },
          "metres per unit of raw for metric frames; None otherwise")
      .def_property_readonly("millimetres",
                             [](const RawFrame& f) {
                               return f.encoding == DepthEncoding::kMetric &&
                                      f.metres_per_unit == 1e-3;
                             })
      .def(
          "metres",
          [](const RawFrame& f, const Calibration& c) {
            CheckFrameAgainst(f, c.depth_camera, "metres(frame)");
            auto* z = new cv::Mat1f;
            {
              py::gil_scoped_release release;
              BackProjector::FrameToDepth(f, MakeDepthTable(c), z);
            }
            return OwnedArray(z);
          },
          py::arg("calibration"),
          "float32 (rows, cols): z in metres, NaN = no depth, as convert computes it: raw codes "
          "through the calibration's depth model, metric frames by their unit")
      .def("__repr__", [](const RawFrame& f) {
        return "<depthgrasp.Frame " + std::to_string(f.index) + " " + std::to_string(f.cols()) +
               "x" + std::to_string(f.rows()) + " host_s=" + std::to_string(f.host_s) + ">";
      });
}

// Recordings.
void BindRecordings(py::module_& m) {
  BindFrame(m);

  py::class_<RecordingIterator>(m, "_RecordingIterator")
      .def(
          "__iter__", [](RecordingIterator& it) -> RecordingIterator& { return it; },
          py::return_value_policy::reference_internal)
      .def("__next__", &RecordingIterator::Next);

  py::class_<Recording>(m, "Recording", "A recording of any supported format")
      .def("__len__", &Recording::size)
      .def(
          "__getitem__",
          [](const Recording& r, int64_t i) {
            if (!r.source->SupportsRandomAccess())
              throw UsageError(r.path.string() + ": this format is read in order; iterate it");
            const int64_t n = r.size();
            if (i < 0) i += n;
            if (i < 0 || i >= n) throw py::index_error("frame " + std::to_string(i));
            py::gil_scoped_release release;
            return r.source->Read(i);
          },
          py::arg("index"))
      .def("__iter__",
           [](const Recording& r) { return RecordingIterator{OpenRecording(r.path, r.options)}; })
      .def_property_readonly("format", [](const Recording& r) { return r.source->Format(); })
      .def_property_readonly("path", [](const Recording& r) { return r.path; })
      .def_property_readonly("metadata",
                             [](const Recording& r) { return JsonToPython(r.source->Metadata()); })
      .def(
          "calibration",
          [](const Recording& r) -> py::object {
            if (!r.source->Intrinsics()) return py::none();
            return py::cast(CalibrationForRecording("", *r.source));
          },
          "The calibration the recording describes itself (a ROS bag's camera_info, a "
          "dataset.yaml, TUM's intrinsics), as convert uses it without -c; None if it has none")
      .def_property_readonly(
          "trajectory",
          [](const Recording& r) -> py::object {
            const auto* tum = dynamic_cast<const TumSource*>(r.source.get());
            if (!tum) return py::none();
            const auto& poses = tum->trajectory();
            py::array_t<double> out({static_cast<py::ssize_t>(poses.size()), py::ssize_t{8}});
            for (size_t i = 0; i < poses.size(); ++i)
              for (size_t k = 0; k < 8; ++k)
                out.mutable_at(static_cast<py::ssize_t>(i), static_cast<py::ssize_t>(k)) =
                    poses[i][k];
            return out;
          },
          "TUM RGB-D groundtruth.txt as an N x 8 array (timestamp tx ty tz qx qy qz qw: the "
          "colour camera in the world); None for other formats")
      .def("__repr__", [](const Recording& r) {
        return "<depthgrasp.Recording " + r.source->Describe() + ">";
      });

  m.def(
      "open_recording",
      [](const fs::path& path, bool rgb, bool accel, std::optional<double> fps,
         std::optional<double> depth_unit_mm, const std::string& topic) {
        RecordingOptions o;
        o.load_rgb = rgb, o.load_accel = accel;
        if (fps) o.fps = *fps, o.fps_given = true;
        o.depth_unit_mm = depth_unit_mm;
        o.topic = topic;
        std::string why;
        if (!o.Check(&why)) throw UsageError(why);
        Recording r;
        r.path = path, r.options = o;
        py::gil_scoped_release release;
        r.source = OpenRecording(path, o);
        return r;
      },
      py::arg("path"), py::arg("rgb") = true, py::arg("accel") = true, py::arg("fps") = py::none(),
      py::arg("depth_unit_mm") = py::none(), py::arg("topic") = "",
      "Opens a fakenect folder, a TUM RGB-D folder, a ROS1 .bag (the depth `topic`, default the "
      "first), a PGM or 16-bit PNG folder or file (PNG depth in millimetres unless "
      "`depth_unit_mm` or the folder's dataset.yaml says otherwise), or a raw stream. `fps` "
      "clocks formats without timestamps (default 30, or dataset.yaml's)");
}

// Cameras and depth models.
void BindCameraAndDepthModel(py::module_& m) {
  py::class_<PinholeCamera>(m, "Camera", "A pinhole camera with Brown-Conrady distortion")
      .def_readwrite("width", &PinholeCamera::width)
      .def_readwrite("height", &PinholeCamera::height)
      .def_readwrite("fx", &PinholeCamera::fx)
      .def_readwrite("fy", &PinholeCamera::fy)
      .def_readwrite("cx", &PinholeCamera::cx)
      .def_readwrite("cy", &PinholeCamera::cy)
      .def_readwrite("distortion", &PinholeCamera::distortion, "k1, k2, p1, p2, k3")
      .def_property_readonly("K",
                             [](const PinholeCamera& c) {
                               py::array_t<double> k({3, 3});
                               const cv::Matx33d K = c.K();
                               for (int i = 0; i < 3; ++i)
                                 for (int j = 0; j < 3; ++j) k.mutable_at(i, j) = K(i, j);
                               return k;
                             })
      .def(
          "project",
          [](const PinholeCamera& c, const py::array_t<double>& p) {
            const auto v = *Vec3From(p, "project(point)");
            const cv::Point2d px = c.Project({v[0], v[1], v[2]});
            return py::make_tuple(px.x, px.y);
          },
          py::arg("point_m"), "A camera-frame point (m) to its distorted pixel (u, v)")
      .def("__repr__", [](const PinholeCamera& c) {
        return "<depthgrasp.Camera " + std::to_string(c.width) + "x" + std::to_string(c.height) +
               " fx=" + std::to_string(c.fx) + " fy=" + std::to_string(c.fy) + ">";
      });

  py::class_<DepthModel, std::shared_ptr<DepthModel>>(
      m, "DepthModel", "Kinect v1 raw 11-bit code to metric z, through its 2048-entry table")
      .def_property_readonly("type", &DepthModel::Type)
      .def_property_readonly("parameters",
                             [](const DepthModel& d) {
                               py::dict out;
                               for (const auto& [k, v] : d.Parameters()) out[py::str(k)] = v;
                               return out;
                             })
      .def(
          "to_metres",
          [](const DepthModel& d, const py::object& obj) -> py::array {
            const DepthTable table(d);
            if (py::isinstance<RawFrame>(obj)) {
              auto* z = new cv::Mat1f;
              BackProjector::FrameToDepth(obj.cast<const RawFrame&>(), table, z);
              return OwnedArray(z);
            }
            if (obj.is_none() || !py::isinstance<py::array>(obj) ||
                !py::reinterpret_borrow<py::array>(obj).dtype().is(py::dtype::of<uint16_t>()))
              throw UsageError("to_metres(raw): expected a Frame or a uint16 array of raw codes");
            const auto raw = py::array_t<uint16_t, py::array::c_style>::ensure(obj);
            py::array_t<float> out(std::vector<py::ssize_t>(raw.shape(), raw.shape() + raw.ndim()));
            const uint16_t* in = raw.data();
            float* o = out.mutable_data();
            const auto n = raw.size();
            for (py::ssize_t i = 0; i < n; ++i) o[i] = table[in[i]];
            return out;
          },
          py::arg("raw"),
          "z in metres (float32, NaN = no depth) for an array of raw codes, any shape, or for a "
          "Frame of any recording (metric frames by their own unit)")
      .def("raw_to_metres", &DepthModel::RawToMetres, py::arg("raw"),
           "z in metres (NaN = no depth) of one raw code, in double precision")
      .def("__repr__", [](const DepthModel& d) { return DepthModelRepr(d); });
}

// Calibrations: the file or preset, its cameras, pose and depth model.
void BindCalibrationFile(py::module_& m) {
  py::class_<Calibration>(m, "Calibration",
                          "Depth camera, optional RGB camera, their pose and the depth model")
      .def_readwrite("depth_camera", &Calibration::depth_camera)
      .def_readwrite("rgb_camera", &Calibration::rgb_camera)
      .def_property_readonly("depth_model",
                             [](const Calibration& c) {
                               return std::shared_ptr<DepthModel>(c.depth_model->Clone().release());
                             })
      .def_property_readonly("depth_from_rgb",
                             [](const Calibration& c) {
                               py::array_t<double> t({4, 4});
                               for (int i = 0; i < 4; ++i)
                                 for (int j = 0; j < 4; ++j)
                                   t.mutable_at(i, j) = i == 3
                                                            ? (j == 3 ? 1.0 : 0.0)
                                                            : (j == 3 ? c.depth_from_rgb.t[i]
                                                                      : c.depth_from_rgb.R(i, j));
                               return t;
                             })
      .def_property_readonly(
          "disparity_distortion",
          [](const Calibration& c) -> py::object {
            if (!c.disparity_distortion) return py::none();
            const DisparityDistortion& d = *c.disparity_distortion;
            const cv::Mat1f map = d.Map();
            py::array_t<float> a({map.rows, map.cols});
            std::copy(map.begin(), map.end(), a.mutable_data());
            py::dict out;
            out["map"] = a;
            out["alpha0"] = d.alpha0;
            out["alpha1"] = d.alpha1;
            out["grid"] = py::make_tuple(d.grid.width, d.grid.height);
            return std::move(out);
          },
          "Herrera's per-pixel disparity distortion, or None: {'map': D at every pixel (raw "
          "codes), 'alpha0', 'alpha1', 'grid'}; d' = d + D exp(alpha0 - alpha1 d)")
      .def(
          "export",
          [](const Calibration& c, const std::string& format, const fs::path& out, bool overwrite) {
            return ExportCalibration(c, format, out, overwrite);
          },
          py::arg("format"), py::arg("output"), py::arg("overwrite") = false,
          "Writes the calibration for another tool: 'rgbdemo', 'ros' (a folder) or 'opencv'; "
          "returns what the format cannot hold")
      .def_readonly("provenance", &Calibration::provenance)
      .def(
          "save",
          [](const Calibration& c, const fs::path& path) {
            std::string why;
            if (!c.Check(&why)) throw DataError({path.string()}, why);
            WriteCalibration(path, c);
          },
          py::arg("path"), "Writes the calibration YAML (OpenCV FileStorage)")
      .def("__repr__", [](const Calibration& c) {
        // What a user checks first: the cameras' focal lengths and principal points,
        // the baseline to the RGB camera and the depth model.
        char b[512];
        const PinholeCamera& d = c.depth_camera;
        std::snprintf(
            b, sizeof b, "<depthgrasp.Calibration depth %dx%d f=(%.2f, %.2f) c=(%.2f, %.2f)%s",
            d.width, d.height, d.fx, d.fy, d.cx, d.cy, d.HasDistortion() ? " distorted" : "");
        std::string out = b;
        if (c.rgb_camera) {
          const PinholeCamera& r = *c.rgb_camera;
          std::snprintf(b, sizeof b, "; rgb %dx%d f=(%.2f, %.2f) c=(%.2f, %.2f), %.1f mm away",
                        r.width, r.height, r.fx, r.fy, r.cx, r.cy,
                        1e3 * cv::norm(c.depth_from_rgb.t));
          out += b;
        } else {
          out += "; no rgb camera";
        }
        return out + "; " + (c.depth_model ? DepthModelRepr(*c.depth_model) : "no depth model") +
               ">";
      });

  m.def(
      "load_calibration",
      [](const std::string& spec) {
        py::gil_scoped_release release;
        return LoadCalibration(spec);
      },
      py::arg("path_or_preset"),
      "A calibration YAML, or preset:NAME (paper, rgbdemo, kinect-synth)");
}

// Back-projection: `convert`'s clouds from Python.
void BindBackProjector(py::module_& m) {
  py::class_<PyBackProjector>(m, "BackProjector",
                              "Raw depth to organised XYZ in the depth camera frame (metres)")
      .def(py::init([](const Calibration& c) {
             // A calibration edited from Python (a camera of width 0, say) is
             // refused here, not deep in the projector.
             std::string why;
             if (!c.Check(&why)) throw UsageError("BackProjector(calibration): " + why);
             return std::make_unique<PyBackProjector>(PyBackProjector{
                 BackProjector(c.depth_camera), MakeDepthTable(c), c.disparity_distortion});
           }),
           py::arg("calibration"))
      .def(
          "xyz",
          [](const PyBackProjector& b, const py::object& raw,
             const std::shared_ptr<DepthModel>& model) {
            auto* xyz = new cv::Mat3f;
            std::unique_ptr<cv::Mat3f> guard(xyz);
            if (py::isinstance<RawFrame>(raw)) {
              const RawFrame& f = raw.cast<const RawFrame&>();
              CheckFrameAgainst(f, b.projector.camera(), "xyz(frame)");
              py::gil_scoped_release release;
              const DepthTable table =
                  model ? (b.distortion ? DepthTable(*model, *b.distortion) : DepthTable(*model))
                        : b.table;
              // convert's own path: codes straight to points, metric frames through z.
              if (f.encoding == DepthEncoding::kRaw11) {
                b.projector.RawToXyz(f.depth, table, xyz);
              } else {
                cv::Mat1f z;
                BackProjector::FrameToDepth(f, table, &z);
                b.projector.DepthToXyz(z, xyz);
              }
            } else {
              const cv::Mat1w in = RawArgument(raw, "xyz(raw)", &b.projector.camera());
              py::gil_scoped_release release;
              if (model) {
                b.projector.RawToXyz(
                    in, b.distortion ? DepthTable(*model, *b.distortion) : DepthTable(*model), xyz);
              } else {
                b.projector.RawToXyz(in, b.table, xyz);
              }
            }
            guard.release();
            return OwnedArray(xyz);
          },
          py::arg("raw"), py::arg("depth_model") = nullptr,
          "float32 (rows, cols, 3): x, y, z per pixel, NaN where there is no depth. `raw` is a "
          "Frame of any recording (as convert computes it) or a uint16 array of raw Kinect codes "
          "of the camera's size; codes go through the calibration's depth model unless another "
          "is given");
}

// The tracker and its evaluation.
void BindTracking(py::module_& m) {
  py::class_<Observation>(m, "Observation", "What the tracker reports for one frame")
      .def_property_readonly("frame", [](const Observation& o) { return o.frame.frame; })
      .def_property_readonly("device_ts", [](const Observation& o) { return o.frame.device_ts; })
      .def_property_readonly(
          "t_s", [](const Observation& o) { return o.frame.t_s; },
          "the filter's clock: seconds since the first frame")
      .def_property_readonly(
          "status", [](const Observation& o) { return std::string(ToString(o.frame.status)); },
          "tracked, coasting, palm, lost or no_hand")
      .def_property_readonly(
          "hand", [](const Observation& o) { return std::string(HandName(o.frame.chirality)); },
          "the track's hand as decided so far: 'right', 'left' or '' (not yet)")
      .def_property_readonly("cpu_ms", [](const Observation& o) { return o.frame.cpu_ms; })
      .def_readonly("hand_found", &Observation::hand_found)
      .def_readonly("rejected", &Observation::rejected,
                    "why no thumb and index were found (empty when they were)")
      .def_property_readonly(
          "points",
          [](const Observation& o) {
            py::dict d;
            for (const auto& [name, p] : o.frame.points) d[py::str(name)] = PointToPython(p);
            return d;
          },
          "per point: filtered, velocity, raw (metres, camera frame) and pixel, None where absent")
      .def("__repr__", [](const Observation& o) {
        return "<depthgrasp.Observation frame " + std::to_string(o.frame.frame) + " " +
               ToString(o.frame.status) + ">";
      });

  py::class_<HandTracker>(m, "HandTracker",
                          "The tracker of `depthgrasp track`; keyword options are its long flags "
                          "(near_m=0.5 for --near-m 0.5, kalman_fixed_r=True, tracker='closest')")
      .def(py::init([](const Calibration& calibration, const py::kwargs& kwargs) {
             auto t = std::make_unique<HandTracker>();
             CLI::App app("HandTracker");
             commands::AddTrackerFlags(&app, &t->options);
             ParseFlags(&app, "HandTracker", KwargsToArgs(app, "HandTracker", kwargs));
             std::string why;
             if (!t->options.Check(&why)) throw UsageError(why);
             if (!calibration.Check(&why)) throw UsageError("HandTracker(calibration): " + why);
             t->calibration = calibration;
             t->table = MakeDepthTable(calibration);
             t->tracker = MakeTracker(calibration, t->options);
             t->names = t->tracker->PointNames();
             return t;
           }),
           py::arg("calibration"))
      .def_readonly("point_names", &HandTracker::names)
      .def_property_readonly("options",
                             [](const HandTracker& t) { return JsonToPython(t.options.ToJson()); })
      .def(
          "track",
          [](HandTracker& t, const RawFrame& frame) {
            CheckFrameAgainst(frame, t.calibration.depth_camera, "track(frame)");
            Observation o;
            {
              py::gil_scoped_release release;
              o.frame = t.tracker->Process(DepthFrame(frame, *t.table));
            }
            o.rejected = t.tracker->last_observation().rejected;
            o.hand_found = t.tracker->last_observation().hand_found;
            return o;
          },
          py::arg("frame"), "Tracks one frame (frames in recording order)");

  m.def(
      "evaluate",
      [](const fs::path& track_dir, const fs::path& groundtruth) {
        const nlohmann::json j = Interruptible([&] {
          const CsvTable track = CsvTable::Read(track_dir / "track.csv");
          const CsvTable gt = CsvTable::Read(groundtruth);
          const Calibration calib = ReadCalibration(track_dir / "calibration.yaml");
          std::vector<ErrorRow> rows;
          return EvaluateTrack(track, gt, calib.depth_camera, &rows).ToJson();
        });
        return JsonToPython(j);
      },
      py::arg("track_dir"), py::arg("groundtruth"),
      "Scores a `track` folder against groundtruth.csv: the `evaluation` of evaluation.json");
}

// The grasp simulation.
void BindSimulation(py::module_& m) {
  py::class_<haptics::GraspSimulation>(m, "GraspSimulation",
                                       "The ODE grasp of a cube by two proxy fingertips at 1 kHz")
      .def(py::init([](const py::object& scenario) {
             haptics::SimulationOptions o;
             if (py::isinstance<py::dict>(scenario)) {
               o = haptics::ScenarioFromJson(PythonToJson(scenario), "scenario");
             } else if (!scenario.is_none()) {
               o = haptics::ReadScenario(py::str(scenario).cast<std::string>());
             }
             std::string why;
             if (!o.Check(&why)) throw UsageError(why);
             return std::make_unique<haptics::GraspSimulation>(o);
           }),
           py::arg("scenario") = py::none(),
           "scenario: a dict in the scenario JSON's shape, a scenario file, or None (defaults)")
      .def(
          "step",
          [](haptics::GraspSimulation& s, const std::optional<py::array_t<double>>& thumb,
             const std::optional<py::array_t<double>>& index,
             const std::optional<py::array_t<double>>& thumb_v,
             const std::optional<py::array_t<double>>& index_v) {
            return SampleToPython(s.Step(Vec3From(thumb, "thumb"), Vec3From(index, "index"),
                                         Vec3From(thumb_v, "thumb_velocity"),
                                         Vec3From(index_v, "index_velocity")));
          },
          py::arg("thumb") = py::none(), py::arg("index") = py::none(),
          py::arg("thumb_velocity") = py::none(), py::arg("index_velocity") = py::none(),
          "One haptic step with the fingertips here (m, camera frame; None = no contact)")
      .def_property_readonly("time_s", &haptics::GraspSimulation::time_s)
      .def_property_readonly("kinetic_energy", &haptics::GraspSimulation::KineticEnergy)
      .def_property_readonly(
          "cube_position",
          [](const haptics::GraspSimulation& s) { return Vec3(s.CubePose().centre_m); })
      .def_property_readonly(
          "cube_velocity", [](const haptics::GraspSimulation& s) { return Vec3(s.CubeVelocity()); })
      .def_property_readonly("options", [](const haptics::GraspSimulation& s) {
        return JsonToPython(s.options().ToJson());
      });
}

// Synthetic recordings and calibration from captures.
void BindSynthAndCalibrate(py::module_& m) {
  m.def(
      "synth",
      [](const std::string& scene, uint64_t seed, int64_t frames, const fs::path& out,
         bool overwrite, bool rgb, int jobs, const std::string& calibration, double hand_scale,
         uint64_t random_hand, const std::string& hand, const std::string& palm, bool mirror) {
        synth::SynthOptions o;
        o.scene = scene, o.seed = seed, o.frames = frames, o.output = out;
        o.hand_scale = hand_scale, o.random_hand = random_hand, o.hand = hand, o.palm = palm;
        o.mirror = mirror;
        o.overwrite = overwrite, o.rgb = rgb, o.jobs = jobs, o.calibration = calibration;
        const synth::SynthSummary s = Interruptible([&] { return synth::RunSynth(o); });
        py::dict d;
        d["scene"] = s.scene, d["frames"] = s.frames, d["seconds"] = s.seconds;
        d["invalid_pixel_share"] = s.invalid_pixel_share, d["output"] = out;
        return d;
      },
      py::arg("scene"), py::arg("seed") = 1, py::arg("frames") = 0, py::arg("out"),
      py::arg("overwrite") = false, py::arg("rgb") = false, py::arg("jobs") = 0,
      py::arg("calibration") = "preset:kinect-synth", py::arg("hand_scale") = 0.0,
      py::arg("random_hand") = 0, py::arg("hand") = "right", py::arg("palm") = "toward",
      py::arg("mirror") = false,
      "Renders a synthetic recording with ground truth (as `depthgrasp synth`)");
  m.def("scenes", &synth::SequenceNames, "The synthetic scenes synth renders (and 'chessboard')");

  m.def(
      "calibrate",
      [](const fs::path& captures, const std::string& board, double square_mm,
         const std::string& layout, const std::optional<fs::path>& output, bool overwrite,
         const std::string& depth_model) {
        CalibrateOptions o;
        o.captures = captures, o.layout = layout, o.overwrite = overwrite;
        o.depth_model = depth_model;
        commands::ParseBoardSize(board, &o.board.cols, &o.board.rows);
        o.board.square_m = square_mm * 1e-3;
        // Without an output the calibration goes to a scratch folder and is read back.
        std::optional<fs::path> scratch;
        if (output) {
          o.output = *output;
        } else {
          scratch =
              fs::temp_directory_path() / ("depthgrasp-calibrate-" + std::to_string(::getpid()) +
                                           "-" + std::to_string(reinterpret_cast<uintptr_t>(&o)));
          fs::create_directories(*scratch);
          o.output = *scratch / "calibration.yaml";
        }
        struct Cleanup {
          std::optional<fs::path> dir;
          ~Cleanup() {
            std::error_code ec;
            if (dir) fs::remove_all(*dir, ec);
          }
        } cleanup{scratch};
        const auto [calib, report] = Interruptible([&] {
          const CalibrateReport r = RunCalibrate(o);
          return std::make_pair(o.layout == "images" ? Calibration{} : ReadCalibration(o.output),
                                r.ToJson());
        });
        return py::make_tuple(layout == "images" ? py::none() : py::cast(calib),
                              JsonToPython(report));
      },
      py::arg("captures"), py::arg("board") = "8x6", py::arg("square_mm") = 40.0,
      py::arg("layout") = "ir", py::arg("output") = py::none(), py::arg("overwrite") = false,
      py::arg("depth_model") = "inverse_disparity",
      "Calibrates from chessboard captures (as `depthgrasp calibrate`): (Calibration, report)");
}

}  // namespace
PYBIND11_MODULE(_core, m) {
  m.doc() =
      "depthgrasp: Kinect v1 depth recordings, calibration, hand tracking and grasp simulation";
  m.attr("__version__") = kVersion;
  // As the command does: frame buffers stay in the heap between frames.
  KeepFrameBuffersInHeap();

  // Errors: the library's classes, with its one-line located messages.
  // DataError is a ValueError (bad data) and an OSError (it comes from a file), so
  // that `except OSError` catches unreadable input; NotFoundError is also a
  // FileNotFoundError. Built with type() for the two bases pybind11's classes lack.
  auto make_error = [&m](const char* name, py::tuple bases, const char* doc) {
    py::dict ns;
    ns["__module__"] = "depthgrasp";
    ns["__doc__"] = doc;
    py::object cls = py::reinterpret_borrow<py::object>(reinterpret_cast<PyObject*>(&PyType_Type))(
        name, bases, ns);
    m.attr(name) = cls;
    return cls;
  };
  static py::object data_error = make_error(
      "DataError", py::make_tuple(py::handle(PyExc_ValueError), py::handle(PyExc_OSError)),
      "Bad input data; the message names the file, frame and byte");
  static py::object not_found =
      make_error("NotFoundError", py::make_tuple(data_error, py::handle(PyExc_FileNotFoundError)),
                 "A file or folder the input names does not exist");
  static py::object usage_error =
      make_error("UsageError", py::make_tuple(py::handle(PyExc_ValueError)),
                 "A bad argument; the message names it and what was expected");
  static py::object io_error = make_error("IoError", py::make_tuple(py::handle(PyExc_OSError)),
                                          "An output could not be written");
  py::register_exception_translator([](std::exception_ptr p) {
    // The library's messages name the command line's flags; here they are arguments.
    auto words = [](const char* what) {
      static const std::regex kFlag("--([a-z][a-z0-9-]*)(/-[a-zA-Z])?");
      std::string out;
      auto it = std::cregex_iterator(what, what + std::strlen(what), kFlag);
      const char* last = what;
      for (; it != std::cregex_iterator(); ++it) {
        out.append(last, what + it->position());
        std::string name = (*it)[1];
        std::replace(name.begin(), name.end(), '-', '_');
        out += name;
        last = what + it->position() + it->length();
      }
      out += last;
      return out;
    };
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Interrupted&) {
      PyErr_SetNone(PyExc_KeyboardInterrupt);
    } catch (const NotFoundError& e) {
      PyErr_SetString(not_found.ptr(), words(e.what()).c_str());
    } catch (const DataError& e) {
      PyErr_SetString(data_error.ptr(), words(e.what()).c_str());
    } catch (const UsageError& e) {
      PyErr_SetString(usage_error.ptr(), words(e.what()).c_str());
    } catch (const IoError& e) {
      PyErr_SetString(io_error.ptr(), e.what());
    }
  });

  BindRecordings(m);
  BindCameraAndDepthModel(m);
  BindCalibrationFile(m);
  BindBackProjector(m);
  BindTracking(m);
  BindSimulation(m);
  BindSynthAndCalibrate(m);
}
