// One real frame's XYZ image written as each cloud format (io/cloud_writers,
// into a file on the build tree's filesystem, per iteration), and OpenEXR's
// lossless compressions on the same image: how far from binary PCD each format
// can come, and the cost of compression itself (OpenEXR 3.1's codecs, called
// directly with the writer's channel layout).
#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>

#include <unistd.h>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfOutputFile.h>

#include "camera/back_projector.h"
#include "camera/calibration.h"
#include "io/cloud_writers.h"
#include "office_frame.h"

namespace {

using namespace depthgrasp;
namespace fs = std::filesystem;

struct Fixture {
  cv::Mat3f xyz;
  std::string source;
  fs::path dir;
  Fixture() {
    const Calibration calib = PresetCalibration("paper");
    const cv::Mat1w raw = bench::OfficeFrame(calib, &source);
    BackProjector(calib.depth_camera).RawToXyz(raw, DepthTable(*calib.depth_model), &xyz);
    dir = fs::temp_directory_path() / ("depthgrasp-writer-bench-" + std::to_string(::getpid()));
    fs::create_directories(dir);
  }
  ~Fixture() { fs::remove_all(dir); }
};

const Fixture& Data() {
  static const Fixture f;
  return f;
}

// Each iteration writes a new file, as convert does (the last one removed
// untimed): rewriting a file in place makes ext4 start its writeback at close.
void Fresh(benchmark::State& state, const fs::path& file) {
  state.PauseTiming();
  fs::remove(file);
  state.ResumeTiming();
}

void Finish(benchmark::State& state, const fs::path& file) {
  const auto bytes = static_cast<int64_t>(fs::file_size(file));
  state.SetBytesProcessed(state.iterations() * bytes);
  state.counters["file_MB"] = static_cast<double>(bytes) / 1e6;
  state.SetLabel(Data().source);
}

void WriteAs(benchmark::State& state, CloudFormat format, bool organized, bool exr_zip) {
  const Fixture& d = Data();
  const fs::path file = d.dir / (std::string("c") + Extension(format));
  for (auto _ : state) {
    Fresh(state, file);
    const CloudStats st = WriteCloud(file, format, d.xyz, cv::Mat3b(), {organized, true, exr_zip});
    benchmark::DoNotOptimize(st.valid);
  }
  Finish(state, file);
}

void BM_WriteCloud_PcdOrganized(benchmark::State& s) { WriteAs(s, CloudFormat::kPcd, true, false); }
void BM_WriteCloud_Pcd(benchmark::State& s) { WriteAs(s, CloudFormat::kPcd, false, false); }
void BM_WriteCloud_PlyOrganized(benchmark::State& s) { WriteAs(s, CloudFormat::kPly, true, false); }
void BM_WriteCloud_ExrNone(benchmark::State& s) { WriteAs(s, CloudFormat::kExr, true, false); }
void BM_WriteCloud_ExrZip(benchmark::State& s) { WriteAs(s, CloudFormat::kExr, true, true); }
BENCHMARK(BM_WriteCloud_PcdOrganized)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WriteCloud_Pcd)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WriteCloud_PlyOrganized)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WriteCloud_ExrNone)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WriteCloud_ExrZip)->Unit(benchmark::kMillisecond);

// OpenEXR's own file writer with the writer's three float channels (X, Y,
// Z from the interleaved image) and each lossless compression.
void BM_OpenExr(benchmark::State& state, Imf::Compression compression, int zip_level) {
  const Fixture& d = Data();
  const fs::path file = d.dir / "openexr.exr";
  const int w = d.xyz.cols, h = d.xyz.rows;
  const char* base = reinterpret_cast<const char*>(d.xyz.ptr<cv::Vec3f>(0));
  const size_t xs = sizeof(cv::Vec3f), ys = xs * static_cast<size_t>(w);
  for (auto _ : state) {
    Fresh(state, file);
    Imf::Header header(w, h);
    for (const char* name : {"X", "Y", "Z"})
      header.channels().insert(name, Imf::Channel(Imf::FLOAT));
    header.compression() = compression;
    if (zip_level > 0) header.zipCompressionLevel() = zip_level;
    Imf::FrameBuffer fb;
    fb.insert("X", Imf::Slice(Imf::FLOAT, const_cast<char*>(base), xs, ys));
    fb.insert("Y", Imf::Slice(Imf::FLOAT, const_cast<char*>(base + 4), xs, ys));
    fb.insert("Z", Imf::Slice(Imf::FLOAT, const_cast<char*>(base + 8), xs, ys));
    Imf::OutputFile out(file.c_str(), header);
    out.setFrameBuffer(fb);
    out.writePixels(h);
  }
  Finish(state, file);
}
BENCHMARK_CAPTURE(BM_OpenExr, none, Imf::NO_COMPRESSION, 0)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OpenExr, rle, Imf::RLE_COMPRESSION, 0)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OpenExr, zips_level1, Imf::ZIPS_COMPRESSION, 1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OpenExr, zip_level1, Imf::ZIP_COMPRESSION, 1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OpenExr, zip_level6, Imf::ZIP_COMPRESSION, 6)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OpenExr, piz, Imf::PIZ_COMPRESSION, 0)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
