#include "marc/security/keystore.hpp"

#include <sys/stat.h>

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/rand.h>
#include <openssl/sha.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include "marc/bus/security.hpp"

namespace marc::security {

namespace fs = std::filesystem;

namespace {

// ---- OpenSSL handles -----------------------------------------------------------------------
struct Free {
  void operator()(EVP_PKEY* p) const { EVP_PKEY_free(p); }
  void operator()(X509* p) const { X509_free(p); }
  void operator()(X509_NAME* p) const { X509_NAME_free(p); }
  void operator()(BIO* p) const { BIO_free_all(p); }
  void operator()(PKCS7* p) const { PKCS7_free(p); }
  void operator()(X509_STORE* p) const { X509_STORE_free(p); }
  void operator()(X509_STORE_CTX* p) const { X509_STORE_CTX_free(p); }
  void operator()(X509_EXTENSION* p) const { X509_EXTENSION_free(p); }
};
template <class T>
using Ptr = std::unique_ptr<T, Free>;

std::string ssl_error() {
  std::string s;
  while (unsigned long e = ERR_get_error()) {
    char buf[256];
    ERR_error_string_n(e, buf, sizeof buf);
    s += (s.empty() ? "" : "; ") + std::string(buf);
  }
  return s.empty() ? "unknown OpenSSL error" : s;
}

[[noreturn]] void fail(const std::string& what) { throw std::runtime_error("security: " + what + ": " + ssl_error()); }

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error("security: cannot read " + p.string());
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write_file(const fs::path& p, const std::string& text, bool secret = false) {
  fs::create_directories(p.parent_path());
  const fs::path tmp = p.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("security: cannot write " + tmp.string());
    if (secret) ::chmod(tmp.c_str(), 0600);
    out << text;
    if (!out.flush()) throw std::runtime_error("security: cannot write " + tmp.string());
  }
  fs::rename(tmp, p);  // a reader sees the old file or the new one, never half of one
}

std::string bio_text(BIO* b) {
  char* data = nullptr;
  const long n = BIO_get_mem_data(b, &data);
  return std::string(data, static_cast<std::size_t>(n));
}

Ptr<EVP_PKEY> new_key() {
  Ptr<EVP_PKEY> k(EVP_PKEY_Q_keygen(nullptr, nullptr, "EC", "P-256"));
  if (!k) fail("EC P-256 key generation");
  return k;
}

std::string pem_of(X509* c) {
  Ptr<BIO> b(BIO_new(BIO_s_mem()));
  if (!PEM_write_bio_X509(b.get(), c)) fail("PEM of a certificate");
  return bio_text(b.get());
}

std::string pem_of(EVP_PKEY* k) {
  Ptr<BIO> b(BIO_new(BIO_s_mem()));
  if (!PEM_write_bio_PrivateKey(b.get(), k, nullptr, nullptr, 0, nullptr, nullptr)) fail("PEM of a key");
  return bio_text(b.get());
}

// A PEM object of `p` read by `read` (PEM_read_bio_X509, PEM_read_bio_PrivateKey).
template <class T, class Read>
Ptr<T> load_pem(const fs::path& p, Read read, const char* what) {
  const std::string text = read_file(p);
  Ptr<BIO> b(BIO_new_mem_buf(text.data(), static_cast<int>(text.size())));
  Ptr<T> x(read(b.get(), nullptr, nullptr, nullptr));
  if (!x) throw std::runtime_error("security: " + p.string() + " is not a PEM " + what + ": " + ssl_error());
  return x;
}
Ptr<X509> load_cert(const fs::path& p) { return load_pem<X509>(p, PEM_read_bio_X509, "certificate"); }
Ptr<EVP_PKEY> load_key(const fs::path& p) { return load_pem<EVP_PKEY>(p, PEM_read_bio_PrivateKey, "private key"); }

Ptr<X509_NAME> name_of(const std::string& subject) {
  // "CN=a,O=b": one attribute per comma-separated part (our subjects have no escaped commas).
  Ptr<X509_NAME> n(X509_NAME_new());
  std::stringstream ss(subject);
  std::string part;
  while (std::getline(ss, part, ',')) {
    const auto eq = part.find('=');
    if (eq == std::string::npos) throw std::invalid_argument("security: subject '" + subject + "' is not CN=...");
    const std::string field = part.substr(0, eq), value = part.substr(eq + 1);
    if (!X509_NAME_add_entry_by_txt(n.get(), field.c_str(), MBSTRING_UTF8,
                                    reinterpret_cast<const unsigned char*>(value.c_str()), -1, -1, 0)) {
      fail("subject attribute " + field);
    }
  }
  return n;
}

std::string subject_text(X509_NAME* n) {
  Ptr<BIO> b(BIO_new(BIO_s_mem()));
  X509_NAME_print_ex(b.get(), n, 0, XN_FLAG_RFC2253);
  return bio_text(b.get());
}

void add_ext(X509* c, X509* issuer, int nid, const char* value) {
  X509V3_CTX ctx;
  X509V3_set_ctx_nodb(&ctx);
  X509V3_set_ctx(&ctx, issuer, c, nullptr, nullptr, 0);
  Ptr<X509_EXTENSION> e(X509V3_EXT_conf_nid(nullptr, &ctx, nid, value));
  if (!e || !X509_add_ext(c, e.get(), -1)) fail(std::string("certificate extension ") + value);
}

std::time_t start_of(const Validity& v) { return v.not_before != 0 ? v.not_before : std::time(nullptr) - 60; }

// A certificate of `subject` for `key`, signed by `issuer_key` (issuer null: self-signed CA).
Ptr<X509> make_cert(const std::string& subject, EVP_PKEY* key, X509* issuer, EVP_PKEY* issuer_key, bool ca,
                    const Validity& v) {
  Ptr<X509> c(X509_new());
  X509_set_version(c.get(), 2);
  unsigned char serial[16];
  RAND_bytes(serial, sizeof serial);
  serial[0] &= 0x7f;
  BIGNUM* bn = BN_bin2bn(serial, sizeof serial, nullptr);
  BN_to_ASN1_INTEGER(bn, X509_get_serialNumber(c.get()));
  BN_free(bn);
  std::time_t from = start_of(v);
  if (!X509_time_adj_ex(X509_getm_notBefore(c.get()), 0, 0, &from) ||
      !X509_time_adj_ex(X509_getm_notAfter(c.get()), v.days, 0, &from)) {
    fail("certificate validity");
  }
  auto name = name_of(subject);
  X509_set_subject_name(c.get(), name.get());
  X509_set_issuer_name(c.get(), issuer ? X509_get_subject_name(issuer) : name.get());
  X509_set_pubkey(c.get(), key);
  X509* is = issuer ? issuer : c.get();
  add_ext(c.get(), is, NID_basic_constraints, ca ? "critical,CA:TRUE" : "critical,CA:FALSE");
  add_ext(c.get(), is, NID_key_usage,
          ca ? "critical,keyCertSign,cRLSign,digitalSignature" : "critical,digitalSignature,keyAgreement");
  add_ext(c.get(), is, NID_subject_key_identifier, "hash");
  if (!X509_sign(c.get(), issuer_key, EVP_sha256())) fail("signing the certificate of " + subject);
  return c;
}

// S/MIME, detached, text: what both vendors' access control plugins read.
std::string smime_sign(const std::string& doc, X509* cert, EVP_PKEY* key) {
  const int flags = PKCS7_DETACHED | PKCS7_TEXT;
  Ptr<BIO> in(BIO_new_mem_buf(doc.data(), static_cast<int>(doc.size())));
  Ptr<PKCS7> p7(PKCS7_sign(cert, key, nullptr, in.get(), flags));
  if (!p7) fail("S/MIME signing");
  Ptr<BIO> again(BIO_new_mem_buf(doc.data(), static_cast<int>(doc.size())));
  Ptr<BIO> out(BIO_new(BIO_s_mem()));
  if (!SMIME_write_PKCS7(out.get(), p7.get(), again.get(), flags)) fail("S/MIME output");
  return bio_text(out.get());
}

// The signed content of an S/MIME file when `ca` signed it; nullopt (with why) otherwise.
std::optional<std::string> smime_verify(const fs::path& p, X509* ca, std::string* why) {
  const std::string text = read_file(p);
  Ptr<BIO> in(BIO_new_mem_buf(text.data(), static_cast<int>(text.size())));
  BIO* content = nullptr;
  Ptr<PKCS7> p7(SMIME_read_PKCS7(in.get(), &content));
  Ptr<BIO> content_owner(content);
  if (!p7) {
    *why = "not an S/MIME signed document (" + ssl_error() + ")";
    return std::nullopt;
  }
  Ptr<X509_STORE> store(X509_STORE_new());
  X509_STORE_add_cert(store.get(), ca);
  Ptr<BIO> out(BIO_new(BIO_s_mem()));
  if (PKCS7_verify(p7.get(), nullptr, store.get(), content, out.get(), PKCS7_TEXT) != 1) {
    *why = "its signature is not the permissions CA's (" + ssl_error() + ")";
    return std::nullopt;
  }
  return bio_text(out.get());
}

std::string iso_time(std::time_t t) {
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return buf;
}

std::string kind(Protection p) {
  return p == Protection::kEncrypt ? "ENCRYPT" : p == Protection::kSign ? "SIGN" : "NONE";
}

std::string domains_xml(int lo, int hi) {
  return "<domains><id_range><min>" + std::to_string(lo) + "</min><max>" + std::to_string(hi) +
         "</max></id_range></domains>";
}

struct Paths {
  fs::path root;
  fs::path identity_ca() const { return root / "public" / "identity_ca.pem"; }
  fs::path permissions_ca() const { return root / "public" / "permissions_ca.pem"; }
  fs::path identity_key() const { return root / "private" / "identity_ca.key"; }
  fs::path permissions_key() const { return root / "private" / "permissions_ca.key"; }
  fs::path governance() const { return root / "governance.p7s"; }
  fs::path enclave(const std::string& e, bus::Vendor v) const { return bus::enclave_dir(root.string(), e, v); }
};

}  // namespace

unsigned subject_hash_first_byte(const std::string& subject) {
  bus::keep_openssl_until_exit();
  auto n = name_of(subject);
  unsigned char* der = nullptr;
  const int len = i2d_X509_NAME(n.get(), &der);
  if (len <= 0) fail("DER of subject " + subject);
  unsigned char md[SHA256_DIGEST_LENGTH];
  SHA256(der, static_cast<std::size_t>(len), md);
  OPENSSL_free(der);
  return md[0];
}

std::string subject_for(const std::string& enclave, bus::Vendor v) {
  const bool low = v == bus::Vendor::kCycloneDds;
  for (int n = 0; n < 256; ++n) {
    std::string s = "CN=" + enclave + "." + std::string(bus::to_string(v)) + "." + std::to_string(n);
    if ((subject_hash_first_byte(s) < 0x80) == low) return s;
  }
  throw std::runtime_error("security: no subject for " + enclave + " in 256 tries");  // p = 2^-256
}

std::string governance_xml(const Governance& g, int lo, int hi) {
  std::string x =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
      "xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd\">\n"
      "  <domain_access_rules>\n    <domain_rule>\n      " +
      domains_xml(lo, hi) +
      "\n      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>\n"
      "      <enable_join_access_control>true</enable_join_access_control>\n"
      "      <discovery_protection_kind>" +
      kind(g.discovery) + "</discovery_protection_kind>\n      <liveliness_protection_kind>" + kind(g.liveliness) +
      "</liveliness_protection_kind>\n      <rtps_protection_kind>NONE</rtps_protection_kind>\n"
      "      <topic_access_rules>\n";
  for (const auto& t : topic_grants()) {
    const Protection p = t.cls == TopicClass::kStream ? g.streams : g.commands;
    x += "        <topic_rule><topic_expression>" + std::string(t.topic) +
         "</topic_expression><enable_discovery_protection>" + (g.discovery != Protection::kNone ? "true" : "false") +
         "</enable_discovery_protection><enable_liveliness_protection>" +
         (g.liveliness != Protection::kNone ? "true" : "false") +
         "</enable_liveliness_protection><enable_read_access_control>true</enable_read_access_control>"
         "<enable_write_access_control>true</enable_write_access_control><metadata_protection_kind>" +
         kind(p) + "</metadata_protection_kind><data_protection_kind>" + kind(p) +
         "</data_protection_kind></topic_rule>\n";
  }
  // Any other topic: access control on, nothing granted to anyone (a grant's default is DENY).
  x += "        <topic_rule><topic_expression>*</topic_expression><enable_discovery_protection>true"
       "</enable_discovery_protection><enable_liveliness_protection>true</enable_liveliness_protection>"
       "<enable_read_access_control>true</enable_read_access_control><enable_write_access_control>true"
       "</enable_write_access_control><metadata_protection_kind>ENCRYPT</metadata_protection_kind>"
       "<data_protection_kind>ENCRYPT</data_protection_kind></topic_rule>\n"
       "      </topic_access_rules>\n    </domain_rule>\n  </domain_access_rules>\n</dds>\n";
  return x;
}

std::string permissions_xml(const std::string& grant_name, const std::string& subject, const Grant& grant,
                            std::time_t not_before, std::time_t not_after, int lo, int hi) {
  std::string x =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
      "xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/"
      "omg_shared_ca_permissions.xsd\">\n  <permissions>\n    <grant name=\"" +
      grant_name + "\">\n      <subject_name>" + subject + "</subject_name>\n      <validity><not_before>" +
      iso_time(not_before) + "</not_before><not_after>" + iso_time(not_after) + "</not_after></validity>\n";
  if (!grant.publish.empty() || !grant.subscribe.empty()) {
    x += "      <allow_rule>\n        " + domains_xml(lo, hi) + "\n";
    const auto list = [&x](const char* tag, const std::vector<std::string>& topics) {
      if (topics.empty()) return;
      x += std::string("        <") + tag + "><topics>";
      for (const auto& t : topics) x += "<topic>" + t + "</topic>";
      x += std::string("</topics></") + tag + ">\n";
    };
    list("publish", grant.publish);
    list("subscribe", grant.subscribe);
    x += "      </allow_rule>\n";
  }
  x += "      <default>DENY</default>\n    </grant>\n  </permissions>\n</dds>\n";
  return x;
}

void init(const std::string& dir, const std::string& name, const Validity& v) {
  bus::keep_openssl_until_exit();
  const Paths p{fs::absolute(dir)};
  for (const auto& f : {p.identity_key(), p.permissions_key(), p.identity_ca(), p.permissions_ca()}) {
    if (fs::exists(f)) {
      throw std::runtime_error("security: " + f.string() +
                               " exists: the keystore has its CAs already (init never replaces a CA; use another "
                               "directory, or remove this one to start over)");
    }
  }
  fs::create_directories(p.root / "private");
  ::chmod((p.root / "private").c_str(), 0700);
  for (const auto& [what, key_path, cert_path] : {std::tuple{"identity", p.identity_key(), p.identity_ca()},
                                                  std::tuple{"permissions", p.permissions_key(), p.permissions_ca()}}) {
    auto key = new_key();
    auto cert = make_cert("CN=" + name + " " + what + " CA", key.get(), nullptr, key.get(), true, v);
    write_file(key_path, pem_of(key.get()), true);
    write_file(cert_path, pem_of(cert.get()));
  }
}

namespace {

struct Signers {
  Ptr<X509> id_ca, perm_ca;
  Ptr<EVP_PKEY> id_key, perm_key;
};

Signers load_signers(const Paths& p, const std::string& dir) {
  for (const auto& f : {p.identity_key(), p.permissions_key(), p.identity_ca(), p.permissions_ca()}) {
    if (!fs::exists(f)) {
      throw std::runtime_error("security: " + f.string() + " is missing: make the CAs first with `marc security init " +
                               dir + "`");
    }
  }
  return {load_cert(p.identity_ca()), load_cert(p.permissions_ca()), load_key(p.identity_key()),
          load_key(p.permissions_key())};
}

std::vector<std::string> make_enclave(const Paths& p, const Signers& s, const std::string& name, const Grant& g,
                                      const std::string& role, const CreateOptions& o) {
  std::vector<std::string> made;
  const std::time_t from = start_of(o.validity);
  const std::time_t to = from + static_cast<std::time_t>(o.validity.days) * 86400;
  for (const bus::Vendor v : o.vendors) {
    const fs::path d = p.enclave(name, v);
    const std::string subject = subject_for(name, v);
    auto key = new_key();
    auto cert = make_cert(subject, key.get(), s.id_ca.get(), s.id_key.get(), false, o.validity);
    write_file(d / "key.pem", pem_of(key.get()), true);
    write_file(d / "cert.pem", pem_of(cert.get()));
    const std::string xml =
        permissions_xml(name + "." + std::string(bus::to_string(v)), subject, g, from, to, o.domain_min, o.domain_max);
    write_file(d / "permissions.xml", xml);
    write_file(d / "permissions.p7s", smime_sign(xml, s.perm_ca.get(), s.perm_key.get()));
    made.push_back(d.string() + " (" + subject + (role.empty() ? "" : ", role " + role) + ")");
  }
  return made;
}

}  // namespace

std::vector<std::string> create_enclave(const std::string& dir, const std::string& name, const Grant& grant,
                                        const CreateOptions& o) {
  bus::keep_openssl_until_exit();
  const Paths p{fs::absolute(dir)};
  return make_enclave(p, load_signers(p, dir), name, grant, "", o);
}

std::vector<std::string> create(const std::string& dir, const std::vector<Enclave>& enclaves, const CreateOptions& o) {
  bus::keep_openssl_until_exit();
  const Paths p{fs::absolute(dir)};
  const Signers s = load_signers(p, dir);
  std::vector<std::string> made;
  write_file(p.governance(),
             smime_sign(governance_xml(o.governance, o.domain_min, o.domain_max), s.perm_ca.get(), s.perm_key.get()));
  made.push_back(p.governance().string());
  for (const auto& e : enclaves) {
    for (auto& line : make_enclave(p, s, e.name, grant_of(e.role), e.role, o)) made.push_back(std::move(line));
  }
  return made;
}

std::vector<Problem> check(const std::string& dir, const std::vector<Enclave>& enclaves, std::time_t now,
                           const std::vector<bus::Vendor>& vendors) {
  bus::keep_openssl_until_exit();
  const Paths p{fs::absolute(dir)};
  std::vector<Problem> out;
  const std::string recreate = "`marc security create " + dir + " SYSTEM`";
  const auto missing = [&](const fs::path& f, const std::string& fix) {
    if (fs::is_regular_file(f)) return false;
    out.push_back({f.string(), "missing", fix});
    return true;
  };
  if (missing(p.identity_ca(), "`marc security init " + dir + "`") ||
      missing(p.permissions_ca(), "`marc security init " + dir + "`")) {
    return out;
  }
  auto id_ca = load_cert(p.identity_ca());
  auto perm_ca = load_cert(p.permissions_ca());
  const auto validity = [&](X509* c, const fs::path& f, const std::string& fix) {
    if (X509_cmp_time(X509_get0_notBefore(c), &now) > 0) {
      out.push_back({f.string(), "not valid yet (its validity starts after now)", fix});
    } else if (X509_cmp_time(X509_get0_notAfter(c), &now) < 0) {
      out.push_back({f.string(), "expired", fix});
    }
  };
  validity(id_ca.get(), p.identity_ca(), "a new keystore: `marc security init DIR`");
  validity(perm_ca.get(), p.permissions_ca(), "a new keystore: `marc security init DIR`");
  std::string why;
  if (!missing(p.governance(), recreate) && !smime_verify(p.governance(), perm_ca.get(), &why)) {
    out.push_back({p.governance().string(), why, recreate});
  }
  for (const auto& e : enclaves) {
    for (const bus::Vendor v : vendors) {
      const fs::path d = p.enclave(e.name, v);
      const fs::path cert_f = d / "cert.pem", key_f = d / "key.pem", perm_f = d / "permissions.p7s";
      const bool gone = missing(cert_f, recreate) | missing(key_f, recreate) | missing(perm_f, recreate);
      if (gone) continue;
      auto cert = load_cert(cert_f);
      Ptr<X509_STORE> store(X509_STORE_new());
      X509_STORE_add_cert(store.get(), id_ca.get());
      Ptr<X509_STORE_CTX> ctx(X509_STORE_CTX_new());
      X509_STORE_CTX_init(ctx.get(), store.get(), cert.get(), nullptr);
      // The chain alone here; the validity is said in its own words below.
      X509_STORE_CTX_set_flags(ctx.get(), X509_V_FLAG_NO_CHECK_TIME);
      if (X509_verify_cert(ctx.get()) != 1) {
        const int err = X509_STORE_CTX_get_error(ctx.get());
        out.push_back({cert_f.string(),
                       std::string("not accepted by the keystore's identity CA: ") + X509_verify_cert_error_string(err),
                       recreate});
      }
      validity(cert.get(), cert_f, recreate);
      auto key = load_key(key_f);
      if (X509_check_private_key(cert.get(), key.get()) != 1) {
        ERR_clear_error();
        out.push_back({key_f.string(), "is not the key of " + cert_f.string(), recreate});
      }
      const std::string subject = subject_text(X509_get_subject_name(cert.get()));
      if (auto xml = smime_verify(perm_f, perm_ca.get(), &why); !xml) {
        out.push_back({perm_f.string(), why, recreate});
      } else if (xml->find("<subject_name>" + subject + "</subject_name>") == std::string::npos) {
        out.push_back(
            {perm_f.string(), "grants another subject than " + subject + " (of " + cert_f.string() + ")", recreate});
      }
    }
  }
  return out;
}

}  // namespace marc::security
