#!/usr/bin/env bash
# Formatting is mechanical (.clang-format at the root): every C++ file of the repository must be
# as clang-format writes it. Fix with `make format`.
set -u
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
command -v clang-format > /dev/null || { echo "format: clang-format is not installed (scripts/setup installs it)"; exit 1; }
files=$(git ls-files '*.cpp' '*.h' 2>/dev/null || find src bench fuzz web tests -name '*.cpp' -o -name '*.h')
bad=$(clang-format --dry-run $files 2>&1 | grep -o '^[^:]*: warning' | cut -d: -f1 | sort -u)
if [ -n "$bad" ]; then
  echo "format: these files differ from clang-format's output (run make format):"
  echo "$bad"
  exit 1
fi
echo "format: all $(echo $files | wc -w) C++ files are formatted"
