#include "io/rosbag_source.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <mutex>

#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>

#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/media.h"
#include "io/png_source.h"
#include "io/tum.h"

namespace fs = std::filesystem;

namespace depthgrasp {

namespace {

constexpr const char* kImageType = "sensor_msgs/Image";
constexpr const char* kCompressedType = "sensor_msgs/CompressedImage";
constexpr const char* kInfoType = "sensor_msgs/CameraInfo";

bool IsDepthEncoding(const std::string& e) { return e == "16UC1" || e == "mono16" || e == "32FC1"; }
bool IsColourEncoding(const std::string& e) {
  return e == "rgb8" || e == "bgr8" || e == "rgba8" || e == "bgra8";
}

size_t CommonPrefix(const std::string& a, const std::string& b) {
  size_t n = 0;
  while (n < a.size() && n < b.size() && a[n] == b[n]) ++n;
  return n;
}

// "/camera/depth/image_raw/compressedDepth" -> "/camera/depth".
std::string CameraNamespace(std::string topic) {
  for (const char* suffix : {"/compressedDepth", "/compressed"})
    if (topic.size() > std::strlen(suffix) &&
        topic.compare(topic.size() - std::strlen(suffix), std::string::npos, suffix) == 0)
      topic.resize(topic.size() - std::strlen(suffix));
  const size_t slash = topic.rfind('/');
  return slash == std::string::npos ? std::string() : topic.substr(0, slash);
}

// The message as T; a message whose definition differs from T's (another md5sum) is bad data.
template <typename T>
boost::shared_ptr<T> Get(const rosbag::MessageInstance& msg, const std::string& where) {
  boost::shared_ptr<T> p = msg.instantiate<T>();
  if (!p)
    throw DataError({where}, "topic " + msg.getTopic() + ": message of type " + msg.getDataType() +
                                 " does not match " + ros::message_traits::DataType<T>::value() +
                                 " (md5sum " + msg.getMD5Sum() + ")");
  return p;
}

std::string AsString(const std::vector<uint8_t>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size());
}

// The messages of an image topic (sensor_msgs/Image or CompressedImage) and
// their header stamps, in seconds.
std::vector<double> ReadImageTopic(const rosbag::Bag& bag, const std::string& topic,
                                   const std::string& type, const std::string& where,
                                   std::vector<rosbag::MessageInstance>* msgs) {
  std::vector<double> stamps;
  rosbag::View view(bag, rosbag::TopicQuery(topic));
  for (const rosbag::MessageInstance& msg : view) {
    msgs->push_back(msg);
    stamps.push_back(type == kImageType
                         ? Get<sensor_msgs::Image>(msg, where)->header.stamp.toSec()
                         : Get<sensor_msgs::CompressedImage>(msg, where)->header.stamp.toSec());
  }
  return stamps;
}

// The first sensor_msgs/CameraInfo of `topic` as the depth camera: K, D, size.
std::optional<SensorIntrinsics> ReadCameraInfo(const rosbag::Bag& bag, const std::string& topic,
                                               const std::string& where) {
  rosbag::View view(bag, rosbag::TopicQuery(topic));
  for (const rosbag::MessageInstance& msg : view) {
    const auto info = Get<sensor_msgs::CameraInfo>(msg, where);
    SensorIntrinsics in;
    in.width = static_cast<int>(info->width);
    in.height = static_cast<int>(info->height);
    in.fx = info->K[0], in.cx = info->K[2], in.fy = info->K[4], in.cy = info->K[5];
    for (size_t k = 0; k < 5 && k < info->D.size(); ++k) in.distortion[k] = info->D[k];
    in.source = "camera_info on " + topic;
    if (in.fx > 0 && in.fy > 0) return in;
    return std::nullopt;
  }
  return std::nullopt;
}

}  // namespace

RawFrame DecodeDepthImage(const std::string& encoding, uint32_t width, uint32_t height,
                          uint32_t step, bool big_endian, const std::string& data,
                          const std::string& where) {
  if (!IsDepthEncoding(encoding))
    throw DataError({where}, "image encoding '" + encoding.substr(0, 40) +
                                 "' is not depth (expected 16UC1 or mono16 in mm, 32FC1 in m)");
  const bool metres = encoding == "32FC1";
  const uint64_t bpp = metres ? 4 : 2;
  if (width == 0 || height == 0 || width > 8192 || height > 8192)
    throw DataError({where}, "image is " + std::to_string(width) + "x" + std::to_string(height) +
                                 ", expected a size of 1..8192 per side");
  if (step < width * bpp || static_cast<uint64_t>(step) * height != data.size())
    throw DataError({where}, "data holds " + std::to_string(data.size()) + " bytes, expected " +
                                 std::to_string(height) + " rows of step " + std::to_string(step) +
                                 " >= " + std::to_string(width * bpp));
  RawFrame f;
  const int w = static_cast<int>(width), h = static_cast<int>(height);
  auto swap_rows = [&](cv::Mat& m) {
    if (!big_endian) return;
    for (int v = 0; v < h; ++v) {
      auto* p = m.ptr<uint8_t>(v);
      for (int u = 0; u < w; ++u) std::reverse(p + u * bpp, p + (u + 1) * bpp);
    }
  };
  if (metres) {
    f.encoding = DepthEncoding::kMetres;
    f.depth_m.create(h, w);
    for (int v = 0; v < h; ++v)
      std::memcpy(f.depth_m.ptr(v), data.data() + size_t(v) * step, w * 4);
    cv::Mat m = f.depth_m;
    swap_rows(m);
  } else {
    f.encoding = DepthEncoding::kMetric;
    f.metres_per_unit = 1e-3;
    f.depth.create(h, w);
    for (int v = 0; v < h; ++v) std::memcpy(f.depth.ptr(v), data.data() + size_t(v) * step, w * 2);
    cv::Mat m = f.depth;
    swap_rows(m);
  }
  return f;
}

RawFrame DecodeCompressedDepth(const std::string& format, const std::string& data,
                               const std::string& where) {
  // format: "16UC1; compressedDepth" or "32FC1; compressedDepth png" (image_transport).
  const std::string encoding = format.substr(0, format.find(';'));
  if (format.find("compressedDepth") == std::string::npos)
    throw DataError(
        {where}, "compressed image format '" + format.substr(0, 60) + "' is not compressedDepth");
  if (format.find("rvl") != std::string::npos)
    throw DataError({where}, "compressedDepth 'rvl' is not supported (expected png)");
  if (encoding != "16UC1" && encoding != "32FC1")
    throw DataError({where},
                    "compressedDepth of '" + encoding.substr(0, 40) + "': expected 16UC1 or 32FC1");
  constexpr size_t kHeader = 12;  // int32 format, float depthParam[2]
  if (data.size() <= kHeader)
    throw DataError({where}, "compressedDepth payload of " + std::to_string(data.size()) +
                                 " bytes, expected a 12-byte header and a PNG");
  float quant[2];
  std::memcpy(quant, data.data() + 4, sizeof quant);
  // The PNG's IHDR before any decoder sees it: a declared size would be allocated.
  const auto header = ParsePngHeader(reinterpret_cast<const unsigned char*>(data.data() + kHeader),
                                     data.size() - kHeader);
  if (!header)
    throw DataError({where, std::nullopt, static_cast<int64_t>(kHeader)},
                    "compressedDepth payload holds no PNG after its 12-byte header");
  if (header->width == 0 || header->height == 0 || header->width > 8192 || header->height > 8192 ||
      header->bit_depth != 16 || header->colour_type != 0)
    throw DataError({where, std::nullopt, static_cast<int64_t>(kHeader) + 16},
                    "compressedDepth PNG is " + std::to_string(header->width) + "x" +
                        std::to_string(header->height) + " at bit depth " +
                        std::to_string(header->bit_depth) + ", colour type " +
                        std::to_string(header->colour_type) +
                        "; expected 16-bit single-channel, up to 8192 per side");
  const cv::Mat png = media::DecodeImage(data.substr(kHeader), media::ImageMode::kGrayAnyDepth);
  if (png.empty() || png.type() != CV_16UC1)
    throw DataError({where, std::nullopt, static_cast<int64_t>(kHeader)},
                    "compressedDepth payload is not a 16-bit PNG");
  RawFrame f;
  if (encoding == "16UC1") {
    f.encoding = DepthEncoding::kMetric;
    f.metres_per_unit = 1e-3;
    f.depth = png;
    return f;
  }
  if (!std::isfinite(quant[0]) || !std::isfinite(quant[1]))
    throw DataError({where, std::nullopt, 4}, "compressedDepth quantisation is not finite");
  f.encoding = DepthEncoding::kMetres;
  f.depth_m.create(png.rows, png.cols);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < png.rows; ++v) {
    const uint16_t* in = png.ptr<uint16_t>(v);
    float* out = f.depth_m.ptr<float>(v);
    for (int u = 0; u < png.cols; ++u)
      out[u] = in[u] ? quant[0] / (static_cast<float>(in[u]) - quant[1]) : nan;
  }
  return f;
}

struct RosbagSource::Impl {
  fs::path path;
  Options options;
  mutable std::mutex mutex;  // rosbag::Bag reads by seeking one file
  rosbag::Bag bag;
  std::string topic, datatype, rgb_topic, rgb_datatype, info_topic;
  std::vector<rosbag::MessageInstance> depth_msgs, rgb_msgs;
  std::vector<double> depth_stamps;
  std::vector<int> rgb_of_depth;
  std::optional<SensorIntrinsics> intrinsics;
  std::string stamps = "header stamps (seconds)";

  std::string Where(int64_t index) const {
    return path.string() + ": topic " + topic + ": message " + std::to_string(index);
  }
  // The calibration from the camera_info beside the depth topic, else the one
  // nearest it in the topic tree.
  void ReadCameraInfoNearest(const std::vector<std::string>& infos) {
    const std::string ns = CameraNamespace(topic);
    size_t best = 0;
    for (const auto& t : infos) {
      const size_t p = t == ns + "/camera_info" ? std::string::npos : CommonPrefix(t, ns);
      if (info_topic.empty() || p > best) info_topic = t, best = p;
    }
    if (info_topic.empty()) return;
    intrinsics = ReadCameraInfo(bag, info_topic, path.string());
    if (intrinsics)
      intrinsics->registered_to_rgb = topic.find("depth_registered") != std::string::npos;
  }
  // Colour from the colour topic nearest the depth topic, each depth image
  // paired with the colour image nearest in time.
  void PairColour(const std::vector<std::pair<std::string, std::string>>& colour_topics) {
    size_t best_prefix = 0;
    for (const auto& [t, type] : colour_topics)
      if (rgb_topic.empty() || CommonPrefix(t, topic) > best_prefix)
        rgb_topic = t, rgb_datatype = type, best_prefix = CommonPrefix(t, topic);
    const std::vector<double> rgb_stamps =
        ReadImageTopic(bag, rgb_topic, rgb_datatype, path.string(), &rgb_msgs);
    rgb_of_depth = AssociateByTime(depth_stamps, rgb_stamps, kTumMaxAssociationS);
  }
};

RosbagSource::RosbagSource(const fs::path& bag, Options options) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.path = bag;
  m.options = options;
  try {
    m.bag.open(bag.string(), rosbag::bagmode::Read);
    rosbag::View all_topics(m.bag);
    // Topics by type; which image topics hold depth needs a look at one message.
    std::vector<std::pair<std::string, std::string>> images;  // topic, datatype
    std::vector<std::string> infos;
    for (const rosbag::ConnectionInfo* c : all_topics.getConnections()) {
      if (c->datatype == kImageType || c->datatype == kCompressedType)
        images.emplace_back(c->topic, c->datatype);
      if (c->datatype == kInfoType) infos.push_back(c->topic);
    }
    std::sort(images.begin(), images.end());
    images.erase(std::unique(images.begin(), images.end()), images.end());
    auto first_format = [&](const std::string& topic, const std::string& type) -> std::string {
      rosbag::View v(m.bag, rosbag::TopicQuery(topic));
      for (const rosbag::MessageInstance& msg : v) {
        if (type == kImageType) return Get<sensor_msgs::Image>(msg, bag.string())->encoding;
        return Get<sensor_msgs::CompressedImage>(msg, bag.string())->format;
      }
      return "";
    };
    std::vector<std::string> depth_topics, listed;
    std::vector<std::pair<std::string, std::string>> colour_topics;
    for (const auto& [topic, type] : images) {
      const std::string format = first_format(topic, type);
      listed.push_back(topic + " (" + type + ", " + format + ")");
      const bool depth = type == kImageType ? IsDepthEncoding(format)
                                            : format.find("compressedDepth") != std::string::npos;
      const bool colour = type == kImageType ? IsColourEncoding(format)
                                             : format.find("compressedDepth") == std::string::npos;
      if (depth) depth_topics.push_back(topic);
      if (colour) colour_topics.emplace_back(topic, type);
      if (topic == options.topic) m.datatype = type;
    }
    auto all = [&] {
      std::string s;
      for (const auto& t : listed) s += (s.empty() ? "" : ", ") + t;
      return s.empty() ? std::string("none") : s;
    };
    if (!options.topic.empty()) {
      if (m.datatype.empty())
        throw DataError({bag.string()},
                        "topic " + options.topic +
                            ": no image topic of that name (image topics: " + all() + ")");
      if (std::find(depth_topics.begin(), depth_topics.end(), options.topic) == depth_topics.end())
        throw DataError({bag.string()}, "topic " + options.topic +
                                            ": not a depth image (expected 16UC1, mono16, 32FC1 "
                                            "or compressedDepth; image topics: " +
                                            all() + ")");
      m.topic = options.topic;
    } else {
      if (depth_topics.empty())
        throw DataError({bag.string()},
                        "no depth image topic (expected sensor_msgs/Image 16UC1, mono16 or 32FC1, "
                        "or compressedDepth; image topics: " +
                            all() + ")");
      m.topic = depth_topics.front();
      for (const auto& [t, type] : images)
        if (t == m.topic) m.datatype = type;
    }
    m.depth_stamps = ReadImageTopic(m.bag, m.topic, m.datatype, bag.string(), &m.depth_msgs);
    if (m.depth_msgs.empty()) throw DataError({bag.string()}, "topic " + m.topic + ": no messages");
    // A recorder that leaves every header stamp at zero: the bag's receive times.
    if (std::all_of(m.depth_stamps.begin(), m.depth_stamps.end(),
                    [](double t) { return t == 0; })) {
      for (size_t i = 0; i < m.depth_msgs.size(); ++i)
        m.depth_stamps[i] = m.depth_msgs[i].getTime().toSec();
      m.stamps = "bag receive times (the header stamps are zero)";
    }
    m.ReadCameraInfoNearest(infos);
    if (options.load_rgb && !colour_topics.empty()) m.PairColour(colour_topics);
    m.rgb_of_depth.resize(m.depth_msgs.size(), -1);
  } catch (const rosbag::BagException& e) {
    throw DataError({bag.string()}, std::string("not a readable ROS1 bag: ") + e.what());
  } catch (const ros::Exception& e) {
    throw DataError({bag.string()}, std::string("cannot decode a message: ") + e.what());
  }
}

RosbagSource::~RosbagSource() = default;

int64_t RosbagSource::Count() const { return static_cast<int64_t>(impl_->depth_msgs.size()); }

std::string RosbagSource::Describe() const {
  return "ROS bag " + impl_->path.string() + " topic " + impl_->topic + " (" +
         std::to_string(impl_->depth_msgs.size()) + " frames)";
}

nlohmann::json RosbagSource::Metadata() const {
  const Impl& m = *impl_;
  nlohmann::json j{
      {"frames", m.depth_msgs.size()},
      {"topic", m.topic},
      {"datatype", m.datatype},
      {"timestamps", m.stamps},
      {"camera_info_topic", m.info_topic.empty() ? nlohmann::json() : nlohmann::json(m.info_topic)},
      {"rgb_topic", m.rgb_topic.empty() ? nlohmann::json() : nlohmann::json(m.rgb_topic)}};
  return j;
}

std::optional<SensorIntrinsics> RosbagSource::Intrinsics() const { return impl_->intrinsics; }

RawFrame RosbagSource::ReadChecked(int64_t index) const {
  const Impl& m = *impl_;
  const auto i = static_cast<size_t>(index);
  RawFrame f;
  std::string rgb_encoding, rgb_bytes, rgb_format;
  uint32_t rgb_w = 0, rgb_h = 0, rgb_step = 0;
  {
    std::lock_guard<std::mutex> lock(m.mutex);
    try {
      if (m.datatype == kImageType) {
        const auto img = Get<sensor_msgs::Image>(m.depth_msgs[i], m.path.string());
        f = DecodeDepthImage(img->encoding, img->width, img->height, img->step,
                             img->is_bigendian != 0, AsString(img->data), m.Where(index));
      } else {
        const auto img = Get<sensor_msgs::CompressedImage>(m.depth_msgs[i], m.path.string());
        f = DecodeCompressedDepth(img->format, AsString(img->data), m.Where(index));
      }
      if (const int j = m.rgb_of_depth[i]; j >= 0) {
        const auto& msg = m.rgb_msgs[static_cast<size_t>(j)];
        if (m.rgb_datatype == kImageType) {
          const auto img = Get<sensor_msgs::Image>(msg, m.path.string());
          rgb_encoding = img->encoding, rgb_w = img->width, rgb_h = img->height;
          rgb_step = img->step, rgb_bytes = AsString(img->data);
        } else {
          const auto img = Get<sensor_msgs::CompressedImage>(msg, m.path.string());
          rgb_format = img->format, rgb_bytes = AsString(img->data);
        }
      }
    } catch (const rosbag::BagException& e) {
      throw DataError({m.path.string(), index}, std::string("cannot read message: ") + e.what());
    } catch (const ros::Exception& e) {
      throw DataError({m.path.string(), index}, std::string("cannot decode message: ") + e.what());
    }
  }
  f.index = index;
  f.host_s = m.depth_stamps[i];
  f.device_ts = 0;  // no device clock: FrameClock follows the stamps
  f.depth_file = m.Where(index);
  if (!rgb_bytes.empty()) {
    const std::string where = m.path.string() + ": topic " + m.rgb_topic;
    cv::Mat rgb;
    if (!rgb_format.empty()) {
      const cv::Mat bgr = media::DecodeImage(rgb_bytes, media::ImageMode::kColor);
      if (bgr.empty()) throw DataError({where, index}, "cannot decode compressed colour image");
      cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    } else {
      const int ch = rgb_encoding.size() > 4 && rgb_encoding[3] == 'a' ? 4 : 3;
      if (rgb_step < rgb_w * ch || uint64_t(rgb_step) * rgb_h != rgb_bytes.size() || rgb_w == 0 ||
          rgb_w > 8192 || rgb_h > 8192)
        throw DataError({where, index},
                        "colour image data does not match its width, height and step");
      const cv::Mat src(static_cast<int>(rgb_h), static_cast<int>(rgb_w), CV_8UC(ch),
                        rgb_bytes.data(), rgb_step);
      const bool bgr = rgb_encoding[0] == 'b';
      const int code = ch == 4 ? (bgr ? cv::COLOR_BGRA2RGB : cv::COLOR_RGBA2RGB)
                               : (bgr ? cv::COLOR_BGR2RGB : -1);
      if (code < 0)
        rgb = src.clone();
      else
        cv::cvtColor(src, rgb, code);
    }
    f.rgb = rgb;
  }
  return f;
}

}  // namespace depthgrasp
