// mien-record-landmarks: runs the reference landmark stage (cascade + dlib)
// over a frame source and writes the 68 landmarks of every frame as raw
// Q15_16 integers, one frame per line ("frame x0 y0 x1 y1 ..."), for tests
// that replay recorded landmark sequences (fitter agreement, cross-arch hashes).
//
//   mien-record-landmarks --camera file:PATH --out FILE [--frames N]

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "camera/frame_source.h"
#include "fixed/q.h"
#include "reference/dlib_landmarks.h"
#include "face_detector.h"
#include "device_pipeline.h"

int main(int argc, char** argv) {
  std::string camera, out;
  long frames = 1L << 30;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--camera")
      camera = argv[i + 1];
    else if (a == "--out")
      out = argv[i + 1];
    else if (a == "--frames")
      frames = std::atol(argv[i + 1]);
    else {
      std::fprintf(stderr, "mien-record-landmarks: unknown argument '%s'\n", a.c_str());
      return 2;
    }
  }
  if (camera.empty() || out.empty()) {
    std::fprintf(stderr, "usage: mien-record-landmarks --camera SOURCE --out FILE [--frames N]\n");
    return 2;
  }
  std::string error;
  auto source = mien::openFrameSource(camera, error);
  if (!source) {
    std::fprintf(stderr, "mien-record-landmarks: %s\n", error.c_str());
    return 1;
  }
  const mien::ModelPaths paths;
  mien::CascadeDetector detector(paths.cascade);
  mien::reference::DlibLandmarks predictor(paths.landmarkModel);
  std::ofstream file(out);
  std::optional<mien::reference::FaceBox> box;
  mien::Frame frame;
  long n = 0, written = 0;
  while (n < frames && source->next(frame) == mien::FrameStatus::Ok) {
    ++n;
    if (!box) box = detector.detect(frame.grey);
    if (!box) continue;
    auto lm = predictor.predict(frame.grey, *box);
    box = predictor.boxFromLandmarks(lm);
    lm = predictor.predict(frame.grey, *box);
    file << frame.index;
    for (const auto& p : lm) {
      file << ' ' << mien::fixed::Q15_16(p.x).raw() << ' ' << mien::fixed::Q15_16(p.y).raw();
    }
    file << '\n';
    ++written;
  }
  std::printf("wrote %ld of %ld frames to %s\n", written, n, out.c_str());
  return written > 0 ? 0 : 1;
}
