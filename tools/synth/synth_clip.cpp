// mien-synth-clip: renders an emulated-camera script (synth:SCRIPT) to a video
// file and/or numbered PNGs, and writes its ground truth as JSON lines in the
// recording format (firmware/core/wire/recording.h), one line per frame; or,
// with --stream, the grey frames and their truth to its standard output
// (drivers/camera/synth_stream.h), which is how mien-device's synth: camera
// gets them without linking the renderer.

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <string>
#include <vector>

#include "camera/synth_source.h"
#include "camera/synth_stream.h"
#include "render/frame_output.h"
#include "wire/recording.h"

namespace {

const char* kUsage =
    "usage: mien-synth-clip --script SCRIPT [--video OUT.avi] [--png DIR] [--truth OUT.jsonl]\n"
    "                       [--avatar PATH] [--grey] [--check] [--stream]\n"
    "  --script SCRIPT  a script file or a bundled name (config/scripts/NAME.toml)\n"
    "  --video PATH     an MJPG .avi at the script's frame rate\n"
    "  --png DIR        DIR/frame_000000.png, ...\n"
    "  --truth PATH     ground truth, one JSON line per frame (seq, t_us, states, au, pose)\n"
    "  --avatar PATH    draw another .glb (default: config/avatars/human.glb)\n"
    "  --grey           write the grey frames the device sees (default: colour)\n"
    "  --check          only parse the script and print what it is\n"
    "  --stream         the grey frames and their truth on standard output, for\n"
    "                   mien-device --camera synth:SCRIPT (drivers/camera/synth_stream.h)\n";

[[noreturn]] void usage(const std::string& m) {
  std::fprintf(stderr, "mien-synth-clip: %s\n(run mien-synth-clip --help for usage)\n", m.c_str());
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
  std::string script, video, png, truth, avatar;
  bool grey = false, check = false, stream = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage(a + " needs a value");
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (a == "--script") {
      script = value();
    } else if (a == "--video") {
      video = value();
    } else if (a == "--png") {
      png = value();
    } else if (a == "--truth") {
      truth = value();
    } else if (a == "--avatar") {
      avatar = value();
    } else if (a == "--grey") {
      grey = true;
    } else if (a == "--check") {
      check = true;
    } else if (a == "--stream") {
      stream = true;
    } else {
      usage("unknown argument '" + a + "'");
    }
  }
  if (script.empty()) usage("--script is required");
  if (check) {
    try {
      const auto s = mien::synth::loadScript(
          mien::synth::resolveScriptPath(script, mien::synth::defaultScriptDir()));
      std::printf("%s: %d frames at %g fps (%dx%d), %zu keys%s%s\n", s.origin.c_str(), s.frameCount,
                  s.fps, s.width, s.height, s.keys.size(), s.description.empty() ? "" : ": ",
                  s.description.c_str());
      return 0;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "mien-synth-clip: %s\n", e.what());
      return 1;
    }
  }
  if (video.empty() && png.empty() && truth.empty() && !stream) {
    usage("give --video, --png, --truth or --stream");
  }

  std::string error;
  auto source = mien::synth::SynthSource::open(script, error, avatar);
  if (!source) {
    std::fprintf(stderr, "mien-synth-clip: %s\n", error.c_str());
    return 1;
  }
  std::vector<std::unique_ptr<mien::render::FrameWriter>> writers;
  if (!video.empty()) writers.push_back(mien::render::openVideoFile(video, source->fps(), error));
  if (!png.empty() && (writers.empty() || writers.back())) {
    writers.push_back(mien::render::openPngFolder(png, error));
  }
  for (const auto& w : writers) {
    if (!w) {
      std::fprintf(stderr, "mien-synth-clip: %s\n", error.c_str());
      return 1;
    }
  }
  std::ofstream truthFile;
  if (!truth.empty()) {
    truthFile.open(truth, std::ios::trunc);
    if (!truthFile) {
      std::fprintf(stderr, "mien-synth-clip: cannot write %s\n", truth.c_str());
      return 1;
    }
  }
  const int w = source->script().width, h = source->script().height;
  if (stream) {
    const mien::synth::StreamHeader header{uint32_t(w), uint32_t(h),
                                           uint32_t(source->script().frameCount), source->fps(),
                                           source->describe()};
    if (!mien::synth::writeStreamHeader(stdout, header)) return 1;  // the reader has gone
  }
  std::vector<uint8_t> greyRgb(grey ? std::size_t(w) * std::size_t(h) * 3 : 0);
  std::string line;
  mien::Frame frame;
  long long n = 0;
  while (source->next(frame) == mien::FrameStatus::Ok) {
    std::span<const uint8_t> rgb = source->rgb();
    if (grey) {
      for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
          const std::size_t k = std::size_t(y) * std::size_t(w) + std::size_t(x);
          greyRgb[3 * k] = greyRgb[3 * k + 1] = greyRgb[3 * k + 2] = frame.grey.at(x, y);
        }
      }
      rgb = greyRgb;
    }
    for (const auto& wr : writers) {
      if (!wr->write(rgb, w, h)) {
        std::fprintf(stderr, "mien-synth-clip: cannot write %s\n", wr->describe().c_str());
        return 1;
      }
    }
    if (stream) {
      const std::span<const uint8_t> g(frame.grey.data, std::size_t(w) * std::size_t(h));
      if (frame.grey.stride != w ||
          !mien::synth::writeStreamFrame(stdout, frame.index, frame.captureTimeUs,
                                         *source->groundTruth(), g)) {
        return 1;  // the reader has gone (mien-device stopped early)
      }
    }
    if (truthFile) {
      line.clear();
      mien::wire::appendJsonLine(*source->groundTruth(), line);
      truthFile << line;
    }
    ++n;
  }
  truthFile.close();
  if (!truth.empty() && !truthFile) {
    std::fprintf(stderr, "mien-synth-clip: cannot write %s\n", truth.c_str());
    return 1;
  }
  if (stream) return 0;  // stderr is the device's: nothing to say when all went well
  std::fprintf(stderr, "mien-synth-clip: %s: %lld frames%s%s%s%s%s%s\n", source->describe().c_str(),
               n, video.empty() ? "" : " -> ", video.c_str(), png.empty() ? "" : " -> ",
               png.c_str(), truth.empty() ? "" : ", truth -> ", truth.c_str());
  return 0;
}
