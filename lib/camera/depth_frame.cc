#include "camera/depth_frame.h"

#include "camera/back_projector.h"

namespace depthgrasp {

const cv::Mat1f& DepthFrame::depth() const {
  if (z_.empty()) BackProjector::FrameToDepth(raw_, table_, &z_);
  return z_;
}

}  // namespace depthgrasp
