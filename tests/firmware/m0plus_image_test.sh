#!/usr/bin/env bash
# The Cortex-M0+ image: ARMv6-M code, no floating-point helpers linked (the report path
# must not need an FPU), a reset vector into flash, and it fits the part. Prints sizes.
# usage: m0plus_image_test.sh ELF
set -u
elf=$1
failures=0
check() { if eval "$2"; then echo "ok: $1"; else echo "FAIL: $1"; failures=$((failures + 1)); fi; }

arm-none-eabi-size "$elf"
read -r text data bss _ < <(arm-none-eabi-size "$elf" | tail -1)
check "built for ARMv6-M (Cortex-M0+)" "arm-none-eabi-readelf -A '$elf' | grep -q 'Tag_CPU_arch: v6S-M'"
check "no soft-float helpers are linked" "! arm-none-eabi-nm '$elf' | grep -qE '__aeabi_[fd]|__(add|sub|mul|div)[sd]f3'"
check "no heap functions are linked" "! arm-none-eabi-nm '$elf' | grep -qwE 'malloc|free|_sbrk'"
check "flash use $((text + data)) B fits 256 KiB" "[ $((text + data)) -le 262144 ]"
check "RAM use $((data + bss)) B fits 32 KiB" "[ $((data + bss)) -le 32768 ]"
reset=$(arm-none-eabi-objdump -s -j .text --start-address=4 --stop-address=8 "$elf" | awk '/^ 0+4 /{print $2}')
# Little-endian word; bit 0 set (Thumb) and inside flash.
word=$(( 16#${reset:6:2}${reset:4:2}${reset:2:2}${reset:0:2} ))
check "reset vector 0x$(printf %x $word) is Thumb code in flash" "[ $((word & 1)) -eq 1 ] && [ $word -lt 262144 ]"
echo "$failures failed"
[ "$failures" -eq 0 ]
