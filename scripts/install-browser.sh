#!/usr/bin/env bash
# Install what the web app's end-to-end tests need: Debian's chromium (Playwright's own
# browser download is not used), and axe-core, the accessibility checker the tests inject
# into the page (an npm package, kept on the test side in build/test-node: the app never
# serves it).
# Idempotent: what is already there is not installed again.
set -euo pipefail

CHROMIUM=${CHROMIUM:-/usr/bin/chromium}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
TEST_NODE=${SWARMPATH_TEST_NODE:-$ROOT/build/test-node}
AXE_VERSION=4

install_chromium() {
    if [ -x "$CHROMIUM" ]; then
        echo "install-browser: $CHROMIUM is already installed ($("$CHROMIUM" --version 2>/dev/null || echo unknown version))"
        return 0
    fi
    if ! command -v apt-get >/dev/null 2>&1; then
        echo "install-browser: apt-get not found; install chromium by hand (expected at $CHROMIUM)" >&2
        return 1
    fi
    local sudo=""
    if [ "$(id -u)" -ne 0 ]; then
        sudo="sudo"
    fi
    export DEBIAN_FRONTEND=noninteractive
    $sudo apt-get update -qq
    $sudo apt-get install -y -qq --no-install-recommends chromium fonts-dejavu-core >/dev/null
    echo "install-browser: installed $("$CHROMIUM" --version 2>/dev/null || echo chromium)"
}

install_axe() {
    local axe="$TEST_NODE/node_modules/axe-core/axe.min.js"
    if [ -f "$axe" ]; then
        echo "install-browser: axe-core is already installed ($axe)"
        return 0
    fi
    if ! command -v npm >/dev/null 2>&1; then
        if command -v apt-get >/dev/null 2>&1; then
            local sudo=""
            [ "$(id -u)" -ne 0 ] && sudo="sudo"
            export DEBIAN_FRONTEND=noninteractive
            $sudo apt-get update -qq
            $sudo apt-get install -y -qq --no-install-recommends npm >/dev/null
        else
            echo "install-browser: npm not found; install axe-core@$AXE_VERSION into $TEST_NODE by hand" >&2
            return 1
        fi
    fi
    mkdir -p "$TEST_NODE"
    npm install --prefix "$TEST_NODE" --no-audit --no-fund --no-save --silent "axe-core@$AXE_VERSION" >/dev/null
    echo "install-browser: installed axe-core ($axe)"
}

install_chromium
install_axe
