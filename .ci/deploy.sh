#!/usr/bin/env bash
# Deployment routes (docs/deploy.md): the C ABI and its header, the C example against the library,
# the FMU validated and simulated with FMPy, the embedded build. Called by .ci/run after the Rust
# tests and `cargo build --release -p dzctl`; runs alone too (it builds what it needs).
set -euo pipefail
cd "$(dirname "$0")/.."

TGT="${CARGO_TARGET_DIR:-target}"
OUT="$TGT/ci-deploy"
TS=0.01 # sample time of the agreement checks (min)
SCENARIO=scenarios/paper-case2.toml
rm -rf "$OUT"
mkdir -p "$OUT"
passed=0
failed=0
skipped=0
ok() { echo "  ok: $1"; passed=$((passed + 1)); }
bad() { echo "  FAILED: $1"; failed=$((failed + 1)); }
t0=$(date +%s)

# Tools of the checks below, from Debian when missing (gcc, llvm-size/objdump, valgrind).
missing=()
command -v gcc >/dev/null || missing+=(gcc)
command -v llvm-objdump >/dev/null || missing+=(llvm)
command -v valgrind >/dev/null || missing+=(valgrind)
if [ "${#missing[@]}" -gt 0 ] && command -v apt-get >/dev/null && [ "$(id -u)" -eq 0 ]; then
  echo "== installing ${missing[*]} (apt-get)"
  timeout 300 apt-get update -qq && timeout 300 apt-get install -y -qq "${missing[@]}" >/dev/null ||
    echo "  (could not install ${missing[*]}; the steps needing them say so)"
fi

echo "== C ABI: include/dzctl.h is what cbindgen generates from crates/dzctl-ffi"
if cargo test -q -p dzctl-ffi --test header; then ok "header current"; else bad "include/dzctl.h is stale"; fi

printf '#include "dzctl.h"\nint main(void) { DzctlOptions o; dzctl_options_default(&o); return o.struct_size == 0; }\n' >"$OUT/h.c"
if gcc -std=c99 -pedantic -Wall -Wextra -Werror -fsyntax-only -Iinclude "$OUT/h.c" &&
  gcc -std=c99 -pedantic -Wall -Werror -fsyntax-only -DDZCTL_NO_STD -Iinclude "$OUT/h.c"; then
  ok "header compiles as C99 (hosted and DZCTL_NO_STD)"
else bad "header does not compile as C99"; fi
if command -v g++ >/dev/null; then
  if g++ -x c++ -std=c++17 -Wall -Werror -fsyntax-only -Iinclude "$OUT/h.c"; then
    ok "header compiles as C++17"
  else bad "header does not compile as C++17"; fi
fi

echo "== static and shared libraries, FMU binary, dzctl (release)"
cargo build --release -p dzctl-ffi -p dzctl-fmu -p dzctl
for f in libdzctl.a libdzctl.so libdzctl_fmu.so dzctl; do
  if [ -s "$TGT/release/$f" ]; then ok "$TGT/release/$f"; else bad "$TGT/release/$f missing"; fi
done

echo "== Rust sampled run: dzctl run $SCENARIO --sample-time $TS"
"$TGT/release/dzctl" run "$SCENARIO" --sample-time "$TS" --out "$OUT/rust" >"$OUT/rust.log"
tail -1 "$OUT/rust.log"

echo "== C example: gcc against the static library, then the shared one"
CFLAGS="-std=c11 -O2 -Wall -Wextra -Werror -pedantic -ffp-contract=off -Iinclude"
gcc $CFLAGS examples/c/reactor_loop.c "$TGT/release/libdzctl.a" -lm -lpthread -ldl \
  -o "$OUT/reactor_loop_static"
gcc $CFLAGS examples/c/reactor_loop.c -L"$TGT/release" -ldzctl -lm \
  -Wl,-rpath,"$(cd "$TGT/release" && pwd)" -o "$OUT/reactor_loop_shared"
for kind in static shared; do
  "$OUT/reactor_loop_$kind" "$TS" "$OUT/c_$kind.csv"
  echo "  C ($kind library) against the Rust run, relative tolerance 1e-12:"
  if python3 .ci/compare_csv.py "$OUT/c_$kind.csv" "$OUT/rust/timeseries.csv" --cols x1,u,u_nc,r \
    --rtol 1e-12; then ok "C example ($kind) agrees"; else bad "C example ($kind) disagrees"; fi
done
if ldd "$OUT/reactor_loop_shared" | grep libdzctl.so >/dev/null; then ok "shared build links libdzctl.so"; else bad "shared build does not use libdzctl.so"; fi

echo "== FMU: dzctl export-fmu, then FMPy (validate, closed loop, simulate_fmu)"
"$TGT/release/dzctl" export-fmu "$SCENARIO" --out "$OUT/fmu/dzctl_case2.fmu"
if "$TGT/release/dzctl" export-fmu "$SCENARIO" --out "$OUT/x.fmu" --binary "$OUT/none.so" 2>"$OUT/missing.txt"; then
  bad "a missing FMU binary was not an error"
elif grep -q "cargo build --release -p dzctl-fmu" "$OUT/missing.txt"; then
  ok "a missing FMU binary is an error naming the cargo command"
else
  bad "missing-binary message: $(cat "$OUT/missing.txt")"
fi
VENV="$TGT/deploy-venv"
if [ ! -x "$VENV/bin/python" ]; then python3 -m venv "$VENV"; fi
"$VENV/bin/pip" install -q --disable-pip-version-check fmpy numpy
"$VENV/bin/python" -c 'import fmpy; print("  FMPy", fmpy.__version__)'
if "$VENV/bin/python" .ci/fmu_check.py "$OUT/fmu/dzctl_case2.fmu" "$SCENARIO" \
  "$OUT/rust/timeseries.csv" "$TS" "$OUT/fmu"; then ok "FMU validated and simulated"; else bad "FMU check"; fi

echo "== embedded: stack.py reads llvm-objdump text across mapping symbols (fixture, Python only)"
if python3 -B examples/embedded/test_stack.py; then ok "stack.py parser"; else bad "stack.py parser"; fi

echo "== embedded: thumbv7em-none-eabihf (Cortex-M4F/M7F)"
if rustup target list --installed 2>/dev/null | grep -q '^thumbv7em-none-eabihf$' ||
  timeout 180 rustup target add thumbv7em-none-eabihf; then
  if cargo build --release -p dzctl-core --target thumbv7em-none-eabihf; then
    ok "dzctl-core builds for thumbv7em-none-eabihf"
  else bad "dzctl-core for thumbv7em-none-eabihf"; fi
  if cargo build --release -p dzctl-ffi --target thumbv7em-none-eabihf \
    --no-default-features --features panic-handler; then
    ok "dzctl-ffi no_std staticlib for thumbv7em-none-eabihf"
    ls -l "$TGT/thumbv7em-none-eabihf/release/libdzctl.a"
  else bad "dzctl-ffi no_std staticlib"; fi
  FW="$(cd "$TGT" && pwd)/embedded"
  if (cd examples/embedded && CARGO_TARGET_DIR="$FW" cargo build --release --target thumbv7em-none-eabihf); then
    ok "firmware image links"
    ELF="$FW/thumbv7em-none-eabihf/release/dzctl-firmware"
    if command -v llvm-size >/dev/null; then
      llvm-size -A "$ELF" | grep -E '^(\.text|\.rodata|\.data|\.bss) '
      llvm-nm --print-size --size-sort "$ELF" | tail -3
    fi
    if command -v llvm-objdump >/dev/null; then
      python3 examples/embedded/stack.py "$ELF" dzctl_fw_step cortex-m4 && ok "stack bound (no indirect calls)" || bad "stack analysis"
    fi
  else bad "firmware image"; fi
else
  echo "  SKIPPED: the thumbv7em-none-eabihf target could not be installed (rustup target add failed)"
  skipped=$((skipped + 1))
fi

echo "== cost of dzctl_step (instructions, x86-64 host, valgrind callgrind)"
if command -v valgrind >/dev/null && command -v callgrind_annotate >/dev/null; then
  valgrind -q --tool=callgrind --callgrind-out-file="$OUT/callgrind.out" \
    "$OUT/reactor_loop_static" "$TS" "$OUT/cg.csv" >/dev/null
  callgrind_annotate --inclusive=yes "$OUT/callgrind.out" >"$OUT/callgrind.txt" 2>/dev/null || true
  calls=$(($(wc -l <"$OUT/cg.csv") - 1))
  ir=$(grep -m1 ':dzctl_step ' "$OUT/callgrind.txt" | awk '{gsub(",", "", $1); print $1}' || true)
  if [ -n "$ir" ]; then
    echo "  dzctl_step: $ir instructions in $calls calls, $((ir / calls)) per call (inclusive)"
  else
    echo "  (dzctl_step not found in the callgrind profile)"
  fi
else
  echo "  (valgrind not installed: not measured)"
fi

echo "== deploy checks took $(($(date +%s) - t0)) s"
echo "deploy: $passed passed, $failed failed, $skipped skipped"
[ "$failed" -eq 0 ]
