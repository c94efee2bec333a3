# Continuous integration on GitHub's hosted runners.
#
# Only x86-64 Linux has the cross tools that build the FMU binaries of
# every platform (scripts/cross-env), so the Linux job builds the FMUs once
# and runs every test of the project; the Windows and macOS jobs then take
# those very archives and run the loader harness (the isolator-fmi-harness
# crate) natively: each unpacks the FMUs, loads the binary of its own
# platform and drives it through the FMI 2.0 and FMI 3.0 C API as an
# importer on that system does. The same 120 Hz case must give the same
# numbers as on Linux (ISOLATOR_COMPARE_WITH). They also install the
# Python package's wheel for their platform, built on Linux by cargo xtask
# wheel, and run its pytest suite against a natively built isolator
# command. scripts/lint-workflows
# checks this file with actionlint.
name: CI

on:
  push:
  pull_request:

# Reading the repository is all any job needs.
permissions:
  contents: read

# A newer push to the same branch or pull request cancels the run it
# supersedes.
concurrency:
  group: ${{ github.workflow }}-${{ github.event.pull_request.number || github.ref }}
  cancel-in-progress: true

env:
  CARGO_TERM_COLOR: always
  CARGO_INCREMENTAL: "0"

jobs:
  # Every test, exactly as on a developer's machine: scripts/test-all, the
  # README's test command (and what .ci/run runs). It builds the FMUs and
  # SSPs for linux64, win64 and darwin64 (twice, to prove the archives are
  # reproducible), runs fmt, clippy and the whole cargo test suite, the
  # harness under valgrind and under Wine against the win64 DLLs, checks the
  # darwin64 dylibs with LLVM's tools, and validates the FMUs with fmpy and
  # the mobility model against numpy/scipy. The FMUs it built, with the
  # numbers the platform test recorded on Linux (and under Wine), are kept
  # as the artifact the Windows and macOS jobs test.
  linux:
    name: Linux x86-64 (scripts/test-all)
    runs-on: ubuntu-latest
    timeout-minutes: 120
    steps:
      - uses: actions/checkout@v5
      - uses: dtolnay/rust-toolchain@stable
        with:
          components: rustfmt, clippy
      - uses: actions/setup-python@v6
        with:
          python-version: "3.11"
      # cargo's downloads only: every build starts from an empty target/,
      # as on a fresh clone, so the FMUs handed on are never stale.
      - name: Cache cargo's registry
        uses: actions/cache@v5
        with:
          path: |
            ~/.cargo/registry/index/
            ~/.cargo/registry/cache/
            ~/.cargo/git/db/
          key: cargo-${{ runner.os }}-${{ runner.arch }}-${{ hashFiles('Cargo.lock') }}
          restore-keys: cargo-${{ runner.os }}-${{ runner.arch }}-
      # The test command installs Wine and valgrind with apt itself only
      # when it runs as root; the runner's user has sudo instead.
      - name: Wine and valgrind from apt
        run: |
          sudo apt-get update -qq
          sudo DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends wine64 valgrind
      - name: scripts/test-all
        run: scripts/test-all
      # the macOS wheel (universal2) for the macOS jobs; the test command
      # builds and tests the Linux one
      - name: cargo xtask wheel --platforms darwin64
        run: cargo xtask wheel --platforms darwin64
      - name: Keep the FMUs for the Windows and macOS jobs
        uses: actions/upload-artifact@v6
        with:
          name: fmus
          path: |
            target/fmu/
            target/platform-records/
            target/wheels/
          if-no-files-found: error
          retention-days: 7
          # the archives are zip files already
          compression-level: 0

  # The harness on Windows itself (not Wine), against binaries/win64 of the
  # FMUs the Linux job built: LoadLibrary, Windows paths and file: URIs
  # with drive letters, file sharing and deletion as Windows enforces them,
  # and a C importer compiled by MinGW's gcc calling the FMU through its
  # variadic logger. The harness itself is built with the runner's default
  # Rust toolchain (MSVC), as most Windows importers are built.
  windows:
    name: Windows x86-64 (native harness, win64)
    needs: linux
    runs-on: windows-latest
    timeout-minutes: 60
    defaults:
      run:
        shell: bash
    env:
      # every archive must still carry all three platforms
      ISOLATOR_REQUIRE_PLATFORMS: linux64,win64,darwin64
      # the 120 Hz case must give the numbers the Linux job recorded
      ISOLATOR_COMPARE_WITH: linux64
    steps:
      # the sources byte for byte as on Linux (no CR LF conversion)
      - name: No line-ending conversion
        run: git config --global core.autocrlf false
      - uses: actions/checkout@v5
      - uses: dtolnay/rust-toolchain@stable
      - name: Cache cargo's registry
        uses: actions/cache@v5
        with:
          path: |
            ~/.cargo/registry/index/
            ~/.cargo/registry/cache/
            ~/.cargo/git/db/
          key: cargo-${{ runner.os }}-${{ runner.arch }}-${{ hashFiles('Cargo.lock') }}
          restore-keys: cargo-${{ runner.os }}-${{ runner.arch }}-
      - name: The FMUs built on Linux, into target/fmu
        uses: actions/download-artifact@v7
        with:
          name: fmus
          path: target
      # On Windows the C importer test runs the executable that
      # ISOLATOR_C_IMPORTER names (a Windows path). Warnings are shown, not
      # fatal: the Linux job compiles the same file with -Werror twice (cc,
      # and zig's clang for Windows).
      - name: Compile the C importer (tests/c/importer.c) with gcc
        run: |
          mkdir -p target/c-importer
          gcc --version | head -1
          gcc -O1 -Wall -Wextra -static -o target/c-importer/importer.exe tests/c/importer.c
          echo "ISOLATOR_C_IMPORTER=$(cygpath -w "$PWD/target/c-importer/importer.exe")" >> "$GITHUB_ENV"
      - name: cargo test --package isolator-fmi-harness (binaries/win64)
        run: cargo test --release --package isolator-fmi-harness
      # no wheel is cross-built for Windows (xtask/src/wheel.rs says why):
      # pip builds the package from the checkout with the native (MSVC)
      # toolchain, as a Windows user does, and its tests run against the
      # isolator command built natively
      - uses: actions/setup-python@v6
        with:
          python-version: "3.12"
      - name: pip install ./python, and the package's tests
        run: |
          cargo build --release --package isolator-cli
          python -m pip install --disable-pip-version-check -r tests/python/requirements.txt
          python -m pip install --disable-pip-version-check ./python
          cd tests/python/package
          ISOLATOR_CLI="$PWD/../../../target/release/isolator.exe" python -m pytest -q -p no:cacheprovider

  # The harness on macOS itself, where the Linux job can only inspect the
  # darwin64 dylibs: dlopen of the universal dylib's arm64 slice (Apple
  # silicon) and its x86-64 slice (Intel), each on its own runner.
  macos:
    name: macOS ${{ matrix.arch }} (native harness, darwin64)
    needs: linux
    strategy:
      # one architecture's failure does not hide the other's result
      fail-fast: false
      matrix:
        include:
          - runner: macos-14
            arch: arm64
          - runner: macos-15-intel
            arch: x86_64
    runs-on: ${{ matrix.runner }}
    timeout-minutes: 60
    env:
      ISOLATOR_REQUIRE_PLATFORMS: linux64,win64,darwin64
      ISOLATOR_COMPARE_WITH: linux64
    steps:
      - uses: actions/checkout@v5
      - uses: dtolnay/rust-toolchain@stable
      - name: Cache cargo's registry
        uses: actions/cache@v5
        with:
          path: |
            ~/.cargo/registry/index/
            ~/.cargo/registry/cache/
            ~/.cargo/git/db/
          key: cargo-${{ runner.os }}-${{ runner.arch }}-${{ hashFiles('Cargo.lock') }}
          restore-keys: cargo-${{ runner.os }}-${{ runner.arch }}-
      - name: The FMUs built on Linux, into target/fmu
        uses: actions/download-artifact@v7
        with:
          name: fmus
          path: target
      # The C importer test is left out here: tests/c/importer.c knows
      # Windows and Linux only (outside _WIN32 it loads
      # binaries/linux64/*.so), so on macOS it cannot load the FMU yet.
      - name: cargo test --package isolator-fmi-harness (binaries/darwin64, ${{ matrix.arch }})
        run: >-
          cargo test --release --package isolator-fmi-harness --
          --skip a_c_importer_with_a_variadic_logger_runs_the_fmu
      # the wheel cross-built on Linux, installed and tested here, against
      # the isolator command built natively
      - uses: actions/setup-python@v6
        with:
          python-version: "3.12"
      - name: The Python package's wheel for this platform, and its tests
        run: |
          cargo build --release --package isolator-cli
          python -m pip install --disable-pip-version-check -r tests/python/requirements.txt
          python -m pip install --disable-pip-version-check --no-deps target/wheels/isolator-*-macosx_11_0_universal2.whl
          cd tests/python/package
          ISOLATOR_CLI="$PWD/../../../target/release/isolator" python -m pytest -q -p no:cacheprovider
