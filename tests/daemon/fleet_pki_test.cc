// Tests for the product PKI (fleet_pki.h): the CSR round trip a real fleet uses (request on the
// robot, sign on the CA host, the certificate verifies against the CA, names the id and matches
// the key that never left the robot), refusal of bad requests, and the files' modes. Checked
// with OpenSSL itself (X509_STORE verification, X509_check_host, X509_check_private_key).
#include "privauctiond/fleet_pki.h"

#include <gtest/gtest.h>
#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>
#include <openssl/x509v3.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "privauctiond/net/openssl_ptr.h"

namespace privauctiond {
namespace {

using privauction::StatusCode;

using BioPtr = net::OpensslPtr<BIO, BIO_free_all>;
using KeyPtr = net::OpensslPtr<EVP_PKEY, EVP_PKEY_free>;
using X509Ptr = net::OpensslPtr<X509, X509_free>;
using RequestPtr = net::OpensslPtr<X509_REQ, X509_REQ_free>;
using StorePtr = net::OpensslPtr<X509_STORE, X509_STORE_free>;
using StoreCtxPtr = net::OpensslPtr<X509_STORE_CTX, X509_STORE_CTX_free>;

X509Ptr ParseCert(const std::string& pem) {
  BioPtr bio(BIO_new_mem_buf(pem.data(), static_cast<int>(pem.size())));
  return X509Ptr(bio ? PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr) : nullptr);
}

KeyPtr ParseKey(const std::string& pem) {
  BioPtr bio(BIO_new_mem_buf(pem.data(), static_cast<int>(pem.size())));
  return KeyPtr(bio ? PEM_read_bio_PrivateKey(bio.get(), nullptr, nullptr, nullptr) : nullptr);
}

std::string ToPem(X509_REQ* req) {
  BioPtr bio(BIO_new(BIO_s_mem()));
  PEM_write_bio_X509_REQ(bio.get(), req);
  char* data = nullptr;
  const long n = BIO_get_mem_data(bio.get(), &data);
  return std::string(data, static_cast<size_t>(n));
}

// X509_V_OK when leaf_pem verifies against a store holding only ca_pem for TLS client and
// server use.
int Verify(const std::string& ca_pem, const std::string& leaf_pem, int purpose) {
  X509Ptr ca = ParseCert(ca_pem);
  X509Ptr leaf = ParseCert(leaf_pem);
  StorePtr store(X509_STORE_new());
  StoreCtxPtr ctx(X509_STORE_CTX_new());
  if (!ca || !leaf || X509_STORE_add_cert(store.get(), ca.get()) != 1 ||
      X509_STORE_CTX_init(ctx.get(), store.get(), leaf.get(), nullptr) != 1) {
    ADD_FAILURE() << "cannot set up verification";
    return X509_V_ERR_UNSPECIFIED;
  }
  X509_STORE_CTX_set_purpose(ctx.get(), purpose);
  const int ok = X509_verify_cert(ctx.get());
  const int err = X509_STORE_CTX_get_error(ctx.get());
  ERR_clear_error();
  return ok == 1 ? X509_V_OK : (err == X509_V_OK ? X509_V_ERR_UNSPECIFIED : err);
}

bool NamesHost(X509* cert, const std::string& host) {
  return X509_check_host(cert, host.data(), host.size(), X509_CHECK_FLAG_NEVER_CHECK_SUBJECT,
                         nullptr) == 1;
}

unsigned ModeOf(const std::string& path) {
  struct stat st;
  return stat(path.c_str(), &st) == 0 ? (st.st_mode & 07777) : 0xffffffffu;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class FleetPkiTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto ca = FleetCa::Create("test fleet CA");
    ASSERT_TRUE(ca.ok()) << ca.status().ToString();
    ca_ = std::make_unique<FleetCa>(std::move(ca).value());
    char tmpl[] = "/tmp/fleet_pki_test.XXXXXX";
    ASSERT_NE(mkdtemp(tmpl), nullptr);
    root_ = tmpl;
  }
  void TearDown() override {
    std::error_code ec;
    if (!root_.empty()) std::filesystem::remove_all(root_, ec);
  }

  std::unique_ptr<FleetCa> ca_;
  std::string root_;
};

TEST_F(FleetPkiTest, RequestSignRoundTrip) {
  auto req = MakeCertificateRequest("robot-07");
  ASSERT_TRUE(req.ok()) << req.status().ToString();
  EXPECT_NE(req->csr_pem.find("-----BEGIN CERTIFICATE REQUEST-----"), std::string::npos);
  EXPECT_NE(req->key_pem.find("-----BEGIN PRIVATE KEY-----"), std::string::npos);
  EXPECT_EQ(req->csr_pem.find("PRIVATE"), std::string::npos);  // the request carries no key

  auto id = CheckCertificateRequest(req->csr_pem);
  ASSERT_TRUE(id.ok()) << id.status().ToString();
  EXPECT_EQ(*id, "robot-07");

  std::string named;
  auto cert_pem = ca_->SignRequest(req->csr_pem, 90, "", &named);
  ASSERT_TRUE(cert_pem.ok()) << cert_pem.status().ToString();
  EXPECT_EQ(named, "robot-07");
  EXPECT_EQ(Verify(ca_->cert_pem(), *cert_pem, X509_PURPOSE_SSL_CLIENT), X509_V_OK);
  EXPECT_EQ(Verify(ca_->cert_pem(), *cert_pem, X509_PURPOSE_SSL_SERVER), X509_V_OK);

  X509Ptr cert = ParseCert(*cert_pem);
  KeyPtr key = ParseKey(req->key_pem);
  ASSERT_TRUE(cert && key);
  EXPECT_TRUE(NamesHost(cert.get(), "robot-07"));
  EXPECT_FALSE(NamesHost(cert.get(), "robot-08"));
  EXPECT_EQ(X509_check_private_key(cert.get(), key.get()), 1);
  EXPECT_EQ(X509_check_ca(cert.get()), 0);
  EXPECT_EQ(X509_get_extended_key_usage(cert.get()),
            static_cast<uint32_t>(XKU_SSL_SERVER | XKU_SSL_CLIENT));
  EXPECT_EQ(X509_get_key_usage(cert.get()), static_cast<uint32_t>(KU_DIGITAL_SIGNATURE));
  const int days_left = [&] {
    int days = 0, secs = 0;
    ASN1_TIME_diff(&days, &secs, nullptr, X509_get0_notAfter(cert.get()));
    return days;
  }();
  EXPECT_GE(days_left, 89);
  EXPECT_LE(days_left, 90);

  // Another CA's certificate does not verify; the expected-id check holds.
  auto other = FleetCa::Create("other CA");
  ASSERT_TRUE(other.ok());
  EXPECT_NE(Verify(other->cert_pem(), *cert_pem, X509_PURPOSE_SSL_CLIENT), X509_V_OK);
  auto wrong_id = ca_->SignRequest(req->csr_pem, 90, "robot-08");
  ASSERT_FALSE(wrong_id.ok());
  EXPECT_NE(wrong_id.status().message().find("robot-08"), std::string::npos);
  EXPECT_EQ(ca_->SignRequest(req->csr_pem, 0).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ca_->SignRequest(req->csr_pem, kMaxCertValidDays + 1).status().code(),
            StatusCode::kInvalidArgument);
}

// A request that asks for CA:TRUE gets a CA:FALSE leaf: nothing of a request is copied.
TEST_F(FleetPkiTest, SigningCopiesNoRequestedExtension) {
  KeyPtr key(EVP_EC_gen("P-256"));
  RequestPtr req(X509_REQ_new());
  X509_NAME_add_entry_by_NID(X509_REQ_get_subject_name(req.get()), NID_commonName, MBSTRING_UTF8,
                             reinterpret_cast<const unsigned char*>("robot-01"), -1, -1, 0);
  X509_REQ_set_pubkey(req.get(), key.get());
  STACK_OF(X509_EXTENSION)* exts = sk_X509_EXTENSION_new_null();
  sk_X509_EXTENSION_push(exts, X509V3_EXT_conf_nid(nullptr, nullptr, NID_subject_alt_name,
                                                   "DNS:robot-01"));
  sk_X509_EXTENSION_push(exts, X509V3_EXT_conf_nid(nullptr, nullptr, NID_basic_constraints,
                                                   "critical,CA:TRUE"));
  X509_REQ_add_extensions(req.get(), exts);
  sk_X509_EXTENSION_pop_free(exts, X509_EXTENSION_free);
  ASSERT_GT(X509_REQ_sign(req.get(), key.get(), EVP_sha256()), 0);
  auto cert_pem = ca_->SignRequest(ToPem(req.get()), 30);
  ASSERT_TRUE(cert_pem.ok()) << cert_pem.status().ToString();
  X509Ptr cert = ParseCert(*cert_pem);
  ASSERT_TRUE(cert);
  EXPECT_EQ(X509_check_ca(cert.get()), 0);
}

// Builds a request with the given SAN value ("" for none) and CN, signed by a P-256 key.
std::string MakeRequest(const std::string& san, const std::string& cn) {
  KeyPtr key(EVP_EC_gen("P-256"));
  RequestPtr req(X509_REQ_new());
  if (!cn.empty()) {
    X509_NAME_add_entry_by_NID(X509_REQ_get_subject_name(req.get()), NID_commonName,
                               MBSTRING_UTF8, reinterpret_cast<const unsigned char*>(cn.c_str()),
                               -1, -1, 0);
  }
  X509_REQ_set_pubkey(req.get(), key.get());
  if (!san.empty()) {
    STACK_OF(X509_EXTENSION)* exts = sk_X509_EXTENSION_new_null();
    sk_X509_EXTENSION_push(exts, X509V3_EXT_conf_nid(nullptr, nullptr, NID_subject_alt_name,
                                                     san.c_str()));
    X509_REQ_add_extensions(req.get(), exts);
    sk_X509_EXTENSION_pop_free(exts, X509_EXTENSION_free);
  }
  X509_REQ_sign(req.get(), key.get(), EVP_sha256());
  return ToPem(req.get());
}

TEST_F(FleetPkiTest, BadRequestsAreRefusedWithTheReason) {
  struct Case {
    std::string csr;
    std::string reason;
  };
  auto good = MakeCertificateRequest("robot-01");
  ASSERT_TRUE(good.ok());
  std::string tampered = good->csr_pem;
  // Flip one base64 character in the middle of the body: the signature no longer verifies (or
  // the DER no longer parses).
  const size_t mid = tampered.size() / 2;
  tampered[mid] = tampered[mid] == 'A' ? 'B' : 'A';
  const std::vector<Case> cases = {
      {"", "not a PEM certificate request"},
      {"-----BEGIN CERTIFICATE REQUEST-----\nAAAA\n-----END CERTIFICATE REQUEST-----\n",
       "not a PEM certificate request"},
      {ca_->cert_pem(), "not a PEM certificate request"},
      {MakeRequest("", "robot-01"), "no subjectAltName"},
      {MakeRequest("DNS:Robot_A", "Robot_A"), "no valid peer id"},
      {MakeRequest("DNS:robot-01,DNS:robot-02", "robot-01"), "exactly one name"},
      {MakeRequest("IP:127.0.0.1", "robot-01"), "not a DNS name"},
      {MakeRequest("DNS:robot-01", "robot-02"), "CN differs"},
      {std::string(70000, 'x'), "larger than 64 KiB"},
  };
  for (const Case& c : cases) {
    auto id = CheckCertificateRequest(c.csr);
    ASSERT_FALSE(id.ok()) << c.reason;
    EXPECT_EQ(id.status().code(), StatusCode::kInvalidArgument) << c.reason;
    EXPECT_NE(id.status().message().find(c.reason), std::string::npos)
        << id.status().message() << " should say " << c.reason;
    EXPECT_FALSE(ca_->SignRequest(c.csr, 30).ok()) << c.reason;
  }
  auto t = CheckCertificateRequest(tampered);
  EXPECT_FALSE(t.ok());
  EXPECT_EQ(ERR_peek_error(), 0UL);  // failures leave no stale OpenSSL errors behind
  EXPECT_EQ(MakeCertificateRequest("Robot_A").status().code(), StatusCode::kInvalidArgument);
}

TEST_F(FleetPkiTest, SaveAndLoadKeepTheCaKeyPrivate) {
  const std::string dir = root_ + "/ca";
  ASSERT_TRUE(ca_->Save(dir).ok());
  EXPECT_EQ(ModeOf(dir), 0700u);
  EXPECT_EQ(ModeOf(dir + "/ca.key"), 0600u);
  EXPECT_EQ(ModeOf(dir + "/ca.pem"), 0644u);
  EXPECT_EQ(ReadFile(dir + "/ca.pem"), ca_->cert_pem());

  // A CA key is never replaced.
  const std::string key_before = ReadFile(dir + "/ca.key");
  auto other = FleetCa::Create("other CA");
  ASSERT_TRUE(other.ok());
  const auto again = other->Save(dir);
  EXPECT_EQ(again.code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(again.message().find("exists"), std::string::npos);
  EXPECT_EQ(ReadFile(dir + "/ca.key"), key_before);

  auto loaded = FleetCa::Load(dir);
  ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
  EXPECT_EQ(loaded->cert_pem(), ca_->cert_pem());
  auto req = MakeCertificateRequest("helper-01");
  ASSERT_TRUE(req.ok());
  auto cert = loaded->SignRequest(req->csr_pem, 30);
  ASSERT_TRUE(cert.ok()) << cert.status().ToString();
  EXPECT_EQ(Verify(ca_->cert_pem(), *cert, X509_PURPOSE_SSL_SERVER), X509_V_OK);

  ASSERT_EQ(chmod((dir + "/ca.key").c_str(), 0640), 0);
  const auto exposed = FleetCa::Load(dir);
  EXPECT_EQ(exposed.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(exposed.status().message().find("chmod 600"), std::string::npos);
  EXPECT_FALSE(FleetCa::Load(root_ + "/missing").ok());

  // A leaf is not a CA, and a key must match its certificate.
  auto leaf = ca_->Issue(FleetLeafSpec("robot-01", 30));
  ASSERT_TRUE(leaf.ok());
  EXPECT_EQ(FleetCa::FromPem(leaf->cert_pem, leaf->key_pem).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(FleetCa::FromPem(ca_->cert_pem(), leaf->key_pem).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(ERR_peek_error(), 0UL);
}

TEST_F(FleetPkiTest, WritePemFileModesAndNoReplace) {
  const std::string secret = root_ + "/k.key";
  const std::string pub = root_ + "/c.pem";
  ASSERT_TRUE(WritePemFile(secret, "secret", FileSecrecy::kSecret).ok());
  ASSERT_TRUE(WritePemFile(pub, "public", FileSecrecy::kPublic).ok());
  EXPECT_EQ(ModeOf(secret), 0600u);
  EXPECT_EQ(ModeOf(pub), 0644u);
  const auto refused = WritePemFile(secret, "other", FileSecrecy::kSecret, Replace::kNo);
  EXPECT_EQ(refused.code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(refused.message().find(secret), std::string::npos);
  EXPECT_EQ(ReadFile(secret), "secret");
  ASSERT_TRUE(WritePemFile(secret, "new", FileSecrecy::kSecret, Replace::kYes).ok());
  EXPECT_EQ(ReadFile(secret), "new");
  EXPECT_EQ(ModeOf(secret), 0600u);
  // No temporary files left behind.
  size_t entries = 0;
  for (const auto& e : std::filesystem::directory_iterator(root_)) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 2u);
  EXPECT_EQ(WritePemFile(root_ + "/no/such/dir/x", "x", FileSecrecy::kPublic).code(),
            StatusCode::kInternal);
  EXPECT_EQ(EnsurePrivateDirectory(pub).code(), StatusCode::kFailedPrecondition);
}

TEST(WipeSecretTest, EmptiesTheString) {
  std::string s = "-----BEGIN PRIVATE KEY-----";
  WipeSecret(s);
  EXPECT_TRUE(s.empty());
}

}  // namespace
}  // namespace privauctiond
