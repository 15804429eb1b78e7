// The CSV readers: any table, read as track.csv (points, gesture input),
// ground truth (the evaluation) and gesture labels (the scoring).
#include "apps/gestures.h"
#include "camera/calibration.h"
#include "core/csv.h"
#include "fuzz_util.h"
#include "tracking/evaluation.h"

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
    std::vector<ErrorRow> rows;
    EvaluateTrack(t, t, calib.depth_camera, &rows);
  });
  return 0;
}
