#!/usr/bin/env bash
# The launcher (./tessera): its usage text is the comment block (not its own code), and it picks the
# packages of Debian 12, Debian 13 and Ubuntu 24.04 (and their derivatives) from os-release, refusing
# clearly on any other system. Usage: launcher_test.sh <repository root> <work dir>
set -uo pipefail
launcher=$1/tessera
work=$2
rm -rf "$work" && mkdir -p "$work"
fail=0
check() {  # check <description> <condition...>
  local what=$1
  shift
  if "$@"; then echo "ok: $what"; else echo "FAILED: $what"; fail=1; fi
}
has() { grep -qF -- "$2" "$1"; }
lacks() { ! grep -qF -- "$2" "$1"; }

# No command: the usage, and no line of the script's code.
TESSERA_BUILD_DIR=$work/no-build "$launcher" >"$work/usage.txt" 2>&1
check "no command prints the usage" has "$work/usage.txt" "./tessera test"
check "the usage has no line of code" lacks "$work/usage.txt" "set -euo pipefail"
check "the usage has no comment marks" lacks "$work/usage.txt" "# "

release() {  # release <name> <os-release lines...>
  local name=$1
  shift
  printf '%s\n' "$@" >"$work/$name.os-release"
  TESSERA_OS_RELEASE=$work/$name.os-release "$launcher" packages >"$work/$name.out" 2>&1
  echo $? >"$work/$name.status"
}
release debian12 'PRETTY_NAME="Debian GNU/Linux 12 (bookworm)"' ID=debian VERSION_ID=12 VERSION_CODENAME=bookworm
release debian13 'PRETTY_NAME="Debian GNU/Linux 13 (trixie)"' ID=debian VERSION_ID=13 VERSION_CODENAME=trixie
release ubuntu2404 'PRETTY_NAME="Ubuntu 24.04.1 LTS"' ID=ubuntu VERSION_ID=24.04 VERSION_CODENAME=noble
release mint 'PRETTY_NAME="Linux Mint 22"' ID=linuxmint VERSION_ID=22 'ID_LIKE="ubuntu debian"' UBUNTU_CODENAME=noble
release fedora 'PRETTY_NAME="Fedora Linux 40"' ID=fedora VERSION_ID=40
release ubuntu2204 'PRETTY_NAME="Ubuntu 22.04.4 LTS"' ID=ubuntu VERSION_ID=22.04 VERSION_CODENAME=jammy

for r in debian12 debian13 ubuntu2404 mint; do
  check "$r is known" [ "$(cat "$work/$r.status")" = 0 ]
  for p in catch2 nlohmann-json3-dev libopenmpi-dev clang libclang-rt-dev liblz4-dev; do
    check "$r installs $p" has "$work/$r.out" " $p"
  done
done
check "Debian 12 uses pkg-config" has "$work/debian12.out" " pkg-config"
for r in debian13 ubuntu2404 mint; do check "$r uses pkgconf" has "$work/$r.out" " pkgconf"; done
check "Mint 22 is Ubuntu 24.04's list" [ "$(cut -d: -f2 "$work/mint.out")" = "$(cut -d: -f2 "$work/ubuntu2404.out")" ]
for r in fedora ubuntu2204; do
  check "$r is refused" [ "$(cat "$work/$r.status")" = 2 ]
  check "$r is named in the refusal" has "$work/$r.out" "$(sed -n 's/^PRETTY_NAME="\(.*\)"/\1/p' "$work/$r.os-release")"
done

# Setting up on an unknown system stops before building, naming the system and what to install.
TESSERA_OS_RELEASE=$work/fedora.os-release TESSERA_BUILD_DIR=$work/no-build "$launcher" setup >"$work/setup.txt" 2>&1
status=$?
check "setup on Fedora exits 2" [ $status = 2 ]
check "setup on Fedora says it cannot choose" has "$work/setup.txt" "cannot choose packages for this system: Fedora Linux 40"
check "setup on Fedora lists the packages" has "$work/setup.txt" "nlohmann-json3-dev"
check "setup on Fedora names the way out" has "$work/setup.txt" "TESSERA_NO_INSTALL=1"
check "setup on Fedora built nothing" [ ! -e "$work/no-build" ]
exit $fail
