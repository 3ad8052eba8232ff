// Link framing of the TLS peer mesh: how frames travel on one TLS stream between two daemons.
// See doc/wire-format.md ("Link frames") for the grammar.
//
//   link_frame := length:u32le header payload        length = 24 + |payload| <= max_frame_bytes
//   header     := version:u8(=1) type:u8 reserved:u16le(=0) session:u64le step:u64le sender:u32le
//
// The decoder is fed whatever bytes a read returned and yields whole frames. Anything malformed
// (bad version, unknown type, reserved bits set, a length below the header or above the limit)
// is a DataLoss error that names the field and never echoes payload bytes; after an error the
// decoder stays failed (the link must be closed). Frames may carry keys (the PRSS set-up) and
// shares, so the decoder wipes every byte it no longer needs: parsed frames as soon as they are
// copied out, its old storage when it grows, and everything when destroyed. Not thread-safe:
// one decoder per link, used on that link's strand.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include "privauction/status.h"
#include "privauction/transport.h"

namespace privauctiond::net {

using privauction::Bytes;

inline constexpr uint8_t kLinkVersion = 1;
inline constexpr size_t kLinkHeaderBytes = 24;
inline constexpr size_t kLengthBytes = 4;
inline constexpr size_t kDefaultMaxFrameBytes = size_t{64} << 20;
// The Transport step at which session set-up proposals travel (as kSetup frames); the engine's
// steps count up from 0 and never reach it.
inline constexpr uint64_t kSetupStep = ~uint64_t{0} - 0xff;

enum class LinkFrameType : uint8_t {
  kData = 1,       // protocol payload for (session, step): Transport::Send
  kAbort = 2,      // the sender aborts `session`; payload is an encoded AbortInfo
  kHello = 3,      // first frame on a link, both directions: payload = the sender's peer id
  kHeartbeat = 4,  // keeps the link alive; session, step = where the sender is; empty payload
  kSetup = 5,      // a session set-up proposal (session_setup.h) for `session`
  kControl = 6,    // a daemon control message (readiness, start; privauctiond/control_message.h);
                   // session = step = 0
};

const char* LinkFrameTypeName(LinkFrameType type);

struct LinkFrame {
  LinkFrameType type = LinkFrameType::kData;
  uint64_t session = 0;
  uint64_t step = 0;
  uint32_t sender = 0;  // the sender's party index in the fleet's sorted peer list
  Bytes payload;
};

// The whole link frame (length prefix included) for `frame`.
Bytes EncodeLinkFrame(const LinkFrame& frame);
// The same, from parts, without copying the payload twice.
Bytes EncodeLinkFrame(LinkFrameType type, uint64_t session, uint64_t step, uint32_t sender,
                      const uint8_t* payload, size_t payload_size);

class FrameDecoder {
 public:
  explicit FrameDecoder(size_t max_frame_bytes = kDefaultMaxFrameBytes)
      : max_frame_bytes_(max_frame_bytes) {}
  FrameDecoder(const FrameDecoder&) = delete;
  FrameDecoder& operator=(const FrameDecoder&) = delete;
  ~FrameDecoder();

  // Appends bytes read from the link. Returns the first error met (and keeps failing after it).
  // Bytes beyond a complete frame stay buffered for the next one.
  privauction::Status Feed(const uint8_t* data, size_t size);
  // The next complete frame, if any.
  std::optional<LinkFrame> Next();

  bool failed() const { return !error_.ok(); }
  size_t buffered_bytes() const { return end_; }
  // Tests: the decoder's whole storage; every byte past buffered_bytes() is zero.
  std::span<const uint8_t> storage_for_tests() const { return {storage_.get(), capacity_}; }

 private:
  privauction::Status Parse();
  // Moves the unparsed bytes [consumed_, end_) to the front and wipes the rest.
  void Compact();

  size_t max_frame_bytes_;
  std::unique_ptr<uint8_t[]> storage_;  // [0, end_) holds bytes not yet handed out
  size_t capacity_ = 0;
  size_t end_ = 0;
  size_t consumed_ = 0;   // prefix of storage_ already parsed into frames
  std::deque<LinkFrame> ready_;
  privauction::Status error_;
};

}  // namespace privauctiond::net
