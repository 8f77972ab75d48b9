#!/usr/bin/env bash
# The plugin library under AddressSanitizer and UndefinedBehaviorSanitizer (as firmware/Makefile's `make test` runs
# the board's core): src/*.c compiled with the sanitizers into a separate library (not the installed one), and
# check/step_model.c, linked with them too, loads it into MuJoCo, loads MODEL and steps it; any sanitizer report,
# a leak included, or any MuJoCo error or warning fails.
# usage: inchworm_mj/plugin/sanitize.sh [MODEL.xml [STEPS]]   (default: models/scene.xml, 2000 steps)
# The MuJoCo headers and engine are those of the mujoco package of $PYTHON (default python3); the compiler is $CC
# (default cc: the sanitizers need GCC's or Clang's runtime; Zig's cc has no LeakSanitizer).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
model=${1:-$here/../../models/scene.xml}
steps=${2:-2000}
cc=${CC:-cc}
mujoco=$("${PYTHON:-python3}" -c 'import importlib.util as u, os; print(os.path.dirname(u.find_spec("mujoco").origin))')
engine=$(ls "$mujoco"/libmujoco.so.* | tail -n 1)
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
flags=(-std=c11 -O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all -Wall
       -I"$mujoco/include")
link=("$engine" -lm -Wl,-rpath,"$mujoco")
$cc "${flags[@]}" -fPIC -shared "$here"/src/*.c -o "$out/libinchworm_plugins_asan.so" "${link[@]}"
$cc "${flags[@]}" "$here/check/step_model.c" -o "$out/step_model" "${link[@]}"
ASAN_OPTIONS=detect_leaks=1:halt_on_error=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
  "$out/step_model" "$model" "$steps" "$out/libinchworm_plugins_asan.so"
