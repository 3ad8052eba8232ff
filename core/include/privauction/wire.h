// Encoding of the core's frame payloads (see doc/wire-format.md).
//
//   elements := count:u32le  element{count}      element := byte_width() bytes, little-endian, < p
//   abort    := version:u8(=2) step:u64le culprit:i32le cause:u8 reporter:i32le
//
// Decoders check every length and range and return DataLoss on anything malformed; they never
// echo payload bytes in their messages.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "privauction/field.h"
#include "privauction/status.h"
#include "privauction/transport.h"

namespace privauction {

Bytes EncodeElements(const Field& f, const Fp* data, size_t count);
inline Bytes EncodeElements(const Field& f, const std::vector<Fp>& v) {
  return EncodeElements(f, v.data(), v.size());
}
// Decodes exactly `expected` elements (a count mismatch is DataLoss).
Result<std::vector<Fp>> DecodeElements(const Field& f, const Bytes& payload, size_t expected);

// Committee mode (committee.h): the steps of a client's frames, above every engine step.
inline constexpr uint64_t kClientStepBase = uint64_t{1} << 63;
inline constexpr uint64_t kClientInputStep = kClientStepBase + 1;   // client -> each member
inline constexpr uint64_t kClientOutputStep = kClientStepBase + 2;  // member -> client
// "step 17", or for the reserved steps "the clients' input step" / "the clients' output step".
std::string StepText(uint64_t step);

inline constexpr uint8_t kAbortVersion = 2;  // 2: the reporter field
inline constexpr size_t kAbortPayloadBytes = 18;
Bytes EncodeAbort(const AbortInfo& info);
// The session is not on the wire inside the payload (the frame carries it); it is filled in.
// `parties` is the number of transport endpoints: the culprit must be in [-1, parties), the
// reporter in [0, parties), the cause a known nonzero StatusCode; anything else is DataLoss.
Result<AbortInfo> DecodeAbort(const Bytes& payload, uint64_t session, int parties);

// Little-endian helpers shared by encoders.
void PutU32(Bytes& out, uint32_t v);
void PutU64(Bytes& out, uint64_t v);
uint32_t GetU32(const uint8_t* p);
uint64_t GetU64(const uint8_t* p);

}  // namespace privauction
