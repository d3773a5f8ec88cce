// DDS-Security properties on the participant QoS (the same ones deploy/security/
// secure-profile.xml sets for plain Fast DDS tools).
#include "teleop/transport/security.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <memory>
#include <stdexcept>

namespace teleop::transport {

namespace {

std::string absolute(const std::string& path) {
  if (path.empty() || path.front() == '/') return path;
  std::unique_ptr<char, decltype(&std::free)> cwd(getcwd(nullptr, 0), &std::free);
  if (!cwd) return path;
  return std::string(cwd.get()) + "/" + path;
}

void check_readable(const std::string& path, const char* what, const std::string& dir) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f) {
    std::fclose(f);
    return;
  }
  const int err = errno;
  throw std::runtime_error("security: cannot read the " + std::string(what) + " '" + path + "' (" +
                           std::strerror(err) + "); create the credentials with " +
                           "deploy/security/make-pki.sh " + (dir.empty() ? "DIR" : dir) +
                           " and point the security dir at it (or at its hosts/<side>/)");
}

}  // namespace

SecurityFiles security_files(const SecurityOptions& s, const std::string& side_name) {
  std::string dir = absolute(s.dir.empty() ? std::string(".") : s.dir);
  while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
  const std::string id = s.identity.empty() ? side_name : s.identity;
  SecurityFiles f;
  f.identity_ca = dir + "/ca.pem";
  f.identity_certificate = dir + "/" + id + ".pem";
  f.private_key = dir + "/" + id + ".key";
  f.permissions_ca = dir + "/permissions_ca.pem";
  f.governance = dir + "/governance.smime";
  f.permissions = dir + "/permissions.smime";
  return f;
}

SecurityFiles check_security_files(const SecurityOptions& s, const std::string& side_name) {
  if (s.dir.empty()) {
    throw std::runtime_error(
        "security: enabled but no credentials directory given (security { dir: \"...\" } or "
        "--security-dir); create one with deploy/security/make-pki.sh DIR");
  }
  if (s.identity.empty() && side_name.empty()) {
    throw std::runtime_error("security: no identity name (neither identity nor side given)");
  }
  const SecurityFiles f = security_files(s, side_name);
  check_readable(f.identity_ca, "identity CA certificate", s.dir);
  check_readable(f.identity_certificate, "identity certificate", s.dir);
  check_readable(f.private_key, "private key", s.dir);
  check_readable(f.permissions_ca, "permissions CA certificate", s.dir);
  check_readable(f.governance, "signed governance document", s.dir);
  check_readable(f.permissions, "signed permissions document", s.dir);
  return f;
}

void apply_security(const SecurityOptions& s, const std::string& side_name,
                    eprosima::fastdds::dds::DomainParticipantQos& qos) {
  if (!s.enabled) return;
  const SecurityFiles f = check_security_files(s, side_name);

  // Fast DDS 2.x takes "file://" + path (so "file:///abs/path").
  const auto uri = [](const std::string& p) { return "file://" + p; };
  auto& props = qos.properties().properties();
  const auto set = [&props](const std::string& name, const std::string& value) {
    for (auto& p : props) {
      if (p.name() == name) {
        p.value() = value;
        return;
      }
    }
    props.emplace_back(name, value);
  };
  set("dds.sec.auth.plugin", "builtin.PKI-DH");
  set("dds.sec.auth.builtin.PKI-DH.identity_ca", uri(f.identity_ca));
  set("dds.sec.auth.builtin.PKI-DH.identity_certificate", uri(f.identity_certificate));
  set("dds.sec.auth.builtin.PKI-DH.private_key", uri(f.private_key));
  set("dds.sec.access.plugin", "builtin.Access-Permissions");
  set("dds.sec.access.builtin.Access-Permissions.permissions_ca", uri(f.permissions_ca));
  set("dds.sec.access.builtin.Access-Permissions.governance", uri(f.governance));
  set("dds.sec.access.builtin.Access-Permissions.permissions", uri(f.permissions));
  set("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

}  // namespace teleop::transport
