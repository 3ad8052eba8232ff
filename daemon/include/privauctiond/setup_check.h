// privauctiond --check: CheckSetup reads the files the configuration names (certificate, key,
// CA) and returns every problem found (empty: all well); it never prints key material.
// ProvisioningSteps says how to make the files that do not exist yet.
#pragma once

#include <string>
#include <vector>

#include "privauctiond/config.h"

namespace privauctiond {

// For --check: the CA, certificate and key are readable PEM; the key matches the certificate;
// the certificate names config.self_id in a DNS subjectAltName, is within its validity period
// and is signed by the CA; the key file grants nothing to others nor to any group but read to
// this process's own group with no other members (root:privauctiond 0640 under the package),
// never to the [api] group; [api] group exists. Returns one sentence per problem, each naming
// the file or key concerned.
std::vector<std::string> CheckSetup(const DaemonConfig& config);

// The packaged unit's user (User=privauctiond).
inline constexpr const char* kDaemonUser = "privauctiond";

// For --check as root: whether `user` (its uid, primary group and supplementary groups, by the
// mode bits of each file and of every directory above it) may read the configuration, the CA,
// the certificate and the key, as the daemon under the unit will. Root reads everything, so a
// check as root would otherwise call a key "usable" that the daemon cannot open. One sentence
// per file it may not read, with the chgrp/chmod to fix it; empty when it may read all, or
// when `user` does not exist (not the packaged layout).
std::vector<std::string> CheckUserAccess(const DaemonConfig& config, const std::string& user);

// For a peer whose key, certificate or CA file does not exist yet (a fresh install): what to
// run where to provision it, one line each, with its peer id and the paths of [tls] filled in
// (the CA's directory is written CA_DIR); for a key this user may not read (made by root, not
// yet given to the daemon's group), the chgrp and chmod. Empty when all three files exist and
// the key is readable. Looks only at whether the files exist, never at their contents.
std::vector<std::string> ProvisioningSteps(const DaemonConfig& config);

}  // namespace privauctiond
