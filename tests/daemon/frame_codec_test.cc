// Tests for the link frame codec (frame_codec.h) and the session set-up proposal codec and
// helpers (session_setup.h): round trips, streaming in arbitrary pieces, every malformed header
// field (detected as early as possible, never echoing payload bytes), and seeded mutation fuzzing
// of both decoders.
#include "privauctiond/net/frame_codec.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "privauctiond/net/session_setup.h"

namespace privauctiond::net {
namespace {

using privauction::Status;
using privauction::StatusCode;

constexpr LinkFrameType kAllTypes[] = {LinkFrameType::kData, LinkFrameType::kAbort,
                                       LinkFrameType::kHello, LinkFrameType::kHeartbeat,
                                       LinkFrameType::kSetup, LinkFrameType::kControl};
constexpr size_t kOverhead = kLengthBytes + kLinkHeaderBytes;  // 28

Bytes ToBytes(const std::string& s) { return Bytes(s.begin(), s.end()); }

LinkFrame MakeFrame(LinkFrameType type, uint64_t session, uint64_t step, uint32_t sender,
                    Bytes payload) {
  return LinkFrame{type, session, step, sender, std::move(payload)};
}

bool SameFrame(const LinkFrame& a, const LinkFrame& b) {
  return a.type == b.type && a.session == b.session && a.step == b.step && a.sender == b.sender &&
         a.payload == b.payload;
}

LinkFrame RandomFrame(std::mt19937_64& rng, size_t max_payload) {
  LinkFrame f = MakeFrame(kAllTypes[rng() % 6], rng(), rng(), static_cast<uint32_t>(rng()), {});
  f.payload.resize(rng() % (max_payload + 1));
  for (auto& b : f.payload) b = static_cast<uint8_t>(rng());
  return f;
}

void Append(Bytes& out, const Bytes& more) { out.insert(out.end(), more.begin(), more.end()); }

void Drain(FrameDecoder& d, std::vector<LinkFrame>& out) {
  while (std::optional<LinkFrame> f = d.Next()) out.push_back(std::move(*f));
}

struct Decoded {
  std::vector<LinkFrame> frames;
  Status status;
};

Decoded DecodeWhole(const Bytes& bytes, size_t max_frame_bytes = kDefaultMaxFrameBytes) {
  FrameDecoder d(max_frame_bytes);
  Decoded out;
  out.status = d.Feed(bytes.data(), bytes.size());
  Drain(d, out.frames);
  return out;
}

// A length prefix and header (no payload) with arbitrary field values.
Bytes RawHeader(uint32_t length, uint8_t version, uint8_t type, uint16_t reserved) {
  Bytes b = EncodeLinkFrame(MakeFrame(LinkFrameType::kData, 7, 8, 9, {}));
  for (int i = 0; i < 4; ++i) b[i] = static_cast<uint8_t>(length >> (8 * i));
  b[4] = version;
  b[5] = type;
  b[6] = static_cast<uint8_t>(reserved);
  b[7] = static_cast<uint8_t>(reserved >> 8);
  return b;
}

TEST(FrameCodec, RoundTripsEveryTypeAndExtremeValues) {
  constexpr uint64_t kMax64 = std::numeric_limits<uint64_t>::max();
  constexpr uint32_t kMax32 = std::numeric_limits<uint32_t>::max();
  Bytes big(size_t{1} << 20);
  for (size_t i = 0; i < big.size(); ++i) big[i] = static_cast<uint8_t>(i * 131 + 7);
  std::vector<LinkFrame> frames;
  for (LinkFrameType t : kAllTypes) {
    frames.push_back(MakeFrame(t, 0, 0, 0, {}));
    frames.push_back(MakeFrame(t, kMax64, kMax64, kMax32, ToBytes("payload")));
    frames.push_back(MakeFrame(t, 1, kSetupStep, 3, big));
  }
  for (const LinkFrame& f : frames) {
    const Bytes enc = EncodeLinkFrame(f);
    ASSERT_EQ(enc.size(), kOverhead + f.payload.size());
    EXPECT_EQ(enc, EncodeLinkFrame(f.type, f.session, f.step, f.sender, f.payload.data(),
                                   f.payload.size()));
    const uint32_t length = enc[0] | enc[1] << 8 | enc[2] << 16 | uint32_t{enc[3]} << 24;
    EXPECT_EQ(length, kLinkHeaderBytes + f.payload.size());
    EXPECT_EQ(enc[4], kLinkVersion);
    EXPECT_EQ(enc[5], static_cast<uint8_t>(f.type));
    const Decoded d = DecodeWhole(enc);
    ASSERT_TRUE(d.status.ok()) << d.status.ToString();
    ASSERT_EQ(d.frames.size(), 1u);
    EXPECT_TRUE(SameFrame(d.frames[0], f)) << LinkFrameTypeName(f.type);
  }
  EXPECT_STREQ(LinkFrameTypeName(LinkFrameType::kHeartbeat), "heartbeat");
  EXPECT_STREQ(LinkFrameTypeName(static_cast<LinkFrameType>(0)), "unknown");
}

TEST(FrameCodec, StreamsRandomFramesInRandomPiecesAndByteByByte) {
  std::mt19937_64 rng(20240611);
  std::vector<LinkFrame> sent;
  Bytes stream;
  for (int i = 0; i < 50; ++i) {
    sent.push_back(RandomFrame(rng, i % 10 == 0 ? 20000 : 600));
    Append(stream, EncodeLinkFrame(sent.back()));
  }
  for (const bool byte_by_byte : {false, true}) {
    FrameDecoder d;
    std::vector<LinkFrame> got;
    ASSERT_TRUE(d.Feed(nullptr, 0).ok());
    for (size_t pos = 0; pos < stream.size();) {
      const size_t n =
          std::min(stream.size() - pos, byte_by_byte ? 1 : 1 + static_cast<size_t>(rng() % 5000));
      ASSERT_TRUE(d.Feed(stream.data() + pos, n).ok());
      Drain(d, got);
      pos += n;
    }
    EXPECT_FALSE(d.failed());
    ASSERT_EQ(got.size(), sent.size());
    for (size_t i = 0; i < sent.size(); ++i) EXPECT_TRUE(SameFrame(got[i], sent[i])) << i;
  }
}

// Feeds `input` byte by byte: every Feed before byte `error_at` succeeds, the one carrying it
// fails with DataLoss naming `field`, and every later Feed returns the same error.
void ExpectErrorAtByte(const Bytes& input, size_t error_at, const std::string& field,
                       size_t max_frame_bytes = 1024) {
  SCOPED_TRACE("field " + field + ", error at byte " + std::to_string(error_at));
  FrameDecoder d(max_frame_bytes);
  for (size_t i = 0; i < error_at; ++i) {
    ASSERT_TRUE(d.Feed(&input[i], 1).ok()) << "byte " << i;
  }
  const Status s = d.Feed(&input[error_at], 1);
  ASSERT_EQ(s.code(), StatusCode::kDataLoss);
  EXPECT_NE(s.message().find(field), std::string::npos) << s.message();
  EXPECT_TRUE(d.failed());
  for (size_t i = error_at + 1; i < input.size(); ++i) {
    const Status again = d.Feed(&input[i], 1);
    EXPECT_EQ(again.code(), StatusCode::kDataLoss);
    EXPECT_EQ(again.message(), s.message());
  }
  EXPECT_FALSE(d.Next().has_value());
}

TEST(FrameCodec, MalformedHeaderFieldsAreDataLossAsSoonAsTheyArrive) {
  constexpr size_t kLastLengthByte = kLengthBytes - 1;
  constexpr size_t kLastHeaderByte = kOverhead - 1;
  const uint32_t kLongFrame = 24 + 500;  // the payload never arrives
  for (uint32_t length : {0u, 1u, 23u, 1025u, 1u << 20, 0xffffffffu}) {
    ExpectErrorAtByte(RawHeader(length, 1, 1, 0), kLastLengthByte,
                      "length " + std::to_string(length));
  }
  ExpectErrorAtByte(RawHeader(23, 1, 1, 0), kLastLengthByte, "24-byte header");
  ExpectErrorAtByte(RawHeader(1025, 1, 1, 0), kLastLengthByte, "maximum frame size 1024");
  for (uint8_t version : {0, 2, 255}) {
    ExpectErrorAtByte(RawHeader(kLongFrame, version, 1, 0), kLastHeaderByte, "version");
  }
  for (uint8_t type : {0, 7, 255}) {
    ExpectErrorAtByte(RawHeader(kLongFrame, 1, type, 0), kLastHeaderByte, "type");
  }
  for (uint16_t reserved : {1, 0x100, 0xffff}) {
    ExpectErrorAtByte(RawHeader(kLongFrame, 1, 1, reserved), kLastHeaderByte, "reserved");
  }
  // The limits themselves are fine: exactly max_frame_bytes, and the bare 24-byte header.
  Bytes ok = EncodeLinkFrame(MakeFrame(LinkFrameType::kData, 1, 2, 3, Bytes(1024 - 24, 0xab)));
  Append(ok, EncodeLinkFrame(MakeFrame(LinkFrameType::kHeartbeat, 0, 0, 0, {})));
  const Decoded d = DecodeWhole(ok, 1024);
  EXPECT_TRUE(d.status.ok()) << d.status.ToString();
  EXPECT_EQ(d.frames.size(), 2u);
}

TEST(FrameCodec, FramesBeforeAnErrorAreKeptAndTheDecoderStaysFailed) {
  const LinkFrame a = MakeFrame(LinkFrameType::kHello, 0, 0, 1, ToBytes("peer-1"));
  const LinkFrame b = MakeFrame(LinkFrameType::kData, 5, 6, 1, ToBytes("xyz"));
  for (const bool split : {false, true}) {
    FrameDecoder d(1024);
    Bytes good = EncodeLinkFrame(a);
    Append(good, EncodeLinkFrame(b));
    Bytes bad = RawHeader(30, 1, 9, 0);
    Status s;
    if (split) {
      ASSERT_TRUE(d.Feed(good.data(), good.size()).ok());
      s = d.Feed(bad.data(), bad.size());
    } else {
      Append(good, bad);
      s = d.Feed(good.data(), good.size());
    }
    ASSERT_EQ(s.code(), StatusCode::kDataLoss);
    const Bytes valid = EncodeLinkFrame(a);
    EXPECT_EQ(d.Feed(valid.data(), valid.size()).message(), s.message());
    std::vector<LinkFrame> got;
    Drain(d, got);
    ASSERT_EQ(got.size(), 2u);
    EXPECT_TRUE(SameFrame(got[0], a));
    EXPECT_TRUE(SameFrame(got[1], b));
    EXPECT_EQ(d.Feed(valid.data(), valid.size()).code(), StatusCode::kDataLoss);
    EXPECT_FALSE(d.Next().has_value());
    EXPECT_TRUE(d.failed());
  }
}

TEST(FrameCodec, ErrorsNeverEchoPayloadBytes) {
  const std::string kSecret = "SECRET-SHARE-0123";
  const Bytes secret_frame =
      EncodeLinkFrame(MakeFrame(LinkFrameType::kData, 1, 2, 3, ToBytes(kSecret)));
  // Corruptions of the frame's own header: length, version, type, reserved.
  std::vector<std::pair<size_t, uint8_t>> corruptions = {{0, 0x05}, {3, 0xff}, {4, 0x09}, {4, 'S'},
                                                         {5, 0x00}, {5, 'S'},  {6, 'E'},  {7, 'C'}};
  for (const auto& [offset, value] : corruptions) {
    Bytes input = secret_frame;  // a good frame carrying the secret, then the corrupted one
    Bytes bad = secret_frame;
    bad[offset] = value;
    Append(input, bad);
    const Decoded d = DecodeWhole(input, 1024);
    ASSERT_EQ(d.status.code(), StatusCode::kDataLoss) << offset;
    EXPECT_EQ(d.status.ToString().find("SECRET"), std::string::npos) << d.status.ToString();
    EXPECT_EQ(d.status.ToString().find("SHARE"), std::string::npos) << d.status.ToString();
    ASSERT_EQ(d.frames.size(), 1u);
  }
}

// One of the mutations of the fuzzers below, applied to `in`; `starts` are the offsets where
// frames began before mutation (targets for length-field overwrites).
void Mutate(Bytes& in, const std::vector<size_t>& starts, std::mt19937_64& rng) {
  const size_t n = in.size();
  const auto pos = [&](size_t bound) -> size_t { return bound == 0 ? 0 : rng() % bound; };
  const uint64_t op = rng() % 10;
  if (op < 4) {  // flip a bit, or set a byte to 0x00, 0xff or a random value
    if (n == 0) return;
    uint8_t& b = in[pos(n)];
    b = static_cast<uint8_t>(op == 0   ? b ^ (1u << rng() % 8)
                             : op == 1 ? 0
                             : op == 2 ? 0xff
                                       : rng());
    return;
  }
  switch (op) {
    case 4:
      in.resize(pos(n + 1));
      break;
    case 5: {  // duplicate a range
      const size_t a = pos(n + 1), len = std::min(n - a, pos(64) + 1);
      const Bytes range(in.begin() + a, in.begin() + a + len);
      in.insert(in.begin() + pos(n + 1), range.begin(), range.end());
      break;
    }
    case 6: {  // insert random bytes
      Bytes more(pos(16) + 1);
      for (auto& b : more) b = static_cast<uint8_t>(rng());
      in.insert(in.begin() + pos(n + 1), more.begin(), more.end());
      break;
    }
    case 7: {  // erase a range
      const size_t a = pos(n + 1), len = std::min(n - a, pos(32) + 1);
      in.erase(in.begin() + a, in.begin() + a + len);
      break;
    }
    default: {  // overwrite a length field (or, for proposals, any 4 bytes)
      const size_t at = starts.empty() || rng() % 4 == 0 ? pos(n) : starts[pos(starts.size())];
      const uint32_t kEdges[] = {0, 23, 24, 25, 1u << 20, (1u << 20) + 1, 0xffffffffu, 0x80000000u};
      const uint32_t v = rng() % 3 == 0   ? static_cast<uint32_t>(rng())
                         : rng() % 2 == 0 ? static_cast<uint32_t>(24 + pos(200))
                                          : kEdges[pos(8)];
      for (size_t i = 0; i < 4 && at + i < in.size(); ++i) {
        in[at + i] = static_cast<uint8_t>(v >> 8 * i);
      }
    }
  }
}

TEST(FrameCodecFuzz, MutatedStreamsInRandomPieces) {
  constexpr size_t kMax = size_t{1} << 20;
  constexpr size_t kInputs = 100000;
  std::mt19937_64 rng(0xf4a3'c0de'0001);
  std::vector<std::pair<Bytes, std::vector<size_t>>> corpus(32);
  for (auto& [bytes, starts] : corpus) {
    for (size_t i = 0, frames = 2 + rng() % 5; i < frames; ++i) {
      starts.push_back(bytes.size());
      Append(bytes, EncodeLinkFrame(RandomFrame(rng, rng() % 16 == 0 ? 3000 : 48)));
    }
  }
  size_t inputs = 0, frames_seen = 0, errors = 0;
  for (; inputs < kInputs; ++inputs) {
    const auto& [seed, starts] = corpus[rng() % corpus.size()];
    Bytes in = seed;
    for (size_t m = 0, count = rng() % 5; m < count; ++m) Mutate(in, starts, rng);
    const size_t kPieceBounds[] = {1, 16, 256, 5000};
    const size_t piece_bound = kPieceBounds[rng() % 4];
    FrameDecoder d(kMax);
    Decoded got;
    size_t largest = 0;
    for (size_t pos = 0; pos < in.size();) {
      const size_t n = std::min(in.size() - pos, 1 + static_cast<size_t>(rng() % piece_bound));
      largest = std::max(largest, n);
      got.status = d.Feed(in.data() + pos, n);
      ASSERT_LE(d.buffered_bytes(), kMax + kOverhead + largest);
      Drain(d, got.frames);
      if (!got.status.ok()) {
        ASSERT_EQ(got.status.code(), StatusCode::kDataLoss);
        ASSERT_TRUE(d.failed());
        ASSERT_EQ(d.Feed(in.data(), 1).message(), got.status.message());
        ASSERT_FALSE(d.Next().has_value());
        ++errors;
        break;
      }
      pos += n;
    }
    // Every frame is well-formed, and re-encoding them gives back the input's prefix.
    Bytes reencoded;
    for (const LinkFrame& f : got.frames) {
      const auto t = static_cast<uint8_t>(f.type);
      ASSERT_TRUE(t >= 1 && t <= 6) << int{t};
      ASSERT_LE(f.payload.size() + kLinkHeaderBytes, kMax);
      const Bytes enc = EncodeLinkFrame(f);
      ASSERT_EQ(enc.size(), kOverhead + f.payload.size());
      Append(reencoded, enc);
    }
    ASSERT_LE(reencoded.size(), in.size());
    ASSERT_TRUE(std::equal(reencoded.begin(), reencoded.end(), in.begin()));
    // The pieces make no difference: one Feed of everything gives the same result.
    const Decoded whole = DecodeWhole(in, kMax);
    ASSERT_EQ(whole.status.message(), got.status.message());
    ASSERT_EQ(whole.frames.size(), got.frames.size());
    for (size_t i = 0; i < whole.frames.size(); ++i) {
      ASSERT_TRUE(SameFrame(whole.frames[i], got.frames[i]));
    }
    frames_seen += got.frames.size();
  }
  EXPECT_GE(inputs, kInputs);
  EXPECT_GT(errors, kInputs / 10);  // the mutator does reach the error paths...
  EXPECT_GT(frames_seen, kInputs);  // ...and the frame paths
}

SessionProposal SampleProposal() {
  SessionProposal p;
  p.session_id = 42;
  p.parties = {"robot-a.fleet", "robot-b.fleet", "robot-c.fleet"};
  p.params = {{"p", "2305843009213693951"}, {"ell", "16"}, {"kappa", "40"}};
  p.task_hash = TaskListHash("[{\"id\":1},{\"id\":2}]");
  return p;
}

bool SameProposal(const SessionProposal& a, const SessionProposal& b) {
  return a.session_id == b.session_id && a.parties == b.parties && a.params == b.params &&
         a.task_hash == b.task_hash;
}

privauction::Result<SessionProposal> DecodeText(const std::string& s) {
  return DecodeProposal(ToBytes(s));
}

TEST(SessionSetup, ProposalsRoundTrip) {
  SessionProposal max = SampleProposal();
  max.session_id = std::numeric_limits<uint64_t>::max();
  max.params.clear();
  SessionProposal odd = SampleProposal();
  odd.params.emplace_back("epsilon", "a=b,c");  // '=' and ',' are fine in values
  for (const SessionProposal& p : {SampleProposal(), max, odd}) {
    const auto r = DecodeProposal(EncodeProposal(p));
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    EXPECT_TRUE(SameProposal(*r, p));
  }
}

TEST(SessionSetup, FirstDifferenceNamesTheFirstDifferingField) {
  const SessionProposal base = SampleProposal();
  EXPECT_EQ(FirstDifference(base, base).field, "");
  SessionProposal p = base;
  p.session_id = 43;
  p.task_hash = "0";
  const FieldDifference d = FirstDifference(base, p);
  EXPECT_EQ(d.field, "session");  // the first of two differences
  EXPECT_EQ(d.ours, "42");
  EXPECT_EQ(d.theirs, "43");
  p = base;
  std::swap(p.parties[1], p.parties[2]);
  EXPECT_EQ(FirstDifference(base, p).field, "parties");
  p = base;
  p.params[1].second = "32";
  EXPECT_EQ(FirstDifference(base, p).field, "param.ell");
  EXPECT_EQ(FirstDifference(base, p).theirs, "32");
  p = base;
  p.task_hash = TaskListHash("[]");
  EXPECT_EQ(FirstDifference(base, p).field, "tasks");
  // An extra parameter: on our side it is named; on theirs, our field at that position is named
  // and their value says which field they have there.
  p = base;
  p.params.emplace_back("k", "3");
  EXPECT_EQ(FirstDifference(p, base).field, "param.k");
  EXPECT_EQ(FirstDifference(base, p).field, "tasks");
  EXPECT_NE(FirstDifference(base, p).theirs.find("param.k"), std::string::npos);
  p = base;
  p.params.insert(p.params.begin() + 1, {"caps", "1"});
  EXPECT_EQ(FirstDifference(base, p).field, "param.ell");
  EXPECT_EQ(FirstDifference(p, base).field, "param.caps");
}

TEST(SessionSetup, TaskListHashIsLowercaseHexSha256) {
  EXPECT_EQ(TaskListHash(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(TaskListHash("abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  const std::string h = TaskListHash("[{\"id\":1}]");
  ASSERT_EQ(h.size(), 64u);
  EXPECT_EQ(h.find_first_not_of("0123456789abcdef"), std::string::npos);
  EXPECT_NE(h, TaskListHash("[{\"id\":2}]"));
  EXPECT_NE(TaskListHash("[]"), TaskListHash("[ ]"));
}

TEST(SessionSetup, DecodeRejectsMalformedProposals) {
  const std::string kHead = "privauction-setup 1\n";
  const std::string kTail = "parties=a,b\nparam.ell=16\ntasks=" + TaskListHash("t") + "\n";
  const std::string kGood = kHead + "session=7\n" + kTail;
  ASSERT_TRUE(DecodeText(kGood).ok());
  const std::vector<std::string> bad = {
      "",
      "privauction-setup 2\nsession=7\n" + kTail,  // wrong magic line
      "Privauction-setup 1\nsession=7\n" + kTail,
      "privauction-setup 1",
      kHead + "session=7\nparties=a,b\nparam.ell=16\n",  // missing tasks
      kHead,
      kHead + "parties=a,b\nsession=7\ntasks=x\n",  // fields out of order
      kHead + "session=7\ntasks=x\nparties=a,b\n",
      kHead + "session=7\nparam.ell=16\nparties=a,b\ntasks=x\n",
      kHead + "session=7\nsession=7\n" + kTail,
      kHead + "session=7\nparties=a\nparties=a\ntasks=x\n",
      kHead + "session=12a\n" + kTail,  // non-numeric or non-canonical id
      kHead + "session=\n" + kTail,
      kHead + "session=-1\n" + kTail,
      kHead + "session=+1\n" + kTail,
      kHead + "session= 1\n" + kTail,
      kHead + "session=07\n" + kTail,
      kHead + "session=184467440737095516150\n" + kTail,  // 21 digits
      kHead + "session=7\nparties=a,\x01\ntasks=x\n",     // non-printable bytes
      kHead + "session=7\nparties=a\ntasks=x\x7f\n",
      kHead + "session=7\nparties=a\ntasks=x\xff\n",
      kHead + "session=7\nparties=a\ntasks=x\r\n",
      kHead + "session=7\nparties=a\nparam.e\tll=1\ntasks=x\n",
      kGood + "param.k=3\n",  // a field after tasks
      kGood + "tasks=x\n",
      kHead + "session=7\n" + kTail.substr(0, kTail.size() - 1),  // unterminated line
      kHead + "session=7\n\n" + kTail,                            // bad lines, unknown field
      kHead + "=7\n" + kTail,
      kHead + "session=7\nrobots=a\n" + kTail,
  };
  for (const std::string& text : bad) {
    const auto r = DecodeText(text);
    ASSERT_FALSE(r.ok()) << text;
    EXPECT_EQ(r.status().code(), StatusCode::kDataLoss) << text;
    EXPECT_NE(r.status().message().find("set-up proposal"), std::string::npos);
  }
  // The size limit is 64 KiB, exactly.
  SessionProposal p = SampleProposal();
  p.params.emplace_back("pad", "");
  p.params.back().second.assign(64 * 1024 - EncodeProposal(p).size(), 'x');
  Bytes bytes = EncodeProposal(p);
  ASSERT_EQ(bytes.size(), 64u * 1024);
  EXPECT_TRUE(DecodeProposal(bytes).ok());
  p.params.back().second += "x";
  EXPECT_EQ(DecodeProposal(EncodeProposal(p)).status().code(), StatusCode::kDataLoss);
  // Messages do not echo the input.
  const auto r = DecodeText(kHead + "session=SECRET\n" + kTail);
  EXPECT_EQ(r.status().message().find("SECRET"), std::string::npos);
}

TEST(SessionSetup, DecodeRejectsSessionIdAboveUint64Max) {
  // Found by this suite: std::stoull threw out of DecodeProposal on such ids.
  const std::string tail = "parties=a\ntasks=x\n";
  for (const std::string id : {"18446744073709551616", "99999999999999999999"}) {
    const auto r = DecodeText("privauction-setup 1\nsession=" + id + "\n" + tail);
    EXPECT_EQ(r.status().code(), StatusCode::kDataLoss);
  }
  const auto max = DecodeText("privauction-setup 1\nsession=18446744073709551615\n" + tail);
  ASSERT_TRUE(max.ok());
  EXPECT_EQ(max->session_id, ~uint64_t{0});
}

TEST(SessionSetup, EmptyPartyIdsAreKeptByTheEncoderAndRefusedByTheDecoder) {
  // Found by this suite: the encoder used to drop a leading empty id.
  SessionProposal p = SampleProposal();
  p.parties = {"", "robot-a"};
  const Bytes enc = EncodeProposal(p);
  EXPECT_NE(std::string(enc.begin(), enc.end()).find("parties=,robot-a\n"), std::string::npos);
  EXPECT_EQ(DecodeProposal(enc).status().code(), StatusCode::kDataLoss);
  SessionProposal q = p;
  q.parties = {"robot-a"};
  EXPECT_EQ(FirstDifference(p, q).field, "parties");
}

TEST(SessionSetupFuzz, MutatedProposals) {
  constexpr size_t kInputs = 100000;
  std::mt19937_64 rng(0x5e7'0b'0001);
  std::vector<Bytes> corpus;
  for (int i = 0; i < 16; ++i) {
    SessionProposal p = SampleProposal();
    p.session_id = i % 4 == 0 ? std::numeric_limits<uint64_t>::max() : rng() >> (rng() % 64);
    p.parties.resize(1 + rng() % 3);
    p.params.resize(rng() % 4);
    if (i % 3 == 0) p.params.emplace_back("epsilon", "1/2,1/4,1/8");
    corpus.push_back(EncodeProposal(p));
  }
  const std::string kSpecial = "=\n,.0123456789";
  size_t inputs = 0, accepted = 0;
  for (; inputs < kInputs; ++inputs) {
    Bytes in = corpus[rng() % corpus.size()];
    for (size_t m = 0, count = 1 + rng() % 3; m < count; ++m) {
      if (rng() % 4 == 0 && !in.empty()) {
        in[rng() % in.size()] = static_cast<uint8_t>(kSpecial[rng() % kSpecial.size()]);
      } else {
        Mutate(in, {}, rng);
      }
    }
    std::optional<privauction::Result<SessionProposal>> r;
    r.emplace(DecodeProposal(in));  // must never throw
    if (!r->ok()) {
      ASSERT_EQ(r->status().code(), StatusCode::kDataLoss);
      continue;
    }
    ++accepted;
    // The encoding is canonical: what decodes re-encodes to the same bytes, and decodes again
    // to an equal proposal.
    const Bytes again = EncodeProposal(**r);
    ASSERT_EQ(std::string(again.begin(), again.end()), std::string(in.begin(), in.end()));
    const auto r2 = DecodeProposal(again);
    ASSERT_TRUE(r2.ok());
    ASSERT_TRUE(SameProposal(*r2, **r));
  }
  EXPECT_GE(inputs, kInputs);
  EXPECT_GT(accepted, kInputs / 50);
  EXPECT_LT(accepted, kInputs / 2);
}

// Frames carry PRSS keys at set-up: what the decoder has handed out must not linger in it.
TEST(FrameDecoder, WipesWhatItHasHandedOut) {
  const Bytes key_bytes(100, 0xab), more(100, 0xcd);
  const Bytes first = EncodeLinkFrame(LinkFrameType::kData, 1, 1, 0, key_bytes.data(),
                                      key_bytes.size());
  const Bytes second = EncodeLinkFrame(LinkFrameType::kData, 1, 2, 0, more.data(), more.size());
  Bytes stream = first;
  stream.insert(stream.end(), second.begin(), second.begin() + 60);  // and part of the next
  FrameDecoder d;
  ASSERT_TRUE(d.Feed(stream.data(), stream.size()).ok());
  auto f = d.Next();
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->payload, key_bytes);
  EXPECT_EQ(d.buffered_bytes(), 60u);
  auto contains_run = [](std::span<const uint8_t> s, uint8_t byte) {
    int run = 0;
    for (const uint8_t b : s) {
      run = b == byte ? run + 1 : 0;
      if (run >= 8) return true;
    }
    return false;
  };
  EXPECT_FALSE(contains_run(d.storage_for_tests(), 0xab)) << "a handed-out payload lingers";
  // Growing past the first storage, then draining everything, leaves only zeros behind.
  const Bytes big(8000, 0xcd);
  const Bytes third = EncodeLinkFrame(LinkFrameType::kData, 1, 3, 0, big.data(), big.size());
  Bytes rest(second.begin() + 60, second.end());
  rest.insert(rest.end(), third.begin(), third.end());
  ASSERT_TRUE(d.Feed(rest.data(), rest.size()).ok());
  ASSERT_TRUE(d.Next().has_value());
  ASSERT_TRUE(d.Next().has_value());
  EXPECT_EQ(d.buffered_bytes(), 0u);
  for (const uint8_t b : d.storage_for_tests()) ASSERT_EQ(b, 0) << "storage not wiped";
}

}  // namespace
}  // namespace privauctiond::net
