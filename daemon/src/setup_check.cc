// --check of privauctiond's set-up and the provisioning hints (setup_check.h).
#include "privauctiond/setup_check.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <ctime>
#include <optional>
#include <utility>

#include <grp.h>
#include <pwd.h>
#include <sys/stat.h>
#include <unistd.h>

#include <openssl/crypto.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>

#include "privauctiond/net/openssl_ptr.h"
#include "privauctiond/net/tls_identity.h"

namespace privauctiond {

namespace {

using net::OpensslPtr;

OpensslPtr<X509, X509_free> ParseCertificate(const std::string& pem) {
  OpensslPtr<BIO, BIO_free> bio(BIO_new_mem_buf(pem.data(), static_cast<int>(pem.size())));
  if (bio == nullptr) return OpensslPtr<X509, X509_free>(nullptr);
  return OpensslPtr<X509, X509_free>(PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr));
}

// Signed by one of the CA certificates in `ca_pem`, for client and server use.
std::string VerifyAgainstCa(X509* cert, const std::string& ca_pem) {
  OpensslPtr<X509_STORE, X509_STORE_free> store(X509_STORE_new());
  OpensslPtr<BIO, BIO_free> bio(BIO_new_mem_buf(ca_pem.data(), static_cast<int>(ca_pem.size())));
  if (store == nullptr || bio == nullptr) return "out of memory";
  int loaded = 0;
  while (X509* ca = PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr)) {
    X509_STORE_add_cert(store.get(), ca);
    X509_free(ca);
    ++loaded;
  }
  ERR_clear_error();
  if (loaded == 0) return "the CA file holds no certificate";
  OpensslPtr<X509_STORE_CTX, X509_STORE_CTX_free> ctx(X509_STORE_CTX_new());
  if (ctx == nullptr || X509_STORE_CTX_init(ctx.get(), store.get(), cert, nullptr) != 1) {
    return "cannot set up verification";
  }
  if (X509_verify_cert(ctx.get()) == 1) return "";
  return X509_verify_cert_error_string(X509_STORE_CTX_get_error(ctx.get()));
}

// "Dec 16 00:00:00 2027 GMT", as `openssl x509 -dates` prints it.
std::string TimeText(const ASN1_TIME* t) {
  OpensslPtr<BIO, BIO_free> bio(BIO_new(BIO_s_mem()));
  if (bio == nullptr || t == nullptr || ASN1_TIME_print(bio.get(), t) != 1) return "?";
  char* data = nullptr;
  const long n = BIO_get_mem_data(bio.get(), &data);
  return n > 0 ? std::string(data, static_cast<size_t>(n)) : "?";
}

// The validity window against this machine's clock, which on a robot without a real-time clock
// may be behind until it has synchronised (fake-hwclock, no network yet).
std::string ClockText() {
  OpensslPtr<ASN1_TIME, ASN1_TIME_free> now(ASN1_TIME_set(nullptr, std::time(nullptr)));
  return "this machine's clock says " + TimeText(now.get()) + ": check it with timedatectl";
}

// An encrypted key is refused rather than prompting on a terminal.
int NoPassword(char*, int, int, void*) { return 0; }

// Names this peer, within its validity period, signed by the CA.
void CheckCertificate(X509* cert, const DaemonConfig& config, const std::string& ca_pem,
                      std::vector<std::string>& problems) {
  const std::string what = "tls.certificate " + config.cert_path;
  if (!net::CertificateNamesPeer(cert, config.self_id)) {
    problems.push_back(what + ": does not name this peer's id \"" + config.self_id +
                       "\" in a DNS subjectAltName");
  }
  if (X509_cmp_current_time(X509_get0_notAfter(cert)) <= 0) {
    problems.push_back(what + ": expired on " + TimeText(X509_get0_notAfter(cert)) + " (" +
                       ClockText() + ")");
  } else if (X509_cmp_current_time(X509_get0_notBefore(cert)) >= 0) {
    problems.push_back(what + ": not valid yet: valid from " +
                       TimeText(X509_get0_notBefore(cert)) + " (" + ClockText() + ")");
  }
  if (!ca_pem.empty()) {
    const std::string why = VerifyAgainstCa(cert, ca_pem);
    if (!why.empty()) {
      problems.push_back(what + ": not accepted by the CA " + config.ca_path + ": " + why);
    }
  }
}

std::string GroupName(gid_t gid) {
  const struct group* g = ::getgrgid(gid);
  return g != nullptr ? std::string(g->gr_name) : std::to_string(gid);
}

// The group of this process (the daemon's own: Group=privauctiond under the packaged unit),
// when nobody but this process's user is listed in it and it is not the API socket's group.
bool IsOwnPrivateGroup(gid_t gid, const DaemonConfig& config) {
  if (gid != ::getegid()) return false;
  const struct group* g = ::getgrgid(gid);
  if (g == nullptr) return false;
  if (!config.api.group.empty() && config.api.group == g->gr_name) return false;
  const struct passwd* me = ::getpwuid(::geteuid());
  for (char** m = g->gr_mem; m != nullptr && *m != nullptr; ++m) {
    if (me == nullptr || std::string(*m) != me->pw_name) return false;
  }
  return true;
}

// Only the key's owner may use it, and at most the daemon's own private group may read it (the
// packaged layout: root:privauctiond 0640); any access by other users, the API group (robot
// software) or any other group is a problem.
void CheckKeyFile(const DaemonConfig& config, std::vector<std::string>& problems) {
  const std::string& path = config.key_path;
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return;  // the read already said why
  const unsigned mode = static_cast<unsigned>(st.st_mode & 07777);
  if ((mode & 077) == 0) return;
  if ((mode & 077) == 040 && IsOwnPrivateGroup(st.st_gid, config)) return;
  char text[8];
  std::snprintf(text, sizeof(text), "%04o", mode);
  const std::string group = GroupName(st.st_gid), own = GroupName(::getegid());
  std::string who;
  if ((mode & S_IROTH) != 0) {
    who = "readable by every user";
  } else if ((mode & 007) != 0) {
    who = "writable or executable by every user";
  } else if ((mode & 030) != 0) {
    who = "writable or executable by group " + group;
  } else if (st.st_gid != ::getegid()) {
    who = "readable by group " + group + ", which is not this daemon's own group (" + own + ")";
  } else if (!config.api.group.empty() && config.api.group == group) {
    who = "readable by group " + group + ", the API socket's group (robot software)";
  } else {
    who = "readable by group " + group + ", which has other members";
  }
  std::string fix = "chmod 0600 " + path + " (the daemon's user owning it)";
  if (IsOwnPrivateGroup(::getegid(), config)) {
    fix += ", or chgrp " + own + " " + path + " && chmod 0640 " + path;
  }
  problems.push_back("tls.key " + path + ": " + who + " (mode " + text + "); " + fix);
}

}  // namespace

std::vector<std::string> CheckSetup(const DaemonConfig& config) {
  std::vector<std::string> problems;
  const auto read = [&](const char* key, const std::string& path) {
    auto text = net::ReadTextFile(path);
    if (!text.ok()) {
      problems.push_back(std::string(key) + ": " + text.status().message());
      return std::string();
    }
    return std::move(text).value();
  };
  net::TlsCredentials c{read("tls.ca", config.ca_path), read("tls.certificate", config.cert_path),
                        read("tls.key", config.key_path)};
  CheckKeyFile(config, problems);
  const size_t before = problems.size();
  OpensslPtr<X509, X509_free> cert;
  if (!c.cert_pem.empty()) {
    cert = ParseCertificate(c.cert_pem);
    if (cert == nullptr) {
      problems.push_back("tls.certificate " + config.cert_path + ": no PEM certificate");
    } else {
      CheckCertificate(cert.get(), config, c.ca_pem, problems);
    }
  }
  if (!c.key_pem.empty()) {
    OpensslPtr<BIO, BIO_free> bio(BIO_new_mem_buf(c.key_pem.data(), static_cast<int>(c.key_pem.size())));
    OpensslPtr<EVP_PKEY, EVP_PKEY_free> key(
        bio ? PEM_read_bio_PrivateKey(bio.get(), nullptr, NoPassword, nullptr) : nullptr);
    if (key == nullptr) {
      problems.push_back("tls.key " + config.key_path + ": no PEM private key (or it is encrypted)");
    } else if (cert != nullptr && X509_check_private_key(cert.get(), key.get()) != 1) {
      problems.push_back("tls.key " + config.key_path + ": does not match tls.certificate " +
                         config.cert_path);
    }
  }
  ERR_clear_error();
  // The mesh's own loader, for whatever the checks above do not cover.
  if (problems.size() == before && !c.ca_pem.empty() && !c.cert_pem.empty() && !c.key_pem.empty()) {
    auto ctx = net::MakeMeshTlsContext(c);
    if (!ctx.ok()) problems.push_back(ctx.status().message());
  }
  if (!c.key_pem.empty()) OPENSSL_cleanse(c.key_pem.data(), c.key_pem.size());
  if (!config.api.group.empty() && ::getgrnam(config.api.group.c_str()) == nullptr) {
    problems.push_back("api.group \"" + config.api.group + "\": no such group");
  }
  return problems;
}

namespace {

// A user's identity for a permission check: uid, primary and supplementary groups.
struct UserIds {
  uid_t uid = 0;
  std::vector<gid_t> groups;
};

std::optional<UserIds> IdsOf(const std::string& user) {
  const struct passwd* pw = ::getpwnam(user.c_str());
  if (pw == nullptr) return std::nullopt;
  UserIds ids;
  ids.uid = pw->pw_uid;
  int n = 64;
  std::vector<gid_t> groups(n);
  if (::getgrouplist(user.c_str(), pw->pw_gid, groups.data(), &n) < 0) {
    groups.resize(n);
    if (::getgrouplist(user.c_str(), pw->pw_gid, groups.data(), &n) < 0) n = 0;
  }
  groups.resize(std::max(n, 0));
  groups.push_back(pw->pw_gid);
  ids.groups = std::move(groups);
  return ids;
}

// The mode bit (0400 owner, 0040 group, 0004 other, scaled by `want`: 4 read, 1 search) that
// applies to `ids` for `st`.
bool Grants(const struct stat& st, const UserIds& ids, unsigned want) {
  if (st.st_uid == ids.uid) return (st.st_mode & (want << 6)) != 0;
  if (std::find(ids.groups.begin(), ids.groups.end(), st.st_gid) != ids.groups.end()) {
    return (st.st_mode & (want << 3)) != 0;
  }
  return (st.st_mode & want) != 0;
}

std::string OwnerText(const struct stat& st) {
  const struct passwd* pw = ::getpwuid(st.st_uid);
  char mode[8];
  std::snprintf(mode, sizeof(mode), "%04o", static_cast<unsigned>(st.st_mode & 07777));
  return (pw != nullptr ? std::string(pw->pw_name) : std::to_string(st.st_uid)) + ":" +
         GroupName(st.st_gid) + " " + mode;
}

// "" when `ids` may reach and read `path`; else why not, naming the file or directory.
std::string ReadBlocker(const std::string& path, const UserIds& ids, const std::string& user) {
  std::string dir;
  for (size_t slash = path.find('/', 1); slash != std::string::npos;
       slash = path.find('/', slash + 1)) {
    dir = path.substr(0, slash);
    struct stat st {};
    if (::stat(dir.c_str(), &st) == 0 && !Grants(st, ids, 1)) {
      return "user " + user + " may not enter directory " + dir + " (" + OwnerText(st) + ")";
    }
  }
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return "";  // missing: the read check says so
  if (Grants(st, ids, 4)) return "";
  return "user " + user + " may not read it (" + OwnerText(st) + "); chgrp " + user + " " +
         path + " && chmod 0640 " + path;
}

}  // namespace

std::vector<std::string> CheckUserAccess(const DaemonConfig& config, const std::string& user) {
  const std::optional<UserIds> ids = IdsOf(user);
  if (!ids) return {};
  std::vector<std::string> problems;
  const std::pair<const char*, const std::string*> files[] = {{"configuration", &config.path},
                                                              {"tls.ca", &config.ca_path},
                                                              {"tls.certificate", &config.cert_path},
                                                              {"tls.key", &config.key_path}};
  for (const auto& [what, path] : files) {
    if (path->empty() || path->front() != '/') continue;  // relative: not the packaged layout
    if (std::string why = ReadBlocker(*path, *ids, user); !why.empty()) {
      problems.push_back(std::string(what) + " " + *path + ": " + why);
    }
  }
  return problems;
}

namespace {

bool Absent(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) != 0 && errno == ENOENT;
}

bool Unreadable(const std::string& path) {
  return ::access(path.c_str(), R_OK) != 0 && errno == EACCES;
}

std::string DirectoryOf(const std::string& path) {
  const size_t slash = path.rfind('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

// cert request writes DIR/ID.key and DIR/ID.csr; the key must end up readable by the daemon.
void KeySteps(const DaemonConfig& c, std::vector<std::string>& steps) {
  const std::string dir = DirectoryOf(c.key_path);
  const std::string key = dir + "/" + c.self_id + ".key";
  steps.push_back("  on this peer: privauctionctl cert request --id " + c.self_id + " --out " +
                  dir + " (writes " + key + ", which never leaves this peer, and " + dir + "/" +
                  c.self_id + ".csr)");
  if (key != c.key_path) {
    steps.push_back("  name " + key + " as [tls] key (now " + c.key_path + ")");
  }
  steps.push_back("  under the packaged unit, let the daemon read the key: chgrp privauctiond " +
                  key + " && chmod 0640 " + key);
}

void CertificateSteps(const DaemonConfig& c, std::vector<std::string>& steps) {
  steps.push_back("  on the CA host (privauctionctl cert init-ca --dir CA_DIR made the fleet CA): "
                  "privauctionctl cert sign --ca CA_DIR --csr " + c.self_id + ".csr --out " +
                  c.self_id + ".pem --id " + c.self_id);
  steps.push_back("  copy " + c.self_id + ".pem back to " + c.cert_path);
}

// The shipped configuration's [[peers]] are documentation addresses (192.0.2.0/24, RFC 5737).
bool ListsExamplePeers(const DaemonConfig& c) {
  return std::any_of(c.peers.begin(), c.peers.end(),
                     [](const PeerEntry& p) { return p.host.rfind("192.0.2.", 0) == 0; });
}

}  // namespace

std::vector<std::string> ProvisioningSteps(const DaemonConfig& config) {
  if (Unreadable(config.key_path)) {
    // Made by root with cert request (0600), not yet handed to the daemon's user.
    return {"this user may not read [tls] key " + config.key_path + "; under the packaged unit "
            "the daemon runs as user privauctiond: chgrp privauctiond " + config.key_path +
            " && chmod 0640 " + config.key_path};
  }
  const bool key = Absent(config.key_path);
  const bool cert = Absent(config.cert_path);
  const bool ca = Absent(config.ca_path);
  if (!key && !cert && !ca) return {};
  std::vector<std::string> steps = {"to provision peer " + config.self_id + " (the [peer] id of " +
                                    config.path + "; change it first if this is another peer):"};
  if (key) KeySteps(config, steps);
  if (key || cert) CertificateSteps(config, steps);
  if (ca) steps.push_back("  copy the fleet CA's certificate CA_DIR/ca.pem to " + config.ca_path);
  if (ListsExamplePeers(config)) {
    steps.push_back("  list every other peer of the fleet in [[peers]] of " + config.path +
                    " (it still holds the shipped examples, 192.0.2.x)");
  }
  steps.push_back("  then: privauctiond --check --config " + config.path);
  return steps;
}

}  // namespace privauctiond
