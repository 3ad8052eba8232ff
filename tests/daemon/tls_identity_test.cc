// tls_identity.h. Issue 23: a peer's id is compared with the certificate's DNS subjectAltName
// entries byte for byte; X509_check_host, used before, compares ASCII case-insensitively, so a
// certificate for DNS:ROBOT-02 was taken as robot-02 (doc/threat-model.md says "compared
// exactly"). And the PEM reader that reads the daemon's key.
#include "privauctiond/net/tls_identity.h"

#include <array>
#include <chrono>
#include <cstdio>
#include <string>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/ssl.hpp>
#include <gtest/gtest.h>
#include <openssl/pem.h>
#include <unistd.h>

#include "privauction/testkit/captured_log.h"
#include "privauction/testkit/loopback_fleet.h"
#include "privauction/testkit/pki.h"
#include "privauctiond/net/openssl_ptr.h"

namespace privauctiond::net {
namespace {

using privauction::testkit::CapturedLog;
using privauction::testkit::IssueOptions;
using privauction::testkit::LoopbackFleet;
using privauction::testkit::LoopbackFleetOptions;
using privauction::testkit::TestPki;
namespace asio = boost::asio;
namespace ssl = boost::asio::ssl;

OpensslPtr<X509, X509_free> Parse(const std::string& pem) {
  OpensslPtr<BIO, BIO_free> bio(BIO_new_mem_buf(pem.data(), static_cast<int>(pem.size())));
  return OpensslPtr<X509, X509_free>(PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr));
}

TEST(TlsIdentityTest, DnsNamesAreComparedByteForByte) {
  auto pki = TestPki::Create("identity-test-ca");
  ASSERT_TRUE(pki.ok());
  IssueOptions o;
  o.extra_dns_names = {"ROBOT-02", "Robot-03", "robot-04."};
  auto leaf = pki->Issue("robot-09", o);
  ASSERT_TRUE(leaf.ok()) << leaf.status().ToString();
  const auto cert = Parse(leaf->cert_pem);
  ASSERT_NE(cert, nullptr);
  EXPECT_TRUE(CertificateNamesPeer(cert.get(), "robot-09"));
  EXPECT_FALSE(CertificateNamesPeer(cert.get(), "robot-02"));
  EXPECT_FALSE(CertificateNamesPeer(cert.get(), "robot-03"));
  EXPECT_FALSE(CertificateNamesPeer(cert.get(), "robot-04"));
  EXPECT_FALSE(CertificateNamesPeer(cert.get(), "robot-0"));  // no prefix match either
  EXPECT_TRUE(
      FleetPeersNamed(cert.get(), {"robot-01", "robot-02", "robot-03", "robot-04"}).empty());
  EXPECT_EQ(FleetPeersNamed(cert.get(), {"robot-01", "robot-09"}), std::vector<int>{1});
}

// Over the mesh: an outsider whose certificate names P00 (and its own id) knocks on p01, which
// p00 dials by the rule, so p01 would have taken it for p00; it is refused as naming no peer.
TEST(TlsIdentityTest, UpperCaseNameOfAPeerIsRefusedByTheMesh) {
  CapturedLog log;
  LoopbackFleetOptions fo;
  fo.parties = 2;
  fo.log = log.logger;
  auto fleet = LoopbackFleet::Start(fo);
  ASSERT_TRUE(fleet.ok()) << fleet.status().ToString();
  IssueOptions o;
  o.extra_dns_names = {"P00"};
  auto cred = (*fleet)->pki().Issue("p07", o);
  ASSERT_TRUE(cred.ok()) << cred.status().ToString();

  asio::io_context io;
  ssl::context ctx(ssl::context::tls);
  ctx.set_verify_mode(ssl::verify_none);
  ctx.use_certificate_chain(asio::buffer(cred->cert_pem));
  ctx.use_private_key(asio::buffer(cred->key_pem), ssl::context::pem);
  ssl::stream<asio::ip::tcp::socket> stream(io, ctx);
  boost::system::error_code ec;
  stream.lowest_layer().connect(
      {asio::ip::address_v4::loopback(), (*fleet)->mesh(1).listen_port()}, ec);
  ASSERT_FALSE(ec) << ec.message();
  timeval tv{5, 0};
  ::setsockopt(stream.lowest_layer().native_handle(), SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
  stream.handshake(ssl::stream_base::client, ec);
  if (!ec) {  // TLS 1.3: the server's refusal shows on the first read
    std::array<uint8_t, 4096> buf;
    for (int i = 0; i < 100 && !ec; ++i) stream.read_some(asio::buffer(buf), ec);
  }
  EXPECT_TRUE(ec);
  EXPECT_TRUE(log.WaitFor({"connection from 127.0.0.1", "refused",
                           "certificate names no peer of this fleet (its DNS names: p07, P00)"}))
      << log.Dump();
  EXPECT_TRUE((*fleet)->mesh(0).IsUp(1));
  EXPECT_TRUE((*fleet)->mesh(1).IsUp(0));
}

// The PEM reader (the daemon reads its key with it) reads with read(2) into one buffer it wipes
// whenever it outgrows it; these pin its results, not the wiping.
TEST(ReadTextFileTest, ReadsWholeFilesAndNamesFailures) {
  char tmpl[] = "/tmp/privauctiond-read-XXXXXX";
  ASSERT_NE(::mkdtemp(tmpl), nullptr);
  const std::string dir = tmpl, path = dir + "/big.pem";
  std::string text;
  for (int i = 0; text.size() < 100000; ++i) text += "line " + std::to_string(i) + "\n";
  {
    std::FILE* f = std::fopen(path.c_str(), "w");
    ASSERT_NE(f, nullptr);
    ASSERT_EQ(std::fwrite(text.data(), 1, text.size(), f), text.size());
    std::fclose(f);
  }
  auto r = ReadTextFile(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(*r, text);
  // A file whose size stat does not know (grows the buffer as it reads).
  r = ReadTextFile("/proc/self/status");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_NE(r->find("Pid:"), std::string::npos);
  r = ReadTextFile(dir + "/absent.pem");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message(), "cannot read " + dir + "/absent.pem: No such file or directory");
  r = ReadTextFile(dir);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message(), "error reading " + dir + ": Is a directory");
  r = ReadTextFile("/dev/zero");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message(), "/dev/zero: larger than 16 MiB");
  ::unlink(path.c_str());
  ::rmdir(dir.c_str());
}

}  // namespace
}  // namespace privauctiond::net
