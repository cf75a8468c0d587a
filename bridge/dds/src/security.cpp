// DDS Security from a directory of fixed file names (docs/hil.md, "Deployment with DDS
// Security"): the files are checked before any DDS entity exists and handed to Cyclone's
// builtin plugins (authentication, access control, cryptography) as participant QoS
// properties.
#include "security.hpp"

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <stdexcept>

namespace dexphase::bridge::dds {

const std::vector<SecurityFile>& security_files() {
  static const std::vector<SecurityFile> files = {
      {"identity_ca.pem", "dds.sec.auth.identity_ca",
       "the identity CA's certificate (PEM): whose identity certificates this participant trusts"},
      {"permissions_ca.pem", "dds.sec.access.permissions_ca",
       "the permissions CA's certificate (PEM): who signs the governance and permissions documents"},
      {"governance.p7s", "dds.sec.access.governance",
       "the domain's governance document, S/MIME signed by the permissions CA"},
      {"permissions.p7s", "dds.sec.access.permissions",
       "this identity's permissions document, S/MIME signed by the permissions CA"},
      {"cert.pem", "dds.sec.auth.identity_certificate",
       "this identity's certificate (PEM), signed by the identity CA"},
      {"key.pem", "dds.sec.auth.private_key", "this identity's private key (PEM, unencrypted)"},
  };
  return files;
}

namespace {

// the text a file of this kind must contain
const char* marker(const std::string& name) {
  if (name == "key.pem") return "PRIVATE KEY-----";
  if (name.size() > 4 && name.compare(name.size() - 4, 4, ".pem") == 0) return "-----BEGIN CERTIFICATE-----";
  // S/MIME, clear-signed (multipart/signed, an application/(x-)pkcs7-signature part: what
  // `openssl smime -sign` writes) or opaque (application/(x-)pkcs7-mime)
  return "pkcs7";
}

}  // namespace

std::string security_problem(const DdsOptions& options, const std::string& source) {
  if (options.security_dir.empty()) return "";
  namespace fs = std::filesystem;
  const fs::path dir(options.security_dir);
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    return options.security_dir + ": error: " + source + ": " +
           (fs::exists(dir, ec) ? "not a directory" : "no such directory") + "; expected the directory of this participant's identity (identity_ca.pem, permissions_ca.pem, "
           "governance.p7s, permissions.p7s, cert.pem, key.pem; scripts/make-lab-identities.sh makes one)";
  for (const SecurityFile& f : security_files()) {
    const std::string path = (dir / f.name).string();
    errno = 0;
    std::ifstream in(path, std::ios::binary);
    if (!in) {
      const std::string why = errno != 0 ? std::strerror(errno) : "cannot open";
      return path + ": error: " + source + ": cannot read (" + why + "); expected " + f.what;
    }
    std::ostringstream ss;
    ss << in.rdbuf();
    const std::string text = ss.str();
    if (in.bad() || fs::is_directory(path, ec))
      return path + ": error: " + source + ": cannot read; expected " + f.what;
    if (text.empty()) return path + ": error: " + source + ": empty; expected " + f.what;
    if (text.find(marker(f.name)) == std::string::npos)
      return path + ": error: " + source + ": no \"" + marker(f.name) + "\" in it; expected " + f.what;
  }
  return "";
}

namespace detail {

void set_security(dds_qos_t* qos, const DdsOptions& options) {
  const std::string problem = security_problem(options);
  if (!problem.empty()) throw std::runtime_error(problem);
  // the builtin plugins, by name: Debian's Cyclone finds them in its own folder
  // (/usr/lib/<arch>/libddsc0debian/libdds_security_*.so)
  dds_qset_prop(qos, "dds.sec.auth.library.path", "dds_security_auth");
  dds_qset_prop(qos, "dds.sec.auth.library.init", "init_authentication");
  dds_qset_prop(qos, "dds.sec.auth.library.finalize", "finalize_authentication");
  dds_qset_prop(qos, "dds.sec.access.library.path", "dds_security_ac");
  dds_qset_prop(qos, "dds.sec.access.library.init", "init_access_control");
  dds_qset_prop(qos, "dds.sec.access.library.finalize", "finalize_access_control");
  dds_qset_prop(qos, "dds.sec.crypto.library.path", "dds_security_crypto");
  dds_qset_prop(qos, "dds.sec.crypto.library.init", "init_crypto");
  dds_qset_prop(qos, "dds.sec.crypto.library.finalize", "finalize_crypto");
  const std::filesystem::path dir = std::filesystem::absolute(options.security_dir);
  for (const SecurityFile& f : security_files())
    dds_qset_prop(qos, f.property, ("file:" + (dir / f.name).string()).c_str());
}

void delete_dds_at_exit() {
  // Cyclone's threads outlive main() while a domain exists (one created by
  // dds_create_domain stays for the process), and with security they decrypt every
  // message they receive with OpenSSL; OpenSSL frees its global state in an atexit handler
  // of its own. A receive thread still at work then crashes the exiting process (measured:
  // SIGSEGV in EVP_CIPHER_fetch, in 2 of 3 sessions). Registered after the plugins loaded
  // OpenSSL, this handler runs before OpenSSL's: it deletes every DDS entity, which stops
  // Cyclone's threads.
  static std::once_flag once;
  std::call_once(once, [] { std::atexit([] { dds_delete(DDS_CYCLONEDDS_HANDLE); }); });
}

}  // namespace detail
}  // namespace dexphase::bridge::dds
