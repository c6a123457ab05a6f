# Paper scale (Campañá 2008): N = 4096, q_l = 1, q_s = 64 (q_s/q_l = q_a/q_s = 64).
N := 4096
QS := 64
LOADS := 0.001 0.002 0.004 0.006
QS_SWEEP := 32 64 128
P_FIG3 := 0.006
QS_FIG6 := 64 256
N_FIG7 := 512 1024 2048 4096
QS_FIG7 := 64 128 256 512 1024 2048
# Fig. 7 at one load (P_FIG7="0.002 0.006" adds ten 4096² relaxations).
P_FIG7 := 0.002
P1 := 0.004

# make error-vs-time and make stability (its awkward grids are the full 1000², 1023², 1024x256
# from N = 128 on; larger N only slows the gfmd single-node cases, whose softest mode is one node).
ERROR_N := 1024 4096
ERROR_FINEST := 4096
STABILITY_N := 128
# Fig. 8 and 9: one surface per H (add seeds with SEEDS="1 2 3").
SEEDS ?= 1
