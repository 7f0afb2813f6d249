// V4L2 capture (see v4l2_source.h).

#include "camera/v4l2_source.h"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <filesystem>

// jpeglib.h needs FILE and size_t declared first.
#include <jpeglib.h>

namespace mien::v4l2 {

namespace {

class SystemIo : public DeviceIo {
 public:
  int open(const char* path) override { return ::open(path, O_RDWR | O_NONBLOCK | O_CLOEXEC); }
  int close(int fd) override { return ::close(fd); }
  int ioctl(int fd, unsigned long request, void* arg) override {
    int r;
    do {
      r = ::ioctl(fd, request, arg);
    } while (r == -1 && errno == EINTR && request != VIDIOC_DQBUF);
    return r;
  }
  void* mmap(size_t length, int fd, off_t offset) override {
    return ::mmap(nullptr, length, PROT_READ | PROT_WRITE, MAP_SHARED, fd, offset);
  }
  int munmap(void* addr, size_t length) override { return ::munmap(addr, length); }
  int poll(int fd, int timeoutMs) override {
    pollfd p{fd, POLLIN, 0};
    const int r = ::poll(&p, 1, timeoutMs);
    if (r > 0 && (p.revents & (POLLERR | POLLHUP | POLLNVAL)) && !(p.revents & POLLIN)) {
      errno = ENODEV;  // unplugged: the node reports an error instead of data
      return -1;
    }
    return r;
  }
};

struct FormatInfo {
  PixelFormat format;
  uint32_t fourcc;
  const char* name;
};
// In order of preference: the Y plane without a copy first.
constexpr std::array<FormatInfo, 5> kFormats{{
    {PixelFormat::Grey, V4L2_PIX_FMT_GREY, "GREY"},
    {PixelFormat::Nv12, V4L2_PIX_FMT_NV12, "NV12"},
    {PixelFormat::Yu12, V4L2_PIX_FMT_YUV420, "YU12"},
    {PixelFormat::Yuyv, V4L2_PIX_FMT_YUYV, "YUYV"},
    {PixelFormat::Mjpeg, V4L2_PIX_FMT_MJPEG, "MJPG"},
}};

std::string errnoText(int e) {
  return std::strerror(e);
}

}  // namespace

DeviceIo& systemIo() {
  static SystemIo io;
  return io;
}

uint32_t fourcc(PixelFormat format) {
  for (const auto& f : kFormats) {
    if (f.format == format) return f.fourcc;
  }
  return 0;
}

std::optional<PixelFormat> fromFourcc(uint32_t code) {
  for (const auto& f : kFormats) {
    if (f.fourcc == code) return f.format;
  }
  return std::nullopt;
}

const char* name(PixelFormat format) {
  for (const auto& f : kFormats) {
    if (f.format == format) return f.name;
  }
  return "?";
}

std::string fourccText(uint32_t code) {
  std::string s(4, ' ');
  for (int i = 0; i < 4; ++i) {
    const char c = char((code >> (8 * i)) & 0xff);
    s[i] = (c >= 32 && c < 127) ? c : '?';
  }
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

std::optional<PixelFormat> choosePixelFormat(std::span<const uint32_t> offered,
                                             const std::string& wanted, std::string& error) {
  auto offers = [&](uint32_t code) {
    return std::find(offered.begin(), offered.end(), code) != offered.end();
  };
  std::string known;
  for (const auto& f : kFormats) known += std::string(known.empty() ? "" : ", ") + f.name;
  if (!wanted.empty()) {
    std::string w = wanted;
    std::transform(w.begin(), w.end(), w.begin(), ::toupper);
    if (w == "MJPEG") w = "MJPG";
    if (w == "YUV420" || w == "I420") w = "YU12";
    for (const auto& f : kFormats) {
      if (w != f.name) continue;
      if (offers(f.fourcc)) return f.format;
      error = std::string("the camera does not offer pixel format ") + f.name;
      return std::nullopt;
    }
    error = "unknown pixel format '" + wanted + "' (known: " + known + ")";
    return std::nullopt;
  }
  for (const auto& f : kFormats) {
    if (offers(f.fourcc)) return f.format;
  }
  std::string list;
  for (uint32_t c : offered) list += " " + fourccText(c);
  error = "the camera offers none of " + known +
          " (it offers:" + (list.empty() ? " nothing" : list) + ")";
  return std::nullopt;
}

// ---- MJPEG -------------------------------------------------------------

struct JpegDecoder::State {
  jpeg_decompress_struct cinfo{};
  struct Error {
    jpeg_error_mgr mgr;
    std::jmp_buf jump;
    char message[JMSG_LENGTH_MAX];
  } err{};
  static void onError(j_common_ptr c) {
    auto* e = reinterpret_cast<Error*>(c->err);
    c->err->format_message(c, e->message);
    std::longjmp(e->jump, 1);
  }
  static void onMessage(j_common_ptr, int) {}  // corrupt-data warnings are not worth a log line
};

JpegDecoder::JpegDecoder() : state_(std::make_unique<State>()) {
  state_->cinfo.err = jpeg_std_error(&state_->err.mgr);
  state_->err.mgr.error_exit = &State::onError;
  state_->err.mgr.emit_message = &State::onMessage;
  jpeg_create_decompress(&state_->cinfo);
}

JpegDecoder::~JpegDecoder() {
  jpeg_destroy_decompress(&state_->cinfo);
}

bool JpegDecoder::decodeGrey(const uint8_t* data, size_t size, int width, int height, uint8_t* out,
                             std::string& error) {
  jpeg_decompress_struct& c = state_->cinfo;
  // libjpeg reports errors by longjmp: nothing with a destructor lives here.
  if (setjmp(state_->err.jump)) {
    jpeg_abort_decompress(&c);
    error = std::string("MJPEG frame: ") + state_->err.message;
    return false;
  }
  // Webcams often omit the Huffman tables; libjpeg-turbo supplies the
  // standard ones itself when a frame has none.
  jpeg_mem_src(&c, data, static_cast<unsigned long>(size));
  jpeg_read_header(&c, TRUE);
  c.out_color_space = JCS_GRAYSCALE;  // luma only, no colour conversion
  c.dct_method = JDCT_ISLOW;          // the same integer IDCT on every architecture
  jpeg_start_decompress(&c);
  if (int(c.output_width) != width || int(c.output_height) != height || c.output_components != 1) {
    jpeg_abort_decompress(&c);
    error = "MJPEG frame is " + std::to_string(c.output_width) + "x" +
            std::to_string(c.output_height) + ", the stream was set to " + std::to_string(width) +
            "x" + std::to_string(height);
    return false;
  }
  while (c.output_scanline < c.output_height) {
    JSAMPROW row = out + size_t(c.output_scanline) * size_t(width);
    jpeg_read_scanlines(&c, &row, 1);
  }
  jpeg_finish_decompress(&c);
  return true;
}

bool extractGrey(const Layout& layout, const uint8_t* data, size_t bytesUsed, uint8_t* scratch,
                 JpegDecoder* jpeg, GreyView& out, std::string& error) {
  const int w = layout.width, h = layout.height, bpl = layout.bytesPerLine;
  auto needs = [&](size_t n) {
    if (bytesUsed >= n) return true;
    error = std::string(name(layout.format)) + " frame has " + std::to_string(bytesUsed) +
            " bytes, needs " + std::to_string(n);
    return false;
  };
  switch (layout.format) {
    case PixelFormat::Grey:
    case PixelFormat::Nv12:
    case PixelFormat::Yu12:
      // The Y plane comes first in all three: hand it out as it is.
      if (!needs(size_t(bpl) * size_t(h - 1) + size_t(w))) return false;
      out = {data, w, h, bpl};
      return true;
    case PixelFormat::Yuyv:
      if (!needs(size_t(bpl) * size_t(h - 1) + size_t(2 * w))) return false;
      for (int y = 0; y < h; ++y) {
        const uint8_t* src = data + size_t(y) * size_t(bpl);
        uint8_t* dst = scratch + size_t(y) * size_t(w);
        for (int x = 0; x < w; ++x) dst[x] = src[2 * x];
      }
      out = {scratch, w, h, w};
      return true;
    case PixelFormat::Mjpeg:
      if (!jpeg || !jpeg->decodeGrey(data, bytesUsed, w, h, scratch, error)) {
        if (!jpeg) error = "MJPEG needs a decoder";
        return false;
      }
      out = {scratch, w, h, w};
      return true;
  }
  error = "unsupported pixel format";
  return false;
}

// ---- the source --------------------------------------------------------

namespace {

class V4l2Source : public FrameSource {
 public:
  V4l2Source(DeviceIo& io, std::string path, int timeoutMs)
      : io_(io), path_(std::move(path)), timeoutMs_(timeoutMs) {}
  ~V4l2Source() override { shutdown(); }

  // Each failing step names itself; the caller prefixes "no camera at PATH: ".
  bool start(const OpenOptions& opt, std::string& error) {
    fd_ = io_.open(path_.c_str());
    if (fd_ < 0) {
      error = errnoText(errno);
      return false;
    }
    v4l2_capability cap{};
    if (io_.ioctl(fd_, VIDIOC_QUERYCAP, &cap) < 0) {
      error = "not a V4L2 device (" + errnoText(errno) + ")";
      return false;
    }
    const uint32_t caps =
        (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
    if (!(caps & V4L2_CAP_VIDEO_CAPTURE)) {
      error = "not a video capture node (a metadata or output node?)";
      return false;
    }
    if (!(caps & V4L2_CAP_STREAMING)) {
      error = "the driver does not support streaming I/O";
      return false;
    }
    card_ = reinterpret_cast<const char*>(cap.card);

    std::vector<uint32_t> offered;
    for (uint32_t i = 0; i < 64; ++i) {
      v4l2_fmtdesc d{};
      d.index = i;
      d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      if (io_.ioctl(fd_, VIDIOC_ENUM_FMT, &d) < 0) break;
      offered.push_back(d.pixelformat);
    }
    const auto format = choosePixelFormat(offered, opt.capture.pixelFormat, error);
    if (!format) return false;

    v4l2_format f{};
    f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    f.fmt.pix.width = uint32_t(opt.capture.width > 0 ? opt.capture.width : 640);
    f.fmt.pix.height = uint32_t(opt.capture.height > 0 ? opt.capture.height : 480);
    f.fmt.pix.pixelformat = fourcc(*format);
    f.fmt.pix.field = V4L2_FIELD_NONE;
    if (io_.ioctl(fd_, VIDIOC_S_FMT, &f) < 0) {
      error = std::string("cannot set format ") + name(*format) + " (" + errnoText(errno) + ")";
      return false;
    }
    // The driver answers with the nearest it can do; take that, unless it
    // swapped the pixel format itself.
    if (f.fmt.pix.pixelformat != fourcc(*format)) {
      error = std::string("asked for ") + name(*format) + ", the driver chose " +
              fourccText(f.fmt.pix.pixelformat);
      return false;
    }
    layout_.format = *format;
    layout_.width = int(f.fmt.pix.width);
    layout_.height = int(f.fmt.pix.height);
    const int bpp = *format == PixelFormat::Yuyv ? 2 : 1;
    layout_.bytesPerLine = *format == PixelFormat::Mjpeg
                               ? layout_.width
                               : std::max(int(f.fmt.pix.bytesperline), layout_.width * bpp);
    layout_.sizeImage = f.fmt.pix.sizeimage;
    if (layout_.width <= 0 || layout_.height <= 0) {
      error = "the driver gave an empty frame size";
      return false;
    }

    v4l2_streamparm parm{};
    parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (opt.capture.fps > 0) {
      parm.parm.capture.timeperframe = {1000, uint32_t(opt.capture.fps * 1000 + 0.5)};
      io_.ioctl(fd_, VIDIOC_S_PARM, &parm);  // a fixed-rate camera refuses: keep its rate
    }
    if (io_.ioctl(fd_, VIDIOC_G_PARM, &parm) == 0 && parm.parm.capture.timeperframe.numerator) {
      fps_ = double(parm.parm.capture.timeperframe.denominator) /
             double(parm.parm.capture.timeperframe.numerator);
    }

    v4l2_requestbuffers req{};
    req.count = uint32_t(std::max(opt.bufferCount, 2));
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_MMAP;
    if (io_.ioctl(fd_, VIDIOC_REQBUFS, &req) < 0) {
      error = "cannot get mmap buffers (" + errnoText(errno) + ")";
      return false;
    }
    requested_ = true;
    if (req.count < 2) {
      error = "the driver gave " + std::to_string(req.count) + " buffer(s), streaming needs 2";
      return false;
    }
    for (uint32_t i = 0; i < req.count; ++i) {
      v4l2_buffer b{};
      b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      b.memory = V4L2_MEMORY_MMAP;
      b.index = i;
      if (io_.ioctl(fd_, VIDIOC_QUERYBUF, &b) < 0) {
        error = "cannot query buffer " + std::to_string(i) + " (" + errnoText(errno) + ")";
        return false;
      }
      void* p = io_.mmap(b.length, fd_, off_t(b.m.offset));
      if (p == MAP_FAILED) {
        error = "cannot map buffer " + std::to_string(i) + " (" + errnoText(errno) + ")";
        return false;
      }
      buffers_.push_back({static_cast<uint8_t*>(p), b.length});
    }
    for (uint32_t i = 0; i < buffers_.size(); ++i) {
      if (!queue(i, error)) return false;
    }
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (io_.ioctl(fd_, VIDIOC_STREAMON, &type) < 0) {
      error = "cannot start streaming (" + errnoText(errno) + ")";
      return false;
    }
    streaming_ = true;
    if (layout_.format == PixelFormat::Yuyv || layout_.format == PixelFormat::Mjpeg) {
      scratch_.resize(size_t(layout_.width) * size_t(layout_.height));
    }
    if (layout_.format == PixelFormat::Mjpeg) jpeg_ = std::make_unique<JpegDecoder>();
    return true;
  }

  FrameStatus next(Frame& out) override {
    if (fd_ < 0) {
      if (error_.empty()) error_ = "camera " + path_ + " is closed";
      return FrameStatus::Error;
    }
    // The buffer handed out last time goes back to the driver first.
    if (held_ >= 0) {
      const int i = held_;
      held_ = -1;
      if (!queue(uint32_t(i), error_)) return lost();
    }
    int waitedMs = 0;
    for (;;) {
      v4l2_buffer b{};
      b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      b.memory = V4L2_MEMORY_MMAP;
      if (io_.ioctl(fd_, VIDIOC_DQBUF, &b) == 0) {
        if (b.index >= buffers_.size()) {
          error_ = "driver returned buffer " + std::to_string(b.index) + " of " +
                   std::to_string(buffers_.size());
          return lost();
        }
        --queued_;
        countSequence(b.sequence);
        if (b.flags & V4L2_BUF_FLAG_ERROR) {
          // A corrupt frame (e.g. a USB packet lost): drop it, keep streaming.
          ++dropped_;
          if (!queue(b.index, error_)) return lost();
          continue;
        }
        GreyView grey;
        const size_t used = std::min<size_t>(b.bytesused, buffers_[b.index].length);
        if (!extractGrey(layout_, buffers_[b.index].data, used, scratch_.data(), jpeg_.get(), grey,
                         frameError_)) {
          ++dropped_;  // an undecodable MJPEG frame is one lost frame, not a lost camera
          if (!queue(b.index, error_)) return lost();
          continue;
        }
        held_ = int(b.index);
        monotonic_ = (b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
        out.grey = grey;
        out.captureTimeUs = uint64_t(b.timestamp.tv_sec) * 1000000u + uint64_t(b.timestamp.tv_usec);
        out.index = delivered_++;
        return FrameStatus::Ok;
      }
      if (errno != EAGAIN) {
        error_ = "camera " + path_ + " lost: " + errnoText(errno);
        return lost();
      }
      if (waitedMs >= timeoutMs_) {
        error_ = "no frame from " + path_ + " in " + std::to_string(timeoutMs_) + " ms";
        if (!frameError_.empty()) error_ += " (last bad frame: " + frameError_ + ")";
        return lost();
      }
      // Short waits, so that a signal or a stop request is seen within a frame.
      const int slice = std::min(100, timeoutMs_ - waitedMs);
      const int r = io_.poll(fd_, slice);
      if (r < 0) {
        if (errno == EINTR) {
          error_ = "interrupted";
          return FrameStatus::Error;  // the caller decides; the stream stays up
        }
        error_ = "camera " + path_ + " lost: " + errnoText(errno);
        return lost();
      }
      if (r == 0) waitedMs += slice;
    }
  }

  double fps() const override { return fps_; }
  uint64_t droppedFrames() const override { return dropped_; }
  bool monotonicTimestamps() const override { return monotonic_; }

  std::string describe() const override {
    return "v4l2:" + path_ + " (" + card_ + ", " + name(layout_.format) + " " +
           std::to_string(layout_.width) + "x" + std::to_string(layout_.height) + ", " +
           std::to_string(int(fps_ + 0.5)) + " fps, " + std::to_string(buffers_.size()) +
           " buffers)";
  }

  size_t queuedBuffers() const { return size_t(queued_); }

 private:
  struct Mapped {
    uint8_t* data;
    size_t length;
  };

  bool queue(uint32_t index, std::string& error) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = index;
    if (io_.ioctl(fd_, VIDIOC_QBUF, &b) < 0) {
      error = "camera " + path_ + " lost: cannot queue buffer (" + errnoText(errno) + ")";
      return false;
    }
    ++queued_;
    return true;
  }

  void countSequence(uint32_t seq) {
    if (haveSequence_ && seq > lastSequence_ + 1) dropped_ += seq - lastSequence_ - 1;
    lastSequence_ = seq;
    haveSequence_ = true;
  }

  // The device is gone or broken: release it; reopening is the caller's.
  FrameStatus lost() {
    shutdown();
    return FrameStatus::Error;
  }

  void shutdown() {
    if (fd_ < 0) return;
    if (streaming_) {
      int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      io_.ioctl(fd_, VIDIOC_STREAMOFF, &type);
      streaming_ = false;
    }
    for (const Mapped& m : buffers_) io_.munmap(m.data, m.length);
    buffers_.clear();
    if (requested_) {
      v4l2_requestbuffers req{};
      req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      req.memory = V4L2_MEMORY_MMAP;
      io_.ioctl(fd_, VIDIOC_REQBUFS, &req);  // count 0 frees them; harmless if unplugged
      requested_ = false;
    }
    io_.close(fd_);
    fd_ = -1;
    held_ = -1;
    queued_ = 0;
  }

  DeviceIo& io_;
  std::string path_;
  int timeoutMs_;
  int fd_ = -1;
  std::string card_;
  std::string frameError_;  // why the last dropped frame could not be used
  Layout layout_;
  double fps_ = 0;
  std::vector<Mapped> buffers_;
  std::vector<uint8_t> scratch_;
  std::unique_ptr<JpegDecoder> jpeg_;
  bool requested_ = false;
  bool streaming_ = false;
  int held_ = -1;
  int queued_ = 0;
  uint32_t delivered_ = 0;
  uint32_t lastSequence_ = 0;
  bool haveSequence_ = false;
  uint64_t dropped_ = 0;
  bool monotonic_ = false;
};

}  // namespace

std::unique_ptr<FrameSource> openV4l2Source(const std::string& path, const OpenOptions& options,
                                            DeviceIo& io, std::string& error) {
  auto s = std::make_unique<V4l2Source>(io, path, std::max(options.capture.frameTimeoutMs, 1));
  std::string why;
  if (!s->start(options, why)) {
    error = "no camera at " + path + ": " + why;
    return nullptr;
  }
  return s;
}

std::vector<std::string> listV4l2Devices(DeviceIo& io) {
  namespace fs = std::filesystem;
  std::vector<std::string> nodes, lines;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/dev", ec)) {
    const std::string n = e.path().filename().string();
    if (n.rfind("video", 0) == 0) nodes.push_back(e.path().string());
  }
  std::sort(nodes.begin(), nodes.end());
  for (const std::string& node : nodes) {
    const int fd = io.open(node.c_str());
    if (fd < 0) {
      lines.push_back("v4l2:" + node + "  (cannot open: " + errnoText(errno) + ")");
      continue;
    }
    v4l2_capability cap{};
    if (io.ioctl(fd, VIDIOC_QUERYCAP, &cap) == 0) {
      const uint32_t caps =
          (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
      if (caps & V4L2_CAP_VIDEO_CAPTURE) {
        std::string line = "v4l2:" + node + "  " + reinterpret_cast<const char*>(cap.card) + " (" +
                           reinterpret_cast<const char*>(cap.driver) + "):";
        for (uint32_t i = 0; i < 64; ++i) {
          v4l2_fmtdesc d{};
          d.index = i;
          d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
          if (io.ioctl(fd, VIDIOC_ENUM_FMT, &d) < 0) break;
          line += " " + fourccText(d.pixelformat);
          if (!fromFourcc(d.pixelformat)) line += "(unused)";
          std::string sizes;
          for (uint32_t k = 0; k < 16; ++k) {
            v4l2_frmsizeenum s{};
            s.index = k;
            s.pixel_format = d.pixelformat;
            if (io.ioctl(fd, VIDIOC_ENUM_FRAMESIZES, &s) < 0) break;
            if (s.type == V4L2_FRMSIZE_TYPE_DISCRETE) {
              sizes += (sizes.empty() ? "" : ",") + std::to_string(s.discrete.width) + "x" +
                       std::to_string(s.discrete.height);
            } else {
              sizes += (sizes.empty() ? "" : ",") + std::to_string(s.stepwise.min_width) + "x" +
                       std::to_string(s.stepwise.min_height) + "-" +
                       std::to_string(s.stepwise.max_width) + "x" +
                       std::to_string(s.stepwise.max_height);
              break;
            }
          }
          if (!sizes.empty()) line += "[" + sizes + "]";
        }
        lines.push_back(line);
      }
    }
    io.close(fd);
  }
  return lines;
}

}  // namespace mien::v4l2
