// marc::security — the keystore of DDS Security (`marc security init | create | check`): an identity
// CA and a permissions CA, one identity per process and vendor, the permissions of its role from
// one table (grants.hpp), and the governance; X.509 and S/MIME with OpenSSL's libcrypto. No DDS:
// the bus reads the files (marc/bus/security.hpp).
#pragma once

#include <ctime>
#include <string>
#include <vector>

#include "marc/bus/bus.hpp"
#include "marc/security/grants.hpp"

namespace marc::security {

// One identity to make: a process of a system (its name and role), or a tool.
struct Enclave {
  std::string name;  // also the participant's name: control.1, planner.standby, marc-record ...
  std::string role;  // a row of the grants table
};

struct Validity {
  std::time_t not_before = 0;  // 0: now (minus a minute of clock skew)
  int days = 365;
};

// Makes DIR/private/{identity,permissions}_ca.key (mode 0600) and DIR/public/*_ca.pem: two
// self-signed EC P-256 CAs named after `name`. Throws std::runtime_error when DIR already has a
// CA (never overwrites one).
void init(const std::string& dir, const std::string& name = "marc", const Validity& v = {0, 3650});

struct CreateOptions {
  Validity validity;
  std::vector<bus::Vendor> vendors{bus::Vendor::kCycloneDds, bus::Vendor::kFastDds};
  Governance governance;
  int domain_min = 0;    // the domains the governance and every grant cover
  int domain_max = 230;  // Cyclone DDS 0.10 refuses a governance or a grant reaching 231 or 232
};

// For every enclave and vendor: a key, a certificate from the identity CA whose subject suits
// the vendor (subject_for), permissions of its role signed by the permissions CA; and the signed
// governance. Existing identities are replaced. Returns one line per file made.
std::vector<std::string> create(const std::string& dir, const std::vector<Enclave>& enclaves,
                                const CreateOptions& o = {});

// One identity: `name` for each of o.vendors with exactly `grant` (create's step per enclave; the
// tests make identities with no grant, or with permissions of another keystore, this way).
// Returns one line per vendor.
std::vector<std::string> create_enclave(const std::string& dir, const std::string& name, const Grant& grant,
                                        const CreateOptions& o = {});

// A problem `check` found: the file, what is wrong, how to fix it.
struct Problem {
  std::string file;
  std::string what;
  std::string fix;
};
// Every file a secure participant of each enclave needs, for each vendor: present, the
// certificate signed by the keystore's identity CA and valid at `now`, the key its own, the
// permissions and governance signed by the permissions CA and naming this certificate's subject.
std::vector<Problem> check(const std::string& dir, const std::vector<Enclave>& enclaves,
                           std::time_t now = std::time(nullptr),
                           const std::vector<bus::Vendor>& vendors = {bus::Vendor::kCycloneDds, bus::Vendor::kFastDds});

// The subject name of enclave's certificate for vendor v: "CN=<name>.<vendor>.<n>", with the
// smallest n whose DER encoding's SHA-256 starts below 0x80 for Cyclone DDS and at or above it
// for Fast DDS. Both vendors derive a secure participant's GUID prefix from that hash (its
// first byte is 0x80 | hash[0] >> 1), so every Cyclone DDS participant has the lower prefix of
// any mixed pair and starts the handshake: the one direction in which Fast DDS 2.9.1 and Cyclone
// DDS 0.10.2 agree on a key (docs/security.md, "Mixed vendors").
std::string subject_for(const std::string& enclave, bus::Vendor v);
// The first byte of SHA-256 of a subject name's DER encoding (for the tests).
unsigned subject_hash_first_byte(const std::string& subject);

// The signed documents as the vendors read them (S/MIME, detached, text).
std::string governance_xml(const Governance& g, int domain_min, int domain_max);
std::string permissions_xml(const std::string& grant_name, const std::string& subject, const Grant& grant,
                            std::time_t not_before, std::time_t not_after, int domain_min, int domain_max);

}  // namespace marc::security
