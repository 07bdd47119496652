#!/usr/bin/env bash
# End-to-end test of the browser view (issue 8): builds the demo archive in a temporary folder
# exactly as scripts/demo.sh does, starts `mocapdb serve` on it (any free port, the built front
# end from <build>/web) as a team would (issue 22): HTTPS with a certificate made here by
# openssl, a tokens file with one read token; and, for the suggested labels (issue 21), a copy of
# the archive with two unlabelled clips and their suggestions served once with --write and once
# read-only (a write token); runs tests/web/e2e.mjs in Debian's headless Chromium through
# playwright-core (it signs in with the tokens through the page), stops the servers and exits
# with the test's status.
#
#   scripts/web_test.sh MOCAPDB_BINARY [SCREENSHOT.png]
#
# MOCAPDB_WEB_DIR: the served folder (default: <build>/web for <build>/cli/mocapdb, where the
# mocapdb_web target writes it). MOCAPDB_CHROMIUM: the browser (default /usr/bin/chromium).
# Installs what is missing when run as root: chromium, and nodejs + npm only when npm is
# missing. playwright-core goes into <build>/web-test (or a temporary folder), never into the
# source tree; Chromium's own downloads are never used.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
started=$(date +%s)

die() {
  echo "web_test: $*" >&2
  exit 1
}

[ $# -ge 1 ] && [ $# -le 2 ] || die "usage: scripts/web_test.sh MOCAPDB_BINARY [SCREENSHOT.png]"
[ -x "$1" ] || die "$1: not an executable"
mocapdb="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
screenshot=""
if [ $# -eq 2 ]; then
  mkdir -p "$(dirname "$2")"
  screenshot="$(cd "$(dirname "$2")" && pwd)/$(basename "$2")"
fi
build="$(dirname "$(dirname "$mocapdb")")"
web="${MOCAPDB_WEB_DIR:-$build/web}"
[ -f "$web/index.html" ] && [ -f "$web/app.js" ] ||
  die "no built front end in $web (build the mocapdb_web target, or set MOCAPDB_WEB_DIR)"
web="$(cd "$web" && pwd)"
chromium="${MOCAPDB_CHROMIUM:-/usr/bin/chromium}"

# What the test needs from Debian: the browser, and node/npm when there is no npm at all.
packages=()
[ -x "$chromium" ] || packages+=(chromium)
command -v npm >/dev/null || packages+=(nodejs npm)
if [ ${#packages[@]} -gt 0 ]; then
  [ "$(id -u)" -eq 0 ] || die "missing ${packages[*]}: run as root, or apt-get install ${packages[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get install -y -q "${packages[@]}" >/dev/null ||
    { apt-get update -q >/dev/null && apt-get install -y -q "${packages[@]}" >/dev/null; } ||
    die "apt-get install ${packages[*]} failed"
fi
node_major=$(node -p 'process.versions.node.split(".")[0]')
[ "$node_major" -ge 18 ] || die "node $(node -v) is too old (18 or newer needed)"

# playwright-core, pinned by tests/web/package-lock.json; npm ci again only when the lock changed.
work="${MOCAPDB_E2E_DIR:-$build/web-test}"
if ! mkdir -p "$work" 2>/dev/null || [ ! -w "$work" ]; then
  work="$(mktemp -d "${TMPDIR:-/tmp}/mocapdb-web-test.XXXXXX")"
fi
cp "$root/tests/web/package.json" "$root/tests/web/package-lock.json" "$root/tests/web/e2e.mjs" "$work/"
if ! cmp -s "$work/package-lock.json" "$work/installed.lock" ||
   [ ! -d "$work/node_modules/playwright-core" ]; then
  (cd "$work" && npm ci --no-audit --no-fund --loglevel=error >/dev/null) || die "npm ci in $work failed"
  cp "$work/package-lock.json" "$work/installed.lock"
fi

tmp="$(mktemp -d "${TMPDIR:-/tmp}/mocapdb-web-demo.XXXXXX")"
server=""
more_servers=()
cleanup() {
  for pid in "$server" "${more_servers[@]}"; do
    if [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null; then
      kill "$pid" 2>/dev/null || true
      wait "$pid" 2>/dev/null || true
    fi
  done
  rm -rf "$tmp"
}
trap cleanup EXIT

# The demo archive, as scripts/demo.sh builds it.
"$mocapdb" demo-data "$tmp/bvh" >/dev/null
"$mocapdb" import "$tmp/demo.db" "$tmp/bvh" --labels '{dataset}_{content}_{style}_{take}' >/dev/null

# A certificate for the loopback and a token, made for this run only.
openssl req -x509 -newkey rsa:2048 -nodes -days 1 -subj /CN=localhost \
  -addext "subjectAltName=IP:127.0.0.1,DNS:localhost" -keyout "$tmp/key.pem" -out "$tmp/cert.pem" \
  2>/dev/null || die "openssl could not make a test certificate"
token="$(openssl rand -hex 24)"
echo "$token read" >"$tmp/tokens.txt"

# Started in the archive's folder, so the page names it "demo.db" (as in the README screenshot).
(cd "$tmp" && exec "$mocapdb" serve demo.db --port 0 --web "$web" --tokens tokens.txt \
  --tls-cert cert.pem --tls-key key.pem) 2>"$tmp/serve.log" &
server=$!
url=""
for _ in $(seq 1 150); do
  url="$(grep -o 'https://127\.0\.0\.1:[0-9]*/' "$tmp/serve.log" | head -n 1 || true)"
  [ -n "$url" ] && break
  kill -0 "$server" 2>/dev/null || { cat "$tmp/serve.log" >&2; die "mocapdb serve exited early"; }
  sleep 0.1
done
[ -n "$url" ] || { cat "$tmp/serve.log" >&2; die "mocapdb serve printed no address in 15 s"; }
echo "web_test: server on $url, front end from $web"

# Suggested labels (issue 21): a copy of the archive with two unlabelled clips of another seed
# and their suggested contents, served with --write (a write token) and read-only.
"$mocapdb" demo-data "$tmp/seed7" --seed 7 --takes 1 >/dev/null
mkdir "$tmp/unlabelled"
cp "$tmp/seed7/demo_walk_normal_001.bvh" "$tmp/seed7/demo_squat_big_001.bvh" "$tmp/unlabelled/"
cp "$tmp/demo.db" "$tmp/labels.db"
"$mocapdb" import "$tmp/labels.db" "$tmp/unlabelled" >/dev/null
"$mocapdb" suggest "$tmp/labels.db" --label content --apply --min-confidence 0 >/dev/null
write_token="$(openssl rand -hex 24)"
echo "$write_token write" >"$tmp/write-tokens.txt"
# Starts `mocapdb serve labels.db FLAGS...` logging to $tmp/$1 and sets served_url.
serve_labels() {
  local log="$tmp/$1"
  shift
  (cd "$tmp" && exec "$mocapdb" serve labels.db --port 0 --web "$web" --tokens write-tokens.txt \
    --tls-cert cert.pem --tls-key key.pem "$@") 2>"$log" &
  local pid=$!
  more_servers+=("$pid")
  served_url=""
  for _ in $(seq 1 150); do
    served_url="$(grep -o 'https://127\.0\.0\.1:[0-9]*/' "$log" | head -n 1 || true)"
    [ -n "$served_url" ] && return 0
    kill -0 "$pid" 2>/dev/null || { cat "$log" >&2; die "mocapdb serve $* exited early"; }
    sleep 0.1
  done
  cat "$log" >&2
  die "mocapdb serve $* printed no address in 15 s"
}
serve_labels serve-write.log --write
write_url="$served_url"
serve_labels serve-read.log
read_url="$served_url"

status=0
NODE_EXTRA_CA_CERTS="$tmp/cert.pem" node "$work/e2e.mjs" --url "$url" --bvh "$tmp/bvh" \
  --chromium "$chromium" --token "$token" \
  --write-url "$write_url" --read-url "$read_url" --write-token "$write_token" \
  ${screenshot:+--screenshot "$screenshot"} || status=$?
if [ "$status" -ne 0 ]; then
  echo "web_test: server log:" >&2
  tail -n 20 "$tmp/serve.log" >&2
fi
echo "web_test: $([ "$status" -eq 0 ] && echo passed || echo FAILED) in $(( $(date +%s) - started )) s"
exit "$status"
