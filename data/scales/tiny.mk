# Tiny scale for the end-to-end pipeline test: seconds. Too few clusters for trustworthy fits;
# it checks that every step runs and connects, not the physics.
N := 256
QS := 16
P1 := 0.006
LOADS := 0.002 0.006
QS_SWEEP := 8 16
P_FIG3 := 0.006
QS_FIG6 := 8 32
N_FIG7 := 128 256
QS_FIG7 := 16 32
P_FIG7 := 0.002 0.006
MIN_CLUSTERS := 3

ERROR_N := 32 64
ERROR_FINEST := 128
# The stability table's wiring (make stability, gfmd-study, the CSV): every case at 16² in a few
# seconds; the cases at 32² are a library test (crates/gfmd/tests/study.rs).
STABILITY_N := 16
SEEDS ?= 1 2

# make convergence and make decades: a few resolutions in seconds.
CONV_QS := 16
CONV_RATIOS := 2 4 8
DECADES_QS := 32
DECADES_RATIOS := 2 4
