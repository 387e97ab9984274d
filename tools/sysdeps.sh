#!/usr/bin/env bash
# Installs the Debian packages the pipeline needs when any is missing (as root, with apt-get):
# cross toolchain + newlib, QEMU, clang + libFuzzer, cppcheck, valgrind, cmake, pkg-config,
# llvm (llvm-mca).
set -euo pipefail
need=()
command -v arm-none-eabi-gcc >/dev/null || need+=(gcc-arm-none-eabi)
[ -e /usr/lib/arm-none-eabi/newlib/libc.a ] || [ -d /usr/lib/arm-none-eabi/newlib ] || need+=(libnewlib-arm-none-eabi)
command -v qemu-system-arm >/dev/null || need+=(qemu-system-arm)
command -v clang >/dev/null || need+=(clang)
ls /usr/lib/llvm-14/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a >/dev/null 2>&1 || need+=(libclang-rt-14-dev)
command -v cppcheck >/dev/null || need+=(cppcheck)
command -v valgrind >/dev/null || need+=(valgrind)
command -v cc >/dev/null || need+=(gcc)
command -v openssl >/dev/null || need+=(openssl)   # self-made certificates of the Dask TLS test
command -v cmake >/dev/null || need+=(cmake)
command -v pkg-config >/dev/null || need+=(pkg-config)
command -v llvm-mca >/dev/null || ls /usr/bin/llvm-mca-* >/dev/null 2>&1 || need+=(llvm)
if [ ${#need[@]} -eq 0 ]; then exit 0; fi
echo "sysdeps: installing ${need[*]}"
if [ "$(id -u)" != 0 ] || ! command -v apt-get >/dev/null; then
  echo "sysdeps: missing ${need[*]}; install them with apt-get (needs root)" >&2
  exit 1
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq "${need[@]}" >/dev/null
