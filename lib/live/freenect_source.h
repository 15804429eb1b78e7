// FreenectSource: a Kinect v1 streaming through libfreenect's asynchronous API
// (11-bit depth and RGB at 30 Hz, accelerometer), behind the same FrameSource
// interface the recording readers implement, so `track`, `simulate` and the
// live loop consume a device exactly as they consume a recording. Debian's
// fakenect library stands in for a device when it replaces libfreenect.so
// (LD_LIBRARY_PATH=/usr/lib/x86_64-linux-gnu/fakenect FAKENECT_PATH=REC).
#pragma once

#include <atomic>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <thread>

#include "io/frame_source.h"

typedef struct _freenect_context freenect_context;
typedef struct _freenect_device freenect_device;

namespace depthgrasp {

struct FreenectOptions {
  int device_index = 0;
  bool rgb = true;               // also stream RGB (attached to the depth frame that follows it)
  double stall_timeout_s = 3.0;  // no depth frame for this long: the device stopped streaming
};

class FreenectSource : public FrameSource {
 public:
  // Throws IoError when no device is connected or it cannot be opened.
  explicit FreenectSource(const FreenectOptions& options);
  ~FreenectSource() override;
  FreenectSource(const FreenectSource&) = delete;
  FreenectSource& operator=(const FreenectSource&) = delete;

  std::string Describe() const override;
  std::string Format() const override { return "libfreenect"; }
  // Blocks until the next depth frame. Throws IoError when the device stops
  // streaming (no frame within stall_timeout_s) or libfreenect reports an error;
  // returns false after Stop().
  bool Next(RawFrame* frame) override;
  nlohmann::json Metadata() const override;

  void Stop();
  // Frames the device never delivered (gaps in its 30 Hz timestamps) and frames
  // this side discarded because the consumer fell behind.
  int64_t dropped_by_device() const { return dropped_device_; }
  int64_t dropped_by_consumer() const { return dropped_queue_; }

 private:
  static void DepthCallback(freenect_device* dev, void* depth, uint32_t timestamp);
  static void VideoCallback(freenect_device* dev, void* rgb, uint32_t timestamp);
  void OnDepth(const uint16_t* depth, uint32_t timestamp);
  void OnVideo(const uint8_t* rgb, uint32_t timestamp);
  void EventLoop();

  FreenectOptions options_;
  freenect_context* ctx_ = nullptr;
  freenect_device* dev_ = nullptr;
  std::thread events_;
  std::atomic<bool> stop_{false};
  mutable std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<RawFrame> queue_;
  cv::Mat3b latest_rgb_;
  std::optional<AccelSample> latest_accel_;
  std::string error_;
  int64_t received_ = 0;   // frames the device delivered
  int64_t delivered_ = 0;  // frames handed on by Next(): their numbers
  std::atomic<int64_t> dropped_device_{0}, dropped_queue_{0};
  std::optional<uint32_t> last_ts_;
  double ts_period_ = 0;  // device ticks per frame, learned from the stream
};

}  // namespace depthgrasp
