// DDS-Security properties on the participant QoS (the same ones deploy/security/
// secure-profile.xml sets for plain Fast DDS tools).
#include "teleop/transport/security.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <memory>
#include <stdexcept>
#include <utility>

namespace teleop::transport {

namespace {

std::string absolute(const std::string& path) {
  if (path.empty() || path.front() == '/') return path;
  std::unique_ptr<char, decltype(&std::free)> cwd(getcwd(nullptr, 0), &std::free);
  if (!cwd) return path;
  return std::string(cwd.get()) + "/" + path;
}

// How deploy/security/make-pki.sh PKI lays its output out, for the messages below.
std::string pki_layout(const std::string& side) {
  return "one bundle per host, PKI/hosts/master/ and "
         "PKI/hosts/slave/ (ca.pem, permissions_ca.pem, governance.smime, permissions.smime and "
         "that side's <side>.pem, <side>.key), and every file of both in PKI/ itself (one host "
         "running both sides); the " +
         side + " takes --security-dir PKI/hosts/" + side + " (or PKI)";
}

bool readable(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f) std::fclose(f);
  return f != nullptr;
}

// The first file of `f` that cannot be read, as a message saying which bundle this side needs;
// empty when all can.
std::string unreadable(const SecurityFiles& f, const std::string& dir, const std::string& id) {
  const std::pair<const std::string*, const char*> files[] = {
      {&f.identity_ca, "identity CA certificate"},
      {&f.identity_certificate, "identity certificate"},
      {&f.private_key, "private key"},
      {&f.permissions_ca, "permissions CA certificate"},
      {&f.governance, "signed governance document"},
      {&f.permissions, "signed permissions document"}};
  for (const auto& [path, what] : files) {
    if (readable(*path)) continue;
    const int err = errno;  // fopen's
    std::string msg = "security: cannot read the " + std::string(what) + " '" + *path + "' (" +
                      std::strerror(err) + ")";
    // The other side's bundle given to this one (pki/hosts/master for the slave): name the right
    // one rather than suggest making new credentials into it (a new, unrelated CA).
    const std::string other = id == "master" ? "slave" : id == "slave" ? "master" : "";
    std::string given = dir;
    while (given.size() > 1 && given.back() == '/') given.pop_back();
    const std::filesystem::path here(given);
    if (!other.empty() && path == &f.identity_certificate &&
        readable((here / (other + ".pem")).string())) {
      msg += "; " + given + " holds the " + other + "'s credentials (" + other +
             ".pem), not the " + id + "'s: the " + id + " needs its own bundle";
      const std::filesystem::path sibling = here.parent_path() / id;
      if (here.filename() == other && readable((sibling / (id + ".pem")).string()))
        msg += ", --security-dir " + sibling.string();
      return msg + ". deploy/security/make-pki.sh PKI writes " + pki_layout(id);
    }
    if (!readable(f.identity_ca) && !readable(f.identity_certificate))
      return msg + "; there are no credentials in " + given +
             ": make them with deploy/security/make-pki.sh PKI (a new directory); it writes " +
             pki_layout(id);
    return msg + "; " + given + " is not a whole bundle: deploy/security/make-pki.sh PKI writes " +
           pki_layout(id);
  }
  return "";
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
  const std::string id = s.identity.empty() ? side_name : s.identity;
  if (const std::string msg = unreadable(f, s.dir, id); !msg.empty()) throw std::runtime_error(msg);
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
