#!/usr/bin/env bash
# Checks a pointact .deb built by CPack (cpack --config build/<preset>/CPackConfig.cmake):
#   1. its contents: the tree under /usr/lib/pointact, the conffile, the unit, the maintainer scripts;
#   2. lintian: no error or warning beyond deploy/deb/lintian-overrides (which says why for each);
#   3. it runs: unpacked into a minimal root file system of its architecture (glibc from Debian's libc6
#      plus the package, nothing else), `pointactd --self-check` passes there; arm64 under qemu-user.
# Usage: scripts/check_deb.sh DEB [DDS_DOMAIN]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
deb="${1:?usage: scripts/check_deb.sh DEB [DDS_DOMAIN]}"
domain="${2:-78}"
[[ -f $deb ]] || { echo "check_deb: $deb: no such file" >&2; exit 1; }
fail() { echo "check_deb: FAIL: $*" >&2; exit 1; }

arch=$(dpkg-deb -f "$deb" Architecture)
echo "check_deb: $deb ($(dpkg-deb -f "$deb" Package) $(dpkg-deb -f "$deb" Version) $arch, $(du -h "$deb" | cut -f1))"

contents=$(dpkg-deb -c "$deb" | awk '{print $6}')
for want in ./usr/lib/pointact/bin/pointactd ./usr/lib/pointact/bin/pointact-arm ./usr/lib/pointact/bin/pointact-flash \
  ./usr/lib/pointact/lib/libddsc.so.0debian ./usr/lib/pointact/share/pointact/BUILD_INFO ./etc/pointact/pointactd.yaml \
  ./lib/systemd/system/pointactd.service ./usr/share/doc/pointact/copyright; do
  grep -qxF "$want" <<< "$contents" || fail "$want is not in the package"
done
# The control listing is read once into a variable: `… | grep -q` under pipefail fails whenever grep exits
# before tar has written everything (SIGPIPE), which made this check fail at random.
control=$(dpkg-deb --ctrl-tarfile "$deb" | tar -tf -)
grep -qx './conffiles' <<< "$control" || fail "no conffiles"
[[ $(dpkg-deb -I "$deb" conffiles) == /etc/pointact/pointactd.yaml ]] || fail "conffiles is not /etc/pointact/pointactd.yaml"
for s in postinst prerm postrm; do grep -qx "./$s" <<< "$control" || fail "no $s"; done
echo "check_deb: contents ok (tree in /usr/lib/pointact, conffile /etc/pointact/pointactd.yaml, unit, maintainer scripts)"

if command -v lintian >/dev/null; then
  lint_rc=0
  lint=$(lintian --fail-on error,warning --tag-display-limit 0 "$deb" 2>&1) || lint_rc=$?
  lint=$(grep -v 'running with root privileges' <<< "$lint" || true)
  if ((lint_rc != 0)) || grep -qE '^[EW]: ' <<< "$lint"; then
    echo "$lint (lintian exit status $lint_rc)" >&2
    fail "lintian reports errors or warnings (fix them, or override in deploy/deb/lintian-overrides with the reason)"
  fi
  echo "check_deb: lintian clean (errors and warnings; overrides with reasons in deploy/deb/lintian-overrides)${lint:+; notes:}"
  [[ -z $lint ]] || sed 's/^/  /' <<< "$lint"
else
  fail "lintian is not installed (scripts/deps.sh installs it)"
fi

root=$(mktemp -d "${TMPDIR:-/tmp}/pointact-deb-root.XXXXXX")
trap 'rm -rf "$root"' EXIT
case "$arch" in
  amd64) libc_deb=$(ls /var/cache/apt/archives/libc6_*_amd64.deb 2>/dev/null | tail -1 || true) run=() ;;
  arm64) libc_deb=$(ls .deps/debs-aarch64-rootfs/libc6_*_arm64.deb 2>/dev/null | tail -1 || true) run=(qemu-aarch64-static -L "$root") ;;
  *) fail "no run check for architecture $arch" ;;
esac
if [[ -z $libc_deb && $arch == amd64 ]]; then
  mkdir -p "$root/.debs" && chmod 777 "$root/.debs"
  (cd "$root/.debs" && apt-get download -q libc6:amd64 >/dev/null 2>&1) || true
  libc_deb=$(ls "$root"/.debs/libc6_*_amd64.deb 2>/dev/null | tail -1 || true)
fi
[[ -n $libc_deb ]] || fail "no libc6 $arch package to build the root file system from (scripts/deps.sh downloads it)"
dpkg-deb -x "$libc_deb" "$root"
dpkg-deb -x "$deb" "$root"
if [[ $arch == amd64 ]]; then
  # Natively: through the root file system's own dynamic loader and glibc, not the host's.
  loader=$(find "$root" -name 'ld-linux-x86-64.so.2' -print -quit)
  [[ -n $loader ]] || fail "no dynamic loader in $libc_deb"
  run=("$loader" --library-path "$root/lib/x86_64-linux-gnu")
fi
echo "check_deb: root file system of $(basename "$libc_deb") + the package; pointactd --self-check in it"
out=$(env -u LD_LIBRARY_PATH "${run[@]}" "$root/usr/lib/pointact/bin/pointactd" --self-check --dds-domain "$domain" 2>&1) ||
  { echo "$out" >&2; fail "pointactd --self-check failed in the $arch root file system"; }
grep -q "self-check passed" <<< "$out" || { echo "$out" >&2; fail "no 'self-check passed'"; }
echo "$out" | tail -2 | sed 's/^/  /'
echo "check_deb: $arch package passed"
