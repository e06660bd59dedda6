#!/usr/bin/env bash
# The README's two commands on a truly fresh Debian: builds a minimal root of each release
# with debootstrap (minbase, plus git and the CA certificates a clone needs), clones this
# repository's HEAD into it and runs `bash scripts/main.sh` and `bash scripts/test.sh`
# exactly as written, in a chroot with a clean environment. Reports each step's time and
# result; exits non-zero if any step failed.
#   bash scripts/fresh-machine.sh               Debian 12 (bookworm)
#   bash scripts/fresh-machine.sh 12 13         Debian 12, then Debian 13 (trixie)
# Needs root. Roots live in build/fresh/<release> (FRESH_DIR overrides) and are made anew
# on every run; the package mirror and its apt settings are the host's own.
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$PWD
fresh_dir=${FRESH_DIR:-$repo/build/fresh}

[ "$(id -u)" -eq 0 ] || { echo "fresh-machine: needs root (debootstrap, chroot, mounts)" >&2; exit 2; }
[ -n "$(git -C "$repo" rev-parse --verify -q HEAD)" ] || { echo "fresh-machine: $repo is no git clone" >&2; exit 2; }

codename() {
  case "$1" in
    12 | bookworm) echo bookworm ;;
    13 | trixie) echo trixie ;;
    *) echo "fresh-machine: unknown release '$1' (12, 13, bookworm or trixie)" >&2; return 2 ;;
  esac
}

# The Debian archive the host's apt uses (deb822 or one-line sources), so that nothing here names a host.
host_mirror() {
  local uri
  uri=$(grep -hs -E '^URIs:' /etc/apt/sources.list.d/*.sources | awk '{print $2}' | grep -E '/debian/?$' | head -n 1)
  [ -n "$uri" ] || uri=$(grep -hs -E '^deb ' /etc/apt/sources.list | awk '{print $2}' | grep -E '/debian/?$' | head -n 1)
  [ -n "$uri" ] || { echo "fresh-machine: no Debian archive in the host's apt sources" >&2; return 2; }
  echo "$uri"
}

# Every path this script mounted under ROOT, deepest first.
mounts_under() { awk -v r="$1" '$2 == r || index($2, r "/") == 1 {print $2}' /proc/mounts | sort -r; }

unmount_all() {
  local m
  for m in $(mounts_under "$1"); do umount -l "$m" 2>/dev/null || true; done
}

# Deletes a root only when nothing is mounted inside it: a recursive delete through a bind
# mount of /dev would delete the host's devices.
remove_root() {
  local root=$1
  [ -e "$root" ] || return 0
  unmount_all "$root"
  if [ -n "$(mounts_under "$root")" ]; then
    echo "fresh-machine: $root still has mounts; not deleting it" >&2
    return 1
  fi
  rm -rf --one-file-system "$root"
}

active_root=""
cleanup() { [ -z "$active_root" ] || unmount_all "$active_root"; }
trap cleanup EXIT
trap 'exit 130' INT TERM

results=()
failed=0

# step NAME COMMAND...: runs and times one step, recording its result.
step() {
  local name=$1 start rc
  shift
  start=$(date +%s)
  echo "fresh-machine: == $name"
  set +e
  "$@"
  rc=$?
  set -e
  results+=("$(printf '%-34s %5d s  %s' "$name" $(($(date +%s) - start)) "$([ $rc -eq 0 ] && echo ok || echo "FAILED (exit $rc)")")")
  [ $rc -eq 0 ] || failed=1
  return $rc
}

# bootstrap RELEASE ROOT MIRROR: a minbase root with what a clone needs; its log beside the root.
bootstrap() {
  local log="$fresh_dir/$1-debootstrap.log"
  debootstrap --variant=minbase --include=ca-certificates,git "$1" "$2" "$3" >"$log" 2>&1 || {
    tail -n 20 "$log" >&2
    return 1
  }
}

prepare_root() {
  local release=$1 root=$2 mirror=$3 host_release f
  host_release=$(. /etc/os-release && echo "${VERSION_CODENAME:-}")
  # The host's apt settings that reach the archive (sources with the release swapped in,
  # Acquire options such as a snapshot mirror's validity settings).
  if [ -f /etc/apt/sources.list.d/debian.sources ] && [ -n "$host_release" ]; then
    sed "s/\b$host_release\b/$release/g" /etc/apt/sources.list.d/debian.sources >"$root/etc/apt/sources.list.d/debian.sources"
    : >"$root/etc/apt/sources.list"
  fi
  for f in /etc/apt/apt.conf.d/*; do
    grep -qs '^Acquire::' "$f" && cp "$f" "$root/etc/apt/apt.conf.d/"
  done
  # The host's certificate authorities and pip settings, as a machine set up on this network has them.
  cp /etc/ssl/certs/ca-certificates.crt "$root/etc/ssl/certs/ca-certificates.crt"
  [ ! -f /etc/pip.conf ] || cp /etc/pip.conf "$root/etc/pip.conf"
  cp /etc/resolv.conf "$root/etc/resolv.conf"
  git clone -q "$repo" "$root/root/gfxcore"
}

enter() {
  local root=$1
  mount --bind /dev "$root/dev"
  mount --bind /dev/pts "$root/dev/pts"
  mount -t proc proc "$root/proc"
  mount -t sysfs sysfs "$root/sys"
  mount -t tmpfs tmpfs "$root/dev/shm"
}

in_root() {
  local root=$1
  shift
  chroot "$root" /usr/bin/env -i HOME=/root TERM=dumb LANG=C.UTF-8 \
    PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \
    /bin/bash -c "cd /root/gfxcore && $*"
}

run_release() {
  local release=$1 root mirror
  root="$fresh_dir/$release"
  mirror=$(host_mirror)
  command -v debootstrap >/dev/null || step "install debootstrap (host)" \
    bash -c 'apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq debootstrap >/dev/null'
  remove_root "$root"
  mkdir -p "$fresh_dir"
  step "$release: debootstrap" bootstrap "$release" "$root" "$mirror" || return 1
  prepare_root "$release" "$root" "$mirror"
  active_root=$root
  enter "$root"
  step "$release: bash scripts/main.sh" in_root "$root" "bash scripts/main.sh" || true
  step "$release: bash scripts/test.sh" in_root "$root" "bash scripts/test.sh" || true
  unmount_all "$root"
  active_root=""
}

releases=("${@:-12}")
for r in "${releases[@]}"; do
  run_release "$(codename "$r")" || failed=1
done

echo "fresh-machine: results"
printf '  %s\n' "${results[@]}"
exit $failed
