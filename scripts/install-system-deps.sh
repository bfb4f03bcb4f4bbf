#!/usr/bin/env bash
# Install the system libraries headless rendering needs (Mesa's EGL and OSMesa),
# when they are missing and we are allowed to: as root with apt-get. Otherwise say
# what is missing and carry on -- simulation and analysis need no GL at all.
set -u
need=()
have_lib() { ldconfig -p 2>/dev/null | grep -q "$1"; }
have_lib 'libEGL.so.1'       || need+=(libegl1)
have_lib 'libEGL_mesa.so.0'  || need+=(libegl-mesa0)
have_lib 'libOSMesa.so'      || need+=(libosmesa6)
[ -d /usr/lib/x86_64-linux-gnu/dri ] || [ -d /usr/lib/aarch64-linux-gnu/dri ] || need+=(libgl1-mesa-dri)
have_lib 'libGL.so.1'        || need+=(libgl1)
[ ${#need[@]} -eq 0 ] && exit 0
if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
  echo "installing system packages for headless rendering: ${need[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  log=$(mktemp); (apt-get update -qq && apt-get install -y -qq --no-install-recommends "${need[@]}") >"$log" 2>&1 \
    || { tail -5 "$log" >&2; echo "warning: could not install ${need[*]}; rendering may be unavailable" >&2; }
else
  echo "note: for headless rendering install: ${need[*]} (Debian package names)" >&2
fi
exit 0
