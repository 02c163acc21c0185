#include "arkiosk/hil_usbip/usb_uvc_camera.hpp"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>

namespace arkiosk::hil::usbip {
namespace {

// USB 2.0 chapter 9.
constexpr std::uint8_t kGetStatus = 0x00, kClearFeature = 0x01, kGetDescriptor = 0x06, kGetConfiguration = 0x08,
                       kSetConfiguration = 0x09, kGetInterface = 0x0A, kSetInterface = 0x0B;
constexpr std::uint8_t kDtDevice = 1, kDtConfig = 2, kDtString = 3, kDtInterface = 4, kDtEndpoint = 5,
                       kDtQualifier = 6, kDtIad = 11;
constexpr std::uint8_t kTypeMask = 0x60, kTypeStandard = 0x00, kTypeClass = 0x20;
constexpr std::uint8_t kRecipientMask = 0x1F, kRecipientDevice = 0, kRecipientInterface = 1, kRecipientEndpoint = 2;
constexpr std::uint16_t kEndpointHalt = 0;

// UVC 1.1: the class, its descriptors (A.4-A.6) and requests (A.8, A.9.7).
constexpr std::uint8_t kCcVideo = 0x0E, kScControl = 0x01, kScStreaming = 0x02, kScCollection = 0x03;
constexpr std::uint8_t kCsInterface = 0x24;
constexpr std::uint8_t kVcHeader = 0x01, kVcInputTerminal = 0x02, kVcOutputTerminal = 0x03;
constexpr std::uint8_t kVsInputHeader = 0x01, kVsFormatUncompressed = 0x04, kVsFrameUncompressed = 0x05,
                       kVsFormatMjpeg = 0x06, kVsFrameMjpeg = 0x07, kVsColorFormat = 0x0D;
constexpr std::uint8_t kSetCur = 0x01, kGetCur = 0x81, kGetMin = 0x82, kGetMax = 0x83, kGetRes = 0x84,
                       kGetLen = 0x85, kGetInfo = 0x86, kGetDef = 0x87;
constexpr std::uint8_t kVsProbe = 0x01, kVsCommit = 0x02;
constexpr std::uint8_t kStreamingInterface = 1, kStreamingEndpoint = 0x81;
constexpr std::size_t kProbeLength = 34;               // UVC 1.1's probe and commit controls
constexpr std::uint32_t kClockHz = 48'000'000;         // dwClockFrequency (no PTS/SCR is sent)
constexpr std::uint32_t kMaxPayload = 16 * 1024;       // one bulk transfer: 32 packets of 512
constexpr std::uint8_t kHeaderFid = 0x01, kHeaderEof = 0x02, kHeaderEoh = 0x80;

void put16(std::vector<std::uint8_t>& d, std::uint32_t v) { d.insert(d.end(), {std::uint8_t(v), std::uint8_t(v >> 8)}); }
void put32(std::vector<std::uint8_t>& d, std::uint32_t v) {
  d.insert(d.end(), {std::uint8_t(v), std::uint8_t(v >> 8), std::uint8_t(v >> 16), std::uint8_t(v >> 24)});
}

std::uint32_t frame_interval_100ns(double fps) { return std::uint32_t(1e7 / fps + 0.5); }
// An uncompressed frame's exact size; MJPEG's bound (a JPEG is far smaller).
std::uint32_t max_frame_bytes(UvcFormat f, UvcFrameSize s) {
  return std::uint32_t(s.width * s.height * (f == UvcFormat::nv12 ? 3 : 4) / 2);
}

std::vector<std::uint8_t> device_descriptor() {
  std::vector<std::uint8_t> d = {18, kDtDevice, 0x00, 0x02, 0xEF, 0x02, 0x01, 64};  // USB 2.0, IAD class triple
  put16(d, kUvcVendor);
  put16(d, kUvcProduct);
  d.insert(d.end(), {0x00, 0x01, 1, 2, 3, 1});  // bcdDevice 1.00, strings, one configuration
  return d;
}

// A high-speed device's qualifier: what it would be at full speed (USB 2.0 9.6.2).
std::vector<std::uint8_t> device_qualifier() { return {10, kDtQualifier, 0x00, 0x02, 0xEF, 0x02, 0x01, 64, 1, 0}; }

void frame_descriptor(std::vector<std::uint8_t>& d, UvcFormat format, std::uint8_t index, UvcFrameSize s,
                      std::uint32_t interval) {
  const std::uint8_t subtype = format == UvcFormat::mjpeg ? kVsFrameMjpeg : kVsFrameUncompressed;
  d.insert(d.end(), {30, kCsInterface, subtype, index, 0x00});
  put16(d, std::uint32_t(s.width));
  put16(d, std::uint32_t(s.height));
  const std::uint32_t bits_per_s = max_frame_bytes(format, s) * 8 * std::uint32_t(1e7 / interval);
  put32(d, bits_per_s);  // dwMinBitRate
  put32(d, bits_per_s);  // dwMaxBitRate
  put32(d, max_frame_bytes(format, s));
  put32(d, interval);  // dwDefaultFrameInterval
  d.push_back(1);      // one discrete interval
  put32(d, interval);
}

// BT.709 (sRGB) primaries, BT.709 transfer, BT.601 (SMPTE 170M) matrix: what the YUYV
// is made with.
void color_matching(std::vector<std::uint8_t>& d) { d.insert(d.end(), {6, kCsInterface, kVsColorFormat, 1, 1, 4}); }

// An uncompressed format (UVC 1.1 payload "Uncompressed", table 3-1) with its frames.
void uncompressed_format(std::vector<std::uint8_t>& d, UvcFormat format, const char fourcc[4], std::uint8_t bits,
                         std::uint32_t interval) {
  d.insert(d.end(), {27, kCsInterface, kVsFormatUncompressed, std::uint8_t(format), 2});
  d.insert(d.end(), fourcc, fourcc + 4);  // the GUID: the fourcc, then the fixed tail
  d.insert(d.end(), {0x00, 0x00, 0x10, 0x00, 0x80, 0x00, 0x00, 0xAA, 0x00, 0x38, 0x9B, 0x71});
  d.insert(d.end(), {bits, 1, 0, 0, 0, 0});  // bits a pixel, frame 1 by default
  for (std::uint8_t i = 0; i < 2; ++i) frame_descriptor(d, format, i + 1, kUvcFrameSizes[i], interval);
  color_matching(d);
}

std::vector<std::uint8_t> streaming_descriptors(std::uint32_t interval) {
  std::vector<std::uint8_t> formats;
  uncompressed_format(formats, UvcFormat::yuyv, "YUY2", 16, interval);
  formats.insert(formats.end(), {11, kCsInterface, kVsFormatMjpeg, std::uint8_t(UvcFormat::mjpeg), 2, 0x01, 1, 0, 0, 0, 0});
  for (std::uint8_t i = 0; i < 2; ++i) frame_descriptor(formats, UvcFormat::mjpeg, i + 1, kUvcFrameSizes[i], interval);
  color_matching(formats);
  uncompressed_format(formats, UvcFormat::nv12, "NV12", 12, interval);

  std::vector<std::uint8_t> d = {16, kCsInterface, kVsInputHeader, 3};  // three formats
  put16(d, std::uint32_t(16 + formats.size()));
  // Linked to the output terminal (2); each format's bmaControls byte (none).
  d.insert(d.end(), {kStreamingEndpoint, 0, 2, 0, 0, 0, 1, 0, 0, 0});
  d.insert(d.end(), formats.begin(), formats.end());
  return d;
}

std::vector<std::uint8_t> configuration(std::uint32_t interval) {
  std::vector<std::uint8_t> control = {13, kCsInterface, kVcHeader, 0x10, 0x01};  // bcdUVC 1.10
  put16(control, 13 + 18 + 9);
  put32(control, kClockHz);
  control.insert(control.end(), {1, kStreamingInterface});
  // The camera (input terminal 1, ITT_CAMERA, no controls) straight to the streaming
  // output terminal 2.
  control.insert(control.end(), {18, kCsInterface, kVcInputTerminal, 1, 0x01, 0x02, 0, 0, 0, 0, 0, 0, 0, 0, 3, 0, 0, 0});
  control.insert(control.end(), {9, kCsInterface, kVcOutputTerminal, 2, 0x01, 0x01, 0, 1, 0});
  const std::vector<std::uint8_t> streaming = streaming_descriptors(interval);

  std::vector<std::uint8_t> d = {9, kDtConfig, 0, 0, 2, 1, 0, 0x80, 250};  // two interfaces, 500 mA
  d.insert(d.end(), {8, kDtIad, 0, 2, kCcVideo, kScCollection, 0, 2});
  d.insert(d.end(), {9, kDtInterface, 0, 0, 0, kCcVideo, kScControl, 0, 0});
  d.insert(d.end(), control.begin(), control.end());
  d.insert(d.end(), {9, kDtInterface, kStreamingInterface, 0, 1, kCcVideo, kScStreaming, 0, 0});
  d.insert(d.end(), streaming.begin(), streaming.end());
  d.insert(d.end(), {7, kDtEndpoint, kStreamingEndpoint, 0x02, 0x00, 0x02, 0});  // bulk IN, 512 bytes
  d[2] = std::uint8_t(d.size());
  d[3] = std::uint8_t(d.size() >> 8);
  return d;
}

// The probe and commit controls' fields that this camera reads or sets (UVC 1.1 table 4-47).
struct StreamParameters {
  std::uint8_t format = 1, frame = 1;
  std::uint32_t interval = 333'333;

  UvcFormat uvc_format() const { return UvcFormat(format); }
  UvcFrameSize size() const { return kUvcFrameSizes[frame - 1]; }
  std::vector<std::uint8_t> encode() const {
    std::vector<std::uint8_t> d;
    put16(d, 1);  // bmHint: the frame interval is fixed
    d.insert(d.end(), {format, frame});
    put32(d, interval);
    d.insert(d.end(), 10, 0);  // key frame rate, P frame rate, quality, window, delay
    put32(d, max_frame_bytes(uvc_format(), size()));
    put32(d, kMaxPayload);
    put32(d, kClockHz);
    d.insert(d.end(), {0x03, 0x11, 0x10, 0x11});  // FID and EOF in every header; UVC 1.1
    return d;
  }
};

}  // namespace

std::vector<std::uint8_t> uvc_configuration_descriptor() { return configuration(333'333); }

const char* uvc_format_name(UvcFormat format) {
  switch (format) {
    case UvcFormat::yuyv: return "yuyv";
    case UvcFormat::mjpeg: return "mjpeg";
    case UvcFormat::nv12: return "nv12";
  }
  return "?";
}

struct UsbUvcCamera::Impl {
  UsbUvcCameraOptions options;
  const std::uint32_t interval = frame_interval_100ns(options.fps);
  const std::vector<std::uint8_t> config = configuration(interval);

  mutable std::mutex mutex;
  std::condition_variable wake;  // an IN token, a commit or a stop, power off
  bool configured = false, streaming = false, stopping = false;
  std::uint64_t generation = 0;  // each start and stop of the stream
  StreamParameters probe, commit;
  UsbUvcCameraCounters counters;
  Server* server = nullptr;
  std::thread thread;

  explicit Impl(UsbUvcCameraOptions o) : options(std::move(o)) {
    probe.interval = commit.interval = interval;
  }

  ControlReply refuse() {
    ++counters.refused;
    return ControlReply::stall();
  }

  // The host's probe as the camera can meet it: a format and frame it has (else its
  // first), and its one frame interval whatever interval was asked for.
  StreamParameters negotiate(std::span<const std::uint8_t> data) const {
    StreamParameters p;
    p.format = data[2] >= 1 && data[2] <= 3 ? data[2] : 1;
    p.frame = data[3] == 1 || data[3] == 2 ? data[3] : 1;
    p.interval = interval;
    return p;
  }

  ControlReply streaming_control(const SetupPacket& s, std::span<const std::uint8_t> data) {
    const std::uint8_t selector = std::uint8_t(s.value >> 8);
    if (selector != kVsProbe && selector != kVsCommit) return refuse();
    StreamParameters& target = selector == kVsProbe ? probe : commit;
    switch (s.request) {
      case kSetCur:
        if (data.size() < 26) return refuse();  // UVC 1.0's 26 bytes at the least
        target = negotiate(data);
        if (selector == kVsProbe) {
          ++counters.probes;
        } else {
          ++counters.commits;
          if (!streaming) ++counters.streams;
          streaming = true;
          ++generation;
          counters.format = commit.uvc_format();
          counters.size = commit.size();
          wake.notify_all();
        }
        return {};
      case kGetCur: return {0, target.encode()};
      case kGetMin:
      case kGetMax:
      case kGetDef: return {0, StreamParameters{1, 1, interval}.encode()};
      case kGetRes: return {0, std::vector<std::uint8_t>(kProbeLength, 0)};
      case kGetLen: return {0, {std::uint8_t(kProbeLength), 0}};
      case kGetInfo: return {0, {0x03}};  // GET and SET supported
      default: return refuse();
    }
  }

  void stop_stream() {
    if (streaming) {
      streaming = false;
      ++generation;
      wake.notify_all();
    }
  }

  ControlReply control(const SetupPacket& s, std::span<const std::uint8_t> data) {
    const std::lock_guard lock(mutex);
    const std::uint8_t type = s.request_type & kTypeMask, recipient = s.request_type & kRecipientMask;
    const std::uint8_t high = std::uint8_t(s.value >> 8), low = std::uint8_t(s.value & 0xFF);
    if (type == kTypeClass && recipient == kRecipientInterface) {
      if ((s.index & 0xFF) == kStreamingInterface) return streaming_control(s, data);
      return refuse();  // the control interface: its terminals have no controls
    }
    if (type != kTypeStandard) return refuse();
    switch (s.request) {
      case kGetDescriptor:
        if (recipient != kRecipientDevice) return refuse();
        if (high == kDtDevice) return {0, device_descriptor()};
        if (high == kDtConfig) return {0, config};
        if (high == kDtQualifier) return {0, device_qualifier()};
        if (high == kDtString) {
          const std::string strings[] = {"arkiosk", "arkiosk emulated webcam", options.serial};
          auto text = string_descriptor(low, strings);
          return text.empty() ? refuse() : ControlReply{0, std::move(text)};
        }
        return refuse();
      case kSetConfiguration:
        if (s.value > 1) return refuse();
        configured = s.value == 1;
        if (!configured) stop_stream();
        return {};
      case kGetConfiguration: return {0, {std::uint8_t(configured ? 1 : 0)}};
      case kGetStatus: return {0, {0, 0}};
      case kGetInterface: return {0, {0}};
      case kSetInterface:
        if (s.value != 0) return refuse();  // one alternate setting a interface
        if (s.index == kStreamingInterface) stop_stream();
        return {};
      case kClearFeature:
        // How a bulk camera is told the stream has stopped (uvcvideo, as Windows does).
        if (recipient == kRecipientEndpoint && s.value == kEndpointHalt && (s.index & 0xFF) == kStreamingEndpoint) {
          stop_stream();
          return {};
        }
        return refuse();
      default: return refuse();
    }
  }

  // The camera's thread: a frame every interval while streaming, each in payloads as
  // the host queues its bulk transfers.
  void run() {
    using Clock = std::chrono::steady_clock;
    const auto period = std::chrono::nanoseconds(std::int64_t(interval) * 100);
    std::unique_lock lock(mutex);
    std::uint64_t seen = generation, frame_number = 0;
    std::vector<std::uint8_t> frame, payload;
    std::size_t offset = 0, chunk = 0, sent_of_payload = 0;  // in the frame; the payload's data; sent of it
    bool last = false, zero_length_due = false;
    std::uint8_t fid = 0;
    auto due = Clock::now();
    while (!stopping) {
      if (!streaming) {
        wake.wait(lock);
        continue;
      }
      if (seen != generation) {  // a new stream: from its first frame
        seen = generation;
        frame.clear();
        payload.clear();
        offset = sent_of_payload = 0;
        zero_length_due = false;
        frame_number = 0;
        due = Clock::now();
      }
      if (offset >= frame.size() && !zero_length_due) {
        if (Clock::now() < due) {
          wake.wait_until(lock, due);
          continue;
        }
        const StreamParameters p = commit;
        lock.unlock();
        std::vector<std::uint8_t> next = options.frames(p.uvc_format(), p.size(), frame_number);
        lock.lock();
        if (next.empty()) wake.wait_for(lock, period);  // nothing to show yet: try at the next frame
        if (seen != generation || next.empty()) continue;
        frame = std::move(next);
        offset = 0;
        payload.clear();
        sent_of_payload = 0;
        fid ^= kHeaderFid;
        ++frame_number;
        due = std::max(due + period, Clock::now() - period);  // behind: no burst to catch up
      }
      if (sent_of_payload >= payload.size() && !zero_length_due) {  // the next payload of the frame
        chunk = std::min<std::size_t>(kMaxPayload - 2, frame.size() - offset);
        last = offset + chunk == frame.size();
        payload.assign({2, std::uint8_t(kHeaderEoh | fid | (last ? kHeaderEof : 0))});
        payload.insert(payload.end(), frame.begin() + std::ptrdiff_t(offset),
                       frame.begin() + std::ptrdiff_t(offset + chunk));
        sent_of_payload = 0;
      }
      // A payload goes in as many of the host's transfers as their lengths need. uvcvideo
      // ends a payload at a short transfer or at dwMaxPayloadTransferSize, so a shorter
      // payload that fills its last transfer exactly is ended by a zero-length one, as a
      // real device ends it with a zero-length packet. Sent with the lock held: a stop
      // or a new commit cannot slip between the choice and the send (the server takes
      // no lock of the device's while it writes).
      const std::int32_t room = server == nullptr ? 0 : server->next_in_length(1);
      if (room <= 0) {  // no transfer queued: wait for the host's next
        wake.wait_for(lock, std::chrono::milliseconds(20));
        continue;
      }
      const std::size_t piece = zero_length_due ? 0 : std::min(std::size_t(room), payload.size() - sent_of_payload);
      if (!server->send_in(1, std::span(payload).subspan(sent_of_payload, piece))) continue;
      const bool ended_by_zero_length = zero_length_due;
      zero_length_due = false;
      sent_of_payload += piece;
      if (sent_of_payload < payload.size()) continue;
      if (!ended_by_zero_length) {
        zero_length_due = piece == std::size_t(room) && payload.size() < kMaxPayload;
        if (zero_length_due) continue;
      }
      offset += chunk;
      ++counters.payloads;
      if (last) ++counters.frames_sent;
    }
  }
};

UsbUvcCamera::UsbUvcCamera(UsbUvcCameraOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}

UsbUvcCamera::~UsbUvcCamera() { power_off(); }

void UsbUvcCamera::power_cycle() {
  power_off();
  const std::lock_guard lock(impl_->mutex);
  impl_->configured = impl_->streaming = false;
  impl_->probe = impl_->commit = StreamParameters{1, 1, impl_->interval};
}

void UsbUvcCamera::power_on(Server& server) {
  power_off();
  const std::lock_guard lock(impl_->mutex);
  impl_->server = &server;
  impl_->stopping = false;
  impl_->thread = std::thread([this] { impl_->run(); });
}

void UsbUvcCamera::power_off() {
  {
    const std::lock_guard lock(impl_->mutex);
    impl_->stopping = true;
    impl_->streaming = false;
    impl_->wake.notify_all();
  }
  if (impl_->thread.joinable()) impl_->thread.join();
  const std::lock_guard lock(impl_->mutex);
  impl_->server = nullptr;
}

ControlReply UsbUvcCamera::control(const SetupPacket& setup, std::span<const std::uint8_t> out_data) {
  return impl_->control(setup, out_data);
}

void UsbUvcCamera::in_token(Server&, std::uint8_t) {
  const std::lock_guard lock(impl_->mutex);
  impl_->wake.notify_all();
}

std::int32_t UsbUvcCamera::out(std::uint8_t, std::span<const std::uint8_t>) {
  const std::lock_guard lock(impl_->mutex);
  ++impl_->counters.refused;  // it has no OUT endpoint
  return -EPIPE;
}

UsbUvcCameraCounters UsbUvcCamera::counters() const {
  const std::lock_guard lock(impl_->mutex);
  UsbUvcCameraCounters c = impl_->counters;
  c.streaming = impl_->streaming;
  return c;
}

}  // namespace arkiosk::hil::usbip
