#!/usr/bin/env bash
# Install headingd's build and test dependencies from Debian bookworm (the same packages
# Raspberry Pi OS bookworm has). Idempotent: installs only what is missing.
set -euo pipefail

packages=(
	build-essential cmake ninja-build pkg-config git python3
	liblcm-dev liblcm-bin libglib2.0-dev         # LCM (lcm.pc requires glib)
	libgeographiclib-dev                          # World Magnetic Model, UTM convergence
	libgpiod-dev gpiod                            # data-ready and disruptor GPIO lines (1.6 API)
	libinih-dev libjansson-dev libsystemd-dev     # config, JSON, sd_notify
	liblapacke-dev liblapack-dev libblas-dev      # eigen/least-squares solves in the fits
	systemd                                       # systemd-analyze for unit checks
	iproute2 util-linux                           # private network namespaces for LCM tests
	python3-pip python3-venv                     # the Python LCM subscriber test (pip lcm)
)
if [ "${HEADINGD_DEPS_EXTRA:-}" != "" ]; then
	read -r -a extra <<<"$HEADINGD_DEPS_EXTRA"
	packages+=("${extra[@]}")
fi

missing=()
for p in "${packages[@]}"; do
	dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
	echo "install-deps: all ${#packages[@]} packages present"
	exit 0
fi
if [ "$(id -u)" -ne 0 ]; then
	echo "install-deps: missing ${missing[*]}; run as root (sudo $0)" >&2
	exit 1
fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}"
