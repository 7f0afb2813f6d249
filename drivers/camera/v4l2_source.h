#pragma once
// V4L2 capture: one /dev/videoN node, a negotiated size, rate and pixel
// format, mmap streaming over a small queue of driver buffers. Every system
// call goes through DeviceIo so that tests can put a fake device behind it
// (format negotiation, buffer bookkeeping, unplugging) without a kernel driver.
//
// The Y plane is handed out without a copy for GREY, NV12 and YU12 (the luma
// plane comes first in the buffer). YUYV interleaves Y with chroma (Y0 U Y1 V),
// so no stride can skip the chroma bytes: it needs one de-interleaving copy
// into a buffer allocated at open. MJPEG is decoded to grey by libjpeg-turbo
// (luma only: the chroma planes are never upsampled or converted).

#include <sys/types.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "camera/frame_source.h"

namespace mien::v4l2 {

// The system calls the source makes; the real one forwards to the kernel.
class DeviceIo {
 public:
  virtual ~DeviceIo() = default;
  // Like open(2) with O_RDWR | O_NONBLOCK: an fd, or -1 with errno set.
  virtual int open(const char* path) = 0;
  virtual int close(int fd) = 0;
  // Like ioctl(2): 0 or -1 with errno set.
  virtual int ioctl(int fd, unsigned long request, void* arg) = 0;
  // Like mmap(2) with PROT_READ | PROT_WRITE, MAP_SHARED: MAP_FAILED on error.
  virtual void* mmap(size_t length, int fd, off_t offset) = 0;
  virtual int munmap(void* addr, size_t length) = 0;
  // Waits for a buffer to be ready: > 0 ready, 0 timeout, -1 with errno.
  virtual int poll(int fd, int timeoutMs) = 0;
};

// The kernel.
DeviceIo& systemIo();

enum class PixelFormat : uint8_t { Grey, Nv12, Yu12, Yuyv, Mjpeg };

uint32_t fourcc(PixelFormat format);
std::optional<PixelFormat> fromFourcc(uint32_t fourcc);
const char* name(PixelFormat format);  // "GREY", "NV12", ...
std::string fourccText(uint32_t fourcc);

// Picks the format to capture in from the ones a device offers. `wanted`
// empty: the cheapest way to a Y plane (GREY, NV12, YU12, YUYV, MJPEG, in that
// order); else that format, by its V4L2 name. nullopt + error when none fits.
std::optional<PixelFormat> choosePixelFormat(std::span<const uint32_t> offered,
                                             const std::string& wanted, std::string& error);

// A negotiated frame layout, as the driver reported it.
struct Layout {
  PixelFormat format = PixelFormat::Grey;
  int width = 0;
  int height = 0;
  int bytesPerLine = 0;  // of the Y plane (YUYV: 2 bytes a pixel)
  size_t sizeImage = 0;  // bytes the driver fills for a whole frame
};

// Decodes MJPEG frames to grey; reuses its state and output buffer, so no
// allocation per frame.
class JpegDecoder {
 public:
  JpegDecoder();
  ~JpegDecoder();
  JpegDecoder(const JpegDecoder&) = delete;
  JpegDecoder& operator=(const JpegDecoder&) = delete;
  // Decodes into `out` (width*height bytes); false + error when the data is
  // not a JPEG of that size.
  bool decodeGrey(const uint8_t* data, size_t size, int width, int height, uint8_t* out,
                  std::string& error);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

// The Y plane of one captured buffer. GREY/NV12/YU12 point into `data`;
// YUYV and MJPEG write into `scratch` (width*height bytes, sized by the
// caller once). false + error when the buffer is too short or undecodable.
bool extractGrey(const Layout& layout, const uint8_t* data, size_t bytesUsed, uint8_t* scratch,
                 JpegDecoder* jpeg, GreyView& out, std::string& error);

struct OpenOptions {
  CaptureOptions
      capture;          // with capture.frameTimeoutMs: no frame for this long, the camera is lost
  int bufferCount = 4;  // asked of the driver; it may give more or fewer (>= 2)
};

// Opens and starts streaming; nullptr + "no camera at PATH: why" on failure.
std::unique_ptr<FrameSource> openV4l2Source(const std::string& path, const OpenOptions& options,
                                            DeviceIo& io, std::string& error);

// One line per capture node under /dev: "v4l2:/dev/video0  CARD (DRIVER): YUYV 640x480 ...".
std::vector<std::string> listV4l2Devices(DeviceIo& io);

}  // namespace mien::v4l2
