// DDS-Security for one side: authentication (PKI-DH), access control (signed governance and
// permissions) and encryption (AES-GCM-GMAC) with the credentials deploy/security/make-pki.sh
// makes. Off by default; then the two sides are isolated only by their domain id.
#pragma once

#include <string>

namespace eprosima::fastdds::dds {
class DomainParticipantQos;
}

namespace teleop::transport {

struct SecurityOptions {
  bool enabled = false;
  /// Holds ca.pem, permissions_ca.pem, <identity>.pem, <identity>.key, governance.smime,
  /// permissions.smime (deploy/security/make-pki.sh OUT_DIR: OUT_DIR or OUT_DIR/hosts/<side>).
  std::string dir;
  /// File stem of the identity in `dir` ("master" / "slave"); empty: the side's name.
  std::string identity;
};

/// The files `apply_security` reads, as absolute paths, in the order of the properties.
struct SecurityFiles {
  std::string identity_ca, identity_certificate, private_key;
  std::string permissions_ca, governance, permissions;
};

/// Resolves the file names of `s` for `side_name` (no checks).
SecurityFiles security_files(const SecurityOptions& s, const std::string& side_name);

/// Checks that the directory is given and every file exists and is readable; throws
/// std::runtime_error naming the missing one and deploy/security/make-pki.sh.
SecurityFiles check_security_files(const SecurityOptions& s, const std::string& side_name);

/// Checks that the files exist and are readable (throws std::runtime_error naming the missing
/// file and how to create it: deploy/security/make-pki.sh), then sets the DDS-Security properties
/// on the participant QoS: dds.sec.auth.plugin builtin.PKI-DH (identity_ca,
/// identity_certificate, private_key), dds.sec.access.plugin builtin.Access-Permissions
/// (permissions_ca, governance, permissions), dds.sec.crypto.plugin builtin.AES-GCM-GMAC.
/// No-op when !s.enabled.
void apply_security(const SecurityOptions& s, const std::string& side_name,
                    eprosima::fastdds::dds::DomainParticipantQos& qos);

}  // namespace teleop::transport
