#!/usr/bin/env bash
# `ibrac serve --bind 0.0.0.0` prints addresses a browser can open: the machine's own (not
# 0.0.0.0) and localhost, each of which serves the page. Usage: cli_serve_test.sh PATH/TO/ibrac
set -uo pipefail
ibrac="${1:?usage: cli_serve_test.sh PATH/TO/ibrac}"
tmp="$(mktemp -d "${TMPDIR:-/tmp}/ibrac-cli-serve.XXXXXX")"
server_pid=""
trap '[ -n "$server_pid" ] && kill "$server_pid" 2>/dev/null; rm -rf "$tmp"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

"$ibrac" serve --bind 0.0.0.0 --port 0 --size 32x32 --quality fast >"$tmp/out" 2>"$tmp/err" &
server_pid=$!
for _ in $(seq 1 600); do
  grep -q '^ibrac: serving http://' "$tmp/out" && break
  kill -0 "$server_pid" 2>/dev/null || break
  sleep 0.1
done
sleep 0.2  # the "also at" lines follow the first in the same write
cat "$tmp/out"
grep -q '^ibrac: serving http://' "$tmp/out" || fail "serve printed no address: $(cat "$tmp/err")"
grep -q '0\.0\.0\.0' "$tmp/out" && fail "an address printed is 0.0.0.0, which cannot be opened"
mapfile -t urls < <(grep -o 'http://[^ ]*' "$tmp/out")
printf '%s\n' "${urls[@]}" | grep -q '^http://localhost:[0-9]*/' || fail "localhost is not among the addresses"
if ip -4 -o addr show scope global 2>/dev/null | grep -q inet; then
  [ "${#urls[@]}" -ge 2 ] || fail "the machine has a non-loopback address, but only ${urls[*]} is printed"
fi
for url in "${urls[@]}"; do
  curl -sf --noproxy '*' --max-time 10 -o "$tmp/page.html" "$url" || fail "$url: cannot be opened"
  grep -q '<canvas id="view"' "$tmp/page.html" || fail "$url: is not the page"
done
kill -TERM "$server_pid"
wait "$server_pid" || fail "serve exited with $? on SIGTERM"
server_pid=""

# --max-session-memory (docs/security.md section 6): a --size whose sessions would need more is
# refused at start, exit 2, one line naming the size, the transport and the limit.
"$ibrac" serve --port 0 --size 2048x2048 --max-session-memory 64 >"$tmp/out" 2>"$tmp/err"
rc=$?
[ "$rc" -eq 2 ] || fail "--max-session-memory 64 at 2048x2048: exit $rc, expected 2"
[ "$(wc -l <"$tmp/err")" -eq 1 ] || fail "--max-session-memory: not one error line: $(cat "$tmp/err")"
grep -q -- '--size 2048x2048: a session of the av1 transport needs about 264 MiB .*more than --max-session-memory 64 MiB' "$tmp/err" \
  || fail "--max-session-memory: unexpected error: $(cat "$tmp/err")"
# Each reference slot beyond the first (--references, default 4) holds one more reference.
"$ibrac" serve --port 0 --size 2048x2048 --transport ibrac --max-session-memory 64 >"$tmp/out" 2>"$tmp/err"
grep -q -- 'a session of the ibrac transport needs about 345 MiB' "$tmp/err" \
  || fail "--max-session-memory with --transport ibrac: unexpected error: $(cat "$tmp/err")"
"$ibrac" serve --port 0 --size 2048x2048 --transport ibrac --references 1 --max-session-memory 64 >"$tmp/out" 2>"$tmp/err"
grep -q -- 'a session of the ibrac transport needs about 129 MiB' "$tmp/err" \
  || fail "--max-session-memory with --references 1: unexpected error: $(cat "$tmp/err")"
"$ibrac" serve --port 0 --references 2 --derived-references >"$tmp/out" 2>"$tmp/err"
rc=$?
[ "$rc" -eq 2 ] || fail "--references 2 --derived-references: exit $rc, expected 2"
grep -q -- '--references 2 and --derived-references exclude each other' "$tmp/err" \
  || fail "--references 2 --derived-references: unexpected error: $(cat "$tmp/err")"

if [ "$failures" -ne 0 ]; then
  echo "cli_serve: $failures failure(s)"
  exit 1
fi
echo "cli_serve: ${#urls[@]} addresses, each serves the page"
