#!/bin/sh
# `make deps`: the programs some tests drive for real, installed where this machine allows it.
# Debian packages through apt-get when run as root, axe-core through npm; otherwise one line per
# missing program saying which tests skip and how to get it. Nothing missing: one line, no network.
# Under CI=true a program still missing at the end is an error (CI must run every test).
# Run from the project folder (axe-core goes to its node_modules/).
AXE_VERSION=4.14.1
AXE=node_modules/axe-core/axe.min.js

# name|how it is found|why the tests need it
TOOLS='chromium|/usr/bin/chromium|the browser and accessibility tests drive Debian'"'"'s Chromium through Playwright
redis-server|redis-server|classroom mode across workers (tests/classroom/test_scale_out.py, tests/project/test_deploy.py)
caddy|caddy|the reverse proxy of deploy/Caddyfile run for real (tests/project/test_deploy.py)
maxima|maxima|the STACK export'"'"'s answers evaluated by Maxima (tests/variants/test_variants_export.py)'

present() {
    case "$1" in
    /*) [ -x "$1" ] ;;
    *) command -v "$1" >/dev/null 2>&1 ;;
    esac
}

missing_tools() {
    echo "$TOOLS" | while IFS='|' read -r name found why; do
        present "$found" || echo "$name"
    done
}

why() {
    echo "$TOOLS" | while IFS='|' read -r name found reason; do
        [ "$name" = "$1" ] && echo "$reason"
    done
}

missing=$(echo $(missing_tools))
axe_missing=
[ -f "$AXE" ] || axe_missing=yes
if [ -z "$missing" ] && [ -z "$axe_missing" ]; then
    echo "deps: chromium, redis-server, caddy, maxima and axe-core are all here: nothing to do"
    exit 0
fi

root=
[ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1 && root=yes
apt_packages=$missing
if [ -n "$axe_missing" ] && ! command -v npm >/dev/null 2>&1 && [ -n "$root" ]; then
    apt_packages=$(echo $apt_packages npm)
fi

if [ -n "$root" ] && [ -n "$apt_packages" ]; then
    for name in $apt_packages; do
        if [ "$name" = npm ]; then
            echo "deps: installing npm (apt-get): it fetches axe-core for the accessibility tests"
        else
            echo "deps: installing $name (apt-get): $(why "$name")"
        fi
    done
    export DEBIAN_FRONTEND=noninteractive
    # shellcheck disable=SC2086  # the package names are words
    if ! { apt-get update -qq && apt-get install -y -qq $apt_packages >/dev/null; }; then
        echo "deps: apt-get could not install $apt_packages (offline, or no package mirror?)"
    fi
fi

if [ -n "$axe_missing" ] && command -v npm >/dev/null 2>&1; then
    echo "deps: installing axe-core $AXE_VERSION (npm, into node_modules/): the accessibility tests inject it"
    if ! said=$(npm install --no-save --no-audit --no-fund --loglevel=error "axe-core@$AXE_VERSION" 2>&1); then
        printf '%s\n' "$said" | {
            read -r first
            echo "deps: npm could not fetch axe-core (offline, or no registry?): $first"
        }
    fi
fi

# What is still missing: the tests that need it skip outside CI (each naming its cause).
status=0
for name in $(missing_tools); do
    if [ -n "$root" ]; then
        how="apt-get install -y $name"
    else
        how="sudo apt-get install -y $name (as root, \`make deps\` does it)"
    fi
    echo "deps: $name missing, skipped: $(why "$name"). Get it: $how"
    status=1
done
if [ ! -f "$AXE" ]; then
    if command -v npm >/dev/null 2>&1; then
        how="npm install --no-save axe-core@$AXE_VERSION"
    else
        how="install npm (apt-get install -y npm), then npm install --no-save axe-core@$AXE_VERSION"
    fi
    echo "deps: axe-core missing, skipped: the accessibility tests inject it into pages. Get it: $how"
    status=1
fi
if [ "$status" != 0 ] && [ "${CI:-}" = true ]; then
    echo "deps: CI must run every test, so a missing program is an error here"
    exit 1
fi
exit 0
