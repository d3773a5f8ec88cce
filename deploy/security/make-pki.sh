#!/usr/bin/env bash
# DDS-Security credentials for teleop: an identity CA, a permissions CA, one identity per side
# (master, slave) and per tool (monitor: read-only; operator: the console that drives the
# master), and the governance and permissions documents signed by the permissions CA
# (S/MIME, as Fast DDS's builtin Access-Permissions plugin reads them). openssl only.
#
#   deploy/security/make-pki.sh OUT_DIR [--domain N] [--days D]
#                               [--extra-identity NAME[:TOPIC,...]]... [--extra-topics T1,T2,...]
#                               [--org NAME] [--force]
#
# See --help and deploy/security/README.md.
set -euo pipefail

PROG=$(basename "$0")

usage() {
  cat <<EOF
Usage: $PROG OUT_DIR [options]

Creates (or completes) DDS-Security credentials for teleop in OUT_DIR:
  ca.pem, ca.key                      identity CA (signs the participants' certificates)
  permissions_ca.pem, permissions_ca.key
                                      permissions CA (signs governance and permissions)
  master.pem, master.key              the master's identity (ECDSA prime256v1)
  slave.pem, slave.key                the slave's identity
  monitor.pem, monitor.key            teleop-monitor's identity (subscribes only)
  operator.pem, operator.key          the operator's console (teleop-console, teleop-monitor
                                       --drive): publishes teleop_operator only
  governance.xml  -> governance.smime  authentication required, join access control,
                                       discovery/liveliness/RTPS and teleop_* data ENCRYPTed
  permissions.xml -> permissions.smime master: publish teleop_master_state, teleop_session,
                                       subscribe teleop_slave_state, teleop_session,
                                       teleop_operator; slave: publish teleop_slave_state,
                                       teleop_session, subscribe teleop_master_state,
                                       teleop_session; monitor: subscribe the state topics and
                                       teleop_session, publish nothing; operator: publish
                                       teleop_operator, subscribe the state topics and
                                       teleop_session; default DENY
  hosts/master/, hosts/slave/, hosts/monitor/, hosts/operator/
                                      exactly the six files each host needs (copy one of
                                       these directories to the host; no CA key in them); their
                                       permissions.smime holds that identity's grant only

Existing CAs and identities are kept (run it again to add identities or re-sign the documents
with other options); governance and permissions are always regenerated and re-signed.

Options:
  --domain N            restrict governance and permissions to DDS domain N (default: 0-232)
  --days D              validity of new certificates and of the permission grants (default 365)
  --extra-identity NAME[:TOPIC,...]
                        another identity from the same CA (e.g. a test intruder, a monitor
                        tool); repeatable. Its grant allows publishing and subscribing only the
                        listed topics (default: those of --extra-topics).
  --extra-topics LIST   comma-separated topics for the extra identities that list none
                        (default: other_topic)
  --protection P        full (default): whole RTPS messages encrypted (rtps_protection_kind
                        ENCRYPT, metadata ENCRYPT). payload: only the samples' payloads
                        encrypted (and discovery and liveliness), submessage headers in clear
                        (writer ids, sequence numbers): the netem shim can then still tell
                        state samples apart and record per-sample ground truth
  --org NAME            organisation in the subjects (default: teleop); two runs with
                        different OUT_DIRs make two unrelated CAs either way
  --force               regenerate everything, CAs included (invalidates issued credentials)
  -h, --help            this text

Needs: openssl (1.1.1 or 3.x).
EOF
}

die() {
  echo "$PROG: error: $*" >&2
  exit 1
}

OUT=""
DOMAIN=""
DAYS=365
ORG="teleop"
PROTECTION=full
FORCE=0
EXTRA_NAMES=()
EXTRA_TOPICS=()
DEFAULT_TOPICS="other_topic"

while [[ $# -gt 0 ]]; do
  case "$1" in
    -h | --help)
      usage
      exit 0
      ;;
    --domain)
      [[ $# -ge 2 ]] || die "--domain needs a value"
      DOMAIN=$2
      shift 2
      ;;
    --days)
      [[ $# -ge 2 ]] || die "--days needs a value"
      DAYS=$2
      shift 2
      ;;
    --protection)
      [[ $# -ge 2 ]] || die "--protection needs full or payload"
      PROTECTION=$2
      shift 2
      ;;
    --org)
      [[ $# -ge 2 ]] || die "--org needs a value"
      ORG=$2
      shift 2
      ;;
    --extra-topics)
      [[ $# -ge 2 ]] || die "--extra-topics needs a value"
      DEFAULT_TOPICS=$2
      shift 2
      ;;
    --extra-identity)
      [[ $# -ge 2 ]] || die "--extra-identity needs a value"
      EXTRA_NAMES+=("${2%%:*}")
      if [[ "$2" == *:* ]]; then EXTRA_TOPICS+=("${2#*:}"); else EXTRA_TOPICS+=(""); fi
      shift 2
      ;;
    --force)
      FORCE=1
      shift
      ;;
    -*)
      die "unknown option '$1' (see --help)"
      ;;
    *)
      [[ -z "$OUT" ]] || die "more than one OUT_DIR ('$OUT', '$1') (see --help)"
      OUT=$1
      shift
      ;;
  esac
done

[[ -n "$OUT" ]] || {
  usage >&2
  die "missing OUT_DIR"
}
case "$PROTECTION" in
  full) RTPS_KIND=ENCRYPT META_KIND=ENCRYPT ;;
  payload) RTPS_KIND=NONE META_KIND=NONE ;;
  *) die "--protection must be full or payload, got '$PROTECTION'" ;;
esac

if [[ -n "$DOMAIN" ]]; then
  [[ "$DOMAIN" =~ ^[0-9]+$ && "$DOMAIN" -le 232 ]] || die "--domain must be an integer in [0, 232], got '$DOMAIN'"
fi
[[ "$DAYS" =~ ^[0-9]+$ && "$DAYS" -ge 1 ]] || die "--days must be a positive integer, got '$DAYS'"
[[ "$ORG" =~ ^[A-Za-z0-9._-]+$ ]] || die "--org must be letters, digits, '.', '_' or '-', got '$ORG'"
for i in "${!EXTRA_NAMES[@]}"; do
  n=${EXTRA_NAMES[$i]}
  [[ -n "${EXTRA_TOPICS[i]}" ]] || EXTRA_TOPICS[i]=$DEFAULT_TOPICS
  [[ "$n" =~ ^[A-Za-z0-9_-]+$ ]] || die "--extra-identity must be letters, digits, '_' or '-', got '$n'"
  case $n in
    ca | permissions_ca | master | slave | monitor | operator) die "--extra-identity '$n' is a reserved name" ;;
  esac
  [[ "${EXTRA_TOPICS[$i]}" =~ ^[A-Za-z0-9_,*?-]+$ ]] ||
    die "the topics of --extra-identity $n must be a comma-separated list of topic names, got '${EXTRA_TOPICS[$i]}'"
done
command -v openssl >/dev/null 2>&1 || die "openssl not found (Debian: apt-get install openssl)"

mkdir -p "$OUT" || die "cannot create '$OUT'"
OUT=$(cd "$OUT" && pwd)
[[ -w "$OUT" ]] || die "'$OUT' is not writable"
umask 077
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT

run() {
  # openssl, quiet on success, its output shown on failure.
  if ! "$@" >"$TMP/log" 2>&1; then
    cat "$TMP/log" >&2
    die "failed: $*"
  fi
}

if [[ $FORCE -eq 1 ]]; then
  # Only what this script made: the CAs, and the identities it has grants for.
  if [[ -d "$OUT/grants" ]]; then
    for g in "$OUT"/grants/*; do
      [[ -e "$g" ]] && rm -f "$OUT/$(basename "$g")".{pem,key}
    done
  fi
  rm -rf "$OUT"/{ca,permissions_ca}.{pem,key} "$OUT/ca.srl" "$OUT/hosts" "$OUT/grants"
fi

# A self-signed ECDSA P-256 CA (SHA-256: the only signature algorithms Fast DDS accepts are
# ecdsa-with-SHA256 and sha256WithRSAEncryption). digitalSignature lets it sign S/MIME too.
make_ca() {
  local stem=$1 cn=$2
  if [[ -s "$OUT/$stem.pem" && -s "$OUT/$stem.key" ]]; then
    echo "kept    $OUT/$stem.pem"
    return
  fi
  run openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:prime256v1 -out "$OUT/$stem.key"
  run openssl req -x509 -new -sha256 -key "$OUT/$stem.key" -days "$DAYS" \
    -subj "/C=XX/O=$ORG/CN=$cn" \
    -addext "basicConstraints=critical,CA:TRUE" \
    -addext "keyUsage=critical,keyCertSign,cRLSign,digitalSignature" \
    -addext "subjectKeyIdentifier=hash" \
    -out "$OUT/$stem.pem"
  chmod 600 "$OUT/$stem.key"
  chmod 644 "$OUT/$stem.pem"
  echo "created $OUT/$stem.pem"
}

# An identity signed by the identity CA.
make_identity() {
  local name=$1
  if [[ -s "$OUT/$name.pem" && -s "$OUT/$name.key" ]] &&
    openssl verify -CAfile "$OUT/ca.pem" "$OUT/$name.pem" >/dev/null 2>&1; then
    echo "kept    $OUT/$name.pem"
    return
  fi
  run openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:prime256v1 -out "$OUT/$name.key"
  run openssl req -new -sha256 -key "$OUT/$name.key" -subj "/C=XX/O=$ORG/CN=teleop-$name" \
    -out "$TMP/$name.csr"
  printf '%s\n' "basicConstraints=critical,CA:FALSE" \
    "keyUsage=critical,digitalSignature,keyAgreement" \
    "subjectKeyIdentifier=hash" "authorityKeyIdentifier=keyid" >"$TMP/$name.ext"
  run openssl x509 -req -sha256 -in "$TMP/$name.csr" -CA "$OUT/ca.pem" -CAkey "$OUT/ca.key" \
    -CAserial "$OUT/ca.srl" -CAcreateserial -days "$DAYS" -extfile "$TMP/$name.ext" \
    -out "$OUT/$name.pem"
  chmod 600 "$OUT/$name.key"
  chmod 644 "$OUT/$name.pem"
  echo "created $OUT/$name.pem"
}

# The subject exactly as Fast DDS compares it (X509_NAME_print_ex with XN_FLAG_RFC2253).
subject_of() {
  openssl x509 -in "$1" -noout -subject -nameopt RFC2253 | sed -e 's/^subject=//' -e 's/^ *//'
}

make_ca ca "teleop identity CA"
make_ca permissions_ca "teleop permissions CA"
make_identity master
make_identity slave

# The grants: one file per identity (name, publish list, subscribe list), so that a later run
# with another --extra-identity keeps the earlier ones.
mkdir -p "$OUT/grants"
# The master also reads the operator's console (teleop_operator, on a participant of its own with
# the same identity: common/transport/src/console.cpp).
printf 'publish teleop_master_state teleop_session\nsubscribe teleop_slave_state teleop_session teleop_operator\n' \
  >"$OUT/grants/master"
printf 'publish teleop_slave_state teleop_session\nsubscribe teleop_master_state teleop_session\n' \
  >"$OUT/grants/slave"
# teleop-monitor (docs/monitor.md): reads all three topics, may publish nothing.
make_identity monitor
printf 'publish\nsubscribe teleop_master_state teleop_slave_state teleop_session\n' \
  >"$OUT/grants/monitor"
# The operator's console (teleop-console, teleop-monitor --drive): publishes its input on
# teleop_operator and nothing else; reads the state topics and the session (it shows the master's
# state and force). The monitor's identity may not drive: the master's reader refuses any other
# writer on teleop_operator.
make_identity operator
printf 'publish teleop_operator\nsubscribe teleop_master_state teleop_slave_state teleop_session\n' \
  >"$OUT/grants/operator"
for i in "${!EXTRA_NAMES[@]}"; do
  n=${EXTRA_NAMES[$i]}
  make_identity "$n"
  topics=${EXTRA_TOPICS[$i]//,/ }
  printf 'publish %s\nsubscribe %s\n' "$topics" "$topics" >"$OUT/grants/$n"
done

if [[ -n "$DOMAIN" ]]; then
  DOMAINS_XML="<id>$DOMAIN</id>"
else
  DOMAINS_XML="<id_range><min>0</min><max>232</max></id_range>"
fi

# Governance: nobody unauthenticated, join access control, everything encrypted (--protection
# payload: the samples' payloads, discovery and liveliness encrypted; RTPS and submessage headers
# in clear).
cat >"$OUT/governance.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- Generated by deploy/security/make-pki.sh; signed copy: governance.smime. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>
        $DOMAINS_XML
      </domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>$RTPS_KIND</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>teleop_*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>$META_KIND</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
        <!-- Any other topic (tools, extra identities): the same protection. -->
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>$META_KIND</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF

# Permissions: one grant per identity, its subject exactly as in its certificate.
NOT_BEFORE=$(date -u -d '-1 day' +%Y-%m-%dT%H:%M:%S)
NOT_AFTER=$(date -u -d "+$DAYS days" +%Y-%m-%dT%H:%M:%S)
topics_xml() {
  local t
  for t in "$@"; do printf '              <topic>%s</topic>\n' "$t"; done
}
# A <publish> rule for the topics given; none for none (a read-only identity).
publish_xml() {
  [[ $# -gt 0 ]] || return 0
  printf '        <publish>\n          <topics>\n'
  topics_xml "$@"
  printf '          </topics>\n        </publish>\n'
}
grant_xml() {
  local n=$1 pub sub
  read -r -a pub < <(sed -n 's/^publish //p' "$OUT/grants/$n") || pub=()  # none: read-only
  read -r -a sub < <(sed -n 's/^subscribe //p' "$OUT/grants/$n")
  cat <<EOF
    <grant name="${n}_grant">
      <subject_name>$(subject_of "$OUT/$n.pem")</subject_name>
      <validity>
        <not_before>$NOT_BEFORE</not_before>
        <not_after>$NOT_AFTER</not_after>
      </validity>
      <allow_rule>
        <domains>
          $DOMAINS_XML
        </domains>
$(publish_xml "${pub[@]}")
        <subscribe>
          <topics>
$(topics_xml "${sub[@]}")
          </topics>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
EOF
}
# permissions_xml FILE NAME...: a permissions document with the grants of NAME...
permissions_xml() {
  local file=$1 n
  shift
  {
    cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- Generated by deploy/security/make-pki.sh; signed copy: permissions.smime. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_permissions.xsd">
  <permissions>
EOF
    for n in "$@"; do grant_xml "$n"; done
    cat <<EOF
  </permissions>
</dds>
EOF
  } >"$file"
}
# Signed with the permissions CA, clear-signed S/MIME with a text/plain part: what Fast DDS's
# SMIME_read_PKCS7 + PKCS7_verify(..., PKCS7_TEXT) expects.
sign() {
  local xml=$1 smime=$2
  run openssl smime -sign -text -in "$xml" -out "$smime" \
    -signer "$OUT/permissions_ca.pem" -inkey "$OUT/permissions_ca.key"
  run openssl smime -verify -text -in "$smime" -CAfile "$OUT/permissions_ca.pem" \
    -out "$TMP/check"
  chmod 644 "$xml" "$smime"
}

NAMES=()
for g in "$OUT"/grants/*; do
  n=$(basename "$g")
  [[ -s "$OUT/$n.pem" ]] && NAMES+=("$n")
done
permissions_xml "$OUT/permissions.xml" "${NAMES[@]}"
sign "$OUT/governance.xml" "$OUT/governance.smime"
echo "signed  $OUT/governance.smime"
sign "$OUT/permissions.xml" "$OUT/permissions.smime"
echo "signed  $OUT/permissions.smime (all grants: ${NAMES[*]})"

# Per-host bundles: the files one host needs, without any CA key. Each carries a permissions
# document with its own grant only: a participant sends its permissions document in clear
# during the authentication handshake, so the others' grants stay off the wire.
rm -rf "$OUT/hosts"
for n in "${NAMES[@]}"; do
  mkdir -p "$OUT/hosts/$n"
  chmod 700 "$OUT/hosts/$n"
  cp -p "$OUT/ca.pem" "$OUT/permissions_ca.pem" "$OUT/$n.pem" "$OUT/$n.key" \
    "$OUT/governance.smime" "$OUT/hosts/$n/"
  permissions_xml "$TMP/$n.xml" "$n"
  sign "$TMP/$n.xml" "$OUT/hosts/$n/permissions.smime"
  echo "bundle  $OUT/hosts/$n/ (permissions: $n only)"
done

echo "done: $OUT (per-host directories in $OUT/hosts/)"
