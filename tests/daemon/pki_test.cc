// Tests for TestPki: the certificates it issues are checked with OpenSSL itself (X509_STORE
// verification, X509_check_host, X509_check_private_key, SSL_CTX loading), and WriteFleet's
// files are checked with stat.
#include "privauction/testkit/pki.h"
#include "privauctiond/net/openssl_ptr.h"

#include <gtest/gtest.h>
#include <openssl/bio.h>
#include <openssl/crypto.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/ssl.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>
#include <openssl/x509v3.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace privauctiond::net {
namespace {

using namespace privauction::testkit;  // throwaway PKI, relays, log capture

using privauction::StatusCode;

using BioPtr = OpensslPtr<BIO, BIO_free_all>;
using KeyPtr = OpensslPtr<EVP_PKEY, EVP_PKEY_free>;
using X509Ptr = OpensslPtr<X509, X509_free>;
using StorePtr = OpensslPtr<X509_STORE, X509_STORE_free>;
using StoreCtxPtr = OpensslPtr<X509_STORE_CTX, X509_STORE_CTX_free>;
using SslCtxPtr = OpensslPtr<SSL_CTX, SSL_CTX_free>;
using TimePtr = OpensslPtr<ASN1_TIME, ASN1_TIME_free>;
using BasicConstraintsPtr = OpensslPtr<BASIC_CONSTRAINTS, BASIC_CONSTRAINTS_free>;

X509Ptr ParseCert(const std::string& pem) {
  BioPtr bio(BIO_new_mem_buf(pem.data(), static_cast<int>(pem.size())));
  return X509Ptr(bio ? PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr) : nullptr);
}

KeyPtr ParseKey(const std::string& pem) {
  BioPtr bio(BIO_new_mem_buf(pem.data(), static_cast<int>(pem.size())));
  return KeyPtr(bio ? PEM_read_bio_PrivateKey(bio.get(), nullptr, nullptr, nullptr) : nullptr);
}

// Verifies leaf_pem against a store holding only ca_pem, for TLS purpose `purpose` (0: none).
// Returns the X509_V_* result (X509_V_OK on success).
int Verify(const std::string& ca_pem, const std::string& leaf_pem, int purpose = 0) {
  X509Ptr ca = ParseCert(ca_pem);
  X509Ptr leaf = ParseCert(leaf_pem);
  StorePtr store(X509_STORE_new());
  StoreCtxPtr ctx(X509_STORE_CTX_new());
  if (!ca || !leaf || !store || !ctx || X509_STORE_add_cert(store.get(), ca.get()) != 1 ||
      X509_STORE_CTX_init(ctx.get(), store.get(), leaf.get(), nullptr) != 1) {
    ADD_FAILURE() << "cannot set up verification";
    return X509_V_ERR_UNSPECIFIED;
  }
  if (purpose != 0) X509_STORE_CTX_set_purpose(ctx.get(), purpose);
  const int ok = X509_verify_cert(ctx.get());
  const int err = X509_STORE_CTX_get_error(ctx.get());
  ERR_clear_error();
  return ok == 1 ? X509_V_OK : (err == X509_V_OK ? X509_V_ERR_UNSPECIFIED : err);
}

// X509_check_host against the subjectAltName only, never the subject CN.
int CheckSanHost(const std::string& cert_pem, const std::string& host) {
  X509Ptr cert = ParseCert(cert_pem);
  if (!cert) return -1;
  return X509_check_host(cert.get(), host.data(), host.size(), X509_CHECK_FLAG_NEVER_CHECK_SUBJECT,
                         nullptr);
}

std::string SubjectCn(const X509* cert) {
  char buf[256] = {};
  X509_NAME_get_text_by_NID(X509_get_subject_name(cert), NID_commonName, buf, sizeof(buf));
  return buf;
}

// Seconds from `from` to `to`.
int64_t SecondsBetween(const ASN1_TIME* from, const ASN1_TIME* to) {
  int days = 0;
  int secs = 0;
  EXPECT_EQ(ASN1_TIME_diff(&days, &secs, from, to), 1);
  return int64_t{days} * 86400 + secs;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

mode_t ModeOf(const std::string& path) {
  struct stat st;
  if (stat(path.c_str(), &st) != 0) return static_cast<mode_t>(-1);
  return st.st_mode & 07777;
}

class PkiTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto pki = TestPki::Create("fleet-ca");
    ASSERT_TRUE(pki.ok()) << pki.status().ToString();
    pki_ = new TestPki(std::move(pki).value());
  }
  static void TearDownTestSuite() {
    delete pki_;
    pki_ = nullptr;
  }

  static PemCredential MustIssue(const std::string& id, const IssueOptions& opts = {}) {
    auto cred = pki_->Issue(id, opts);
    EXPECT_TRUE(cred.ok()) << cred.status().ToString();
    return cred.ok() ? std::move(cred).value() : PemCredential{};
  }

  static TestPki* pki_;
};

TestPki* PkiTest::pki_ = nullptr;

TEST_F(PkiTest, LeafVerifiesAgainstItsCaForTlsServerAndClient) {
  const PemCredential cred = MustIssue("robot-a");
  EXPECT_EQ(Verify(pki_->ca_cert_pem(), cred.cert_pem), X509_V_OK);
  EXPECT_EQ(Verify(pki_->ca_cert_pem(), cred.cert_pem, X509_PURPOSE_SSL_SERVER), X509_V_OK);
  EXPECT_EQ(Verify(pki_->ca_cert_pem(), cred.cert_pem, X509_PURPOSE_SSL_CLIENT), X509_V_OK);
}

TEST_F(PkiTest, LeafDoesNotVerifyAgainstAnotherCa) {
  auto other = TestPki::Create("fleet-ca");  // same name, different key
  ASSERT_TRUE(other.ok()) << other.status().ToString();
  const PemCredential cred = MustIssue("robot-a");
  const int err = Verify(other->ca_cert_pem(), cred.cert_pem);
  EXPECT_NE(err, X509_V_OK);
  EXPECT_TRUE(err == X509_V_ERR_CERT_SIGNATURE_FAILURE ||
              err == X509_V_ERR_UNABLE_TO_GET_ISSUER_CERT_LOCALLY)
      << X509_verify_cert_error_string(err);
}

TEST_F(PkiTest, SanMatchesPeerIdOnly) {
  const PemCredential cred = MustIssue("robot-a");
  EXPECT_EQ(CheckSanHost(cred.cert_pem, "robot-a"), 1);
  EXPECT_EQ(CheckSanHost(cred.cert_pem, "ROBOT-A"), 1);  // DNS names compare case-insensitively
  EXPECT_EQ(CheckSanHost(cred.cert_pem, "robot-b"), 0);
  EXPECT_EQ(CheckSanHost(cred.cert_pem, "robot-a.fleet"), 0);
}

TEST_F(PkiTest, NoSanFailsHostCheckEvenThoughCnIsThePeerId) {
  IssueOptions opts;
  opts.dns_san = false;
  const PemCredential cred = MustIssue("robot-a", opts);
  X509Ptr cert = ParseCert(cred.cert_pem);
  ASSERT_TRUE(cert);
  EXPECT_LT(X509_get_ext_by_NID(cert.get(), NID_subject_alt_name, -1), 0);
  EXPECT_EQ(SubjectCn(cert.get()), "robot-a");
  EXPECT_EQ(CheckSanHost(cred.cert_pem, "robot-a"), 0);
  // Without NEVER_CHECK_SUBJECT OpenSSL would fall back to the CN: that is why callers set it.
  EXPECT_EQ(X509_check_host(cert.get(), "robot-a", 0, 0, nullptr), 1);
  EXPECT_EQ(Verify(pki_->ca_cert_pem(), cred.cert_pem), X509_V_OK);
}

TEST_F(PkiTest, CommonNameOptionChangesOnlyTheSubject) {
  IssueOptions opts;
  opts.common_name = "Robot A (warehouse 3)";
  const PemCredential cred = MustIssue("robot-a", opts);
  X509Ptr cert = ParseCert(cred.cert_pem);
  ASSERT_TRUE(cert);
  EXPECT_EQ(SubjectCn(cert.get()), "Robot A (warehouse 3)");
  EXPECT_EQ(CheckSanHost(cred.cert_pem, "robot-a"), 1);
}

TEST_F(PkiTest, ExpiredLeafFailsWithCertHasExpired) {
  IssueOptions opts;
  opts.expired = true;
  const PemCredential cred = MustIssue("robot-a", opts);
  EXPECT_EQ(Verify(pki_->ca_cert_pem(), cred.cert_pem), X509_V_ERR_CERT_HAS_EXPIRED);
  X509Ptr cert = ParseCert(cred.cert_pem);
  ASSERT_TRUE(cert);
  TimePtr now(ASN1_TIME_set(nullptr, std::time(nullptr)));
  EXPECT_NEAR(SecondsBetween(X509_get0_notBefore(cert.get()), now.get()), 2 * 86400, 60);
  EXPECT_NEAR(SecondsBetween(X509_get0_notAfter(cert.get()), now.get()), 86400, 60);
}

TEST_F(PkiTest, LeafValidityStartsAnHourAgoAndLastsValidDays) {
  IssueOptions opts;
  opts.valid_days = 7;
  const PemCredential cred = MustIssue("robot-a", opts);
  X509Ptr cert = ParseCert(cred.cert_pem);
  ASSERT_TRUE(cert);
  TimePtr now(ASN1_TIME_set(nullptr, std::time(nullptr)));
  EXPECT_NEAR(SecondsBetween(X509_get0_notBefore(cert.get()), now.get()), 3600, 60);
  EXPECT_NEAR(SecondsBetween(now.get(), X509_get0_notAfter(cert.get())), 7 * 86400, 60);
}

TEST_F(PkiTest, CaCertIsASelfSignedCa) {
  X509Ptr ca = ParseCert(pki_->ca_cert_pem());
  ASSERT_TRUE(ca);
  int critical = -1;
  BasicConstraintsPtr bc(static_cast<BASIC_CONSTRAINTS*>(
      X509_get_ext_d2i(ca.get(), NID_basic_constraints, &critical, nullptr)));
  ASSERT_TRUE(bc);
  EXPECT_NE(bc->ca, 0);
  EXPECT_EQ(critical, 1);
  EXPECT_EQ(X509_check_ca(ca.get()), 1);
  EXPECT_EQ(X509_self_signed(ca.get(), /*verify_signature=*/1), 1);
  EXPECT_EQ(X509_get_key_usage(ca.get()), static_cast<uint32_t>(KU_KEY_CERT_SIGN | KU_CRL_SIGN));
  EXPECT_EQ(SubjectCn(ca.get()), "fleet-ca");
  EXPECT_EQ(X509_get_signature_nid(ca.get()), NID_ecdsa_with_SHA256);
  EXPECT_NE(X509_get0_subject_key_id(ca.get()), nullptr);
}

TEST_F(PkiTest, LeafHasEndEntityExtensions) {
  const PemCredential cred = MustIssue("robot-a");
  X509Ptr ca = ParseCert(pki_->ca_cert_pem());
  X509Ptr leaf = ParseCert(cred.cert_pem);
  ASSERT_TRUE(ca && leaf);
  int critical = -1;
  BasicConstraintsPtr bc(static_cast<BASIC_CONSTRAINTS*>(
      X509_get_ext_d2i(leaf.get(), NID_basic_constraints, &critical, nullptr)));
  ASSERT_TRUE(bc);
  EXPECT_EQ(bc->ca, 0);
  EXPECT_EQ(X509_check_ca(leaf.get()), 0);
  EXPECT_EQ(X509_get_key_usage(leaf.get()), static_cast<uint32_t>(KU_DIGITAL_SIGNATURE));
  EXPECT_EQ(X509_get_extended_key_usage(leaf.get()),
            static_cast<uint32_t>(XKU_SSL_SERVER | XKU_SSL_CLIENT));
  EXPECT_EQ(X509_get_signature_nid(leaf.get()), NID_ecdsa_with_SHA256);
  ASSERT_NE(X509_get0_subject_key_id(leaf.get()), nullptr);
  ASSERT_NE(X509_get0_authority_key_id(leaf.get()), nullptr);
  EXPECT_EQ(ASN1_OCTET_STRING_cmp(X509_get0_authority_key_id(leaf.get()),
                                  X509_get0_subject_key_id(ca.get())),
            0);
  EXPECT_EQ(X509_NAME_cmp(X509_get_issuer_name(leaf.get()), X509_get_subject_name(ca.get())), 0);

  EVP_PKEY* pub = X509_get0_pubkey(leaf.get());
  ASSERT_NE(pub, nullptr);
  EXPECT_TRUE(EVP_PKEY_is_a(pub, "EC"));
  char group[64] = {};
  ASSERT_EQ(EVP_PKEY_get_group_name(pub, group, sizeof(group), nullptr), 1);
  EXPECT_STREQ(group, "prime256v1");
}

TEST_F(PkiTest, SerialsAreRandomAndPositive) {
  X509Ptr a = ParseCert(MustIssue("robot-a").cert_pem);
  X509Ptr b = ParseCert(MustIssue("robot-a").cert_pem);
  X509Ptr ca = ParseCert(pki_->ca_cert_pem());
  ASSERT_TRUE(a && b && ca);
  EXPECT_NE(ASN1_INTEGER_cmp(X509_get0_serialNumber(a.get()), X509_get0_serialNumber(b.get())), 0);
  EXPECT_NE(ASN1_INTEGER_cmp(X509_get0_serialNumber(a.get()), X509_get0_serialNumber(ca.get())), 0);
  EXPECT_NE(ASN1_STRING_type(X509_get0_serialNumber(a.get())), V_ASN1_NEG_INTEGER);
  EXPECT_GE(ASN1_STRING_length(X509_get0_serialNumber(a.get())), 8);  // 16 bytes, rarely fewer
  EXPECT_LE(ASN1_STRING_length(X509_get0_serialNumber(a.get())), 16);
}

TEST_F(PkiTest, PrivateKeyMatchesItsCertOnly) {
  const PemCredential a = MustIssue("robot-a");
  const PemCredential b = MustIssue("robot-b");
  X509Ptr cert = ParseCert(a.cert_pem);
  KeyPtr key = ParseKey(a.key_pem);
  KeyPtr other_key = ParseKey(b.key_pem);
  ASSERT_TRUE(cert && key && other_key);
  EXPECT_EQ(X509_check_private_key(cert.get(), key.get()), 1);
  EXPECT_EQ(X509_check_private_key(cert.get(), other_key.get()), 0);
  ERR_clear_error();
  EXPECT_NE(a.key_pem.find("-----BEGIN PRIVATE KEY-----"), std::string::npos);  // PKCS#8
}

TEST_F(PkiTest, SslCtxAcceptsThePems) {
  const PemCredential cred = MustIssue("robot-a");
  SslCtxPtr ctx(SSL_CTX_new(TLS_method()));
  ASSERT_TRUE(ctx);
  X509Ptr cert = ParseCert(cred.cert_pem);
  KeyPtr key = ParseKey(cred.key_pem);
  X509Ptr ca = ParseCert(pki_->ca_cert_pem());
  ASSERT_TRUE(cert && key && ca);
  EXPECT_EQ(SSL_CTX_use_certificate(ctx.get(), cert.get()), 1);
  EXPECT_EQ(SSL_CTX_use_PrivateKey(ctx.get(), key.get()), 1);
  EXPECT_EQ(SSL_CTX_check_private_key(ctx.get()), 1);
  EXPECT_EQ(X509_STORE_add_cert(SSL_CTX_get_cert_store(ctx.get()), ca.get()), 1);
  EXPECT_EQ(ERR_peek_error(), 0UL);
}

TEST_F(PkiTest, RejectsBadInputsWithNamedErrors) {
  const std::vector<std::string> bad_ids = {
      "",   "../etc/passwd", "a/b",     "a,DNS:evil", ".hidden",
      "-x", "a..b",          "robot a", "robot-a.",   std::string(64, 'a'),
      // The mesh's peer-id rule (tls_identity.h) is the PKI's: ids the mesh would refuse
      // (upper case, '_') get no certificate.
      "Robot_A", "robot_a", "ROBOT"};
  for (const std::string& id : bad_ids) {
    auto cred = pki_->Issue(id);
    ASSERT_FALSE(cred.ok()) << id;
    EXPECT_EQ(cred.status().code(), StatusCode::kInvalidArgument) << id;
    EXPECT_NE(cred.status().message().find("peer id"), std::string::npos) << id;
  }
  IssueOptions opts;
  opts.valid_days = 0;
  auto zero_days = pki_->Issue("robot-a", opts);
  ASSERT_FALSE(zero_days.ok());
  EXPECT_EQ(zero_days.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(zero_days.status().message().find("robot-a"), std::string::npos);
  opts.valid_days = TestPki::kMaxValidDays + 1;
  EXPECT_FALSE(pki_->Issue("robot-a", opts).ok());
  opts = {};
  opts.common_name = std::string(65, 'x');
  EXPECT_FALSE(pki_->Issue("robot-a", opts).ok());

  EXPECT_EQ(TestPki::Create("").status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(TestPki::Create(std::string(65, 'c')).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ERR_peek_error(), 0UL);  // failures leave no stale OpenSSL errors behind
}

TEST(TestPkiMoveTest, MovedFromPkiFailsCleanly) {
  auto created = TestPki::Create("move-ca");
  ASSERT_TRUE(created.ok()) << created.status().ToString();
  TestPki a = std::move(created).value();
  const std::string ca_pem = a.ca_cert_pem();
  TestPki b = std::move(a);
  EXPECT_EQ(b.ca_cert_pem(), ca_pem);
  auto cred = b.Issue("robot-a");
  ASSERT_TRUE(cred.ok()) << cred.status().ToString();
  EXPECT_EQ(Verify(ca_pem, cred->cert_pem), X509_V_OK);
  // NOLINTNEXTLINE(bugprone-use-after-move): a moved-from TestPki must fail, not crash.
  EXPECT_TRUE(a.ca_cert_pem().empty());
  EXPECT_EQ(a.Issue("robot-a").status().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(a.WriteFleet("/nonexistent", {"robot-a"}).code(), StatusCode::kFailedPrecondition);
}

class WriteFleetTest : public PkiTest {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/pki_test.XXXXXX";
    ASSERT_NE(mkdtemp(tmpl), nullptr);
    root_ = tmpl;
    dir_ = root_ + "/fleet";  // missing: WriteFleet creates it
  }
  void TearDown() override {
    std::error_code ec;
    if (!root_.empty()) std::filesystem::remove_all(root_, ec);
  }

  std::string root_;
  std::string dir_;
};

TEST_F(WriteFleetTest, WritesFilesWithTheRightModes) {
  const std::vector<std::string> ids = {"robot-a", "robot-b", "sim.3"};
  ASSERT_TRUE(pki_->WriteFleet(dir_, ids).ok());
  EXPECT_EQ(ModeOf(dir_), 0700u);
  EXPECT_EQ(ModeOf(dir_ + "/ca.pem"), 0644u);
  EXPECT_EQ(ReadFile(dir_ + "/ca.pem"), pki_->ca_cert_pem());
  for (const std::string& id : ids) {
    EXPECT_EQ(ModeOf(dir_ + "/" + id + ".pem"), 0644u) << id;
    EXPECT_EQ(ModeOf(dir_ + "/" + id + ".key"), 0600u) << id;
    const std::string cert_pem = ReadFile(dir_ + "/" + id + ".pem");
    EXPECT_EQ(Verify(ReadFile(dir_ + "/ca.pem"), cert_pem), X509_V_OK) << id;
    EXPECT_EQ(CheckSanHost(cert_pem, id), 1) << id;
    X509Ptr cert = ParseCert(cert_pem);
    KeyPtr key = ParseKey(ReadFile(dir_ + "/" + id + ".key"));
    ASSERT_TRUE(cert && key) << id;
    EXPECT_EQ(X509_check_private_key(cert.get(), key.get()), 1) << id;
  }
  // Nothing else: no temporary files left behind.
  size_t entries = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir_)) {
    (void)entry;
    ++entries;
  }
  EXPECT_EQ(entries, 1 + 2 * ids.size());
}

TEST_F(WriteFleetTest, ReplacesEarlierFilesAndNeverLeavesAKeyReadable) {
  ASSERT_EQ(mkdir(dir_.c_str(), 0755), 0);
  const std::string key_path = dir_ + "/robot-a.key";
  { std::ofstream(key_path) << "stale"; }
  ASSERT_EQ(chmod(key_path.c_str(), 0644), 0);
  ASSERT_TRUE(pki_->WriteFleet(dir_, {"robot-a"}).ok());
  EXPECT_EQ(ModeOf(dir_), 0755u);  // an existing directory keeps its mode
  EXPECT_EQ(ModeOf(key_path), 0600u);
  EXPECT_NE(ReadFile(key_path), "stale");
  ASSERT_TRUE(pki_->WriteFleet(dir_, {"robot-a"}).ok());  // again, over its own output
  EXPECT_EQ(ModeOf(key_path), 0600u);
}

TEST_F(WriteFleetTest, RejectsBadFleetsBeforeWritingAnything) {
  EXPECT_EQ(pki_->WriteFleet(dir_, {"robot-a", "ca"}).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(pki_->WriteFleet(dir_, {"robot-a", "robot-a"}).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(pki_->WriteFleet(dir_, {"robot-a", "../x"}).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(pki_->WriteFleet("", {"robot-a"}).code(), StatusCode::kInvalidArgument);
  EXPECT_FALSE(std::filesystem::exists(dir_));

  const auto missing_parent = pki_->WriteFleet(root_ + "/no/such/dir", {"robot-a"});
  EXPECT_EQ(missing_parent.code(), StatusCode::kInternal);
  EXPECT_NE(missing_parent.message().find(root_ + "/no/such/dir"), std::string::npos);

  const std::string file = root_ + "/plain-file";
  { std::ofstream(file) << "x"; }
  EXPECT_EQ(pki_->WriteFleet(file, {"robot-a"}).code(), StatusCode::kFailedPrecondition);
}

}  // namespace
}  // namespace privauctiond::net
