# Quick scale, the default: every figure in minutes on 2 cores. The paper's discretisation ratio
# q_a/q_s = 64 is kept (N = 1024, q_s = 16); the roughness ratio q_s/q_l is 16 instead of 64, so
# each run has tens of clusters instead of hundreds. Sweeps keep the paper's factors where they
# fit on the grid.
N := 1024
QS := 16
# Fig. 1, 4: one load. Fig. 2: loads up to A_real/A0 of about 14 %.
P1 := 0.004
LOADS := 0.001 0.002 0.004 0.006
# Fig. 3, 5: q_s/q_l varied at fixed q_a/q_l = N, about A_real/A0 = 0.145.
QS_SWEEP := 8 16 32
P_FIG3 := 0.006
# Fig. 6: two roughness ratios a factor 4 apart (paper: 64 and 256), H = 0.3 and 0.8.
QS_FIG6 := 8 32
# Fig. 7: q_a/q_s varied by the resolution (q_s/q_l fixed) and by q_s (q_a/q_l fixed).
N_FIG7 := 128 256 512 1024
QS_FIG7 := 16 32 64 128 256
P_FIG7 := 0.002 0.006

# make error-vs-time and make stability.
ERROR_N := 256 1024
ERROR_FINEST := 1024
STABILITY_N := 128

# make convergence (Fig. 10): q_s/q_l = 16 refined from q_a/q_s = 2 (32²) to 128 (2048²) over
# SEEDS, and to 256 (4096²) for two seeds. make decades (Fig. 11): three decades, q_s/q_l =
# 1024, at q_a/q_s = 2 (2048²) and 4 (4096²) over four seeds and 8 (8192²) for one.
CONV_QS := 16
CONV_RATIOS := 2 4 8 16 32 64 128
CONV_FINE_RATIOS := 256
CONV_FINE_SEEDS := 1 2
DECADES_QS := 1024
DECADES_RATIOS := 2 4
DECADES_SEEDS := 1 2 3 4
DECADES_FINE_RATIOS := 8
DECADES_FINE_SEEDS := 1
