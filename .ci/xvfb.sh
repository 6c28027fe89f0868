#!/usr/bin/env bash
# What tests/window.rs needs to open a real window without a desktop: Xvfb
# (a virtual X server, which the test starts itself) and the X11 libraries
# that minifb loads at run time (libX11, libXcursor). Called from .ci/run;
# does nothing when everything is already there.
set -euo pipefail
need=()
command -v Xvfb >/dev/null 2>&1 || need+=(xvfb)
ldconfig -p 2>/dev/null | grep -q 'libX11\.so\.6' || need+=(libx11-6)
ldconfig -p 2>/dev/null | grep -q 'libXcursor\.so\.1' || need+=(libxcursor1)
if [ "${#need[@]}" -gt 0 ]; then
    echo "xvfb.sh: installing ${need[*]}"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update
    apt-get install -y --no-install-recommends "${need[@]}"
fi
