// The CSV readers: any table, read as track.csv (points, gesture input),
// ground truth (the evaluation), gesture labels (the scoring) and 2D pixel
// labels (evaluate --labels, scored against the table as a track).
#include "apps/gestures.h"
#include "camera/calibration.h"
#include "core/csv.h"
#include "fuzz_util.h"
#include "tracking/evaluation.h"
#include "tracking/labels.h"

using namespace depthgrasp;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = fuzz::Scratch() / "table.csv";
  fuzz::WriteFile(path, data, size);
  fuzz::Guard([&] {
    const CsvTable t = CsvTable::Read(path);
    for (size_t r = 0; r < t.rows(); ++r) {
      for (size_t c = 0; c < t.header().size(); ++c) t.Number(r, static_cast<int>(c));
      t.Point3(r, "thumb_tip");
    }
    if (t.Has("palm_center_x") && t.Has("t_s") && t.Has("frame") && t.Has("device_ts"))
      for (size_t r = 0; r < t.rows(); ++r) GestureInputFrom(t, r);
    if (t.Has("start_frame")) ScoreGestures({}, t, 300, 30.0);
    static const Calibration calib = PresetCalibration("paper");
    if (t.Has("point")) {
      const PixelLabels labels = PixelLabels::Read(path);
      std::string gt;
      ScoreLabels(
          t, labels, calib.depth_camera, [](int64_t) { return cv::Mat1f(480, 640, 0.7f); }, &gt);
    }
    std::vector<ErrorRow> rows;
    EvaluateTrack(t, t, calib.depth_camera, &rows);
  });
  return 0;
}
