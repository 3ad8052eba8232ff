#include "privauction/wire.h"

#include <cstring>
#include <string>

namespace privauction {

std::string StepText(uint64_t step) {
  if (step == kClientInputStep) return "the clients' input step";
  if (step == kClientOutputStep) return "the clients' output step";
  return "step " + std::to_string(step);
}

void PutU32(Bytes& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void PutU64(Bytes& out, uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
uint32_t GetU32(const uint8_t* p) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>(p[i]) << (8 * i);
  return v;
}
uint64_t GetU64(const uint8_t* p) {
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<uint64_t>(p[i]) << (8 * i);
  return v;
}

Bytes EncodeElements(const Field& f, const Fp* data, size_t count) {
  const size_t w = f.byte_width();
  Bytes out;
  out.reserve(4 + count * w);
  PutU32(out, static_cast<uint32_t>(count));
  out.resize(4 + count * w);
  for (size_t i = 0; i < count; ++i) f.Serialize(data[i], out.data() + 4 + i * w);
  return out;
}

Result<std::vector<Fp>> DecodeElements(const Field& f, const Bytes& payload, size_t expected) {
  const size_t w = f.byte_width();
  if (payload.size() < 4) return Status::DataLoss("frame payload shorter than its header");
  const uint32_t count = GetU32(payload.data());
  if (count != expected) {
    return Status::DataLoss("frame carries " + std::to_string(count) + " elements, expected " +
                            std::to_string(expected));
  }
  if (payload.size() != 4 + static_cast<size_t>(count) * w) {
    return Status::DataLoss("frame payload length " + std::to_string(payload.size()) +
                            " does not match its element count");
  }
  std::vector<Fp> out(count);
  for (size_t i = 0; i < count; ++i) {
    Result<Fp> e = f.Deserialize(payload.data() + 4 + i * w);
    if (!e.ok()) return Status::DataLoss("frame element " + std::to_string(i) + " out of range");
    out[i] = *e;
  }
  return out;
}

Bytes EncodeAbort(const AbortInfo& info) {
  Bytes out;
  out.push_back(kAbortVersion);
  PutU64(out, info.step);
  PutU32(out, static_cast<uint32_t>(info.culprit));
  out.push_back(static_cast<uint8_t>(info.cause));
  PutU32(out, static_cast<uint32_t>(info.reporter));
  return out;
}

Result<AbortInfo> DecodeAbort(const Bytes& payload, uint64_t session, int parties) {
  if (payload.size() != kAbortPayloadBytes || payload[0] != kAbortVersion) {
    return Status::DataLoss("malformed abort frame (length " + std::to_string(payload.size()) +
                            ", expected " + std::to_string(kAbortPayloadBytes) + ", version " +
                            std::to_string(kAbortVersion) + ")");
  }
  AbortInfo info;
  info.session = session;
  info.step = GetU64(payload.data() + 1);
  info.culprit = static_cast<int32_t>(GetU32(payload.data() + 9));
  const uint8_t cause = payload[13];
  info.reporter = static_cast<int32_t>(GetU32(payload.data() + 14));
  // A peer's numbers become indices into party tables (fleet ids, link states): range-checked
  // here, before anything else sees them.
  if (info.culprit < -1 || info.culprit >= parties) {
    return Status::DataLoss("abort frame names culprit " + std::to_string(info.culprit) +
                            ", outside -1.." + std::to_string(parties - 1));
  }
  if (info.reporter < 0 || info.reporter >= parties) {
    return Status::DataLoss("abort frame names reporter " + std::to_string(info.reporter) +
                            ", outside 0.." + std::to_string(parties - 1));
  }
  if (cause == 0 || cause > static_cast<uint8_t>(StatusCode::kIntegrity)) {
    return Status::DataLoss("abort frame with unknown cause " + std::to_string(cause));
  }
  info.cause = static_cast<StatusCode>(cause);
  return info;
}

}  // namespace privauction
