// DDS Security (authentication PKI-DH, access control, AES-GCM-GMAC) for a participant: the files
// of its identity in a keystore that `marc security create` made (docs/security.md).
//
//   KEYSTORE/public/identity_ca.pem, public/permissions_ca.pem   the two CAs' certificates
//   KEYSTORE/governance.p7s                                      signed by the permissions CA
//   KEYSTORE/enclaves/<enclave>/<vendor>/cert.pem, key.pem, permissions.p7s
//
// One identity per process and per vendor: a secure participant's GUID prefix comes from its
// certificate's subject name, and across vendors the handshake works only when the Cyclone DDS
// side has the lower prefix (docs/security.md, "Mixed vendors"), so the subject names of a
// Cyclone DDS identity and a Fast DDS one differ.
#pragma once

#include <optional>
#include <string>

#include "marc/bus/bus.hpp"

namespace marc::bus {

// $MARC_SECURITY_KEYSTORE: every participant of the process is secure, with the identity of
// $MARC_SECURITY_ENCLAVE (else the participant's name) in that keystore.
inline constexpr const char* kKeystoreEnv = "MARC_SECURITY_KEYSTORE";
inline constexpr const char* kEnclaveEnv = "MARC_SECURITY_ENCLAVE";

// Initialises OpenSSL's libcrypto without its exit-time cleanup (see security.cpp); called before
// a secure participant is made, and by marc::security before its first use of libcrypto.
void keep_openssl_until_exit();

// KEYSTORE/enclaves/<enclave>/<vendor>
std::string enclave_dir(const std::string& keystore, const std::string& enclave, Vendor v);
// The identity of `enclave` for vendor `v` in `keystore`, as absolute paths. Throws ConfigError
// naming the first missing file and how to make it.
SecurityFiles security_files(const std::string& keystore, const std::string& enclave, Vendor v);
// From the environment (above): nullopt when $MARC_SECURITY_KEYSTORE is unset or empty.
std::optional<SecurityFiles> security_from_environment(const std::string& participant_name, Vendor v);

}  // namespace marc::bus
