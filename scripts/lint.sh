#!/usr/bin/env bash
# The repo's own style and lint configs, enforced: clang-format (.clang-format) and clang-tidy (.clang-tidy)
# over every C++ source git tracks (generated code lives under build/ and is not tracked). Fails on the
# first file that differs from the format and on any clang-tidy finding.
#   scripts/lint.sh [BUILD_DIR]   BUILD_DIR holds compile_commands.json (default build/dev, already built:
#                                 the IDL headers are generated there)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
build=${1:-build/dev}
if [[ ! -f $build/compile_commands.json ]]; then
  echo "lint.sh: $build/compile_commands.json missing: configure and build that preset first" >&2
  exit 2
fi
mapfile -t sources < <(git ls-files '*.cpp' '*.h' '*.cc')

echo "clang-format: ${#sources[@]} files"
bad=0
for f in "${sources[@]}"; do
  if ! clang-format --dry-run -Werror "$f" >/dev/null 2>&1; then
    echo "lint.sh: $f differs from .clang-format (run: clang-format -i $f)" >&2
    bad=1
  fi
done
[[ $bad == 0 ]] || exit 1

# clang-tidy on every translation unit of the compile database that git tracks (headers are checked
# through them, .clang-tidy's HeaderFilterRegex), two at a time.
mapfile -t units < <(printf '%s\n' "${sources[@]}" | grep -E '\.(cpp|cc)$' |
                     while read -r f; do grep -q "\"file\": \"$PWD/$f\"" "$build/compile_commands.json" && echo "$f"; done)
echo "clang-tidy: ${#units[@]} translation units (progress: one dot per file)"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# clang-tidy parses with clang: drop the GCC-only flags of the GCC build's compile database.
sed -e 's/ -fvect-cost-model=dynamic//g' -e 's/ -Wno-maybe-uninitialized//g' -e 's/ -fno-tree-pre//g' \
  "$build/compile_commands.json" \
  > "$tmp/compile_commands.json"
# Our headers only: generated code (build/, the IDL's C) and system headers are not ours to lint.
filter="^$PWD/(runtime|kernels|models|firmware|calibration|bench|tests|vlm)/"
printf '%s\n' "${units[@]}" |
  xargs -P 2 -I{} sh -c 'clang-tidy -p "$1" --header-filter="$2" --quiet "$3" 2>/dev/null | grep -E "(warning|error):" ; printf . >&2' \
    _ "$tmp" "$filter" {} |
  sort -u > "$tmp/findings" || true
echo >&2
if [[ -s $tmp/findings ]]; then
  cat "$tmp/findings"
  echo "lint.sh: $(wc -l < "$tmp/findings") clang-tidy findings" >&2
  exit 1
fi
echo "lint: clean"
