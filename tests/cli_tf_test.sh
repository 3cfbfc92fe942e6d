#!/usr/bin/env bash
# End-to-end test of the transfer-function presets on the command line: `--tf list`,
# `ibrac tf list`, `ibrac tf show NAME` read back with `--tf FILE` to the same image, and an
# unknown name's error listing the presets. Usage: cli_tf_test.sh PATH/TO/ibrac
set -uo pipefail
ibrac="${1:?usage: cli_tf_test.sh PATH/TO/ibrac}"
tmp="$(mktemp -d "${TMPDIR:-/tmp}/ibrac-cli-tf.XXXXXX")"
trap 'rm -rf "$tmp"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
presets="auto grayscale ct-bone mri-brain builtin"

for cmd in "render --tf list" "encode --tf list" "serve --tf list" "tf list"; do
  # shellcheck disable=SC2086
  "$ibrac" $cmd >"$tmp/list" 2>"$tmp/err" || fail "$cmd: exit $?: $(cat "$tmp/err")"
  [ "$(wc -l <"$tmp/list")" -eq 5 ] || fail "$cmd: expected 5 lines: $(cat "$tmp/list")"
  for p in $presets; do
    grep -Eq "^$p +[a-z0-9]" "$tmp/list" || fail "$cmd: no line '$p  description': $(cat "$tmp/list")"
  done
done

# Every fixed preset printed as a .tf file renders exactly as the preset does.
for p in grayscale ct-bone mri-brain builtin; do
  "$ibrac" tf show "$p" >"$tmp/$p.tf" 2>"$tmp/err" || fail "tf show $p: exit $?: $(cat "$tmp/err")"
  "$ibrac" render --scene builtin:volume --size 48x48 --quality fast --tf "$p" \
    -o "$tmp/$p.preset.png" >/dev/null 2>"$tmp/err" || fail "render --tf $p: $(cat "$tmp/err")"
  "$ibrac" render --scene builtin:volume --size 48x48 --quality fast --tf "$tmp/$p.tf" \
    -o "$tmp/$p.file.png" >/dev/null 2>"$tmp/err" || fail "render --tf $p.tf: $(cat "$tmp/err")"
  cmp -s "$tmp/$p.preset.png" "$tmp/$p.file.png" || fail "tf show $p read back renders differently"
done
cmp -s "$tmp/grayscale.preset.png" "$tmp/builtin.preset.png" && fail "presets render alike"

# Unknown names: one line naming the presets, non-zero exit.
for cmd in "tf show hot" "render --tf hot -o $tmp/x.png"; do
  # shellcheck disable=SC2086
  "$ibrac" $cmd >"$tmp/out" 2>"$tmp/err" && fail "$cmd: exit 0"
  [ "$(wc -l <"$tmp/err")" -eq 1 ] || fail "$cmd: expected one line: $(cat "$tmp/err")"
  for p in $presets; do
    grep -qF -- "$p" "$tmp/err" || fail "$cmd: error does not list '$p': $(cat "$tmp/err")"
  done
done
"$ibrac" tf show auto >"$tmp/out" 2>"$tmp/err" && fail "tf show auto: exit 0 (auto has no fixed points)"
grep -q "histogram" "$tmp/err" || fail "tf show auto: no reason given: $(cat "$tmp/err")"

if [ "$failures" -ne 0 ]; then
  echo "$failures failure(s)"
  exit 1
fi
echo "cli_tf: all checks passed"
