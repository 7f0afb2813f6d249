// V4L2 capture against a fake device layer: format negotiation, the Y plane
// of every supported format, buffer bookkeeping (every buffer queued, the
// handed-out one given back on the next call, all unmapped at close),
// dropped frames, unplugging; and the real code with no device present.
#include <gtest/gtest.h>
#include <linux/videodev2.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>
#include <deque>
#include <filesystem>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <vector>

#include "camera/v4l2_source.h"

namespace mien::v4l2 {
namespace {

// A capture device in memory, answering the ioctls the source makes.
class FakeDevice : public DeviceIo {
 public:
  std::vector<uint32_t> formats{V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_MJPEG};
  int maxWidth = 1280, maxHeight = 720;
  int extraStride = 0;        // bytes of row padding the driver adds
  uint32_t buffersGiven = 0;  // 0: what was asked
  bool exists = true;
  bool unplugged = false;
  bool forceFormat = false;  // S_FMT answers with the first format whatever was asked

  struct Buffer {
    std::vector<uint8_t> mem;
    bool queued = false;
    bool mapped = false;
  };
  std::vector<Buffer> buffers;
  std::deque<uint32_t> queue;  // queued, waiting to be filled
  std::deque<std::pair<uint32_t, v4l2_buffer>> done;
  v4l2_pix_format fmt{};
  bool streaming = false, closed = false;
  uint32_t sequence = 0;
  int qbufCalls = 0;

  // Fills the oldest queued buffer with `data` (a frame the camera took).
  bool produce(const std::vector<uint8_t>& data, bool error = false, uint32_t skip = 0) {
    if (queue.empty()) return false;
    const uint32_t i = queue.front();
    queue.pop_front();
    std::memcpy(buffers[i].mem.data(), data.data(), std::min(data.size(), buffers[i].mem.size()));
    v4l2_buffer b{};
    b.index = i;
    b.bytesused = uint32_t(data.size());
    sequence += skip;
    b.sequence = sequence++;
    b.flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | (error ? V4L2_BUF_FLAG_ERROR : 0);
    b.timestamp = {12, 345678};
    done.push_back({i, b});
    return true;
  }
  size_t mappedCount() const {
    size_t n = 0;
    for (const auto& b : buffers) n += b.mapped;
    return n;
  }

  int open(const char*) override {
    if (!exists) {
      errno = ENOENT;
      return -1;
    }
    closed = false;
    return 7;
  }
  int close(int) override {
    closed = true;
    return 0;
  }
  void* mmap(size_t length, int, off_t offset) override {
    const size_t i = size_t(offset) / 4096;
    if (i >= buffers.size() || length != buffers[i].mem.size()) {
      errno = EINVAL;
      return MAP_FAILED;
    }
    buffers[i].mapped = true;
    return buffers[i].mem.data();
  }
  int munmap(void* addr, size_t) override {
    for (auto& b : buffers) {
      if (b.mem.data() == addr) b.mapped = false;
    }
    return 0;
  }
  int poll(int, int) override {
    if (unplugged) {
      errno = ENODEV;
      return -1;
    }
    return done.empty() ? 0 : 1;
  }
  int ioctl(int, unsigned long request, void* arg) override {
    if (unplugged && request != VIDIOC_STREAMOFF && request != VIDIOC_REQBUFS) {
      errno = ENODEV;
      return -1;
    }
    switch (request) {
      case VIDIOC_QUERYCAP: {
        auto* c = static_cast<v4l2_capability*>(arg);
        std::strcpy(reinterpret_cast<char*>(c->card), "Fake Cam");
        std::strcpy(reinterpret_cast<char*>(c->driver), "fake");
        c->capabilities = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;
        return 0;
      }
      case VIDIOC_ENUM_FMT: {
        auto* d = static_cast<v4l2_fmtdesc*>(arg);
        if (d->index >= formats.size()) return fail(EINVAL);
        d->pixelformat = formats[d->index];
        return 0;
      }
      case VIDIOC_S_FMT: {
        auto* f = static_cast<v4l2_format*>(arg);
        v4l2_pix_format& p = f->fmt.pix;
        if (forceFormat ||
            std::find(formats.begin(), formats.end(), p.pixelformat) == formats.end())
          p.pixelformat = formats[0];
        p.width = std::min<uint32_t>(p.width, uint32_t(maxWidth));
        p.height = std::min<uint32_t>(p.height, uint32_t(maxHeight));
        const uint32_t bpp = p.pixelformat == V4L2_PIX_FMT_YUYV ? 2 : 1;
        p.bytesperline = p.pixelformat == V4L2_PIX_FMT_MJPEG ? 0 : p.width * bpp + extraStride;
        p.sizeimage = p.pixelformat == V4L2_PIX_FMT_MJPEG ? p.width * p.height + 4096
                      : (p.pixelformat == V4L2_PIX_FMT_NV12 || p.pixelformat == V4L2_PIX_FMT_YUV420)
                          ? p.bytesperline * p.height * 3 / 2
                          : p.bytesperline * p.height;
        fmt = p;
        return 0;
      }
      case VIDIOC_S_PARM:
        return 0;
      case VIDIOC_G_PARM: {
        auto* s = static_cast<v4l2_streamparm*>(arg);
        s->parm.capture.timeperframe = {1, 30};
        return 0;
      }
      case VIDIOC_REQBUFS: {
        auto* r = static_cast<v4l2_requestbuffers*>(arg);
        if (r->count == 0) {
          buffers.clear();
          return 0;
        }
        if (buffersGiven) r->count = buffersGiven;
        buffers.assign(r->count, Buffer{});
        for (auto& b : buffers) b.mem.resize(fmt.sizeimage);
        return 0;
      }
      case VIDIOC_QUERYBUF: {
        auto* b = static_cast<v4l2_buffer*>(arg);
        if (b->index >= buffers.size()) return fail(EINVAL);
        b->length = uint32_t(buffers[b->index].mem.size());
        b->m.offset = b->index * 4096;
        return 0;
      }
      case VIDIOC_QBUF: {
        auto* b = static_cast<v4l2_buffer*>(arg);
        ++qbufCalls;
        if (b->index >= buffers.size() || buffers[b->index].queued) return fail(EINVAL);
        buffers[b->index].queued = true;
        queue.push_back(b->index);
        return 0;
      }
      case VIDIOC_DQBUF: {
        if (!streaming || done.empty()) return fail(EAGAIN);
        auto [i, b] = done.front();
        done.pop_front();
        buffers[i].queued = false;
        *static_cast<v4l2_buffer*>(arg) = b;
        return 0;
      }
      case VIDIOC_STREAMON:
        streaming = true;
        return 0;
      case VIDIOC_STREAMOFF:
        streaming = false;
        return 0;
      default:
        return fail(ENOTTY);
    }
  }

 private:
  static int fail(int e) {
    errno = e;
    return -1;
  }
};

OpenOptions options(int w, int h, const std::string& format = "") {
  OpenOptions o;
  o.capture.width = w;
  o.capture.height = h;
  o.capture.pixelFormat = format;
  o.capture.frameTimeoutMs = 300;
  return o;
}

TEST(V4l2Format, PrefersAFormatWhoseYPlaneNeedsNoCopy) {
  std::string error;
  const std::vector<uint32_t> offers{V4L2_PIX_FMT_MJPEG, V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_NV12};
  EXPECT_EQ(choosePixelFormat(offers, "", error), PixelFormat::Nv12);
  const std::vector<uint32_t> webcam{V4L2_PIX_FMT_MJPEG, V4L2_PIX_FMT_YUYV};
  EXPECT_EQ(choosePixelFormat(webcam, "", error), PixelFormat::Yuyv);
  const std::vector<uint32_t> jpegOnly{V4L2_PIX_FMT_MJPEG};
  EXPECT_EQ(choosePixelFormat(jpegOnly, "", error), PixelFormat::Mjpeg);
  EXPECT_EQ(choosePixelFormat(webcam, "mjpg", error), PixelFormat::Mjpeg);
}

TEST(V4l2Format, SaysWhatIsOfferedWhenNothingFits) {
  std::string error;
  const std::vector<uint32_t> bayer{V4L2_PIX_FMT_SRGGB10};
  EXPECT_FALSE(choosePixelFormat(bayer, "", error));
  EXPECT_NE(error.find("RG10"), std::string::npos) << error;
  const std::vector<uint32_t> webcam{V4L2_PIX_FMT_MJPEG, V4L2_PIX_FMT_YUYV};
  EXPECT_FALSE(choosePixelFormat(webcam, "GREY", error));
  EXPECT_NE(error.find("does not offer pixel format GREY"), std::string::npos) << error;
  EXPECT_FALSE(choosePixelFormat(webcam, "RGB3", error));
  EXPECT_NE(error.find("unknown pixel format 'RGB3'"), std::string::npos) << error;
}

TEST(V4l2Format, FourccNamesRoundTrip) {
  for (PixelFormat f : {PixelFormat::Grey, PixelFormat::Nv12, PixelFormat::Yu12, PixelFormat::Yuyv,
                        PixelFormat::Mjpeg}) {
    EXPECT_EQ(fromFourcc(fourcc(f)), f);
    EXPECT_EQ(fourccText(fourcc(f)), name(f));
  }
}

TEST(V4l2Extract, PlanarFormatsHandOutTheYPlaneInPlace) {
  for (PixelFormat f : {PixelFormat::Grey, PixelFormat::Nv12, PixelFormat::Yu12}) {
    const Layout l{f, 8, 4, 10, 10 * 4 * 3 / 2};
    std::vector<uint8_t> buf(l.sizeImage, 9);
    GreyView v;
    std::string error;
    ASSERT_TRUE(extractGrey(l, buf.data(), buf.size(), nullptr, nullptr, v, error)) << error;
    EXPECT_EQ(v.data, buf.data());
    EXPECT_EQ(v.stride, 10);
    EXPECT_EQ(v.width, 8);
    EXPECT_EQ(v.height, 4);
    EXPECT_FALSE(extractGrey(l, buf.data(), 10 * 3, nullptr, nullptr, v, error));
    EXPECT_NE(error.find("needs"), std::string::npos);
  }
}

TEST(V4l2Extract, YuyvIsDeinterleavedIntoTheScratchBuffer) {
  const Layout l{PixelFormat::Yuyv, 4, 2, 12, 24};
  // Y0 U Y1 V per pixel pair, two bytes of row padding.
  const std::vector<uint8_t> buf{10, 200, 11, 201, 12, 202, 13, 203, 0, 0, 0, 0,
                                 20, 210, 21, 211, 22, 212, 23, 213, 0, 0, 0, 0};
  std::vector<uint8_t> scratch(8);
  GreyView v;
  std::string error;
  ASSERT_TRUE(extractGrey(l, buf.data(), buf.size(), scratch.data(), nullptr, v, error));
  EXPECT_EQ(v.data, scratch.data());
  EXPECT_EQ(v.stride, 4);
  EXPECT_EQ(scratch, (std::vector<uint8_t>{10, 11, 12, 13, 20, 21, 22, 23}));
}

TEST(V4l2Extract, MjpegDecodesToLumaAndRejectsGarbage) {
  cv::Mat img(16, 24, CV_8UC1);
  for (int y = 0; y < img.rows; ++y) {
    for (int x = 0; x < img.cols; ++x) img.at<uint8_t>(y, x) = uint8_t(x * 10);
  }
  std::vector<uint8_t> jpg;
  ASSERT_TRUE(cv::imencode(".jpg", img, jpg, {cv::IMWRITE_JPEG_QUALITY, 100}));
  const Layout l{PixelFormat::Mjpeg, 24, 16, 24, jpg.size()};
  std::vector<uint8_t> scratch(24 * 16);
  JpegDecoder jpeg;
  GreyView v;
  std::string error;
  ASSERT_TRUE(extractGrey(l, jpg.data(), jpg.size(), scratch.data(), &jpeg, v, error)) << error;
  int maxErr = 0;
  for (int y = 0; y < 16; ++y) {
    for (int x = 0; x < 24; ++x) maxErr = std::max(maxErr, std::abs(v.at(x, y) - x * 10));
  }
  EXPECT_LE(maxErr, 3);
  const std::vector<uint8_t> junk(100, 0x55);
  EXPECT_FALSE(extractGrey(l, junk.data(), junk.size(), scratch.data(), &jpeg, v, error));
  EXPECT_NE(error.find("MJPEG"), std::string::npos);
  // The decoder recovers after an error.
  EXPECT_TRUE(extractGrey(l, jpg.data(), jpg.size(), scratch.data(), &jpeg, v, error)) << error;
  const Layout wrong{PixelFormat::Mjpeg, 32, 16, 32, jpg.size()};
  std::vector<uint8_t> big(32 * 16);
  EXPECT_FALSE(extractGrey(wrong, jpg.data(), jpg.size(), big.data(), &jpeg, v, error));
  EXPECT_NE(error.find("24x16"), std::string::npos) << error;
}

TEST(V4l2Source, NegotiatesTheNearestSizeAndQueuesEveryBuffer) {
  FakeDevice dev;
  dev.formats = {V4L2_PIX_FMT_YUYV};
  dev.maxWidth = 320;
  dev.maxHeight = 240;
  std::string error;
  auto s = openV4l2Source("/dev/video9", options(640, 480), dev, error);
  ASSERT_TRUE(s) << error;
  EXPECT_TRUE(dev.streaming);
  EXPECT_EQ(dev.buffers.size(), 4u);
  EXPECT_EQ(dev.mappedCount(), 4u);
  EXPECT_EQ(dev.queue.size(), 4u);
  EXPECT_EQ(s->fps(), 30);
  EXPECT_NE(s->describe().find("YUYV 320x240"), std::string::npos) << s->describe();
  s.reset();
  EXPECT_EQ(dev.mappedCount(), 0u);
  EXPECT_TRUE(dev.buffers.empty());
  EXPECT_FALSE(dev.streaming);
  EXPECT_TRUE(dev.closed);
}

TEST(V4l2Source, HandsOutFramesAndGivesEachBufferBackOnTheNextCall) {
  FakeDevice dev;
  dev.formats = {V4L2_PIX_FMT_GREY};
  dev.extraStride = 4;
  dev.buffersGiven = 3;
  std::string error;
  auto s = openV4l2Source("/dev/video9", options(8, 2), dev, error);
  ASSERT_TRUE(s) << error;
  std::vector<uint8_t> frame(12 * 2);
  for (int k = 0; k < 7; ++k) {
    frame[0] = uint8_t(k);
    ASSERT_TRUE(dev.produce(frame));
    Frame f;
    ASSERT_EQ(s->next(f), FrameStatus::Ok) << s->error();
    EXPECT_EQ(f.index, uint32_t(k));
    EXPECT_EQ(f.grey.at(0, 0), k);
    EXPECT_EQ(f.grey.stride, 12);
    EXPECT_EQ(f.captureTimeUs, 12345678u);
    // The handed-out buffer is the driver's memory, and it stays out of the queue.
    bool inDriver = false;
    for (const auto& b : dev.buffers) inDriver |= b.mem.data() == f.grey.data;
    EXPECT_TRUE(inDriver);
    EXPECT_EQ(dev.queue.size(), 2u);
  }
  EXPECT_TRUE(s->monotonicTimestamps());
  EXPECT_EQ(s->droppedFrames(), 0u);
}

TEST(V4l2Source, CountsSequenceGapsAndErrorBuffersAsDropped) {
  FakeDevice dev;
  dev.formats = {V4L2_PIX_FMT_GREY};
  std::string error;
  auto s = openV4l2Source("/dev/video9", options(4, 2), dev, error);
  ASSERT_TRUE(s) << error;
  const std::vector<uint8_t> frame(8, 1);
  Frame f;
  ASSERT_TRUE(dev.produce(frame));
  ASSERT_EQ(s->next(f), FrameStatus::Ok);
  ASSERT_TRUE(dev.produce(frame, false, 3));  // the driver skipped three frames
  ASSERT_EQ(s->next(f), FrameStatus::Ok);
  EXPECT_EQ(s->droppedFrames(), 3u);
  ASSERT_TRUE(dev.produce(frame, true));  // a corrupt buffer: skipped and requeued
  ASSERT_TRUE(dev.produce(frame));
  ASSERT_EQ(s->next(f), FrameStatus::Ok);
  EXPECT_EQ(s->droppedFrames(), 4u);
  EXPECT_EQ(f.index, 2u);
  EXPECT_EQ(dev.queue.size(), 3u);
}

TEST(V4l2Source, UnpluggingReportsTheCameraLostAndReleasesIt) {
  FakeDevice dev;
  dev.formats = {V4L2_PIX_FMT_NV12};
  std::string error;
  auto s = openV4l2Source("/dev/video9", options(4, 2), dev, error);
  ASSERT_TRUE(s) << error;
  Frame f;
  ASSERT_TRUE(dev.produce(std::vector<uint8_t>(12, 5)));
  ASSERT_EQ(s->next(f), FrameStatus::Ok);
  dev.unplugged = true;
  EXPECT_EQ(s->next(f), FrameStatus::Error);
  EXPECT_NE(s->error().find("lost"), std::string::npos) << s->error();
  EXPECT_EQ(dev.mappedCount(), 0u);
  EXPECT_TRUE(dev.closed);
  EXPECT_EQ(s->next(f), FrameStatus::Error);  // stays failed; reopening is the caller's
}

TEST(V4l2Source, NoFrameInTimeIsReportedAsLost) {
  FakeDevice dev;
  dev.formats = {V4L2_PIX_FMT_GREY};
  std::string error;
  auto s = openV4l2Source("/dev/video9", options(4, 2), dev, error);
  ASSERT_TRUE(s) << error;
  Frame f;
  EXPECT_EQ(s->next(f), FrameStatus::Error);
  EXPECT_NE(s->error().find("no frame from /dev/video9 in 300 ms"), std::string::npos)
      << s->error();
}

TEST(V4l2Source, OpenErrorsNameTheNodeAndTheCause) {
  std::string error;
  FakeDevice missing;
  missing.exists = false;
  EXPECT_FALSE(openV4l2Source("/dev/video9", options(4, 2), missing, error));
  EXPECT_EQ(error, "no camera at /dev/video9: " + std::string(std::strerror(ENOENT)));
  FakeDevice oneBuffer;
  oneBuffer.formats = {V4L2_PIX_FMT_GREY};
  oneBuffer.buffersGiven = 1;
  EXPECT_FALSE(openV4l2Source("/dev/video9", options(4, 2), oneBuffer, error));
  EXPECT_NE(error.find("streaming needs 2"), std::string::npos) << error;
  FakeDevice swapped;
  swapped.formats = {V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_GREY};
  swapped.forceFormat = true;
  EXPECT_FALSE(openV4l2Source("/dev/video9", options(4, 2), swapped, error));
  EXPECT_NE(error.find("the driver chose YUYV"), std::string::npos) << error;
}

TEST(V4l2Source, MjpegStreamDecodesEachFrame) {
  FakeDevice dev;
  dev.formats = {V4L2_PIX_FMT_MJPEG};
  std::string error;
  auto s = openV4l2Source("/dev/video9", options(16, 8), dev, error);
  ASSERT_TRUE(s) << error;
  cv::Mat img(8, 16, CV_8UC1, cv::Scalar(77));
  std::vector<uint8_t> jpg;
  ASSERT_TRUE(cv::imencode(".jpg", img, jpg));
  ASSERT_TRUE(dev.produce(jpg));
  Frame f;
  ASSERT_EQ(s->next(f), FrameStatus::Ok) << s->error();
  EXPECT_NEAR(f.grey.at(5, 5), 77, 2);
}

TEST(V4l2Source, BytesUsedBeyondTheBufferIsNotRead) {
  FakeDevice dev;
  dev.formats = {V4L2_PIX_FMT_GREY};
  std::string error;
  auto s = openV4l2Source("/dev/video9", options(4, 2), dev, error);
  ASSERT_TRUE(s) << error;
  // The driver claims more bytes than the 8-byte buffer holds.
  ASSERT_TRUE(dev.produce(std::vector<uint8_t>(64, 3)));
  Frame f;
  ASSERT_EQ(s->next(f), FrameStatus::Ok) << s->error();
  EXPECT_EQ(f.grey.at(3, 1), 3);
}

TEST(V4l2Real, NoDeviceGivesOneClearLine) {
  if (std::filesystem::exists("/dev/video0")) GTEST_SKIP() << "/dev/video0 exists here";
  std::string error;
  auto s = openFrameSource("v4l2:/dev/video0", error);
  EXPECT_FALSE(s);
  EXPECT_EQ(error.rfind("no camera at /dev/video0: ", 0), 0u) << error;
  EXPECT_EQ(error.find('\n'), std::string::npos);
}

TEST(V4l2Real, CapturesFromARealCamera) {
  if (!std::filesystem::exists("/dev/video0")) {
    GTEST_SKIP() << "needs a V4L2 camera at /dev/video0 (v4l2loopback or a webcam)";
  }
  std::string error;
  auto s = openFrameSource("/dev/video0", error);
  ASSERT_TRUE(s) << error;
  Frame f;
  ASSERT_EQ(s->next(f), FrameStatus::Ok) << s->error();
  EXPECT_FALSE(f.grey.empty());
}

}  // namespace
}  // namespace mien::v4l2
