// synth:SCRIPT for mien-device: the emulated camera's frames and ground truth
// read from `mien-synth-clip --script SCRIPT --stream` (synth_stream.h), a
// child process, so that the device links no GL library: the renderer lives
// in mien-synth-clip alone.

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "camera/frame_source.h"
#include "camera/synth_stream.h"
#include "config/data_dir.h"

extern char** environ;

namespace mien {

namespace {

bool executable(const std::string& p) {
  return !p.empty() && access(p.c_str(), X_OK) == 0;
}

// Where mien-synth-clip is: $MIEN_SYNTH_CLIP, next to this program (an
// installed layout), the tools/ of the build tree above this program
// (config/data_dir.h), then the PATH.
std::string findSynthClip() {
  if (const char* env = std::getenv("MIEN_SYNTH_CLIP"); env && *env) return env;
  if (const std::string dir = config::programDir(); !dir.empty()) {
    if (executable(dir + "/mien-synth-clip")) return dir + "/mien-synth-clip";
  }
  if (const std::string build = config::buildTreeDir(); !build.empty()) {
    if (executable(build + "/tools/mien-synth-clip")) return build + "/tools/mien-synth-clip";
  }
  if (const char* path = std::getenv("PATH")) {
    std::string p = path;
    for (size_t start = 0; start <= p.size();) {
      const size_t end = std::min(p.find(':', start), p.size());
      const std::string cand = p.substr(start, end - start) + "/mien-synth-clip";
      if (executable(cand)) return cand;
      start = end + 1;
    }
  }
  return "";
}

bool readFull(void* ctx, uint8_t* dst, size_t n, size_t* got) {
  const int fd = *static_cast<int*>(ctx);
  size_t have = 0;
  while (have < n) {
    const ssize_t r = read(fd, dst + have, n - have);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) break;
    have += size_t(r);
  }
  *got = have;
  return have == n;
}

class SynthPipeSource final : public FrameSource, public GroundTruthSource {
 public:
  ~SynthPipeSource() override {
    if (out_ >= 0) close(out_);
    if (err_ >= 0) close(err_);
    if (child_ > 0) {
      kill(child_, SIGTERM);
      int status = 0;
      while (waitpid(child_, &status, 0) < 0 && errno == EINTR) {
      }
    }
  }

  static std::unique_ptr<SynthPipeSource> open(const std::string& script, std::string& error) {
    const std::string tool = findSynthClip();
    if (tool.empty()) {
      error = "synth:" + script +
              ": the emulated camera needs mien-synth-clip (install the mien-host package, "
              "build the tools, or set MIEN_SYNTH_CLIP to its path)";
      return nullptr;
    }
    int outPipe[2], errPipe[2];
    if (pipe2(outPipe, O_CLOEXEC) != 0) {
      error = "synth:" + script + ": cannot make a pipe: " + std::strerror(errno);
      return nullptr;
    }
    if (pipe2(errPipe, O_CLOEXEC) != 0) {
      close(outPipe[0]);
      close(outPipe[1]);
      error = "synth:" + script + ": cannot make a pipe: " + std::strerror(errno);
      return nullptr;
    }
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, outPipe[1], 1);
    posix_spawn_file_actions_adddup2(&fa, errPipe[1], 2);
    std::vector<std::string> args = {tool, "--script", script, "--stream"};
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    auto s = std::unique_ptr<SynthPipeSource>(new SynthPipeSource(script));
    const int rc = posix_spawn(&s->child_, tool.c_str(), &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    close(outPipe[1]);
    close(errPipe[1]);
    s->out_ = outPipe[0];
    s->err_ = errPipe[0];
    if (rc != 0) {
      s->child_ = -1;
      error = "synth:" + script + ": cannot run " + tool + ": " + std::strerror(rc);
      return nullptr;
    }
    std::string why;
    if (!synth::readStreamHeader(readFull, &s->out_, s->header_, why)) {
      // The child said why (a bad script names its file, line and key).
      const std::string said = s->childMessage();
      error = said.empty() ? "synth:" + script + ": " + why : said;
      return nullptr;
    }
    s->grey_.resize(size_t(s->header_.width) * s->header_.height);
    return s;
  }

  FrameStatus next(Frame& out) override {
    uint32_t index = 0;
    uint64_t t = 0;
    std::string why;
    switch (synth::readStreamFrame(readFull, &out_, header_, index, t, truth_, grey_, why)) {
      case synth::FrameRead::End:
        return FrameStatus::End;
      case synth::FrameRead::Error: {
        const std::string said = childMessage();
        error_ = said.empty() ? why : said;
        return FrameStatus::Error;
      }
      case synth::FrameRead::Ok:
        break;
    }
    out.grey = {grey_.data(), int(header_.width), int(header_.height), int(header_.width)};
    out.index = index;
    out.captureTimeUs = t;
    delivered_ = true;
    return FrameStatus::Ok;
  }

  double fps() const override { return header_.fps; }
  std::string describe() const override { return header_.description; }
  const AuFrame* groundTruth() const override { return delivered_ ? &truth_ : nullptr; }

 private:
  explicit SynthPipeSource(std::string script) : script_(std::move(script)) {}

  // The child's last words on its stderr, once it has ended: its one line.
  std::string childMessage() {
    if (child_ > 0) {
      int status = 0;
      while (waitpid(child_, &status, 0) < 0 && errno == EINTR) {
      }
      child_ = -1;
    }
    std::string text;
    char buf[1024];
    for (ssize_t r; (r = read(err_, buf, sizeof buf)) > 0;) text.append(buf, size_t(r));
    while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
    const std::string prefix = "mien-synth-clip: ";
    if (text.rfind(prefix, 0) == 0) text = text.substr(prefix.size());
    text = text.substr(0, text.find('\n'));
    if (text.empty() || text.rfind("synth:", 0) == 0) return text;
    return "synth:" + script_ + ": " + text;
  }

  std::string script_;
  pid_t child_ = -1;
  int out_ = -1, err_ = -1;
  synth::StreamHeader header_;
  std::vector<uint8_t> grey_;
  AuFrame truth_;
  bool delivered_ = false;
};

}  // namespace

std::unique_ptr<FrameSource> openSynthSourceSpec(const std::string& body, std::string& error) {
  if (body.empty()) {
    error = "synth camera needs a script: synth:PATH or synth:NAME (config/scripts/NAME.toml)";
    return nullptr;
  }
  return SynthPipeSource::open(body, error);
}

}  // namespace mien
