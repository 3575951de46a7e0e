#!/usr/bin/env bash
# Installs what pointact's build and tests need, from Debian packages, only when missing.
# Usage: scripts/deps.sh [--host] [--aarch64]   (no flag: both)
#   --host     compilers, CMake, and the -dev packages for the x86-64 (native) build
#   --aarch64  the cross compiler, qemu-user, and an arm64 sysroot of the same Debian
#              packages under .deps/sysroot-aarch64 (extracted, never installed into dpkg)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
want_host=0 want_cross=0
for a in "$@"; do
  case "$a" in
    --host) want_host=1 ;;
    --aarch64) want_cross=1 ;;
    -h|--help) sed -n '2,7p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "deps.sh: unknown option '$a' (see --help)" >&2; exit 2 ;;
  esac
done
if [[ $want_host == 0 && $want_cross == 0 ]]; then want_host=1 want_cross=1; fi

# Host packages. The firmware needs Eigen, yaml-cpp (its static archive), Cyclone DDS and idlc;
# tests need GoogleTest and OpenCV's calib3d (reference for the camera models); pointact-calib needs
# calib3d and contrib aruco (ChArUco boards); the rig (bench/rig)
# renders with EGL + GLES 3 on Mesa (llvmpipe without a GPU) and draws reports with OpenCV; the VLM
# bridge (vlm/, pointact-vlm) speaks HTTP through libcurl and JSON through nlohmann-json.
host_pkgs=(build-essential cmake ninja-build pkg-config file binutils
  libcurl4-openssl-dev nlohmann-json3-dev
  libeigen3-dev libyaml-cpp-dev cyclonedds-dev cyclonedds-tools
  libpng-dev zlib1g-dev libjpeg62-turbo-dev
  libgtest-dev libgmock-dev libopencv-calib3d-dev libopencv-core-dev libopencv-contrib-dev
  libegl-dev libgles-dev libegl-mesa0 libgl1-mesa-dri libopencv-imgproc-dev libopencv-imgcodecs-dev
  python3 python3-numpy  # the independent NumPy reference of the head (tests/models)
  clang-format clang-tidy  # scripts/lint.sh (run by scripts/test.sh)
  clang libclang-rt-14-dev  # the libFuzzer targets (fuzz/, preset fuzz; bench/fuzz.sh)
  openssh-server openssh-client lintian)  # pointact-flash's tests (an sshd on 127.0.0.1) and the .deb check
cross_pkgs=(g++-aarch64-linux-gnu binutils-aarch64-linux-gnu qemu-user-static)

# arm64 packages unpacked into the sysroot: the same Debian builds the firmware links against on
# an aarch64 robot computer, plus the runtime closure of libddsc that the install tree bundles.
sysroot_pkgs=(cyclonedds-dev libddsc0debian libcycloneddsidl0
  libiceoryx-binding-c-dev libiceoryx-binding-c2 libiceoryx-posh-dev libiceoryx-posh2
  libiceoryx-hoofs-dev libiceoryx-hoofs2 libiceoryx-platform2 libacl1 libssl3 libssl-dev
  libyaml-cpp-dev libyaml-cpp0.7 libgtest-dev libgmock-dev
  libpng-dev libpng16-16 zlib1g-dev zlib1g libjpeg62-turbo-dev libjpeg62-turbo)
sysroot_all_pkgs=(libeigen3-dev nlohmann-json3-dev)  # Architecture: all
# arm64 glibc for a minimal arm64 root file system in which scripts/check_deb.sh runs the arm64 .deb's
# pointactd under qemu (the package carries everything else it needs).
rootfs_pkgs=(libc6)

if [[ $(id -u) != 0 ]]; then SUDO=sudo; else SUDO=; fi
export DEBIAN_FRONTEND=noninteractive

missing() {  # prints the packages of "$@" that dpkg does not have installed
  local p
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || echo "$p"
  done
}

updated=0
apt_update_once() {
  if [[ $updated == 0 ]]; then
    echo "deps: apt-get update"
    $SUDO apt-get update -q >/dev/null
    updated=1
  fi
}

install_missing() {
  local todo
  todo=$(missing "$@")
  if [[ -n "$todo" ]]; then
    apt_update_once
    echo "deps: installing" $todo
    # shellcheck disable=SC2086
    $SUDO apt-get install -y -q --no-install-recommends $todo
  fi
}

if [[ $want_host == 1 ]]; then
  install_missing "${host_pkgs[@]}"
  echo "deps: host packages present"
fi

if [[ $want_cross == 1 ]]; then
  install_missing "${cross_pkgs[@]}"
  sysroot="$here/.deps/sysroot-aarch64"
  stamp="$sysroot/.pointact-sysroot"
  want_stamp="${sysroot_pkgs[*]} ${sysroot_all_pkgs[*]}"
  if [[ -f "$stamp" && "$(cat "$stamp")" == "$want_stamp" ]]; then
    echo "deps: aarch64 sysroot present ($sysroot)"
  else
    if ! dpkg --print-foreign-architectures | grep -qx arm64; then
      echo "deps: adding dpkg architecture arm64 (package lists only; nothing arm64 is installed)"
      $SUDO dpkg --add-architecture arm64
      updated=0
    fi
    apt_update_once
    rm -rf "$sysroot" "$here/.deps/debs-aarch64"
    mkdir -p "$sysroot" "$here/.deps/debs-aarch64"
    echo "deps: downloading ${#sysroot_pkgs[@]} arm64 packages for the sysroot"
    # apt downloads as user _apt; the folder must be writable for it.
    chmod 777 "$here/.deps/debs-aarch64"
    (cd "$here/.deps/debs-aarch64" && apt-get download -q "${sysroot_pkgs[@]/%/:arm64}" "${sysroot_all_pkgs[@]}" 2>&1 |
       grep -v 'unsandboxed' || true)
    n=$(find "$here/.deps/debs-aarch64" -name '*.deb' | wc -l)
    if (( n != ${#sysroot_pkgs[@]} + ${#sysroot_all_pkgs[@]} )); then
      echo "deps: expected $(( ${#sysroot_pkgs[@]} + ${#sysroot_all_pkgs[@]} )) arm64 packages, got $n" >&2; exit 1
    fi
    for deb in "$here"/.deps/debs-aarch64/*.deb; do dpkg -x "$deb" "$sysroot"; done
    # Absolute symlinks inside the packages (e.g. libfoo.so -> /usr/lib/...) must point into the sysroot.
    while IFS= read -r link; do
      target=$(readlink "$link")
      if [[ "$target" == /* ]]; then ln -sfn "$sysroot$target" "$link"; fi
    done < <(find "$sysroot" -type l)
    echo "$want_stamp" > "$stamp"
    echo "deps: aarch64 sysroot ready ($sysroot)"
  fi
  rootfs_debs="$here/.deps/debs-aarch64-rootfs"
  if [[ -n $(find "$rootfs_debs" -name 'libc6_*_arm64.deb' 2>/dev/null) ]]; then
    echo "deps: arm64 glibc for the package check present ($rootfs_debs)"
  else
    apt_update_once
    mkdir -p "$rootfs_debs" && chmod 777 "$rootfs_debs"
    (cd "$rootfs_debs" && apt-get download -q "${rootfs_pkgs[@]/%/:arm64}" 2>&1 | grep -v 'unsandboxed' || true)
    [[ -n $(find "$rootfs_debs" -name 'libc6_*_arm64.deb') ]] || { echo "deps: downloading libc6:arm64 failed" >&2; exit 1; }
    echo "deps: arm64 glibc for the package check downloaded ($rootfs_debs)"
  fi
fi
