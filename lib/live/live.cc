#include "live/live.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <future>
#include <mutex>
#include <thread>

#include <opencv2/imgproc.hpp>

#include "core/check.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "core/media.h"
#include "core/output.h"
#include "core/progress.h"
#include "io/fakenect.h"

namespace fs = std::filesystem;

namespace depthgrasp {

bool LiveOptions::Check(std::string* error) const {
  OptionCheck c("live", error);
  c.Required("calibration", calibration)
      .Required("output", output.string())
      .Ge("frames", frames, static_cast<int64_t>(0))
      .Ge("duration_s", duration_s, 0.0)
      .Ge("decimation", decimation, 1)
      .Gt("stall_timeout_s", device.stall_timeout_s, 0.0)
      .That(record.empty() || fs::absolute(record) != fs::absolute(output), "record",
            record.string(), "must differ from output")
      .That(app.name.empty() || scenario.empty(), "scenario", scenario.string(),
            "a grasp scenario runs without an application (--app)")
      .Nested(c.ok() && tracker.Check(error))
      .Nested(c.ok() && app.Check(error));
  return c.ok();
}

nlohmann::json LiveOptions::ToJson() const {
  return {{"calibration", calibration},
          {"output", output.string()},
          {"scenario", scenario.string()},
          {"record", record.string()},
          {"udp", udp},
          {"headless", headless},
          {"realtime", realtime},
          {"frames", frames},
          {"duration_s", duration_s},
          {"decimation", decimation},
          {"tracker", tracker.ToJson()},
          {"app", app.ToJson()},
          {"device_index", device.device_index}};
}

nlohmann::json LiveSummary::ToJson() const {
  nlohmann::json j = {{"frames", frames},
                      {"seconds", seconds},
                      {"stopped_because", stopped_because},
                      {"dropped_by_device", dropped_by_device},
                      {"dropped_by_consumer", dropped_by_consumer},
                      {"track", track.ToJson()},
                      {"haptic_period_us",
                       {{"mean", period_mean_us},
                        {"std", period_std_us},
                        {"p99", period_p99_us},
                        {"max", period_max_us}}},
                      {"haptic_scheduling", OptionalJson(haptic_scheduling)}};
  if (simulate) j["simulate"] = simulate->ToJson();
  if (!app.is_null()) j["app"] = app;
  return j;
}

std::string LiveSummary::BriefReport() const {
  char buf[400];
  std::snprintf(buf, sizeof buf,
                "live: %lld frames in %.1f s (stopped: %s), dropped %lld by the device and %lld "
                "here; tracker %.2f ms median",
                static_cast<long long>(frames), seconds, stopped_because.c_str(),
                static_cast<long long>(dropped_by_device),
                static_cast<long long>(dropped_by_consumer), track.cpu_ms_median);
  std::string s = buf;
  if (simulate) {
    std::snprintf(buf, sizeof buf, "; haptic loop %lld steps, period %.0f +- %.0f us (p99 %.0f us)",
                  static_cast<long long>(simulate->steps), period_mean_us, period_std_us,
                  period_p99_us);
    s += buf;
  }
  if (!app_report.empty()) s += "\n" + app_report;
  return s;
}

namespace {

// The simulated scene seen through the depth camera: the cube's edges, each
// finger's device point (cross), proxy (circle) and force (arrow, 5 cm per N).
cv::Mat3b DrawSceneView(const PinholeCamera& cam, const haptics::BoxPose& box,
                        const haptics::ForceSample& s) {
  cv::Mat3b img(cam.height, cam.width, cv::Vec3b(40, 30, 30));
  auto px = [&](const cv::Vec3d& p) {
    const cv::Point2d q = cam.Project({p[0], p[1], std::max(p[2], 0.05)});
    return cv::Point(static_cast<int>(std::lround(q.x)), static_cast<int>(std::lround(q.y)));
  };
  cv::Vec3d corners[8];
  for (int i = 0; i < 8; ++i) {
    const cv::Vec3d l((i & 1 ? 1 : -1) * box.half_m[0], (i & 2 ? 1 : -1) * box.half_m[1],
                      (i & 4 ? 1 : -1) * box.half_m[2]);
    corners[i] = box.centre_m + box.R * l;
  }
  for (int i = 0; i < 8; ++i)
    for (int b : {1, 2, 4})
      if (!(i & b))
        cv::line(img, px(corners[i]), px(corners[i | b]), cv::Scalar(60, 200, 240), 2, cv::LINE_AA);
  const cv::Scalar colours[2] = {cv::Scalar(80, 80, 255),
                                 cv::Scalar(255, 160, 60)};  // thumb red, index blue (BGR)
  const char* names[2] = {"thumb", "index"};
  for (int f = 0; f < 2; ++f) {
    const haptics::FingerSample& g = s.fingers[static_cast<size_t>(f)];
    if (g.device_m == cv::Vec3d(0, 0, 0)) continue;
    cv::drawMarker(img, px(g.device_m), colours[f], cv::MARKER_CROSS, 14, 2);
    cv::circle(img, px(g.proxy_m), 9, colours[f], g.contact ? -1 : 2, cv::LINE_AA);
    if (g.contact)
      cv::arrowedLine(img, px(g.proxy_m), px(g.proxy_m + 0.05 * g.force_n),
                      cv::Scalar(255, 255, 255), 2, cv::LINE_AA);
    char buf[80];
    std::snprintf(buf, sizeof buf, "%s %.2f N%s", names[f], cv::norm(g.force_n),
                  g.contact ? " contact" : "");
    cv::putText(img, buf, {10, 24 + 22 * f}, cv::FONT_HERSHEY_SIMPLEX, 0.6, colours[f], 2);
  }
  char t[64];
  std::snprintf(t, sizeof t, "simulation t = %.2f s", s.t_s);
  cv::putText(img, t, {10, cam.height - 12}, cv::FONT_HERSHEY_SIMPLEX, 0.6,
              cv::Scalar(220, 220, 220), 1);
  return img;
}

// A fingertip's filter state on the simulation's clock (from t0_s): track.csv
// records it exactly, so the driver sees what an offline replay of the file
// sees.
std::optional<PointState> Fingertip(const TrackFrame& f, const char* name, double t0_s) {
  const auto it = f.points.find(name);
  if (it == f.points.end() || !it->second.filtered) return std::nullopt;
  PointState s = *it->second.filtered;
  s.t_s -= t0_s;
  return s;
}

// The haptic side of a live run: a HapticDriver stepped every step_s on its own
// thread, fed from the tracking loop.
class HapticThread {
 public:
  HapticThread(const haptics::SimulationOptions& sim, const haptics::HapticOutputs& outputs,
               double t0_s, bool realtime)
      : driver_(sim, outputs), t0_s_(t0_s) {
    std::promise<haptics::Scheduling> scheduled;
    auto scheduling = scheduled.get_future();
    thread_ = std::thread(
        [this, step_s = sim.step_s, realtime, scheduled = std::move(scheduled)]() mutable {
          scheduled.set_value(realtime ? haptics::RequestRealtimeScheduling(kHapticPriority)
                                       : haptics::Scheduling{});
          try {
            periods_ = haptics::RunPeriodicLoop(step_s, stop_, [this] {
              std::lock_guard<std::mutex> lock(mutex_);
              driver_.Step();
            });
          } catch (...) {  // a sink that cannot write: reported to the tracking loop
            std::lock_guard<std::mutex> lock(mutex_);
            failure_ = std::current_exception();
          }
        });
    scheduling_ = scheduling.get();
  }
  ~HapticThread() { Stop(); }
  const haptics::Scheduling& scheduling() const { return scheduling_; }

  // Takes up a tracked frame's fingertips; returns the simulation time from
  // which they act. Rethrows a failure of the loop.
  double Measure(const TrackFrame& f) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (failure_) std::rethrow_exception(failure_);
    driver_.Measure(Fingertip(f, "thumb_tip", t0_s_), Fingertip(f, "index_tip", t0_s_));
    return driver_.time_s();
  }
  cv::Mat3b DrawScene(const PinholeCamera& camera) {
    std::lock_guard<std::mutex> lock(mutex_);
    return DrawSceneView(camera, driver_.simulation().CubePose(), driver_.last());
  }
  void Stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  // After Stop(): the summary, with the loop's wall time.
  haptics::GraspSummary Finish() {
    haptics::GraspSummary s = driver_.Finish();
    s.wall_s = 0;
    for (double p : periods_) s.wall_s += p;
    return s;
  }
  const std::vector<double>& periods() const { return periods_; }

 private:
  haptics::HapticDriver driver_;
  double t0_s_;
  std::mutex mutex_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  std::exception_ptr failure_;
  std::vector<double> periods_;
  haptics::Scheduling scheduling_;
  // Above the kernel's threaded interrupts (50) and below its watchdogs (99).
  static constexpr int kHapticPriority = 80;
};

// What a live run writes: its output folder and, with --record, a recording.
struct LiveOutputs {
  LiveOutputs(const LiveOptions& o) : out(o.output, o.overwrite) {
    if (o.record.empty()) return;
    rec_dir = std::make_unique<StagedOutputDir>(o.record, o.overwrite);
    recorder = std::make_unique<FakenectWriter>(rec_dir->staging());
  }
  StagedOutputDir out;
  std::unique_ptr<StagedOutputDir> rec_dir;
  std::unique_ptr<FakenectWriter> recorder;
};

const char kWindow[] = "depthgrasp live";

// Whether a window can open: without a display (over ssh, in a batch job)
// GUI toolkits abort the process, so the run goes on without one and says so.
bool DisplayForWindow() {
  const char* x11 = std::getenv("DISPLAY");
  const char* wayland = std::getenv("WAYLAND_DISPLAY");
  if ((x11 && *x11) || (wayland && *wayland)) return true;
  std::fprintf(stderr,
               "live: no display (DISPLAY is not set): running without a window, as "
               "--headless does\n");
  return false;
}

// The window's image: the tracking overlay beside the simulated scene or the
// application's view.
cv::Mat3b WindowImage(const TrackSession& session, HapticThread* haptics, const AppRun* app,
                      const PinholeCamera& camera) {
  cv::Mat3b right;
  if (app)
    right = app->View(camera);
  else if (haptics)
    right = haptics->DrawScene(camera);
  else
    right = DrawSceneView(camera, haptics::BoxPose{{0, 0, -1}, cv::Matx33d::eye(), {0, 0, 0}}, {});
  const cv::Mat3b& left = session.overlay();
  if (right.rows != left.rows) {
    cv::Mat3b scaled;
    cv::resize(right, scaled,
               {std::max(1, right.cols * left.rows / std::max(1, right.rows)), left.rows});
    right = scaled;
  }
  cv::Mat3b both;
  cv::hconcat(left, right, both);
  return both;
}

// Why the loop should stop before the next frame, or nothing.
std::optional<std::string> LimitReached(const LiveOptions& o, int64_t frames,
                                        std::chrono::steady_clock::time_point wall0) {
  if (o.frames > 0 && frames >= o.frames) return "frames";
  if (o.duration_s > 0 &&
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count() >=
          o.duration_s)
    return "duration";
  return std::nullopt;
}

// Writes what the run received, whatever ended it.
void WriteLiveOutputs(const LiveOptions& o, const Calibration& calib,
                      const std::optional<haptics::SimulationOptions>& sim,
                      const nlohmann::json& source, const LiveSummary& summary,
                      const std::vector<double>& periods, LiveOutputs* outputs) {
  const fs::path dir = outputs->out.staging();
  if (summary.simulate) {
    std::ofstream loop(dir / "loop_timing.csv");
    loop << "step,period_us\n";
    for (size_t i = 0; i < periods.size(); ++i) loop << i << "," << 1e6 * periods[i] << "\n";
    if (!loop) throw IoError((dir / "loop_timing.csv").string() + ": write failed");
  }
  WriteCalibration(dir / "calibration.yaml", calib);
  nlohmann::json j = SummaryHeader("live", o.ToJson());
  j["source"] = source;
  j["summary"] = summary.ToJson();
  if (sim) j["simulation"] = sim->ToJson();
  WriteJsonAtomic(dir / "summary.json", j);
  outputs->out.Commit();
  if (outputs->recorder) {
    outputs->recorder->Close();
    WriteCalibration(outputs->rec_dir->staging() / "calibration.yaml", calib);
    outputs->rec_dir->Commit();
  }
}

// After the haptic loop stopped: its summary and period statistics.
void SummariseHaptics(HapticThread* haptics, const std::string& gravity_source,
                      LiveSummary* summary) {
  summary->simulate = haptics->Finish();
  summary->simulate->gravity_source = gravity_source;
  const haptics::PeriodStatistics ps = haptics::SummarisePeriods(haptics->periods(), 1.1e-3);
  summary->period_mean_us = ps.mean_us, summary->period_std_us = ps.std_us;
  summary->period_p99_us = ps.p99_us, summary->period_max_us = ps.max_us;
}

// The application's files and summary; a link that took no more bytes is
// reported like a stalled device (the first failure wins).
void FinishApp(AppRun* app, const fs::path& dir, LiveSummary* summary,
               std::exception_ptr* failure) {
  try {
    summary->app = app->Finish(dir, summary->seconds, &summary->app_report);
  } catch (const std::exception& e) {
    if (!*failure) *failure = std::current_exception(), summary->stopped_because = e.what();
  }
}

// Ends the run as its failure asks: a device that stopped or a failing sink
// is reported with the frames written; Ctrl-C as Interrupted.
void RethrowFailure(const std::exception_ptr& failure, const LiveOptions& o, int64_t frames) {
  if (!failure) return;
  const std::string written = std::to_string(frames) + " frames written to " + o.output.string() +
                              (o.record.empty() ? "" : " and recorded in " + o.record.string());
  try {
    std::rethrow_exception(failure);
  } catch (const Interrupted&) {  // the outputs are kept, whatever was received
    throw Interrupted(written);
  } catch (const IoError& e) {
    if (frames == 0) throw;
    throw IoError(std::string(e.what()) + " (" + written + ")");
  }
}

// Opens the window before the stream starts, so that its set-up costs no frames.
void OpenLiveWindow(const PinholeCamera& depth_camera) {
  media::OpenWindow(kWindow);
  media::ShowInWindow(kWindow,
                      cv::Mat3b(depth_camera.height, 2 * depth_camera.width, cv::Vec3b(0, 0, 0)));
  media::WaitKey(1);
}

// Shows a frame's window image (`show`) and writes it to `png` (if named);
// true when the user closed the window (q or Esc).
bool ShowLiveWindow(const cv::Mat3b& image, bool show, const fs::path& png) {
  if (!png.empty() && !media::WriteImage(png, image))
    throw IoError(png.string() + ": cannot write PNG");
  if (!show) return false;
  media::ShowInWindow(kWindow, image);
  const int key = media::WaitKey(1);
  return key == 'q' || key == 27;
}

}  // namespace

LiveSummary RunLive(const LiveOptions& options) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(why);
  CheckOutputFree(options.output, options.overwrite);
  if (!options.record.empty()) CheckOutputFree(options.record, options.overwrite);
  const Calibration calib = LoadCalibration(options.calibration);
  LiveOptions o = options;  // with the tracker the application runs on (for the summary too)
  o.tracker = o.app.Tracker(o.tracker, calib);
  std::optional<haptics::SimulationOptions> sim;
  if (!o.scenario.empty()) sim = haptics::ReadScenario(o.scenario.string());
  if (!o.udp.empty())
    haptics::MakeUdpSink(o.udp);  // a bad address is a usage error before the device opens

  LiveOutputs outputs(o);
  // The application's serial link opens here, before the device: a bad port
  // is an error that costs no frames.
  std::unique_ptr<AppRun> app = AppRun::Make(o.app, calib, kKinectFps);
  TrackSession session(o.tracker, {}, calib, outputs.out.staging());
  const bool show = !o.headless && DisplayForWindow(), draw = show || !o.window_png.empty();
  if (show) OpenLiveWindow(calib.depth_camera);
  // The stream starts once everything downstream is ready for its first frame.
  FreenectSource source(o.device);
  const auto wall0 = std::chrono::steady_clock::now();
  std::unique_ptr<HapticThread> haptics;
  std::string gravity_source = "scenario";
  LiveSummary summary;
  Progress progress("live", o.frames);
  std::exception_ptr failure;
  RawFrame frame;
  try {
    while (true) {
      if (const auto limit = LimitReached(o, summary.frames, wall0)) {
        summary.stopped_because = *limit;
        break;
      }
      ThrowIfInterrupted();
      if (!source.Next(&frame)) {
        summary.stopped_because = "device closed";
        break;
      }
      // The haptic loop starts with the first frame that has an accelerometer
      // reading (for gravity), or the last frame searched for one.
      const bool start_haptics =
          sim && !haptics && (frame.accel || summary.frames + 1 >= kGravityFrames);
      const DepthFrame depth(frame, session.table());
      session.Process(depth, draw, [&](const TrackFrame& tf) -> std::optional<double> {
        if (start_haptics) {
          gravity_source = haptics::SetGravityFromAccelerometer(frame.accel, &*sim);
          haptics = std::make_unique<HapticThread>(
              *sim, haptics::HapticOutputs{outputs.out.staging(), o.decimation, o.udp}, tf.t_s,
              o.realtime);
          summary.haptic_scheduling = haptics->scheduling().description;
          if (o.realtime && !haptics->scheduling().realtime)
            std::fprintf(stderr, "live: --realtime: the haptic loop runs at %s\n",
                         summary.haptic_scheduling.c_str());
        }
        if (!haptics) return std::nullopt;
        return haptics->Measure(tf);
      });
      if (app) app->Add(depth, session.last(), session.tracker());
      if (outputs.recorder) outputs.recorder->AddFrame(frame);
      ++summary.frames;
      progress.Advance();
      if (!draw) continue;
      if (ShowLiveWindow(WindowImage(session, haptics.get(), app.get(), calib.depth_camera), show,
                         o.window_png)) {
        summary.stopped_because = "window closed";
        break;
      }
    }
  } catch (const Interrupted&) {
    summary.stopped_because = "interrupted";
    failure = std::current_exception();
  } catch (const std::exception& e) {  // the device stopped, a bad frame, a sink that failed
    summary.stopped_because = e.what();
    failure = std::current_exception();
  }
  progress.Finish();
  // Flush everything received so far, then report how the run ended.
  if (haptics) haptics->Stop();
  source.Stop();
  if (show) media::CloseWindows();
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  summary.dropped_by_device = source.dropped_by_device();
  summary.dropped_by_consumer = source.dropped_by_consumer();
  summary.track = session.Finish();
  summary.track.seconds = summary.seconds;
  if (haptics) SummariseHaptics(haptics.get(), gravity_source, &summary);
  if (app) FinishApp(app.get(), outputs.out.staging(), &summary, &failure);
  WriteLiveOutputs(o, calib, sim, source.Describe(), summary,
                   haptics ? haptics->periods() : std::vector<double>{}, &outputs);
  RethrowFailure(failure, o, summary.frames);
  return summary;
}

int64_t RunRecord(const RecordOptions& o) {
  std::string why;
  if (!OptionCheck("record", &why)
           .Required("output", o.output.string())
           .Ge("frames", o.frames, static_cast<int64_t>(0))
           .Ge("duration_s", o.duration_s, 0.0)
           .Finite("duration_s", o.duration_s)
           .Gt("stall_timeout_s", o.device.stall_timeout_s, 0.0)
           .ok())
    throw UsageError(why);
  CheckOutputFree(o.output, o.overwrite);
  std::optional<Calibration> calib;
  if (!o.calibration.empty()) calib = LoadCalibration(o.calibration);
  FreenectSource source(o.device);
  StagedOutputDir out(o.output, o.overwrite);
  FakenectWriter writer(out.staging());
  const auto wall0 = std::chrono::steady_clock::now();
  Progress progress("record", o.frames);
  std::exception_ptr failure;
  RawFrame frame;
  int64_t n = 0;
  try {
    while ((o.frames == 0 || n < o.frames) &&
           (o.duration_s == 0 ||
            std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count() <
                o.duration_s)) {
      ThrowIfInterrupted();
      if (!source.Next(&frame)) break;
      writer.AddFrame(frame);
      ++n;
      progress.Advance();
    }
  } catch (const Interrupted&) {
    failure = std::current_exception();
  } catch (const IoError&) {
    failure = std::current_exception();
  }
  progress.Finish();
  source.Stop();
  writer.Close();
  if (calib) WriteCalibration(out.staging() / "calibration.yaml", *calib);
  nlohmann::json j = SummaryHeader("record", {{"output", o.output.string()},
                                              {"calibration", o.calibration},
                                              {"frames", o.frames},
                                              {"duration_s", o.duration_s}});
  j["source"] = source.Describe();
  j["frames"] = n;
  j["device"] = source.Metadata();
  WriteJsonAtomic(out.staging() / "record.json", j);
  if (n > 0) out.Commit();
  if (failure) {
    try {
      std::rethrow_exception(failure);
    } catch (const Interrupted&) {
      if (n == 0) throw;
      throw Interrupted(std::to_string(n) + " frames recorded in " + o.output.string());
    }
  }
  return n;
}

}  // namespace depthgrasp
