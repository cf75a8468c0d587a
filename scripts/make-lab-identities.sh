#!/usr/bin/env bash
# Make a DDS Security set-up for dexphase's DDS sessions (docs/hil.md, "Deployment with DDS
# Security"): a test identity CA and a test permissions CA, the identities of the three
# roles (plant, controller, monitor), the governance document and one permissions document
# per role, signed (S/MIME) by the permissions CA. bash and openssl only.
#
#   scripts/make-lab-identities.sh OUTDIR [--prefix P] [--domain N|MIN-MAX] [--protection KIND] [--streams KIND]
#
# OUTDIR/plant, OUTDIR/controller, OUTDIR/monitor: one directory per identity, each with
# everything that participant needs (`--security OUTDIR/<role>`):
#   identity_ca.pem      the identity CA's certificate (whose signatures to trust)
#   permissions_ca.pem   the permissions CA's certificate (who signs governance and permissions)
#   governance.p7s       the domain's governance, signed
#   permissions.p7s      this identity's permissions, signed
#   cert.pem, key.pem    this identity's certificate (signed by the identity CA) and private key
# OUTDIR/ca: the CAs' private keys and the unsigned XML documents: they stay with whoever
# administers the lab, never on a machine that runs a session.
#
# The CAs made here are for tests and a first look: self-signed, with keys on disk unencrypted.
# A lab makes its CAs once, keeps their keys offline, and uses this script's steps (or its
# own PKI) to issue each machine's identity.
#
# --prefix P          the topic prefix the sessions use (dexphase's --prefix; default dexphase/hand)
# --domain N|MIN-MAX  the DDS domain id(s) the documents allow (default 0)
# --protection KIND   ENCRYPT (default), SIGN or NONE: how discovery, liveliness and the
#                     submessages of hello, session, events and heartbeat are protected
# --streams KIND      SIGN (default), ENCRYPT or NONE: the submessages of hand_state and
#                     hand_command. Protected streams cost Cyclone 0.10's crypto plugin 12
#                     heap allocations per write on the writing (tick) thread; NONE keeps
#                     the tick allocation-free, authentication and access control still
#                     holding (docs/hil.md, "Deployment with DDS Security").
# Payloads are not protected separately (data_protection_kind NONE): the submessage
# protection covers them; nor whole RTPS messages (rtps_protection_kind NONE): every
# submessage of user traffic already is.
set -euo pipefail

usage() {
  echo "usage: $0 OUTDIR [--prefix P] [--domain N|MIN-MAX] [--protection ENCRYPT|SIGN|NONE] [--streams ENCRYPT|SIGN|NONE]" >&2
  exit 2
}

[ $# -ge 1 ] || usage
out=$1
shift
prefix=dexphase/hand
domain=0
protection=ENCRYPT
streams=SIGN
while [ $# -gt 0 ]; do
  case $1 in
    --prefix) [ $# -ge 2 ] || usage; prefix=$2; shift 2 ;;
    --domain) [ $# -ge 2 ] || usage; domain=$2; shift 2 ;;
    --protection) [ $# -ge 2 ] || usage; protection=$2; shift 2 ;;
    --streams) [ $# -ge 2 ] || usage; streams=$2; shift 2 ;;
    *) usage ;;
  esac
done
for kind in "--protection $protection" "--streams $streams"; do
  case ${kind#* } in ENCRYPT | SIGN | NONE) ;; *) echo "$0: error: $kind; expected ENCRYPT, SIGN or NONE" >&2; exit 2 ;; esac
done
if [[ $domain =~ ^[0-9]+$ ]]; then
  domains="<id>$domain</id>"
elif [[ $domain =~ ^([0-9]+)-([0-9]+)$ ]]; then
  domains="<id_range><min>${BASH_REMATCH[1]}</min><max>${BASH_REMATCH[2]}</max></id_range>"
else
  echo "$0: error: --domain: $domain; expected a domain id (0-232) or a range MIN-MAX" >&2
  exit 2
fi
case $prefix in *[\<\>\&\"\']*|'') echo "$0: error: --prefix: '$prefix'; expected a topic prefix without XML characters" >&2; exit 2 ;; esac
command -v openssl >/dev/null || { echo "$0: error: openssl not found (Debian package openssl)" >&2; exit 1; }

org="dexphase test lab"
days=3650
mkdir -p "$out/ca"
ca=$out/ca
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

ec_key() { openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:prime256v1 -out "$1" 2>/dev/null; }

# the two CAs: self-signed, EC prime256v1
for c in identity_ca permissions_ca; do
  ec_key "$ca/$c.key"
  openssl req -new -x509 -key "$ca/$c.key" -sha256 -days $days -subj "/O=$org/CN=dexphase test ${c/_/ }" \
    -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign,digitalSignature" \
    -out "$ca/$c.pem" 2>/dev/null
done
chmod 600 "$ca"/*.key

sign() {  # sign XML $1 into S/MIME $2 with the permissions CA
  openssl smime -sign -in "$1" -text -out "$2" -signer "$ca/permissions_ca.pem" -inkey "$ca/permissions_ca.key"
}

topics() {  # <topics> of the topic names $@ under the prefix
  printf '<topics>'
  for t in "$@"; do printf '<topic>%s/%s</topic>' "$prefix" "$t"; done
  printf '</topics>'
}

# the streams' rules first (the first rule that matches a topic applies)
stream_rules=""
for t in hand_state hand_command; do
  stream_rules+="        <topic_rule>
          <topic_expression>$prefix/$t</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>$streams</metadata_protection_kind>
          <data_protection_kind>NONE</data_protection_kind>
        </topic_rule>
"
done
stream_rules=${stream_rules%$'\n'}

# governance: no unauthenticated participant, join access control, every topic's access
# controlled and protected
cat >"$ca/governance.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>$domains</domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>$protection</discovery_protection_kind>
      <liveliness_protection_kind>$protection</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
$stream_rules
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>$protection</metadata_protection_kind>
          <data_protection_kind>NONE</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
sign "$ca/governance.xml" "$tmp/governance.p7s"

# what each role writes and reads (bridge/dds: the plant serves the hand, the controller
# commands it, the monitor listens to the sessions and their events)
publish_plant=$(topics hand_state hello session heartbeat)
subscribe_plant=$(topics hand_command hello session heartbeat events)
publish_controller=$(topics hand_command hello session heartbeat events)
subscribe_controller=$(topics hand_state hello session heartbeat)
publish_monitor=""
subscribe_monitor=$(topics events session hello heartbeat hand_state hand_command)

not_before=$(date -u +%Y-%m-%dT%H:%M:%S -d '1 day ago')
not_after=$(date -u +%Y-%m-%dT%H:%M:%S -d "$days days")
for role in plant controller monitor; do
  dir=$out/$role
  mkdir -p "$dir"
  ec_key "$dir/key.pem"
  chmod 600 "$dir/key.pem"
  openssl req -new -key "$dir/key.pem" -subj "/O=$org/CN=$role" -out "$tmp/$role.csr" 2>/dev/null
  openssl x509 -req -in "$tmp/$role.csr" -CA "$ca/identity_ca.pem" -CAkey "$ca/identity_ca.key" -CAcreateserial \
    -CAserial "$tmp/identity_ca.srl" -sha256 -days $days -out "$dir/cert.pem" 2>/dev/null
  pub_var=publish_$role
  sub_var=subscribe_$role
  publish_rule=""
  [ -z "${!pub_var}" ] || publish_rule="<publish>${!pub_var}</publish>"
  cat >"$ca/$role.permissions.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="dexphase_$role">
      <subject_name>CN=$role,O=$org</subject_name>
      <validity><not_before>$not_before</not_before><not_after>$not_after</not_after></validity>
      <allow_rule>
        <domains>$domains</domains>
        $publish_rule
        <subscribe>${!sub_var}</subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
  sign "$ca/$role.permissions.xml" "$dir/permissions.p7s"
  cp "$ca/identity_ca.pem" "$ca/permissions_ca.pem" "$tmp/governance.p7s" "$dir/"
done
echo "identities for prefix $prefix, domain $domain, protection $protection, streams $streams in $out: plant controller monitor (CA keys in $ca)"
