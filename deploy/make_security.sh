#!/usr/bin/env bash
# Makes the DDS Security material of a coopnav team with openssl (never committed; tests make it in a
# temporary directory):
#
#   deploy/make_security.sh OUT_DIR [--agents N] [--days D] [--test-material]
#
# OUT_DIR/ca/cert.pem, key.pem        the team's CA (ECDSA P-256, self-signed): identity CA and permissions CA
# OUT_DIR/governance.p7s              domain governance, S/MIME-signed by the CA: no unauthenticated
#                                     participant, join access control, discovery / liveliness / RTPS /
#                                     user data ENCRYPTed (AES-GCM), read and write access control on
#                                     every coopnav topic
# OUT_DIR/<name>/cert.pem, key.pem    identity of each participant, signed by the CA (CN=<name>, O=coopnav)
# OUT_DIR/<name>/permissions.p7s      its permissions, signed by the CA
#     names: coopnav-agent-1 .. coopnav-agent-N (N = 16 by default), coopnav-fusion-center, coopnav-dds-probe:
#            may publish and subscribe every coopnav/* topic;
#            coopnav-rogue: authenticated but may publish only coopnav/Heartbeat (subscribes to everything);
# OUT_DIR/untrusted/...               a second CA and a participant coopnav-intruder it signed, with its own
#                                     governance and permissions: valid-looking material the team does not trust.
# OUT_DIR/no_local_check/            (--test-material only, for the tests) a governance signed by the team CA
#                                     that turns write access control off for coopnav/UpdateMessage, with the
#                                     rogue's identity: a rogue
#                                     whose software skips its own permission check. Never give it to a team.
#
# A participant uses the material with --dds-security OUT_DIR (its participant name picks OUT_DIR/<name>/).
# Domains 0-232 (every domain the tools accept).
set -euo pipefail

usage() { sed -n '2,26p' "$0"; exit 2; }
(($# >= 1)) || usage
OUT=$1; shift
AGENTS=16
DAYS=3650
TEST_MATERIAL=0
while (($#)); do
  case $1 in
    --test-material) TEST_MATERIAL=1; shift ;;
    --agents) AGENTS=$2; shift 2 ;;
    --days) DAYS=$2; shift 2 ;;
    *) usage ;;
  esac
done
command -v openssl >/dev/null || { echo "make_security.sh: openssl not found (apt-get install openssl)" >&2; exit 1; }
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
umask 077

# make_ca DIR CN
make_ca() {
  mkdir -p "$1"
  openssl ecparam -name prime256v1 -genkey -noout -out "$1/key.pem"
  openssl req -new -x509 -sha256 -key "$1/key.pem" -out "$1/cert.pem" -days "$DAYS" \
    -subj "/O=coopnav/CN=$2" -addext "basicConstraints=critical,CA:TRUE" \
    -addext "keyUsage=critical,digitalSignature,keyCertSign,cRLSign" 2>/dev/null
}

# make_identity CA_DIR DIR NAME
make_identity() {
  local ca=$1 dir=$2 name=$3
  mkdir -p "$dir"
  openssl ecparam -name prime256v1 -genkey -noout -out "$dir/key.pem"
  openssl req -new -sha256 -key "$dir/key.pem" -out "$dir/req.csr" -subj "/O=coopnav/CN=$name"
  printf 'basicConstraints=CA:FALSE\nkeyUsage=critical,digitalSignature,keyAgreement\n' >"$dir/ext.cnf"
  openssl x509 -req -sha256 -in "$dir/req.csr" -CA "$ca/cert.pem" -CAkey "$ca/key.pem" -CAcreateserial \
    -out "$dir/cert.pem" -days "$DAYS" -extfile "$dir/ext.cnf" 2>/dev/null
  rm -f "$dir/req.csr" "$dir/ext.cnf"
}

# sign CA_DIR IN OUT: S/MIME (PKCS#7) signature, clear text, as the DDS Security spec asks
sign() {
  openssl smime -sign -text -in "$2" -out "$3" -signer "$1/cert.pem" -inkey "$1/key.pem"
}

governance() {
  cat <<'XML'
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>0</min><max>232</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>ENCRYPT</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
XML
}

# permissions SUBJECT NAME PUBLISH_TOPICS...: one grant; everything not allowed is denied. Every partition is
# allowed: each run's team is a partition of its own (--team); without the element only the empty one would be.
permissions() {
  local subject=$1 name=$2; shift 2
  local pub=""
  for t in "$@"; do pub+="<topic>$t</topic>"; done
  cat <<XML
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="$name">
      <subject_name>$subject</subject_name>
      <validity><not_before>2020-01-01T00:00:00</not_before><not_after>2099-01-01T00:00:00</not_after></validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>232</max></id_range></domains>
        <publish><topics>$pub</topics><partitions><partition>*</partition></partitions></publish>
        <subscribe><topics><topic>coopnav/*</topic></topics><partitions><partition>*</partition></partitions></subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
XML
}

# participant CA_DIR BASE NAME PUBLISH_TOPICS...
participant() {
  local ca=$1 base=$2 name=$3; shift 3
  make_identity "$ca" "$base/$name" "$name"
  # The subject exactly as Fast DDS compares it (RFC 2253).
  local subject
  subject=$(openssl x509 -in "$base/$name/cert.pem" -noout -subject -nameopt RFC2253 | sed 's/^subject=//')
  permissions "$subject" "$name" "$@" >"$base/$name/permissions.xml"
  sign "$ca" "$base/$name/permissions.xml" "$base/$name/permissions.p7s"
}

make_ca "$OUT/ca" "coopnav team CA"
governance >"$OUT/governance.xml"
sign "$OUT/ca" "$OUT/governance.xml" "$OUT/governance.p7s"
for ((i = 1; i <= AGENTS; ++i)); do participant "$OUT/ca" "$OUT" "coopnav-agent-$i" 'coopnav/*'; done
participant "$OUT/ca" "$OUT" coopnav-fusion-center 'coopnav/*'
participant "$OUT/ca" "$OUT" coopnav-dds-probe 'coopnav/*'
participant "$OUT/ca" "$OUT" coopnav-rogue 'coopnav/Heartbeat'

# Material of another authority: well formed, but the team does not trust its CA.
make_ca "$OUT/untrusted/ca" "untrusted CA"
cp "$OUT/governance.xml" "$OUT/untrusted/governance.xml"
sign "$OUT/untrusted/ca" "$OUT/untrusted/governance.xml" "$OUT/untrusted/governance.p7s"
participant "$OUT/untrusted/ca" "$OUT/untrusted" coopnav-intruder 'coopnav/*'
if ((TEST_MATERIAL)); then
  mkdir -p "$OUT/no_local_check"
  ln -sfn ../ca "$OUT/no_local_check/ca"
  ln -sfn ../coopnav-rogue "$OUT/no_local_check/coopnav-rogue"
  # A first topic rule for coopnav/UpdateMessage without write access control; the rest as the team's.
  rule='        <topic_rule><topic_expression>coopnav/UpdateMessage</topic_expression><enable_discovery_protection>true</enable_discovery_protection><enable_liveliness_protection>true</enable_liveliness_protection><enable_read_access_control>true</enable_read_access_control><enable_write_access_control>false</enable_write_access_control><metadata_protection_kind>ENCRYPT</metadata_protection_kind><data_protection_kind>ENCRYPT</data_protection_kind></topic_rule>'
  awk -v rule="$rule" '{print} /<topic_access_rules>/ {print rule}' "$OUT/governance.xml" >"$OUT/no_local_check/governance.xml"
  sign "$OUT/ca" "$OUT/no_local_check/governance.xml" "$OUT/no_local_check/governance.p7s"
fi
rm -f "$OUT"/ca/*.srl "$OUT"/untrusted/ca/*.srl
echo "coopnav: DDS Security material for $AGENTS agents in $OUT"
