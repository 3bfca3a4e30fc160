#!/usr/bin/env bash
# Debian packages the test suite uses: software OpenGL for headless MuJoCo rendering (EGL/OSMesa),
# Chromium + ChromeDriver for the dashboard's browser test, and SLURM with MUNGE for the SLURM
# backend's test (which starts a single-node cluster on localhost in its setup). Installs only what is missing,
# and only where it can (as root with apt-get); tests that need a missing package skip.
set -u
need=()
dpkg -s libegl-mesa0 >/dev/null 2>&1 || need+=(libegl-mesa0 libegl1)
dpkg -s libosmesa6 >/dev/null 2>&1 || need+=(libosmesa6)
command -v chromium >/dev/null 2>&1 || need+=(chromium)
command -v chromedriver >/dev/null 2>&1 || need+=(chromium-driver)
dpkg -s fonts-dejavu-core >/dev/null 2>&1 || need+=(fonts-dejavu-core)  # legible text in the dashboard screenshots
{ command -v slurmctld && command -v slurmd && command -v sbatch; } >/dev/null 2>&1 || need+=(slurm-wlm)
command -v munged >/dev/null 2>&1 || need+=(munge)
command -v ffmpeg >/dev/null 2>&1 || true  # video encoding uses imageio-ffmpeg's own binary
[ ${#need[@]} -eq 0 ] && exit 0
if [ "$(id -u)" -eq 0 ] && command -v apt-get >/dev/null 2>&1; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get install -y -q --no-install-recommends "${need[@]}" >/dev/null 2>&1 \
    || { apt-get update -q >/dev/null 2>&1 && apt-get install -y -q --no-install-recommends "${need[@]}" >/dev/null 2>&1; } \
    || echo "install-system-deps: could not install ${need[*]}; the tests that need them will skip" >&2
else
  echo "install-system-deps: missing ${need[*]} (run as root to install); the tests that need them will skip" >&2
fi
exit 0
