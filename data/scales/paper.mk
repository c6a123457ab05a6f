# Paper scale (Campañá 2008): N = 4096, q_l = 1, q_s = 64 (q_s/q_l = q_a/q_s = 64).
N := 4096
QS := 64
LOADS := 0.001 0.002 0.004 0.006
QS_SWEEP := 32 64 128
P_FIG3 := 0.006
QS_FIG6 := 64 256
N_FIG7 := 512 1024 2048 4096
QS_FIG7 := 64 128 256 512 1024 2048
# Fig. 7 at one load (P_FIG7="0.002 0.006" adds six relaxations a seed, three of them 4096²).
P_FIG7 := 0.002
P1 := 0.004

# make error-vs-time and make stability (its awkward grids are the full 1000², 1023², 1024x256
# from N = 128 on; larger N only slows the gfmd single-node cases, whose softest mode is one node).
ERROR_N := 1024 4096
ERROR_FINEST := 4096
STABILITY_N := 128
# Fig. 8 and 9: one surface per H (add seeds with SEEDS="1 2 3").
SEEDS ?= 1

# make convergence (Fig. 10): q_s/q_l = 64 refined from q_a/q_s = 2 (128²) to 64 (4096², the
# figures' runs) over SEEDS, and to 128 (8192²) for one seed. make decades (Fig. 11): q_s/q_l =
# 1024 at q_a/q_s = 2, 4, 8 (2048² … 8192²) over two seeds and 16 (16384², 14.9 GB peak) for one.
CONV_QS := 64
CONV_RATIOS := 2 4 8 16 32 64
CONV_FINE_RATIOS := 128
CONV_FINE_SEEDS := 1
DECADES_QS := 1024
DECADES_RATIOS := 2 4 8
DECADES_SEEDS := 1 2
DECADES_FINE_RATIOS := 16
DECADES_FINE_SEEDS := 1
