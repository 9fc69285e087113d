#!/usr/bin/env bash
# The certificates of a pfc deployment over Zenoh's TLS transport with mutual TLS
# (deploy/zenoh/router-tls.json5, client-tls.json5; docs/safety.md, "TLS").
#
#   scripts/tls/gen_certs.sh OUT_DIR [USER...]
#
# writes, with the openssl CLI, into OUT_DIR (created, mode 700):
#   ca.pem, ca.key          a certificate authority of its own (CN "pfc CA <date>"): the router
#                           and every client trust it and nothing else of ours;
#   router.pem, router.key  the router's certificate, signed by the CA (extendedKeyUsage
#                           serverAuth), its subjectAltName PFC_TLS_ROUTER_SAN (default
#                           "IP:127.0.0.1,DNS:localhost"; add the router's host names or
#                           addresses, e.g. PFC_TLS_ROUTER_SAN="DNS:robot.lan,IP:10.0.0.2"):
#                           clients check it (verify_name_on_connect);
#   USER.pem, USER.key      one client certificate per user (default: service sim operator
#                           observer), signed by the CA (extendedKeyUsage clientAuth), the user
#                           as its common name: the router's access-control subjects name
#                           users by it (cert_common_names).
# Keys are ECDSA P-256 (PKCS#8, mode 600); certificates are valid PFC_TLS_DAYS days (default
# 365). Keep ca.key offline once the certificates are made: whoever holds it can make a user.
# Give each machine only its own USER.key (and ca.pem); never commit a key.
set -euo pipefail

if [[ $# -lt 1 || "$1" == -* ]]; then
  echo "usage: $0 OUT_DIR [USER...]   (default users: service sim operator observer)" >&2
  exit 2
fi
out=$1
shift
users=("$@")
if [[ ${#users[@]} -eq 0 ]]; then
  users=(service sim operator observer)
fi
days=${PFC_TLS_DAYS:-365}
router_san=${PFC_TLS_ROUTER_SAN:-IP:127.0.0.1,DNS:localhost}

for u in "${users[@]}" router ca; do
  if [[ ! $u =~ ^[A-Za-z0-9_.-]+$ ]]; then
    echo "$0: user names are letters, digits, '_', '.', '-': '$u'" >&2
    exit 2
  fi
done
for u in "${users[@]}"; do
  if [[ $u == router || $u == ca ]]; then
    echo "$0: '$u' is the name of a file of its own; choose another user name" >&2
    exit 2
  fi
done

umask 077
mkdir -p "$out"
chmod 700 "$out"
ext=$(mktemp "$out/ext.XXXXXX")
trap 'rm -f "$ext" "$out"/*.csr' EXIT

key() { openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -out "$1" 2>/dev/null; }

# The CA: self-signed, may sign end-entity certificates only (pathlen 0).
key "$out/ca.key"
openssl req -x509 -new -key "$out/ca.key" -sha256 -days "$days" \
  -subj "/O=pfc/CN=pfc CA $(date -u +%Y-%m-%dT%H:%M:%SZ)" \
  -addext "basicConstraints=critical,CA:TRUE,pathlen:0" \
  -addext "keyUsage=critical,keyCertSign,cRLSign" \
  -addext "subjectKeyIdentifier=hash" \
  -out "$out/ca.pem"

# sign NAME CN EXTENSIONS: NAME.key and NAME.pem, signed by the CA.
sign() {
  local name=$1 cn=$2
  key "$out/$name.key"
  openssl req -new -key "$out/$name.key" -subj "/O=pfc/CN=$cn" -out "$out/$name.csr"
  printf '%s\n' "basicConstraints=critical,CA:FALSE" \
    "keyUsage=critical,digitalSignature" \
    "subjectKeyIdentifier=hash" "authorityKeyIdentifier=keyid" "${@:3}" > "$ext"
  openssl x509 -req -in "$out/$name.csr" -CA "$out/ca.pem" -CAkey "$out/ca.key" \
    -CAcreateserial -sha256 -days "$days" -extfile "$ext" -out "$out/$name.pem" 2>/dev/null
  openssl verify -CAfile "$out/ca.pem" "$out/$name.pem" >/dev/null
}

sign router router "extendedKeyUsage=serverAuth" "subjectAltName=$router_san"
for u in "${users[@]}"; do
  sign "$u" "$u" "extendedKeyUsage=clientAuth"
done
rm -f "$out/ca.srl"
chmod 600 "$out"/*.key
chmod 644 "$out"/*.pem
echo "$0: CA, router ($router_san) and ${users[*]} in $out"
