#include "marc/bus/security.hpp"

#include "backends.hpp"

#include <openssl/crypto.h>

#include <cstdlib>
#include <filesystem>

namespace marc::bus {

namespace fs = std::filesystem;

void keep_openssl_until_exit() {
  // Before anything else in the process initialises libcrypto: without the flag, libcrypto frees
  // its locks in an atexit handler while Cyclone DDS's receive thread (its domain lives until
  // Cyclone's own exit handler) still decrypts, and the process crashed at exit in
  // EVP_CIPHER_fetch (seen in `marc topic list` on a secure domain, 3 of 3 runs).
  static const bool once = OPENSSL_init_crypto(OPENSSL_INIT_NO_ATEXIT, nullptr) == 1;
  (void)once;
}

std::string enclave_dir(const std::string& keystore, const std::string& enclave, Vendor v) {
  return (fs::path(keystore) / "enclaves" / enclave / std::string(to_string(v))).string();
}

SecurityFiles security_files(const std::string& keystore, const std::string& enclave, Vendor v) {
  if (v == Vendor::kMemory) throw ConfigError("security: the memory bus has no DDS Security");
  std::error_code ec;
  const fs::path root = fs::absolute(keystore, ec);
  if (ec || !fs::is_directory(root)) {
    throw ConfigError("security: keystore '" + keystore +
                      "' is not a directory; make one with `marc security init DIR` and "
                      "`marc security create DIR SYSTEM`");
  }
  const fs::path dir = enclave_dir(root.string(), enclave, v);
  SecurityFiles f;
  f.enclave = enclave;
  f.identity_ca = (root / "public" / "identity_ca.pem").string();
  f.permissions_ca = (root / "public" / "permissions_ca.pem").string();
  f.governance = (root / "governance.p7s").string();
  f.certificate = (dir / "cert.pem").string();
  f.private_key = (dir / "key.pem").string();
  f.permissions = (dir / "permissions.p7s").string();
  for (const std::string* p :
       {&f.identity_ca, &f.permissions_ca, &f.governance, &f.certificate, &f.private_key, &f.permissions}) {
    if (!fs::is_regular_file(*p)) {
      throw ConfigError("security: " + *p + " is missing: keystore " + root.string() + " has no " +
                        std::string(to_string(v)) + " identity for '" + enclave +
                        "'; add it with `marc security create " + root.string() +
                        " SYSTEM` (a system that has the process), or check the keystore with "
                        "`marc security check`");
    }
  }
  return f;
}

std::optional<SecurityFiles> security_from_environment(const std::string& participant_name, Vendor v) {
  const char* ks = std::getenv(kKeystoreEnv);
  if (ks == nullptr || *ks == '\0' || v == Vendor::kMemory) return std::nullopt;
  const char* en = std::getenv(kEnclaveEnv);
  return security_files(ks, (en != nullptr && *en != '\0') ? std::string(en) : participant_name, v);
}

std::string not_granted_hint(const std::string& enclave, const std::string& topic, const char* what) {
  if (enclave.empty()) return {};
  return " (or identity '" + enclave + "' may not " + what + " " + topic +
         ": see its role's grants with `marc security grants`)";
}

}  // namespace marc::bus
