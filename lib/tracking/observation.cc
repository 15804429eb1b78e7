#include "tracking/observation.h"

namespace depthgrasp {

const char* ToString(TrackStatus s) {
  switch (s) {
    case TrackStatus::kTracked:
      return "tracked";
    case TrackStatus::kCoasting:
      return "coasting";
    case TrackStatus::kPalm:
      return "palm";
    case TrackStatus::kLost:
      return "lost";
    case TrackStatus::kNoHand:
      return "no_hand";
  }
  return "?";
}

std::optional<TrackStatus> ParseTrackStatus(const std::string& text) {
  for (const TrackStatus s : kTrackStatuses)
    if (text == ToString(s)) return s;
  return std::nullopt;
}

}  // namespace depthgrasp
