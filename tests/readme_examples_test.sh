#!/usr/bin/env bash
# Runs every example command of README.md, so that the README stays true: each line of a code
# block that starts with `build/bin/ibrac` is run, in order (encode writes the stream that
# decode and info then read), in a temporary folder, and must exit 0.
#
# What is changed so that the test is small and needs nothing outside the repository:
# - data files (`data/...`, which `make get-data` fetches and CI may not have) become built-in
#   scenes: volumes (.den .nii .nii.gz .nrrd .raw) builtin:volume, anything else builtin:mesh;
# - render, encode and serve get `--size 48x32 --quality fast`, and `--frames N` becomes 3;
# - serve listens on `--bind 127.0.0.1 --port 0`, runs until it prints its address, and is then
#   stopped with SIGTERM, after which it must exit 0.
# Usage: readme_examples_test.sh PATH/TO/README.md PATH/TO/ibrac
set -uo pipefail
readme="${1:?usage: readme_examples_test.sh README.md PATH/TO/ibrac}"
ibrac="$(realpath "${2:?usage: readme_examples_test.sh README.md PATH/TO/ibrac}")"
tmp="$(mktemp -d "${TMPDIR:-/tmp}/ibrac-readme.XXXXXX")"
server_pid=""
trap '[ -n "$server_pid" ] && kill "$server_pid" 2>/dev/null; rm -rf "$tmp"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

# The example lines: inside ``` blocks, starting with build/bin/ibrac.
mapfile -t examples < <(awk '/^```/ { inside = !inside; next } inside && /^build\/bin\/ibrac/' "$readme")
[ "${#examples[@]}" -ge 5 ] || fail "found only ${#examples[@]} example commands in $readme"

# small_args WORD...: the example's arguments with the substitutions above, one per line.
small_args() {
  local sub="${1:-}" prev=""
  for word in "$@"; do
    case "$prev" in
      --frames) word=3 ;;
      --size) word=48x32 ;;
      --port) word=0 ;;
      --bind) word=127.0.0.1 ;;
    esac
    case "$word" in
      data/*.den | data/*.nii | data/*.nii.gz | data/*.nrrd | data/*.nhdr | data/*.raw) word=builtin:volume ;;
      data/*) word=builtin:mesh ;;
    esac
    printf '%s\n' "$word"
    prev="$word"
  done
  case "$sub" in
    render | encode | serve)
      printf '%s\n' --quality fast
      [[ " $* " == *" --size "* ]] || printf '%s\n' --size 48x32
      ;;
  esac
  if [ "$sub" = serve ]; then
    [[ " $* " == *" --port "* ]] || printf '%s\n' --port 0
    [[ " $* " == *" --bind "* ]] || printf '%s\n' --bind 127.0.0.1
  fi
}

# run_serve ARGS...: serve until it prints its address, then SIGTERM; it must exit 0.
run_serve() {
  "$ibrac" "$@" >"$tmp/serve.out" 2>"$tmp/serve.err" &
  server_pid=$!
  for _ in $(seq 1 600); do
    grep -q '^ibrac: serving http://' "$tmp/serve.out" && break
    kill -0 "$server_pid" 2>/dev/null || break
    sleep 0.1
  done
  grep -q '^ibrac: serving http://' "$tmp/serve.out" || echo "serve printed no address" >>"$tmp/serve.err"
  kill -TERM "$server_pid" 2>/dev/null
  wait "$server_pid"
  local rc=$?
  server_pid=""
  cat "$tmp/serve.err" >&2
  return "$rc"
}

cd "$tmp" || exit 1
for line in "${examples[@]}"; do
  command="${line%%#*}"  # a trailing "# comment" is not part of the command
  read -r -a words <<<"${command#build/bin/ibrac}"
  mapfile -t args < <(small_args "${words[@]}")
  echo "README: $line"
  echo "  runs: ibrac ${args[*]}"
  if [ "${args[0]:-}" = serve ]; then
    run_serve "${args[@]}" 2>"$tmp/err"
  else
    "$ibrac" "${args[@]}" >"$tmp/out" 2>"$tmp/err"
  fi
  rc=$?
  [ "$rc" -eq 0 ] || fail "'$line' exits $rc: $(head -n3 "$tmp/err")"
done

if [ "$failures" -ne 0 ]; then
  echo "readme_examples: $failures failure(s)"
  exit 1
fi
echo "readme_examples: all ${#examples[@]} example commands of the README ran"
