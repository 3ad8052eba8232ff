#include "privauctiond/net/frame_codec.h"

#include <cstring>

#include "privauction/wire.h"

namespace privauctiond::net {

using privauction::GetU32;
using privauction::GetU64;
using privauction::PutU32;
using privauction::PutU64;
using privauction::Status;

const char* LinkFrameTypeName(LinkFrameType type) {
  switch (type) {
    case LinkFrameType::kData: return "data";
    case LinkFrameType::kAbort: return "abort";
    case LinkFrameType::kHello: return "hello";
    case LinkFrameType::kHeartbeat: return "heartbeat";
    case LinkFrameType::kSetup: return "setup";
    case LinkFrameType::kControl: return "control";
  }
  return "unknown";
}

Bytes EncodeLinkFrame(LinkFrameType type, uint64_t session, uint64_t step, uint32_t sender,
                      const uint8_t* payload, size_t payload_size) {
  Bytes out;
  out.reserve(kLengthBytes + kLinkHeaderBytes + payload_size);
  PutU32(out, static_cast<uint32_t>(kLinkHeaderBytes + payload_size));
  out.push_back(kLinkVersion);
  out.push_back(static_cast<uint8_t>(type));
  out.push_back(0);
  out.push_back(0);
  PutU64(out, session);
  PutU64(out, step);
  PutU32(out, sender);
  if (payload_size > 0) out.insert(out.end(), payload, payload + payload_size);
  return out;
}

Bytes EncodeLinkFrame(const LinkFrame& frame) {
  return EncodeLinkFrame(frame.type, frame.session, frame.step, frame.sender,
                         frame.payload.data(), frame.payload.size());
}

Status FrameDecoder::Feed(const uint8_t* data, size_t size) {
  if (!error_.ok()) return error_;
  if (consumed_ > 0) {
    buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(consumed_));
    consumed_ = 0;
  }
  buffer_.insert(buffer_.end(), data, data + size);
  error_ = Parse();
  return error_;
}

Status FrameDecoder::Parse() {
  while (buffer_.size() - consumed_ >= kLengthBytes) {
    const uint8_t* p = buffer_.data() + consumed_;
    const uint32_t length = GetU32(p);
    if (length < kLinkHeaderBytes) {
      return Status::DataLoss("link frame: length " + std::to_string(length) +
                              " is shorter than the " + std::to_string(kLinkHeaderBytes) +
                              "-byte header");
    }
    if (length > max_frame_bytes_) {
      return Status::DataLoss("link frame: length " + std::to_string(length) +
                              " exceeds the maximum frame size " +
                              std::to_string(max_frame_bytes_));
    }
    // The header can be checked as soon as it is here, before the whole payload arrives.
    const size_t available = buffer_.size() - consumed_ - kLengthBytes;
    if (available < kLinkHeaderBytes) return Status::Ok();
    const uint8_t* h = p + kLengthBytes;
    if (h[0] != kLinkVersion) {
      return Status::DataLoss("link frame: unsupported version " + std::to_string(h[0]));
    }
    const uint8_t type = h[1];
    if (type < static_cast<uint8_t>(LinkFrameType::kData) ||
        type > static_cast<uint8_t>(LinkFrameType::kControl)) {
      return Status::DataLoss("link frame: unknown type " + std::to_string(type));
    }
    if (h[2] != 0 || h[3] != 0) return Status::DataLoss("link frame: reserved bits set");
    if (available < length) return Status::Ok();
    LinkFrame f;
    f.type = static_cast<LinkFrameType>(type);
    f.session = GetU64(h + 4);
    f.step = GetU64(h + 12);
    f.sender = GetU32(h + 20);
    f.payload.assign(h + kLinkHeaderBytes, h + length);
    ready_.push_back(std::move(f));
    consumed_ += kLengthBytes + length;
  }
  return Status::Ok();
}

std::optional<LinkFrame> FrameDecoder::Next() {
  if (ready_.empty()) return std::nullopt;
  LinkFrame f = std::move(ready_.front());
  ready_.pop_front();
  return f;
}

}  // namespace privauctiond::net
