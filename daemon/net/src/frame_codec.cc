#include "privauctiond/net/frame_codec.h"

#include <algorithm>
#include <cstring>

#include "privauction/random.h"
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

FrameDecoder::~FrameDecoder() { privauction::SecureWipe(storage_.get(), capacity_); }

void FrameDecoder::Compact() {
  if (consumed_ == 0) return;
  const size_t pending = end_ - consumed_;
  std::memmove(storage_.get(), storage_.get() + consumed_, pending);
  privauction::SecureWipe(storage_.get() + pending, end_ - pending);
  end_ = pending;
  consumed_ = 0;
}

Status FrameDecoder::Feed(const uint8_t* data, size_t size) {
  if (!error_.ok()) return error_;
  if (end_ + size > capacity_) {
    // Grow by hand (not std::vector) so that the old storage is wiped before it is freed.
    const size_t capacity = std::max({capacity_ * 2, end_ + size, size_t{4096}});
    auto grown = std::make_unique<uint8_t[]>(capacity);
    if (end_ > 0) std::memcpy(grown.get(), storage_.get(), end_);
    privauction::SecureWipe(storage_.get(), capacity_);
    storage_ = std::move(grown);
    capacity_ = capacity;
  }
  if (size > 0) std::memcpy(storage_.get() + end_, data, size);
  end_ += size;
  error_ = Parse();
  Compact();
  return error_;
}

Status FrameDecoder::Parse() {
  while (end_ - consumed_ >= kLengthBytes) {
    const uint8_t* p = storage_.get() + consumed_;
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
    const size_t available = end_ - consumed_ - kLengthBytes;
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
