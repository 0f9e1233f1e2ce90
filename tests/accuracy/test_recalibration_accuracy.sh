#!/usr/bin/env bash
# The recalibration path's accuracy, deterministic (issue "Recalibration", item 7: "after
# meets the heading-engine targets"): tools/bench_recalibration --check runs the driver on the
# register-level simulator's virtual clock, collects a 60 deg/s tumble through calib_session
# with the daemon's defaults, fits with calib_pipeline and scores a spin at 12/-8 deg of tilt
# through the heading engine against the simulator's truth, for 6 seeds; every seed must
# meet p95 <= 0.3 deg and max <= 0.5 deg of 1-s mean error. (test_recalibration.sh does the
# same live through the daemon, where timing makes the numbers vary from run to run.)
set -euo pipefail
exec "${HEADINGD_BINARY_DIR:?}/tools/bench_recalibration" --check
