// Reads an OpenEXR file's channels with OpenEXR itself, for the tests of the
// depth maps and clouds the library writes.
#pragma once

#include <cstddef>
#include <exception>
#include <filesystem>
#include <string>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <opencv2/core.hpp>

#include "core/error.h"

namespace depthgrasp::test {

// The channel `name` as a float image; DataError if the file has none.
inline cv::Mat1f ReadExrChannel(const std::filesystem::path& path, const std::string& name) {
  try {
    Imf::InputFile file(path.string().c_str());
    const Imath::Box2i dw = file.header().dataWindow();
    const int w = dw.max.x - dw.min.x + 1, h = dw.max.y - dw.min.y + 1;
    if (file.header().channels().findChannel(name) == nullptr)
      throw DataError({path.string()}, "no channel '" + name + "'");
    cv::Mat1f out(h, w);
    Imf::FrameBuffer fb;
    char* base =
        reinterpret_cast<char*>(out.ptr<float>(0)) -
        (static_cast<ptrdiff_t>(dw.min.x) + static_cast<ptrdiff_t>(dw.min.y) * w) * sizeof(float);
    fb.insert(name, Imf::Slice(Imf::FLOAT, base, sizeof(float), sizeof(float) * w));
    file.setFrameBuffer(fb);
    file.readPixels(dw.min.y, dw.max.y);
    return out;
  } catch (const DataError&) {
    throw;
  } catch (const std::exception& e) {
    throw DataError({path.string()}, std::string("OpenEXR could not read: ") + e.what());
  }
}

}  // namespace depthgrasp::test
