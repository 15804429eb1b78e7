#include "live/freenect_source.h"

#include <libfreenect.h>

#include <chrono>
#include <cmath>
#include <cstring>

#include "core/error.h"

namespace depthgrasp {
namespace {

// Frames held for a slow consumer; older ones are dropped (and counted).
constexpr size_t kQueueFrames = 4;

double HostSeconds() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace

FreenectSource::FreenectSource(const FreenectOptions& options) : options_(options) {
  if (freenect_init(&ctx_, nullptr) < 0)
    throw IoError("libfreenect: cannot initialise (is libusb usable?)");
  freenect_set_log_level(ctx_, FREENECT_LOG_ERROR);
  freenect_select_subdevices(
      ctx_, static_cast<freenect_device_flags>(FREENECT_DEVICE_MOTOR | FREENECT_DEVICE_CAMERA));
  const int n = freenect_num_devices(ctx_);
  if (n <= options_.device_index) {
    freenect_shutdown(ctx_);
    throw IoError("libfreenect: no Kinect found (" + std::to_string(n) + " connected, device " +
                  std::to_string(options_.device_index) +
                  " requested); plug one in or replay a recording through fakenect");
  }
  if (freenect_open_device(ctx_, &dev_, options_.device_index) < 0) {
    freenect_shutdown(ctx_);
    throw IoError("libfreenect: cannot open device " + std::to_string(options_.device_index) +
                  " (in use by another program, or no permission for its USB node)");
  }
  freenect_set_user(dev_, this);
  freenect_set_depth_mode(
      dev_, freenect_find_depth_mode(FREENECT_RESOLUTION_MEDIUM, FREENECT_DEPTH_11BIT));
  freenect_set_depth_callback(dev_, &FreenectSource::DepthCallback);
  if (options_.rgb) {
    freenect_set_video_mode(
        dev_, freenect_find_video_mode(FREENECT_RESOLUTION_MEDIUM, FREENECT_VIDEO_RGB));
    freenect_set_video_callback(dev_, &FreenectSource::VideoCallback);
  }
  if (freenect_start_depth(dev_) < 0 || (options_.rgb && freenect_start_video(dev_) < 0)) {
    freenect_close_device(dev_);
    freenect_shutdown(ctx_);
    throw IoError("libfreenect: cannot start the depth and video streams");
  }
  events_ = std::thread([this] { EventLoop(); });
}

FreenectSource::~FreenectSource() {
  Stop();
  if (dev_) {
    freenect_stop_depth(dev_);
    if (options_.rgb) freenect_stop_video(dev_);
    freenect_close_device(dev_);
  }
  if (ctx_) freenect_shutdown(ctx_);
}

void FreenectSource::Stop() {
  stop_ = true;
  ready_.notify_all();
  if (events_.joinable()) events_.join();
}

void FreenectSource::EventLoop() {
  auto last_tilt = std::chrono::steady_clock::now() - std::chrono::seconds(1);
  while (!stop_) {
    if (freenect_process_events(ctx_) < 0) {
      std::lock_guard<std::mutex> lock(mutex_);
      error_ =
          "libfreenect: the device stopped streaming (event processing failed: unplugged, or the "
          "end of a fakenect recording)";
      ready_.notify_all();
      return;
    }
    // The accelerometer is read here, outside the transfer callbacks (a control
    // transfer may not be issued from inside libusb's event handling).
    // At most every 30 ms: each read is a USB control transfer.
    const auto now = std::chrono::steady_clock::now();
    if (now - last_tilt < std::chrono::milliseconds(30)) continue;
    last_tilt = now;
    if (freenect_update_tilt_state(dev_) < 0) continue;
    if (const freenect_raw_tilt_state* t = freenect_get_tilt_state(dev_)) {
      if (t->accelerometer_x == 0 && t->accelerometer_y == 0 && t->accelerometer_z == 0) continue;
      AccelSample a;
      a.x = t->accelerometer_x;
      a.y = t->accelerometer_y;
      a.z = t->accelerometer_z;
      a.tilt_angle = t->tilt_angle;
      a.tilt_status = static_cast<int32_t>(t->tilt_status);
      std::lock_guard<std::mutex> lock(mutex_);
      latest_accel_ = a;
    }
  }
}

void FreenectSource::DepthCallback(freenect_device* dev, void* depth, uint32_t timestamp) {
  static_cast<FreenectSource*>(freenect_get_user(dev))
      ->OnDepth(static_cast<const uint16_t*>(depth), timestamp);
}

void FreenectSource::VideoCallback(freenect_device* dev, void* rgb, uint32_t timestamp) {
  static_cast<FreenectSource*>(freenect_get_user(dev))
      ->OnVideo(static_cast<const uint8_t*>(rgb), timestamp);
}

void FreenectSource::OnVideo(const uint8_t* rgb, uint32_t) {
  cv::Mat3b copy(kDepthHeight, kDepthWidth);
  std::memcpy(copy.data, rgb, static_cast<size_t>(kDepthWidth) * kDepthHeight * 3);
  std::lock_guard<std::mutex> lock(mutex_);
  latest_rgb_ = copy;
}

void FreenectSource::OnDepth(const uint16_t* depth, uint32_t timestamp) {
  RawFrame f;
  f.host_s = HostSeconds();
  f.device_ts = timestamp;
  f.encoding = DepthEncoding::kRaw11;
  f.depth.create(kDepthHeight, kDepthWidth);
  std::memcpy(f.depth.data, depth,
              static_cast<size_t>(kDepthWidth) * kDepthHeight * sizeof(uint16_t));
  // Frames the device skipped: gaps of whole frame periods in its clock.
  if (last_ts_) {
    const double delta = static_cast<double>(static_cast<uint32_t>(timestamp - *last_ts_));
    if (delta > 0) {
      if (ts_period_ == 0 || delta < 0.75 * ts_period_) ts_period_ = delta;
      const double frames = delta / ts_period_;
      // More than a second apart is a restart of the stream, not a gap.
      if (frames > 1.5 && frames < 30.0)
        dropped_device_ += static_cast<int64_t>(std::lround(frames)) - 1;
    }
  }
  last_ts_ = timestamp;
  std::lock_guard<std::mutex> lock(mutex_);
  f.rgb = latest_rgb_;
  f.accel = latest_accel_;
  if (f.accel) f.accel->host_s = f.host_s;
  ++received_;
  queue_.push_back(std::move(f));
  while (queue_.size() > kQueueFrames) {
    queue_.pop_front();
    ++dropped_queue_;
  }
  ready_.notify_one();
}

bool FreenectSource::Next(RawFrame* frame) {
  std::unique_lock<std::mutex> lock(mutex_);
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(options_.stall_timeout_s);
  while (queue_.empty() && error_.empty() && !stop_) {
    if (ready_.wait_until(lock, deadline) == std::cv_status::timeout && queue_.empty()) {
      char buf[160];
      std::snprintf(
          buf, sizeof buf,
          "libfreenect: no depth frame for %.1f s after frame %lld: the device stopped streaming",
          options_.stall_timeout_s, static_cast<long long>(received_ - 1));
      throw IoError(buf);
    }
  }
  if (!queue_.empty()) {
    *frame = std::move(queue_.front());
    queue_.pop_front();
    // Numbered as handed on, so frame N downstream (and in a --record folder)
    // is the N-th frame processed; a dropped one shows as a gap in device_ts.
    frame->index = delivered_++;
    return true;
  }
  if (!error_.empty()) throw IoError(error_);
  return false;
}

std::string FreenectSource::Describe() const {
  return "libfreenect device " + std::to_string(options_.device_index);
}

nlohmann::json FreenectSource::Metadata() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return {{"device_index", options_.device_index},
          {"received", received_},
          {"dropped_by_device", dropped_device_.load()},
          {"dropped_by_consumer", dropped_queue_.load()}};
}

}  // namespace depthgrasp
