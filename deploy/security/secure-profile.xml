<?xml version="1.0" encoding="UTF-8"?>
<!--
  DDS-Security for teleop as a Fast DDS 2.x XML participant profile, for plain Fast DDS tools and
  applications that configure Fast DDS through XML. teleop-master / teleop-slave do not read it:
  they set the same properties in code (common/transport/src/security.cpp) when the scenario has
  `security { enabled: true dir: "..." }` or the command line has `--security-dir DIR`.

  Credentials: deploy/security/make-pki.sh OUT_DIR makes them; OUT_DIR/hosts/master/ and
  OUT_DIR/hosts/slave/ hold exactly the six files each host needs.

  Placeholder: @SECURITY_DIR@ is the ABSOLUTE path of that directory on the host. Fast DDS 2.9
  does not expand variables in XML, so substitute it before use, e.g.

    sed "s|@SECURITY_DIR@|/etc/teleop/security|g" deploy/security/secure-profile.xml \
        > /etc/teleop/secure-profile.xml
    FASTRTPS_DEFAULT_PROFILES_FILE=/etc/teleop/secure-profile.xml <fast dds tool>

  URIs are "file://" + absolute path (hence three slashes). The two profiles differ only in the
  identity (certificate and private key); both sides use the same CAs and governance, and each
  its own signed permissions document. Merge the <rtps> transport settings of
  deploy/profiles/master.xml / slave.xml (UDPv4 only, initial peers) as needed: security does
  not change the transport, and the other side must run with security too (a secured participant
  ignores unauthenticated ones: allow_unauthenticated_participants is false in the governance).

  Plugins: authentication builtin.PKI-DH (X.509 certificates, ECDSA P-256, DH key agreement),
  access control builtin.Access-Permissions (governance + permissions signed by the permissions
  CA), cryptography builtin.AES-GCM-GMAC (AES-GCM encryption of RTPS messages and payloads).
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
    <participant profile_name="teleop_secure_master">
        <rtps>
            <name>teleop-master</name>
            <propertiesPolicy>
                <properties>
                    <property>
                        <name>dds.sec.auth.plugin</name>
                        <value>builtin.PKI-DH</value>
                    </property>
                    <property>
                        <name>dds.sec.auth.builtin.PKI-DH.identity_ca</name>
                        <value>file://@SECURITY_DIR@/ca.pem</value>
                    </property>
                    <property>
                        <name>dds.sec.auth.builtin.PKI-DH.identity_certificate</name>
                        <value>file://@SECURITY_DIR@/master.pem</value>
                    </property>
                    <property>
                        <name>dds.sec.auth.builtin.PKI-DH.private_key</name>
                        <value>file://@SECURITY_DIR@/master.key</value>
                    </property>
                    <property>
                        <name>dds.sec.access.plugin</name>
                        <value>builtin.Access-Permissions</value>
                    </property>
                    <property>
                        <name>dds.sec.access.builtin.Access-Permissions.permissions_ca</name>
                        <value>file://@SECURITY_DIR@/permissions_ca.pem</value>
                    </property>
                    <property>
                        <name>dds.sec.access.builtin.Access-Permissions.governance</name>
                        <value>file://@SECURITY_DIR@/governance.smime</value>
                    </property>
                    <property>
                        <name>dds.sec.access.builtin.Access-Permissions.permissions</name>
                        <value>file://@SECURITY_DIR@/permissions.smime</value>
                    </property>
                    <property>
                        <name>dds.sec.crypto.plugin</name>
                        <value>builtin.AES-GCM-GMAC</value>
                    </property>
                </properties>
            </propertiesPolicy>
        </rtps>
    </participant>

    <participant profile_name="teleop_secure_slave">
        <rtps>
            <name>teleop-slave</name>
            <propertiesPolicy>
                <properties>
                    <property>
                        <name>dds.sec.auth.plugin</name>
                        <value>builtin.PKI-DH</value>
                    </property>
                    <property>
                        <name>dds.sec.auth.builtin.PKI-DH.identity_ca</name>
                        <value>file://@SECURITY_DIR@/ca.pem</value>
                    </property>
                    <property>
                        <name>dds.sec.auth.builtin.PKI-DH.identity_certificate</name>
                        <value>file://@SECURITY_DIR@/slave.pem</value>
                    </property>
                    <property>
                        <name>dds.sec.auth.builtin.PKI-DH.private_key</name>
                        <value>file://@SECURITY_DIR@/slave.key</value>
                    </property>
                    <property>
                        <name>dds.sec.access.plugin</name>
                        <value>builtin.Access-Permissions</value>
                    </property>
                    <property>
                        <name>dds.sec.access.builtin.Access-Permissions.permissions_ca</name>
                        <value>file://@SECURITY_DIR@/permissions_ca.pem</value>
                    </property>
                    <property>
                        <name>dds.sec.access.builtin.Access-Permissions.governance</name>
                        <value>file://@SECURITY_DIR@/governance.smime</value>
                    </property>
                    <property>
                        <name>dds.sec.access.builtin.Access-Permissions.permissions</name>
                        <value>file://@SECURITY_DIR@/permissions.smime</value>
                    </property>
                    <property>
                        <name>dds.sec.crypto.plugin</name>
                        <value>builtin.AES-GCM-GMAC</value>
                    </property>
                </properties>
            </propertiesPolicy>
        </rtps>
    </participant>
</profiles>
