#include "host_run.h"

#include <algorithm>
#include <cstdio>
#include <exception>
#include <thread>

#include "config/data_dir.h"
#include "forward/csv_writer.h"
#include "forward/vmc_forwarder.h"
#include "rig/rig.h"

namespace mien::host {

std::unique_ptr<Host> Host::open(const HostConfig& config, std::string& error) {
  std::unique_ptr<Host> h(new Host(config));
  if (!config.listen.empty()) {
    link::PacketKey key;
    if (!config.keyFile.empty() && !link::loadPacketKey(config.keyFile, key, error)) {
      return nullptr;
    }
    h->spec_ = link::parseLinkSpec(config.listen, link::LinkRole::Receiver, error);
    if (h->spec_) {
      h->receiver_ =
          link::makePacketReceiver(*h->spec_, error, config.keyFile.empty() ? nullptr : &key);
    }
    if (!h->receiver_) return nullptr;
  } else {
    h->replay_ = replay::ReplaySource::open(config.replay, error);
    if (!h->replay_) return nullptr;
    if (!h->replay_->warning().empty()) {
      std::fprintf(stderr, "mien-host: warning: %s\n", h->replay_->warning().c_str());
    }
  }
  if (!config.record.empty() && !h->recorder_.open(config.record, error)) return nullptr;

  // Forwarders: the rig and, for OpenSeeFace, the face model are loaded
  // once here; loading throws with the file's name.
  try {
    h->arkit_ = rig::ArkitMap::load(config::dataDir() + "/rig/arkit.txt");
    for (const auto& fs : config.forward) {
      std::unique_ptr<forward::Forwarder> f;
      switch (fs.kind) {
        case forward::ForwardKind::Vmc:
          f = forward::VmcForwarder::open(fs.host, fs.port, fs.vmc, error);
          break;
        case forward::ForwardKind::Osf:
          if (!h->osfModel_) h->osfModel_ = forward::OsfFaceModel::load(config::dataDir());
          f = forward::OsfForwarder::open(fs.host, fs.port, *h->osfModel_, fs.camera, error);
          break;
        case forward::ForwardKind::Csv:
          f = forward::CsvWriter::open(fs.path, error);
          break;
      }
      if (!f) return nullptr;
      f->deviceFilter = fs.device;
      h->forwarders_.push_back(std::move(f));
    }
  } catch (const std::exception& e) {
    error = e.what();
    return nullptr;
  }

  if (!config.renderMode.empty()) {
    h->avatar_ = render::openAvatarOutput(config.renderMode, config.avatar, config.sideBySide,
                                          config.width, config.height, config.videoFps, error);
    if (!h->avatar_) return nullptr;
    h->avatar_->mirror = config.mirror;
  }
  h->renderDevice_ = config.renderDevice;
  if (config.latency) h->latencies_.reserve(std::size_t(1) << 22);
  return h;
}

bool Host::handle(const AuFrame& frame, Clock::time_point arrived) {
  if (!config_.record.empty() && !recorder_.write(frame)) {
    std::fprintf(stderr, "mien-host: %s\n", recorder_.lastError().c_str());
    return false;
  }
  if (!forwarders_.empty()) {
    const rig::TargetWeights targets = rig::targetWeights(rig::auValues(frame));
    const rig::ArkitWeights names = arkit_->apply(targets);
    const forward::RiggedFrame rigged{frame, targets, names};
    for (const auto& f : forwarders_) {
      if (f->deviceFilter && *f->deviceFilter != frame.deviceId) continue;
      if (!f->send(rigged)) {
        std::fprintf(stderr, "mien-host: %s: %s\n", f->describe().c_str(), f->lastError().c_str());
        return false;
      }
    }
    if (config_.latency && latencies_.size() < latencies_.capacity()) {
      latencies_.push_back(
          std::chrono::duration<double, std::micro>(Clock::now() - arrived).count());
    }
  }
  if (avatar_) {
    if (renderDevice_ < 0) renderDevice_ = frame.deviceId;
    if (frame.deviceId == renderDevice_ && !render::drawFrame(*avatar_, frame)) {
      std::fprintf(stderr, "mien-host: cannot write %s\n", avatar_->writer->describe().c_str());
      return false;
    }
  }
  return true;
}

int Host::run(const std::atomic<bool>& stop) {
  if (!config_.quiet) printStart();
  const auto start = Clock::now();
  auto lastPacket = start, lastStats = start;
  bool any = false;
  long long received = 0;
  int exitCode = 0;
  auto after = [](Clock::time_point since, double seconds) {
    return Clock::now() - since > std::chrono::duration<double>(seconds);
  };
  while (!stop && (config_.frames < 0 || received < config_.frames)) {
    const auto now = Clock::now();
    if (config_.timeoutSec > 0 && after(start, config_.timeoutSec)) break;
    if (any && config_.idleExitSec > 0 && after(lastPacket, config_.idleExitSec)) break;
    if (config_.statsEverySec > 0 && after(lastStats, config_.statsEverySec)) {
      lastStats = now;
      std::fprintf(stderr, "mien-host: %s\n", rateReport(timing_, receiver_.get()).c_str());
    }
    AuFrame frame;
    if (replay_) {
      if (replay_->done()) break;
      if (config_.speed > 0) {
        const auto due =
            start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                        replay_->dueSeconds(replay_->position()) / config_.speed));
        if (due > now) {
          // Sleep in short steps so that signals and the timeout stay prompt.
          std::this_thread::sleep_for(
              std::min<Clock::duration>(due - now, std::chrono::milliseconds(50)));
          continue;
        }
      }
      frame = replay_->next();
    } else {
      const link::PollStatus st = receiver_->poll(100, frame);
      if (const std::string notice = receiver_->takeNotice(); !notice.empty()) {
        std::fprintf(stderr, "mien-host: %s\n", notice.c_str());
      }
      if (st == link::PollStatus::Error) {
        std::fprintf(stderr, "mien-host: %s\n", receiver_->lastError().c_str());
        exitCode = 1;
        break;
      }
      if (avatar_ && avatar_->context->closeRequested()) break;
      if (st != link::PollStatus::Frame) continue;
    }
    any = true;
    lastPacket = Clock::now();
    ++received;
    StreamTiming& t = timing_[frame.deviceId];
    if (t.frames++ == 0) t.first = lastPacket;
    t.last = lastPacket;
    if (!handle(frame, lastPacket)) {
      exitCode = 1;
      break;
    }
  }
  printSummary(received);
  return exitCode;
}

void Host::printStart() const {
  if (receiver_) {
    std::string where = link::toString(*spec_);
    if (spec_->kind == link::LinkKind::Udp && spec_->port == 0) {
      where += " (port " + std::to_string(receiver_->port()) + ")";
    }
    std::fprintf(stderr, "mien-host: listening on %s\n", where.c_str());
  } else {
    std::fprintf(stderr, "mien-host: replaying %zu frames from %s\n", replay_->size(),
                 config_.replay.c_str());
  }
  for (const auto& f : forwarders_) {
    std::fprintf(stderr, "mien-host: forwarding to %s\n", f->describe().c_str());
  }
  if (avatar_) {
    std::fprintf(stderr, "mien-host: drawing %s on %s\n", config_.avatar.c_str(),
                 avatar_->describe().c_str());
    for (const std::string& w : avatar_->puppet->avatar().warnings) {
      std::fprintf(stderr, "mien-host: warning: %s\n", w.c_str());
    }
  }
}

void Host::printSummary(long long received) {
  if (!config_.quiet) {
    if (receiver_) {
      std::fprintf(stderr, "mien-host: %lld frames; %s\n", received, summarize(*receiver_).c_str());
    } else {
      std::fprintf(stderr, "mien-host: %lld frames replayed\n", received);
    }
    std::fprintf(stderr, "mien-host: %s\n", rateReport(timing_, receiver_.get()).c_str());
    for (const auto& f : forwarders_) {
      std::fprintf(stderr, "mien-host: %s: %llu frames sent\n", f->describe().c_str(),
                   (unsigned long long)f->sent());
    }
  }
  if (config_.latency) {
    std::fprintf(stderr, "mien-host: %s\n", latencyReport(latencies_).c_str());
  }
}

}  // namespace mien::host
