#include "io/frame_source.h"

#include <stdexcept>

namespace depthgrasp {

RawFrame FrameSource::Read(int64_t) const {
  throw std::logic_error(Describe() + ": random access is not supported by this source");
}

bool IndexedFrameSource::Next(RawFrame* frame) {
  if (cursor_ >= Count()) return false;
  const int64_t index = cursor_++;
  *frame = ReadChecked(index);
  return true;
}

RawFrame IndexedFrameSource::Read(int64_t index) const {
  if (index < 0 || index >= Count())
    throw std::logic_error(Describe() + ": frame " + std::to_string(index) + " out of range 0.." +
                           std::to_string(Count() - 1));
  return ReadChecked(index);
}

}  // namespace depthgrasp
