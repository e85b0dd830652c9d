#!/usr/bin/env bash
# Installs what the `osqp` cargo feature needs to build OSQP 0.6.3 (osqp-sys compiles the C
# library with CMake): a CMake 3.x (>= 3.5, < 4) on PATH, `make`, and a C compiler.
#
# - Idempotent: what is already there is left alone; a second run does nothing.
# - Quiet: tools' own output is suppressed; one line per thing checked or done.
# - CMake 4 refuses OSQP 0.6's CMakeLists (cmake_minimum_required < 3.5) unless
#   CMAKE_POLICY_VERSION_MINIMUM=3.5 is set, so a CMake 4 on PATH is not used: a CMake 3 from
#   PyPI (`pip install "cmake>=3.5,<4"`, a self-contained binary) is installed instead and put
#   first where cargo will find it.
set -euo pipefail

say() { printf 'install-osqp-deps: %s\n' "$*"; }
fail() { printf 'install-osqp-deps: ERROR: %s\n' "$*" >&2; exit 1; }

cmake_major_minor() { # prints "MAJOR MINOR" of the cmake at $1, or nothing
    "$1" --version 2>/dev/null | sed -n 's/^cmake version \([0-9]*\)\.\([0-9]*\).*/\1 \2/p' | head -n1
}

usable_cmake() { # true if the cmake at $1 is >= 3.5 and < 4
    local v major minor
    v=$(cmake_major_minor "$1") || return 1
    [ -n "$v" ] || return 1
    read -r major minor <<<"$v"
    [ "$major" -eq 3 ] && [ "$minor" -ge 5 ]
}

# --- C compiler -------------------------------------------------------------------------------
cc_found=""
for c in "${CC:-}" cc gcc clang; do
    if [ -n "$c" ] && command -v "$c" >/dev/null 2>&1; then cc_found=$(command -v "$c"); break; fi
done
[ -n "$cc_found" ] || fail "no C compiler (cc, gcc or clang) found; install one (e.g. apt-get install gcc)"
say "C compiler: $cc_found"

# --- make (CMake's default generator on Unix) ------------------------------------------------
if command -v make >/dev/null 2>&1; then
    say "make: $(command -v make)"
elif [ "$(id -u)" -eq 0 ] && command -v apt-get >/dev/null 2>&1; then
    say "make missing: installing it with apt-get"
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq make >/dev/null
    say "make: $(command -v make)"
else
    fail "make not found; install it (e.g. apt-get install make)"
fi

# --- CMake 3.x --------------------------------------------------------------------------------
if command -v cmake >/dev/null 2>&1 && usable_cmake "$(command -v cmake)"; then
    say "cmake $(cmake_major_minor "$(command -v cmake)" | tr ' ' .) already on PATH at $(command -v cmake): nothing to do"
    exit 0
fi
if command -v cmake >/dev/null 2>&1; then
    say "cmake on PATH ($(command -v cmake), version $(cmake_major_minor "$(command -v cmake)" | tr ' ' .)) is not 3.5-3.x: installing a CMake 3 from PyPI"
else
    say "no cmake on PATH: installing a CMake 3 from PyPI"
fi

python=""
for p in python3 python; do
    if command -v "$p" >/dev/null 2>&1; then python=$(command -v "$p"); break; fi
done
[ -n "$python" ] || fail "python3 not found (needed to install CMake from PyPI)"
"$python" -m pip --version >/dev/null 2>&1 || fail "pip is not available for $python (try: $python -m ensurepip)"

"$python" -m pip install --quiet --disable-pip-version-check "cmake>=3.5,<4" 2>/dev/null \
    || "$python" -m pip install --quiet --disable-pip-version-check --user "cmake>=3.5,<4" \
    || fail "pip install \"cmake>=3.5,<4\" failed"
hash -r

# Where pip put the real binary (the `cmake` package knows its own bin directory).
pip_cmake=$("$python" -c 'import cmake, os; print(os.path.join(cmake.CMAKE_BIN_DIR, "cmake"))' 2>/dev/null || true)
[ -x "$pip_cmake" ] && usable_cmake "$pip_cmake" || fail "pip installed cmake but no usable binary was found"
say "installed cmake $(cmake_major_minor "$pip_cmake" | tr ' ' .) at $pip_cmake"

if command -v cmake >/dev/null 2>&1 && usable_cmake "$(command -v cmake)"; then
    say "cmake on PATH is now $(command -v cmake)"
    exit 0
fi

# Not (first) on PATH: link it into cargo's bin directory, which a Rust toolchain puts on PATH.
cargo_bin="${CARGO_HOME:-$HOME/.cargo}/bin"
mkdir -p "$cargo_bin"
ln -sf "$pip_cmake" "$cargo_bin/cmake"
hash -r
if command -v cmake >/dev/null 2>&1 && usable_cmake "$(command -v cmake)"; then
    say "linked $cargo_bin/cmake -> $pip_cmake; cmake on PATH is now $(command -v cmake)"
else
    say "linked $cargo_bin/cmake -> $pip_cmake, but another cmake comes first on PATH;"
    say "build with CMAKE=$pip_cmake (the cmake crate honours it) or put $cargo_bin first on PATH"
    exit 1
fi
