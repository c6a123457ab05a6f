# gfmd-tools: the figures of Campañá, PRE 78, 026110 (2008), step by step.
#
# Every intermediate lives under build/, named by its parameters, and can be opened with numpy:
#   build/surf/H<H>-N<N>-qs<qs>-s<seed>.npy           surface (gen-surface)
#   build/run/<surface>/p<p>/pressure.npy, summary.csv relaxed contact (gfmd-relax)
#   build/run/<surface>/p<p>/labels.npy                contact clusters (hk-label)
#   build/run/<surface>/p<p>/{clusters,load-area,area-dist,height-dist}.csv   (cluster-stats)
#   build/run/<surface>/p<p>/hertz.csv                 crossover and Hertz fraction
# Each figure asks for only the files it plots. Recipes run through $(RUN), e.g.
#   make -j64 figures SCALE=paper RUN="srun -n1 -c8"

SHELL := /bin/bash

# --- variables from the command line ------------------------------------------------------
# A value given on the command line or in the environment reaches the recipes' shells, so each
# is checked, as written and before anything runs, against what it names: seeds and other
# counts are integers, loads and tolerances numbers, folders one word of letters, digits and
# . _ - + /, solvers and scales names, RUN and CARGO_BUILD commands of such words (= , : @
# too). Anything a shell would act on (backquotes, $, quotes, globs, ;, |, &, <, >) is refused
# with a message. (FILE, PRESSURE, MODULUS, DETREND and IMPORT_FLAGS are checked by `measured`.)
lower := a b c d e f g h i j k l m n o p q r s t u v w x y z
upper := A B C D E F G H I J K L M N O P Q R S T U V W X Y Z
digits := 0 1 2 3 4 5 6 7 8 9
name_chars := $(lower) $(upper) $(digits) _ -
path_chars := $(name_chars) . + /
command_chars := $(path_chars) = , : @
number_chars := $(digits) . e E + -
# $(2) without the characters of the list $(1).
strip_chars = $(if $(1),$(call strip_chars,$(wordlist 2,$(words $(1)),$(1)),$(subst $(firstword $(1)),,$(2))),$(2))
# Whether the text $(2) holds only characters of the list $(1) (and spaces).
only = $(if $(strip $(call strip_chars,$(1),$(2))),,yes)
refuse_value = $(error make: $(1)='$(2)' $(3))
# The checks, each of the variable's name $(1) and its value as written $(2).
check_integers = $(if $(and $(strip $(2)),$(call only,$(digits),$(2))),,$(call refuse_value,$(1),$(2),must be integers 0 1 2 … separated by spaces))
check_seeds = $(call check_integers,$(1),$(2))$(if $(filter-out $(words $(2)),$(words $(sort $(2)))),$(call refuse_value,$(1),$(2),names a seed twice: each seed counts once))
check_numbers = $(if $(and $(strip $(2)),$(call only,$(number_chars),$(2))),,$(call refuse_value,$(1),$(2),must be numbers such as 0.002 or 1e-8 separated by spaces))
check_number = $(call check_numbers,$(1),$(2))$(if $(word 2,$(2)),$(call refuse_value,$(1),$(2),must be one number))
check_name = $(if $(and $(call only,$(name_chars),$(2)),$(filter 1,$(words $(2)))),,$(call refuse_value,$(1),$(2),must be one name of letters$(comma) digits$(comma) _ and -))
check_path = $(if $(and $(call only,$(path_chars),$(2)),$(filter 1,$(words $(2)))),,$(call refuse_value,$(1),$(2),must be one path of letters$(comma) digits and . _ - + / (no spaces or other characters)))
check_command = $(if $(call only,$(command_chars),$(2)),,$(call refuse_value,$(1),$(2),must be a command of words of letters$(comma) digits and . _ - + / = $(comma) : @))
comma := ,
# Folders the recipes write into (and `make clean` removes): a path as above that names a folder
# of its own, never `.`, `/`, the repository or a folder above it, one of the repository's
# sources (its first component inside the tree), nor a path with a `..` component or an empty
# one (`//`, a trailing `/`, which would make `rm -rf` follow a link).
sources := .ci .git .gitignore CHANGELOG.md Cargo.lock Cargo.toml Makefile README.md bench crates data docs \
  pyproject.toml python rustfmt.toml scripts tests
inside = $(patsubst $(CURDIR)/%,%,$(abspath $(1)))
folder_fault = $(strip $(if $(filter ..,$(subst /, ,$(1))),has a .. component,\
  $(if $(or $(findstring //,$(1)),$(filter %/,$(1))),has an empty component (// or a trailing /),\
  $(if $(filter $(abspath $(1))/%,$(CURDIR)/),is the repository or a folder above it,\
  $(if $(and $(filter-out /%,$(call inside,$(1))),$(filter $(sources),$(firstword $(subst /, ,$(call inside,$(1)))))),\
  is one of the repository's sources)))))
check_folder = $(call check_path,$(1),$(2))$(if $(call folder_fault,$(2)),$(call refuse_value,$(1),$(2),$(call folder_fault,$(2)): must name a folder of its own))
# `make clean` removes BUILD and FIG: only inside the repository, the folders above each
# resolved through links.
clean_fault = $(if $(filter $(CURDIR) $(CURDIR)/%,$(or $(realpath $(dir $(abspath $(1)))),$(abspath $(1)))),,is outside the repository)
check_cleanable = $(if $(call clean_fault,$(2)),$(call refuse_value,$(1),$(2),$(call clean_fault,$(2)): make clean removes only folders inside it))
# Only what the user gave is checked: the scale files and the defaults below are the repository's.
given = $(filter command environment override,$(origin $(1)))
check = $(foreach v,$(2),$(if $(call given,$(v)),$(call check_$(1),$(v),$(value $(v)))))
$(call check,name,SCALE SOLVER ESTIMATOR TEST_PROFILE KERNEL)
$(call check,path,BIN GFMD_BIN CARGO_TARGET_DIR)
$(call check,folder,BUILD FIG MAN MPI_TARGET PY_VENV)
$(call check,command,PYTHON)
$(call check,command,RUN CARGO_BUILD)
$(call check,seeds,SEEDS SEED CONV_FINE_SEEDS DECADES_FINE_SEEDS DECADES_SEEDS \
  CONV_RATIOS CONV_FINE_RATIOS DECADES_RATIOS DECADES_FINE_RATIOS QS_SWEEP QS_FIG6 N_FIG7 QS_FIG7 ERROR_N)
$(call check,integers,N QS PDIST_BINS MIN_CLUSTERS CONV_BINS CONV_QS DECADES_QS ERROR_FINEST STABILITY_N BENCH_MAX ADH_N ADH_RANDOM_QS)
$(call check,numbers,LOADS FIG8_LOADS MODEL_LOADS P_FIG7 CONV_LOADS ADH_LAMBDAS)
$(call check,number,TOL SLOPE P1 P_FIG3 P_FIG9 PDIST_MAX CONV_PMAX DECADES_LOAD THICKNESS POISSON \
  ADH_RADIUS ADH_WORK ADH_DMIN ADH_DMAX ADH_DSTEP ADH_TOL ADH_RANDOM_WORK ADH_RANDOM_RANGE \
  ADH_RANDOM_DMIN ADH_RANDOM_DMAX ADH_RANDOM_DSTEP)
$(if $(filter clean,$(MAKECMDGOALS)),$(call check,cleanable,BUILD FIG))

SCALE ?= quick
$(if $(wildcard data/scales/$(SCALE).mk),,$(error make: SCALE=$(SCALE) names no scale: data/scales/ has $(basename $(notdir $(wildcard data/scales/*.mk)))))
include data/scales/$(SCALE).mk
RUN ?=
# The ensemble of surfaces every figure averages over (the scale file may set it); the maps
# of Fig. 1 show seed SEED.
SEEDS ?= 1 2 3 4 5 6 7 8
$(call check_seeds,SEEDS,$(SEEDS))
FIG8_LOADS ?= $(LOADS)
# Loads the asperity models are drawn at (lattice units), and Fig. 9's P(p): its load and bins.
MODEL_LOADS ?= 0.0005 0.0007 0.001 0.0014 0.002 0.003 0.004 0.006 0.008 0.011 0.016
P_FIG9 ?= $(P1)
PDIST_BINS ?= 50
PDIST_MAX ?= 0.2
space := $(subst ,, )
SOLVER ?= bccg
TOL ?= 1e-8
SLOPE ?= 0.031
SEED ?= 1
MIN_CLUSTERS ?= 5
# Which estimator of A* and the Hertzian share Fig. 7 draws (hertz-fraction: cluster, binned, split,
# eq4); fig7-eq4 beside it draws eq4's, the threshold of the paper's Eq. 4.
ESTIMATOR ?= cluster
export ESTIMATOR
BUILD ?= build
# The solid of every relaxation: KERNEL=continuum (the half-space, the default) or lattice (the
# semi-infinite simple-cubic lattice of the paper's sheet), or THICKNESS=T (and POISSON=ν) for a
# continuum layer on a rigid base (gfmd-relax --kernel, --thickness, --poisson). Another solid
# than the default keeps its runs, tables and studies under $(BUILD)/solid-<name>/ and its
# figures under $(FIG)/solid-<name>/ (the surfaces and the asperity models are shared), so
# that kernels never take each other's cache.
KERNEL ?= continuum
THICKNESS ?=
POISSON ?=
# Refused here, before any surface is made or folder named after it: a kernel gfmd-relax does
# not know, a layer under the lattice, a Poisson's ratio without its layer.
$(if $(filter-out continuum lattice,$(KERNEL)),$(call refuse_value,KERNEL,$(KERNEL),names no kernel: continuum or lattice))
$(if $(and $(filter lattice,$(KERNEL)),$(THICKNESS)),$(error make: THICKNESS='$(THICKNESS)' is a continuum layer: it does not combine with KERNEL=lattice))
$(if $(and $(POISSON),$(if $(THICKNESS),,yes)),$(error make: POISSON='$(POISSON)' is the THICKNESS layer's: give THICKNESS too))
SOLID_FLAGS := $(strip $(if $(filter-out continuum,$(KERNEL)),--kernel $(KERNEL)) $(if $(THICKNESS),--thickness $(THICKNESS)) \
  $(if $(POISSON),--poisson $(POISSON)))
SOLID_TAG := $(if $(filter-out continuum,$(KERNEL)),$(KERNEL))$(if $(THICKNESS),layer-T$(THICKNESS)$(if $(POISSON),-nu$(POISSON)))
KB := $(BUILD)$(if $(SOLID_TAG),/solid-$(SOLID_TAG))
# Files that change when ESTIMATOR or SEEDS do (written here only then), so that what depends
# on them is redone: Fig. 7 redrawn, every ensemble table remade over the seeds now asked for
# (a missing seed's runs are intermediates, which make would not otherwise bring back); the
# same for the flags of a step (HERTZ_STAMP below).
stamp = $(shell mkdir -p $(dir $(1)) && { [ "$$(cat $(1) 2>/dev/null)" = "$(2)" ] || echo "$(2)" > $(1); })$(1)
ESTIMATOR_STAMP := $(call stamp,$(KB)/fig7/estimator,$(ESTIMATOR))
SEEDS_STAMP := $(call stamp,$(BUILD)/seeds,$(SEEDS))
BIN ?= target/release
FIG ?= figures$(if $(SOLID_TAG),/solid-$(SOLID_TAG))
# How the tools are built; the pipeline test sets it to true (the binaries are already built).
CARGO_BUILD ?= cargo build --release --workspace --quiet
TOOLS := $(addprefix $(BIN)/,gen-surface import-surface surface-stats gfmd-relax hk-label cluster-stats hertz-fraction \
  asperity-model ensemble-mean plot-figure gfmd-study gfmd-bench convergence-table)

.PHONY: all help figures fig1 fig2 fig3 fig4 fig5 fig6 fig7 fig8 fig9 fig10 fig11 paper-check convergence decades \
  error-vs-time stability adhesion adhesion-random adhesion-refine measured \
  test lint docs man bench tools clean mpi test-mpi test-python

# The default goal: every figure at the scale SCALE.
all: figures
figures: fig1 fig2 fig3 fig4 fig5 fig6 fig7 fig8 fig9

# `make help`: every target, one line each.
define HELP
Figures (SCALE=quick|paper|tiny, SEEDS="1 2 …", FIG=figures, BUILD=build, KERNEL=continuum|lattice, THICKNESS=T):
  figures        Figs. 1–9 (figN.png, .svg and the plotted data .csv in $(FIG))
  fig1           map of the contact clusters on the surface
  fig2           load per cluster against its area, at several loads; crossover fits
  fig3           the same at several roughness ratios q_s/q_l; crossover fits
  fig4           cluster-size distribution, H = 0.3 and 0.8
  fig5           cluster-size distribution at several q_s/q_l
  fig6           heights of the contact nodes, with Gaussian fits
  fig7           Hertzian share of the real area against q_a/q_s
  fig8           A/A0 and κ: GFMD beside the asperity models (GW, BGT, Persson)
  fig9           contacts per area, mean contact area, P(p): GFMD beside the models
  paper-check    the paper's numbers beside ours (prints paper-check.csv, model-check.csv)
  convergence    Fig. 10: one surface per seed refined, q_a/q_s = 2 … (A/A0, κ, clusters, P(p))
  decades        Fig. 11: three decades of roughness at q_a/q_s = 2 … (the Hertzian share)
Studies:
  error-vs-time  every solver's error against run time, and the discretisation error
  stability      every solver on stiff and extreme cases (exit 1 if one fails)
  adhesion       a sphere's adhesive paths against JKR, DMT and Maugis–Dugdale, and a random surface's
  adhesion-random  a random surface's adhesive loading and unloading (exponential law)
  adhesion-refine  the sphere's pull-off at one λ (ADH_REFINE_LAMBDA=3) as the grid is refined
  measured       a measured file through the whole chain: FILE=scan.x3p [PRESSURE= MODULUS= IMPORT_FLAGS= TIP_RADIUS= LOWPASS=]
  bench          solver timings against the FFT floor
Development:
  tools          build the tools (release) into $(BIN)
  mpi            gfmd-relax and gen-surface for MPI jobs into $(MPI_BIN) (needs Open MPI and libclang)
  test-mpi       the MPI tests: 2, 3 and 4 ranks against one process (needs mpirun)
  test-python    the Python module built into $(BUILD)/venv and its pytest tests against the tools
  test           the whole suite: lint, docs tables, unit, CLI and pipeline tests (and test-mpi where mpirun is)
  lint           cargo fmt --check, clippy -D warnings (missing docs included), rustdoc -D warnings
  docs           rewrite the tables in docs/ from the committed CSVs they name
  man            a man page per tool in man/ (man ./man/gfmd-relax.1)
  clean          remove $(BUILD) and $(FIG)
endef
export HELP
help:
	@echo "$$HELP"
.SECONDARY:
.DELETE_ON_ERROR:
.SECONDEXPANSION:


tools: $(TOOLS)
$(TOOLS) &: $(shell find crates -name '*.rs' -o -name Cargo.toml) Cargo.toml
	$(CARGO_BUILD)
	@touch $(TOOLS)

# --- names --------------------------------------------------------------------------------
surf = H$(1)-N$(2)-qs$(3)-s$(SEED)
run = $(KB)/run/$(call surf,$(1),$(2),$(3))/p$(4)
# The same for seed $(5) of the ensemble SEEDS.
run_s = $(KB)/run/H$(1)-N$(2)-qs$(3)-s$(5)/p$(4)
param = $(patsubst $(2)%,%,$(filter $(2)%,$(subst -, ,$(1))))
# Of a run (its stem in a pattern rule, or its full path): surface tag, surface file, load, q_s, N, H.
tag_of = $(firstword $(subst /, ,$(patsubst $(KB)/ensemble/%,%,$(patsubst $(KB)/run/%,%,$(1)))))
surf_of = $(BUILD)/surf/$(call tag_of,$(1)).npy
load_of = $(patsubst p%,%,$(lastword $(subst /, ,$(1))))
qs_of = $(call param,$(call tag_of,$(1)),qs)
n_of = $(call param,$(call tag_of,$(1)),N)
h_of = $(call param,$(call tag_of,$(1)),H)

# --- steps ---------------------------------------------------------------------------------
# Surfaces are remade when the generator's draws change, so that a cache of other draws is not
# taken for today's (the stamp names the draws: one per Fourier mode, from the seed and the mode).
SURF_STAMP := $(call stamp,$(BUILD)/surf/generator,per-mode)
$(BUILD)/surf/%.npy: $(SURF_STAMP) | $(TOOLS)
	@mkdir -p $(@D)
	$(RUN) $(BIN)/gen-surface --n $(call param,$*,N) --hurst $(call param,$*,H) --ql 1 --qs $(call param,$*,qs) \
	  --rms-slope $(SLOPE) --seed $(call param,$*,s) -o $@

$(KB)/run/%/pressure.npy: $$(call surf_of,$$*) | $(TOOLS)
	@mkdir -p $(@D)
	$(RUN) $(BIN)/gfmd-relax $< --pressure $(call load_of,$*) --solver $(SOLVER)$(if $(SOLID_FLAGS), $(SOLID_FLAGS)) --tol $(TOL) -o $(@D) -q

$(KB)/run/%/summary.csv: $(KB)/run/%/pressure.npy ;

# Load sweeps: where the goals need every load of a surface's list (Fig. 2 on H = 0.3, Figs. 8
# and 9 on both), one gfmd-relax solves the list in one process and writes RUN/p<P>/ per load,
# the same files as one load at a time (which is what any other goal, e.g. `make fig1`, runs).
# Where a coarse start applies, as on every surface of these lists at the quick and paper
# scales, a load's solution does not depend on the loads solved before it.
goals := $(or $(MAKECMDGOALS),all)
fig2_goal := $(filter all figures fig2 paper-check,$(goals))
fig8_goal := $(filter all figures fig8 fig9 paper-check,$(goals))
SWEEP_LOADS_H0.3 := $(sort $(if $(fig2_goal),$(LOADS)) $(if $(fig8_goal),$(FIG8_LOADS)))
SWEEP_LOADS_H0.8 := $(sort $(if $(fig8_goal),$(FIG8_LOADS)))
define sweep_rule
$(foreach p,$(2),$(KB)/run/$(1)/p$(p)/pressure.npy) &: $(BUILD)/surf/$(1).npy | $(TOOLS)
	@mkdir -p $(KB)/run/$(1)
	$(RUN) $(BIN)/gfmd-relax $$< --pressure $(subst $(space),$(comma),$(2)) --solver $(SOLVER)$(if $(SOLID_FLAGS), $(SOLID_FLAGS)) --tol $(TOL) -o $(KB)/run/$(1) -q
endef
$(foreach h,0.3 0.8,$(if $(word 2,$(SWEEP_LOADS_H$(h))),$(foreach s,$(SEEDS),\
  $(eval $(call sweep_rule,H$(h)-N$(N)-qs$(QS)-s$(s),$(SWEEP_LOADS_H$(h)))))))

$(KB)/run/%/labels.npy: $(KB)/run/%/pressure.npy | $(TOOLS)
	$(RUN) $(BIN)/hk-label $< -o $@

$(KB)/run/%/clusters.csv: $(KB)/run/%/labels.npy | $(TOOLS)
	$(RUN) $(BIN)/cluster-stats $< $(@D)/pressure.npy -o $@

$(KB)/run/%/load-area.csv: $(KB)/run/%/labels.npy | $(TOOLS)
	$(RUN) $(BIN)/cluster-stats $< $(@D)/pressure.npy --load-area $@ --group 10

$(KB)/run/%/area-dist.csv: $(KB)/run/%/labels.npy | $(TOOLS)
	$(RUN) $(BIN)/cluster-stats $< $(@D)/pressure.npy --area-dist $@

$(KB)/run/%/height-dist.csv: $(KB)/run/%/labels.npy $$(call surf_of,$$*) | $(TOOLS)
	$(RUN) $(BIN)/cluster-stats $< $(@D)/pressure.npy --heights $(call surf_of,$*) --height-dist $@

$(KB)/run/%/totals.csv: $(KB)/run/%/labels.npy | $(TOOLS)
	$(RUN) $(BIN)/cluster-stats $< $(@D)/pressure.npy --summary $@

$(KB)/run/%/pressure-dist.csv: $(KB)/run/%/labels.npy | $(TOOLS)
	$(RUN) $(BIN)/cluster-stats $< $(@D)/pressure.npy --pressure-dist $@ --bins $(PDIST_BINS) --pressure-max $(PDIST_MAX)

# q_s/q_l (for c of Eq. 4 and the eq4 estimator) from the band the run's pressure field records.
# The flags of hertz-fraction for the run in folder $(1) with λ_s = $(2); the stamp holds them
# with both left as names, so that a cache of hertz.csv made with other flags is remade.
hertz_flags = --band-of $(1)/pressure.npy --lambda-s $(2) --min-clusters $(MIN_CLUSTERS) --allow-too-few
HERTZ_STAMP := $(call stamp,$(KB)/hertz-flags,$(call hertz_flags,RUN,N/QS))
$(KB)/run/%/hertz.csv: $(KB)/run/%/clusters.csv $(HERTZ_STAMP) | $(TOOLS)
	$(RUN) $(BIN)/hertz-fraction $< $(call hertz_flags,$(@D),$(shell echo $$(($(call n_of,$*)/$(call qs_of,$*))))) -o $@

# --- figures -------------------------------------------------------------------------------
# The pressure unit of every axis: pressures are in lattice units (the paper's Lamé constants).
PU := lattice units, E' = 8/3

FIG1_RUN := $(call run,0.3,$(N),$(QS),$(P1))
$(FIG)/fig1.png: $(FIG1_RUN)/labels.npy | $(TOOLS)
	@mkdir -p $(@D)
	$(BIN)/plot-figure map --heights $(BUILD)/surf/$(call surf,0.3,$(N),$(QS)).npy --labels $< -o $(FIG)/fig1 \
	  --title "Fig. 1: H = 0.3, qs/ql = $(QS), qa/qs = $(shell echo $$(($(N)/$(QS)))), p̄ = $(P1) ($(PU))"

# Distributions pooled over the seeds SEEDS: one cluster-stats over every seed's run of the
# configuration (each run normalised by its own A_real and L), with the spread over seeds per
# bin (density_se) or per group of clusters (load_norm_se).
ens = $(KB)/ensemble/H$(1)-N$(2)-qs$(3)/p$(4)
ens_runs = $(foreach s,$(SEEDS),$(KB)/run/$(subst /,-s$(s)/,$(1)))
ens_pairs = $(foreach r,$(call ens_runs,$(1)),$(r)/labels.npy $(r)/pressure.npy)
ens_surfs = $(foreach s,$(SEEDS),$(BUILD)/surf/$(firstword $(subst /, ,$(1)))-s$(s).npy)
LOAD_AREA_GROUP := 10
$(KB)/ensemble/%/load-area.csv: $$(addsuffix /labels.npy,$$(call ens_runs,$$*)) $(SEEDS_STAMP) | $(TOOLS)
	@mkdir -p $(@D)
	$(RUN) $(BIN)/cluster-stats $(call ens_pairs,$*) --load-area $@ --group $(LOAD_AREA_GROUP)
$(KB)/ensemble/%/area-dist.csv: $$(addsuffix /labels.npy,$$(call ens_runs,$$*)) $(SEEDS_STAMP) | $(TOOLS)
	@mkdir -p $(@D)
	$(RUN) $(BIN)/cluster-stats $(call ens_pairs,$*) --area-dist $@
$(KB)/ensemble/%/height-dist.csv: $$(addsuffix /labels.npy,$$(call ens_runs,$$*)) $$(call ens_surfs,$$*) $(SEEDS_STAMP) | $(TOOLS)
	@mkdir -p $(@D)
	$(RUN) $(BIN)/cluster-stats $(call ens_pairs,$*) $(addprefix --heights ,$(call ens_surfs,$*)) --height-dist $@

# The crossover of every seed's fit (hertz.csv, one row per estimator), as mean, standard error
# and 95 % interval over SEEDS against a key: $(1) table, $(2) key column, $(3) KEY=RUN pairs.
define crossover_table
$(1): $$(foreach s,$$(SEEDS),$$(foreach r,$(3),$$(subst -s$$(SEED)/,-s$$(s)/,$$(lastword $$(subst =, ,$$(r))))/hertz.csv)) $$(SEEDS_STAMP) | $$(TOOLS)
	@mkdir -p $$(@D)
	$$(BIN)/ensemble-mean --key $(2) --by estimator \
	  $$(foreach s,$$(SEEDS),$$(foreach r,$(3),$$(firstword $$(subst =, ,$$(r)))=$$(subst -s$$(SEED)/,-s$$(s)/,$$(lastword $$(subst =, ,$$(r))))/hertz.csv)) \
	  --value a_star,a_star_over_lambda_s2,c,hertz_fraction,small_exponent,large_exponent,resolved -o $$@
endef

# A load–area figure (Figs. 2 and 3): the pooled L_c(A_c) of every ensemble in $(1)_ENS, the
# series named by $(1)_series of the ensemble, and its crossover fits against the column $(2).
define load_area_figure
$(FIG)/$(1).png: $(addsuffix /load-area.csv,$($(1)_ENS)) $(KB)/$(1)/crossover.csv | $(TOOLS)
	@mkdir -p $$(@D)
	$(BIN)/plot-figure lines $(foreach r,$($(1)_ENS),--input "$(call $(1)_series,$(r))=$(r)/load-area.csv") \
	  --x area_norm --y load_norm --err load_norm=load_norm_se --log-x --log-y -o $(FIG)/$(1) \
	  --slope 1@high --slope-style solid --slope-label "linear L_c ∼ A_c" \
	  --slope 1.5@low --slope-style dashed --slope-label "Hertzian L_c ∼ A_c^(3/2)" \
	  --err-label "± 1 s.e. of the group's mean ($(LOAD_AREA_GROUP) clusters)" \
	  --title "$($(1)_title)" --x-label "(A_c / A_real) (q_s/q_l)²" --y-label "(L_c / L) (q_s/q_l)²"
	$(BIN)/plot-figure lines --input "=$(KB)/$(1)/crossover.csv" --group estimator --x $(2) --y a_star_over_lambda_s2 --y c \
	  --err a_star_over_lambda_s2=a_star_over_lambda_s2_se --err c=c_se --log-x --join --legend upper-right -o $(FIG)/$(1)-crossover \
	  --err-label "± 1 s.e. over $(words $(SEEDS)) seeds" \
	  --title "$($(1)_fit_title)" --x-label "$($(1)_fit_x)" --y-label "A* / λ_s²" --y-label "c of Eq. 4"
endef
# A cluster-size figure (Figs. 4 and 5): the pooled P(A_c) of every ensemble in $(1)_ENS.
define area_dist_figure
$(FIG)/$(1).png: $(addsuffix /area-dist.csv,$($(1)_ENS)) | $(TOOLS)
	@mkdir -p $$(@D)
	$(BIN)/plot-figure lines $(foreach r,$($(1)_ENS),--input "$(call $(1)_series,$(r))=$(r)/area-dist.csv") \
	  --x area --y density --err density=density_se --log-x --log-y --join -o $(FIG)/$(1) \
	  --err-label "± 1 s.e. over $(words $(SEEDS)) seeds (per bin)" \
	  --title "$($(1)_title)" --x-label "A_c / a²" --y-label "P(A_c), per unit area (1/a²)"
endef

FIG2_RUNS := $(foreach p,$(LOADS),$(call run,0.3,$(N),$(QS),$(p)))
fig2_ENS := $(foreach p,$(LOADS),$(call ens,0.3,$(N),$(QS),$(p)))
fig2_series = p̄ = $(call load_of,$(1))
fig2_title := Fig. 2: load per cluster, H = 0.3, qs/ql = $(QS), $(words $(SEEDS)) seeds pooled
fig2_fit_title := Fig. 2 (fits): crossover against load, H = 0.3, qs/ql = $(QS), $(words $(SEEDS)) seeds ± s.e.
fig2_fit_x := p̄ ($(PU))
$(eval $(call crossover_table,$(KB)/fig2/crossover.csv,load,$(foreach r,$(FIG2_RUNS),$(call load_of,$(r))=$(r))))
$(eval $(call load_area_figure,fig2,load))

FIG3_RUNS := $(foreach q,$(QS_SWEEP),$(call run,0.3,$(N),$(q),$(P_FIG3)))
fig3_ENS := $(foreach q,$(QS_SWEEP),$(call ens,0.3,$(N),$(q),$(P_FIG3)))
fig3_series = qs/ql=$(call qs_of,$(1))
fig3_title := Fig. 3: load per cluster, H = 0.3, qa/ql = $(N), p̄ = $(P_FIG3), $(words $(SEEDS)) seeds pooled
fig3_fit_title := Fig. 3 (fits): crossover against q_s/q_l, H = 0.3, p̄ = $(P_FIG3), $(words $(SEEDS)) seeds ± s.e.
fig3_fit_x := q_s / q_l
$(eval $(call crossover_table,$(KB)/fig3/crossover.csv,qs_over_ql,$(foreach r,$(FIG3_RUNS),$(call qs_of,$(r))=$(r))))
$(eval $(call load_area_figure,fig3,qs_over_ql))

fig4_ENS := $(foreach h,0.3 0.8,$(call ens,$(h),$(N),$(QS),$(P1)))
fig4_series = H=$(call h_of,$(1))
fig4_title := Fig. 4: cluster sizes, qs/ql = $(QS), p̄ = $(P1), $(words $(SEEDS)) seeds ± s.e.
$(eval $(call area_dist_figure,fig4))

fig5_ENS := $(foreach q,$(QS_SWEEP),$(call ens,0.3,$(N),$(q),$(P_FIG3)))
fig5_series = qs/ql=$(call qs_of,$(1))
fig5_title := Fig. 5: cluster sizes, H = 0.3, p̄ = $(P_FIG3), $(words $(SEEDS)) seeds ± s.e.
$(eval $(call area_dist_figure,fig5))

FIG6_RUNS := $(foreach h,0.3 0.8,$(foreach q,$(QS_FIG6),$(call run,$(h),$(N),$(q),$(P_FIG3))))
FIG6_ENS := $(foreach h,0.3 0.8,$(foreach q,$(QS_FIG6),$(call ens,$(h),$(N),$(q),$(P_FIG3))))
$(FIG)/fig6.png: $(addsuffix /height-dist.csv,$(FIG6_ENS)) | $(TOOLS)
	@mkdir -p $(@D)
	$(BIN)/plot-figure lines \
	  $(foreach r,$(FIG6_ENS),--input "H=$(call h_of,$(r)) qs/ql=$(call qs_of,$(r))=$(r)/height-dist.csv") \
	  --x h --y density --err density=density_se --fit gauss_density -o $(FIG)/fig6 \
	  --err-label "± 1 s.e. over $(words $(SEEDS)) seeds (per bin)" --x-label "h / a" --y-label "P(h), per unit height (1/a)" \
	  --title "Fig. 6: heights of contact nodes at p̄ = $(P_FIG3), $(words $(SEEDS)) seeds pooled, Gaussian fits (black)"
# The Gaussian width of every seed's P(h) (one row per H, q_s/q_l and seed), and its mean and
# interval over the seeds.
$(KB)/fig6/widths-per-seed.csv: $$(foreach s,$$(SEEDS),$$(foreach r,$$(FIG6_RUNS),$$(subst -s$$(SEED)/,-s$$(s)/,$$(r))/height-dist.csv)) $(SEEDS_STAMP) | $(TOOLS)
	@mkdir -p $(@D)
	scripts/collect.sh $@ H,qs_over_ql,seed,gauss_sd gauss_sd \
	  $(foreach s,$(SEEDS),$(foreach r,$(FIG6_RUNS),$(call h_of,$(r)),$(call qs_of,$(r)),$(s)=$(subst -s$(SEED)/,-s$(s)/,$(r))/height-dist.csv))
$(KB)/fig6/widths.csv: $(KB)/fig6/widths-per-seed.csv | $(TOOLS)
	$(BIN)/ensemble-mean $< --by H,qs_over_ql --seed-column seed --value gauss_sd -o $@

# One series of each kind per load of P_FIG7, each the mean ± standard error over SEEDS (a
# per-seed table, then ensemble-mean), for ESTIMATOR and eq4; paper-check reads the runs of SEED.
# Both figures mark the shares the paper's text gives (data/paper-text/fig7.csv).
qa_over_qs = $(shell echo $$(($(1)/$(2))))
fig7a_runs = $(foreach n,$(N_FIG7),$(call run_s,0.3,$(n),$(QS),$(1),$(2)))
fig7b_runs = $(foreach q,$(QS_FIG7),$(call run_s,0.3,$(N),$(q),$(1),$(2)))
FIG7A_RUNS := $(foreach p,$(P_FIG7),$(call fig7a_runs,$(p),$(SEED)))
FIG7B_RUNS := $(foreach p,$(P_FIG7),$(call fig7b_runs,$(p),$(SEED)))
FIG7_ESTIMATORS := $(ESTIMATOR) $(filter-out $(ESTIMATOR),eq4)
PAPER_FIG7 := data/paper-text/fig7.csv
# $(1) load, $(2) seed, $(3) estimator.
define fig7_seed_tables
$(KB)/fig7/resolution-$(3)-p$(1)-s$(2).csv: $(addsuffix /hertz.csv,$(call fig7a_runs,$(1),$(2))) | $(TOOLS)
	@mkdir -p $$(@D)
	ESTIMATOR=$(3) scripts/collect.sh $$@ qa_over_qs,hertz_fraction hertz_fraction \
	  $(foreach r,$(call fig7a_runs,$(1),$(2)),$(call qa_over_qs,$(call n_of,$(r)),$(QS))=$(r)/hertz.csv)
$(KB)/fig7/roughness-$(3)-p$(1)-s$(2).csv: $(addsuffix /hertz.csv,$(call fig7b_runs,$(1),$(2))) | $(TOOLS)
	@mkdir -p $$(@D)
	ESTIMATOR=$(3) scripts/collect.sh $$@ qa_over_qs,hertz_fraction hertz_fraction \
	  $(foreach r,$(call fig7b_runs,$(1),$(2)),$(call qa_over_qs,$(N),$(call qs_of,$(r)))=$(r)/hertz.csv)
endef
# $(1) load, $(2) kind, $(3) estimator.
define fig7_ensemble
$(KB)/fig7/$(2)-$(3)-p$(1).csv: $(foreach s,$(SEEDS),$(KB)/fig7/$(2)-$(3)-p$(1)-s$(s).csv) $(SEEDS_STAMP) | $(TOOLS)
	$(BIN)/ensemble-mean $$(filter-out $(SEEDS_STAMP),$$^) --by qa_over_qs --value hertz_fraction -o $$@
endef
$(foreach e,$(FIG7_ESTIMATORS),$(foreach p,$(P_FIG7),$(foreach s,$(SEEDS),$(eval $(call fig7_seed_tables,$(p),$(s),$(e))))))
$(foreach e,$(FIG7_ESTIMATORS),$(foreach p,$(P_FIG7),$(foreach k,resolution roughness,$(eval $(call fig7_ensemble,$(p),$(k),$(e))))))
# Every estimator over the seeds for the q_s/q_l series (paper-check's Hertzian shares).
$(foreach p,$(P_FIG7),$(eval $(call crossover_table,$(KB)/fig7/estimators-p$(p).csv,qa_over_qs,$(foreach r,$(call fig7b_runs,$(p),$(SEED)),$(call qa_over_qs,$(N),$(call qs_of,$(r)))=$(r)))))
FIG7_TABLES := $(foreach e,$(FIG7_ESTIMATORS),$(foreach p,$(P_FIG7),$(KB)/fig7/resolution-$(e)-p$(p).csv $(KB)/fig7/roughness-$(e)-p$(p).csv))
fig7_title = $(if $(filter eq4,$(1)),eq4: A_c* = 2 A_real (q_l/q_s)²,$(1) estimator)
# The figure of estimator $(1) at prefix $(2).
define fig7_plot
$(BIN)/plot-figure lines \
  $(foreach p,$(P_FIG7),--input "q_a/q_l varied: one surface refined (q_s/q_l = $(QS)) p=$(p)=$(KB)/fig7/resolution-$(1)-p$(p).csv" \
    --input "q_s/q_l varied (q_a/q_l = $(N)) p=$(p)=$(KB)/fig7/roughness-$(1)-p$(p).csv") \
  --reference "paper (≈, text of Sec. III D)=$(PAPER_FIG7)" \
  --x qa_over_qs --y hertz_fraction --err hertz_fraction=hertz_fraction_se --log-x --join --legend upper-right -o $(2) \
  --title "Fig. 7: Hertzian share ($(call fig7_title,$(1))), $(words $(SEEDS)) seeds, ± s.e." --x-label "q_a / q_s" --y-label "A_Hertzian / A_real"
endef
$(FIG)/fig7.png: $(FIG7_TABLES) $(PAPER_FIG7) $(ESTIMATOR_STAMP) | $(TOOLS)
	@mkdir -p $(@D)
	$(call fig7_plot,$(ESTIMATOR),$(FIG)/fig7)
	$(if $(filter-out eq4,$(ESTIMATOR)),$(call fig7_plot,eq4,$(FIG)/fig7-eq4))

# Fig. 8 and 9 (not in the paper; its question): GFMD over the seeds SEEDS beside the asperity
# models of the first seed's surface (GW, BGT, Persson; GW depends on H through m0 and m4, BGT and
# Persson only on the rms slope, so they are drawn once).
FIRST_SEED := $(firstword $(SEEDS))
$(BUILD)/models/H%.csv: $(BUILD)/surf/H%-s$(FIRST_SEED).npy | $(TOOLS)
	@mkdir -p $(@D)
	$(RUN) $(BIN)/asperity-model $< --pressure $(subst $(space),$(comma),$(sort $(MODEL_LOADS) $(FIG8_LOADS))) \
	  $(if $(filter 0.3-%,$*),,--models gw) -o $@
$(BUILD)/models/pressure-dist-H%.csv: $(BUILD)/surf/H%-s$(FIRST_SEED).npy | $(TOOLS)
	@mkdir -p $(@D)
	$(RUN) $(BIN)/asperity-model $< --pressure $(P_FIG9) --models persson --pressure-dist $@ \
	  --bins $(PDIST_BINS) --pressure-max $(PDIST_MAX) -o $(@D)/persson-H$*.csv
ensemble_runs = $(foreach s,$(SEEDS),$(foreach p,$(2),$(call run_s,$(1),$(N),$(QS),$(p),$(s))))
$(KB)/fig8/gfmd-H%.csv: $$(addsuffix /summary.csv,$$(call ensemble_runs,$$*,$$(FIG8_LOADS))) $(SEEDS_STAMP) | $(TOOLS)
	@mkdir -p $(@D)
	$(BIN)/ensemble-mean --key load $(foreach r,$(call ensemble_runs,$*,$(FIG8_LOADS)),$(call load_of,$(r))=$(r)/summary.csv) \
	  --value mean_pressure,reduced_pressure,area_fraction,kappa -o $@
$(KB)/fig9/gfmd-H%.csv: $$(addsuffix /totals.csv,$$(call ensemble_runs,$$*,$$(FIG8_LOADS))) $(SEEDS_STAMP) | $(TOOLS)
	@mkdir -p $(@D)
	$(BIN)/ensemble-mean --key load $(foreach r,$(call ensemble_runs,$*,$(FIG8_LOADS)),$(call load_of,$(r))=$(r)/totals.csv) \
	  --value mean_pressure,clusters,contacts_per_area,mean_contact_area -o $@
$(KB)/fig9/pressure-dist-H%.csv: $$(addsuffix /pressure-dist.csv,$$(call ensemble_runs,$$*,$(P_FIG9))) $(SEEDS_STAMP) | $(TOOLS)
	@mkdir -p $(@D)
	$(BIN)/ensemble-mean --by p $(addsuffix /pressure-dist.csv,$(call ensemble_runs,$*,$(P_FIG9))) --value density_nominal -o $@

MODEL_TAG = $(1)-N$(N)-qs$(QS)
$(FIG)/fig8.png: $(foreach h,0.3 0.8,$(KB)/fig8/gfmd-H$(h).csv $(BUILD)/models/H$(call MODEL_TAG,$(h)).csv) | $(TOOLS)
	@mkdir -p $(@D)
	$(BIN)/plot-figure lines $(foreach h,0.3 0.8,--input "GFMD H=$(h)=$(KB)/fig8/gfmd-H$(h).csv") \
	  --curve "H=0.3=$(BUILD)/models/H$(call MODEL_TAG,0.3).csv" --curve "H=0.8=$(BUILD)/models/H$(call MODEL_TAG,0.8).csv" --group model \
	  --x reduced_pressure --y area_fraction --y kappa --err area_fraction=area_fraction_se --err kappa=kappa_se --log-x \
	  --legend upper-right -o $(FIG)/fig8 --err-label "± 1 s.e. over $(words $(SEEDS)) seeds" --x-label "p̄ / (E' ḡ)" --y-label "A_real / A0" --y-label "κ = (A/A0) E'ḡ / p̄" \
	  --title "Fig. 8: GFMD ($(words $(SEEDS)) seeds, ± s.e.) against asperity models, qs/ql = $(QS)"
$(FIG)/fig9.png: $(foreach h,0.3 0.8,$(KB)/fig9/gfmd-H$(h).csv $(BUILD)/models/H$(call MODEL_TAG,$(h)).csv) \
                 $(KB)/fig9/pressure-dist-H0.3.csv $(BUILD)/models/pressure-dist-H$(call MODEL_TAG,0.3).csv | $(TOOLS)
	@mkdir -p $(@D)
	$(BIN)/plot-figure lines $(foreach h,0.3 0.8,--input "GFMD H=$(h)=$(KB)/fig9/gfmd-H$(h).csv") \
	  $(foreach h,0.3 0.8,--curve "H=$(h)=$(BUILD)/models/H$(call MODEL_TAG,$(h)).csv") --group model \
	  --x mean_pressure --y contacts_per_area --y mean_contact_area --err contacts_per_area=contacts_per_area_se \
	  --err mean_contact_area=mean_contact_area_se --log-x --log-y -o $(FIG)/fig9 --x-label "p̄ ($(PU); ḡ = $(SLOPE))" \
	  --err-label "± 1 s.e. over $(words $(SEEDS)) seeds" \
	  --y-label "contacts per area (1/a²)" --y-label "mean contact area (a²)" --legend lower-right \
	  --title "Fig. 9: number and size of contacts, GFMD ($(words $(SEEDS)) seeds) against GW, qs/ql = $(QS)"
	$(BIN)/plot-figure lines --input "GFMD H=0.3 ($(words $(SEEDS)) seeds)=$(KB)/fig9/pressure-dist-H0.3.csv" \
	  --curve "Persson=$(BUILD)/models/pressure-dist-H$(call MODEL_TAG,0.3).csv" --x p --y density_nominal \
	  --err density_nominal=density_nominal_se -o $(FIG)/fig9-pressure --legend upper-right --x-label "p ($(PU))" \
	  --err-label "± 1 s.e. over $(words $(SEEDS)) seeds (per bin)" \
	  --title "Fig. 9b: pressure distribution at p̄ = $(P_FIG9), H = 0.3, qs/ql = $(QS)" \
	  --y-label "P(p), per unit pressure (∫ P dp = A_real / A0)"
fig8: $(FIG)/fig8.png
fig9: $(FIG)/fig9.png

fig1: $(FIG)/fig1.png
fig2: $(FIG)/fig2.png
fig3: $(FIG)/fig3.png
fig4: $(FIG)/fig4.png
fig5: $(FIG)/fig5.png
fig6: $(FIG)/fig6.png
fig7: $(FIG)/fig7.png

paper-check: $(KB)/fig2/crossover.csv $(KB)/fig3/crossover.csv $(KB)/fig6/widths.csv \
             $(foreach h,0.3 0.8,$(KB)/fig8/gfmd-H$(h).csv $(KB)/fig9/gfmd-H$(h).csv $(BUILD)/models/H$(call MODEL_TAG,$(h)).csv) \
             $(foreach p,$(P_FIG7),$(KB)/fig7/estimators-p$(p).csv) | $(TOOLS)
	@scripts/paper-check.sh "$(SLOPE)" "$(N)" "$(QS)" $(KB)/fig2/crossover.csv $(KB)/fig3/crossover.csv \
	  $(KB)/fig8/gfmd-H0.3.csv $(BUILD)/models/H$(call MODEL_TAG,0.3).csv $(KB)/fig6/widths.csv \
	  $(foreach p,$(P_FIG7),$(p)=$(KB)/fig7/estimators-p$(p).csv)
	@scripts/model-check.sh $(KB)/fig8 $(KB)/fig9 $(BUILD)/models $(call MODEL_TAG,0.3) $(call MODEL_TAG,0.8)

# --- one surface refined (Figs. 10 and 11, not in the paper: its criterion and its prediction)
# The same surface (nested generation: a seed is one surface at every resolution) solved at
# q_a/q_s = CONV_RATIOS over SEEDS and at CONV_FINE_RATIOS over CONV_FINE_SEEDS, q_s/q_l =
# CONV_QS, for H = 0.3 and 0.8 at the loads CONV_LOADS. Per run: summary, totals, Hertz fraction
# and P(p) in units of its mean contact pressure p_c in bins of CONV_PMAX/CONV_BINS p_c; per H and
# load, convergence-table's tables (mean and 95 % interval over the seeds, per-seed rows, P(p),
# where each quantity settles). Fig. 11 is the same for H = 0.3 at q_s/q_l = DECADES_QS.
CONV_LOADS ?= 0.002 0.006
CONV_FINE_RATIOS ?=
CONV_FINE_SEEDS ?= $(firstword $(SEEDS))
CONV_BINS ?= 250
CONV_PMAX ?= 5
DECADES_LOAD ?= 0.002
DECADES_FINE_RATIOS ?=
DECADES_FINE_SEEDS ?= $(firstword $(SEEDS))
DECADES_SEEDS ?= $(SEEDS)
$(KB)/run/%/pressure-dist-pc.csv: $(KB)/run/%/labels.npy | $(TOOLS)
	$(RUN) $(BIN)/cluster-stats $< $(@D)/pressure.npy --pressure-dist $@ --pressure-unit contact \
	  --bins $(CONV_BINS) --pressure-max $(CONV_PMAX)
# RATIO:SEED=RUN of H $(1), load $(2), q_s/q_l $(3), ratios $(4), seeds $(5).
refined_runs = $(foreach r,$(4),$(foreach s,$(5),$(r):$(s)=$(call run_s,$(1),$(shell echo $$(($(r)*$(3)))),$(3),$(2),$(s))))
refined_files = $(foreach x,$(1),$(addprefix $(lastword $(subst =, ,$(x)))/,summary.csv totals.csv hertz.csv pressure-dist-pc.csv))
# $(1) table prefix, $(2) H, $(3) load, $(4) q_s/q_l, $(5) ratios, $(6) seeds, $(7) fine ratios, $(8) fine seeds.
define refined_table
$(1)_RUNS := $(call refined_runs,$(2),$(3),$(4),$(5),$(6)) $(call refined_runs,$(2),$(3),$(4),$(7),$(8))
$(1).csv $(1)-per-seed.csv $(1)-pressure-dist.csv $(1)-settled.csv &: $$(call refined_files,$$($(1)_RUNS)) $(SEEDS_STAMP) | $(TOOLS)
	@mkdir -p $$(@D)
	$(BIN)/convergence-table $$($(1)_RUNS) -o $(1).csv --per-seed $(1)-per-seed.csv \
	  --pressure-dist $(1)-pressure-dist.csv --settled $(1)-settled.csv
endef
$(foreach h,0.3 0.8,$(foreach p,$(CONV_LOADS),$(eval $(call refined_table,$(KB)/fig10/H$(h)-p$(p),$(h),$(p),$(CONV_QS),$(CONV_RATIOS),$(SEEDS),$(CONV_FINE_RATIOS),$(CONV_FINE_SEEDS)))))
$(eval $(call refined_table,$(KB)/fig11/H0.3-p$(DECADES_LOAD),0.3,$(DECADES_LOAD),$(DECADES_QS),$(DECADES_RATIOS),$(DECADES_SEEDS),$(DECADES_FINE_RATIOS),$(DECADES_FINE_SEEDS)))

# The Hertzian share's panels and P(p) in units of the mean contact pressure (Figs. 10 and 11).
hertz_labels = --y-label "A_Hertzian / A_real, cluster estimator" --y-label "A_Hertzian / A_real, binned estimator" \
  --y-label "A_Hertzian / A_real, split estimator"
pc_label := p / p_c (p_c = p̄ A0/A_real: mean contact pressure)
pdist_label := P(p) p_c, per unit p/p_c (∫ = 1 over A_real)
FIG10_TABLES := $(foreach h,0.3 0.8,$(foreach p,$(CONV_LOADS),$(KB)/fig10/H$(h)-p$(p).csv))
fig10_inputs = $(foreach h,0.3 0.8,$(foreach p,$(CONV_LOADS),--input "H = $(h), p̄ = $(p)=$(KB)/fig10/H$(h)-p$(p).csv"))
fig10_err = --err-label "± 1 s.e. over the seeds"
fig10_title = $(1) (q_s/q_l = $(CONV_QS), $(words $(SEEDS)) seeds$(if $(CONV_FINE_RATIOS),$(comma) $(words $(CONV_FINE_SEEDS)) at $(CONV_FINE_RATIOS)))
$(FIG)/fig10.png: $(FIG10_TABLES) | $(TOOLS)
	@mkdir -p $(@D)
	$(BIN)/plot-figure lines $(fig10_inputs) --x qa_over_qs --y area_fraction --y kappa --y clusters \
	  --err area_fraction=area_fraction_se --err kappa=kappa_se --err clusters=clusters_se \
	  --log-x --join --legend upper-right $(fig10_err) -o $(FIG)/fig10 --title "$(call fig10_title,Fig. 10: one surface per seed refined; ± s.e.)" \
	  --x-label "q_a / q_s" --y-label "A_real / A0" --y-label "κ = (A/A0) E'ḡ / p̄" --y-label "clusters in the box L²"
	$(BIN)/plot-figure lines $(fig10_inputs) --x qa_over_qs --y hertz_fraction_cluster --y hertz_fraction_binned \
	  --y hertz_fraction_split --err hertz_fraction_cluster=hertz_fraction_cluster_se \
	  --err hertz_fraction_binned=hertz_fraction_binned_se --err hertz_fraction_split=hertz_fraction_split_se \
	  --log-x --join --legend upper-right $(fig10_err) -o $(FIG)/fig10-hertz --title "$(call fig10_title,Fig. 10b: Hertzian share)" \
	  --x-label "q_a / q_s" $(hertz_labels)
	$(BIN)/plot-figure lines $(fig10_inputs) --x qa_over_qs --y p_density_at_zero --y area_share_below --y l1_to_coarser \
	  --err p_density_at_zero=p_density_at_zero_se --err area_share_below=area_share_below_se --err l1_to_coarser=l1_to_coarser_se \
	  --log-x --join --legend upper-right $(fig10_err) -o $(FIG)/fig10-small-p --title "$(call fig10_title,Fig. 10c: the small-p end of P(p))" \
	  --x-label "q_a / q_s" --y-label "P(0) p_c, per unit p / p_c (line fitted below 0.2 p_c)" --y-label "share of A_real below 0.1 p_c" \
	  --y-label "∫|P − P(q_a/2)| dp"
	$(foreach h,0.3 0.8,$(BIN)/plot-figure lines --input "=$(KB)/fig10/H$(h)-p$(firstword $(CONV_LOADS))-pressure-dist.csv" \
	  --group qa_over_qs --group-label q_a/q_s --x p --y density --join --legend upper-right -o $(FIG)/fig10-pressure-H$(h) \
	  --title "$(call fig10_title,Fig. 10d: P(p)$(comma) H = $(h)$(comma) p̄ = $(firstword $(CONV_LOADS)))" \
	  --x-label "$(pc_label)" --y-label "$(pdist_label)" &&) true
	$(foreach t,$(FIG10_TABLES),cp $(t) $(FIG)/fig10-$(notdir $(t)) && cp $(t:.csv=-settled.csv) $(FIG)/fig10-$(notdir $(t:.csv=-settled.csv)) &&) true
fig10 convergence: $(FIG)/fig10.png

FIG11_TABLE := $(KB)/fig11/H0.3-p$(DECADES_LOAD)
fig11_series := GFMD, H = 0.3, p̄ = $(DECADES_LOAD)
fig11_title = $(1) (H = 0.3, q_s/q_l = $(DECADES_QS), p̄ = $(DECADES_LOAD), $(words $(DECADES_SEEDS)) seeds$(if $(DECADES_FINE_RATIOS),$(comma) $(words $(DECADES_FINE_SEEDS)) at $(DECADES_FINE_RATIOS)))
$(FIG)/fig11.png: $(FIG11_TABLE).csv | $(TOOLS)
	@mkdir -p $(@D)
	$(BIN)/plot-figure lines --input "$(fig11_series)=$<" --x qa_over_qs --y hertz_fraction_cluster --y hertz_fraction_binned --y hertz_fraction_split \
	  --err hertz_fraction_cluster=hertz_fraction_cluster_se --err hertz_fraction_binned=hertz_fraction_binned_se \
	  --err hertz_fraction_split=hertz_fraction_split_se --log-x --join --legend upper-right $(fig10_err) -o $(FIG)/fig11 \
	  --title "$(call fig11_title,Fig. 11: Hertzian share)" --x-label "q_a / q_s" $(hertz_labels)
	$(BIN)/plot-figure lines --input "$(fig11_series)=$<" --x qa_over_qs --y area_fraction --y p_density_at_zero --y area_share_below \
	  --err area_fraction=area_fraction_se --err p_density_at_zero=p_density_at_zero_se --err area_share_below=area_share_below_se \
	  --log-x --join --legend upper-right $(fig10_err) -o $(FIG)/fig11-area --title "$(call fig11_title,Fig. 11b: area$(comma) small-p end of P(p))" \
	  --x-label "q_a / q_s" --y-label "A_real / A0" --y-label "P(0) p_c, per unit p / p_c (line fitted below 0.2 p_c)" --y-label "share of A_real below 0.1 p_c"
	$(BIN)/plot-figure lines --input "=$(FIG11_TABLE)-pressure-dist.csv" --group qa_over_qs --group-label q_a/q_s --x p --y density --join \
	  --legend upper-right -o $(FIG)/fig11-pressure --title "$(call fig11_title,Fig. 11c: P(p))" \
	  --x-label "$(pc_label)" --y-label "$(pdist_label)"
	cp $< $(FIG)/fig11-table.csv && cp $(FIG11_TABLE)-settled.csv $(FIG)/fig11-settled.csv
fig11 decades: $(FIG)/fig11.png

# --- solver studies ------------------------------------------------------------------------
# Error against run time: every solver to tolerances 1e-2 … 1e-10 on the ERROR_N grids against a
# cg reference at 1e-13, and one surface on grids coarsened from ERROR_FINEST.
$(KB)/study/error-vs-time.csv: | $(TOOLS)
	@mkdir -p $(@D)
	$(RUN) $(BIN)/gfmd-study error-vs-time $(if $(filter-out continuum,$(KERNEL)),--kernel $(KERNEL)) --n $(ERROR_N) --finest $(ERROR_FINEST) -o $@

define error_plot
$(FIG)/error-vs-time$(1).png: $(KB)/study/error-vs-time.csv | $(TOOLS)
	@mkdir -p $$(@D)
	$(BIN)/plot-figure lines --input "=$$<" --where kind=$(2) $(6) --x seconds --y $(3) \
	  --log-x --log-y --join -o $(FIG)/error-vs-time$(1) --data $(KB)/study/error-vs-time$(1)-plotted.csv \
	  --title "$(4)" --x-label "wall-clock seconds (2 cores)" --y-label "$(5)"
endef
$(eval $(call error_plot,,convergence,pressure_error,Solver convergence: pressure error against run time,‖p − p_ref‖ / ‖p_ref‖,--group solver --group n))
$(eval $(call error_plot,-area,convergence,area_error,Solver convergence: contact-area error against run time,|A − A_ref| / A_ref,--group solver --group n))
$(eval $(call error_plot,-residual,convergence,residual,Solver convergence: residual against run time,residual,--group solver --group n))
$(eval $(call error_plot,-discretisation,discretisation,area_error,Discretisation: A_real/A0 against the finest grid (points: n = 64 … 512),|A − A_finest| / A_finest,--group solver))

$(FIG)/error-vs-time.csv: $(KB)/study/error-vs-time.csv
	@mkdir -p $(@D)
	cp $< $@
error-vs-time: $(FIG)/error-vs-time.csv $(FIG)/error-vs-time.png $(FIG)/error-vs-time-area.png $(FIG)/error-vs-time-residual.png $(FIG)/error-vs-time-discretisation.png
	@column -s, -t $(FIG)/error-vs-time.csv 2>/dev/null || cat $(FIG)/error-vs-time.csv

# The stability table always reruns (it is a check); exit 1 if a case fails.
stability: | $(TOOLS)
	@mkdir -p $(FIG)
	$(RUN) $(BIN)/gfmd-study stability $(if $(filter-out continuum,$(KERNEL)),--kernel $(KERNEL)) --n $(STABILITY_N) -o $(FIG)/stability.csv

# --- adhesion: a sphere against JKR, DMT and Maugis–Dugdale; a random surface ---------------
# A paraboloid of radius ADH_RADIUS apex up on an ADH_N² periodic cell (lattice units, E' = 8/3)
# with the Dugdale law (work ADH_WORK) at each Maugis parameter of ADH_LAMBDAS (the range
# ρ = 2W/λ (R/(πWK²))^{1/3}, K = 4E'/3, computed here), along one approach path from ADH_DMIN up
# to ADH_DMAX and back in steps of ADH_DSTEP (gfmd-relax --approach d1,d2,…: each step starts
# from the one before, so loading and unloading follow their own branches). The defaults put
# Maugis' unit of length (πWR²/K)^{1/3} at 20 nodes and of approach (π²W²R/K²)^{1/3} at 2.
# gfmd-study adhesion-reduce turns path.csv into F/(πWR) and δ in that unit (the approach of
# the isolated sphere: the cell's plus the images' 3.9002649 F/(πE'L)); the theories come from
# gfmd-study adhesion-theory. A random surface (H = 0.8, q_s = ADH_RANDOM_QS, rms slope SLOPE,
# seed SEED) with the exponential law is loaded from ADH_RANDOM_DMIN to ADH_RANDOM_DMAX and back.
# `make adhesion` writes $(FIG)/adhesion-sphere-lambda<λ>.{png,svg,csv} and
# $(FIG)/adhesion-pull-off.csv (the least force of each path beside Maugis–Dugdale's pull-off);
# `make adhesion-random` writes $(FIG)/adhesion-random.{png,svg,csv}.
ADH_N ?= 256
ADH_RADIUS ?= 200
ADH_WORK ?= 0.226
ADH_LAMBDAS ?= 0.3 1
ADH_DMIN ?= -4.5
ADH_DMAX ?= 8
ADH_DSTEP ?= 0.25
ADH_TOL ?= 1e-8
ADH_RANDOM_QS ?= 16
ADH_RANDOM_WORK ?= 0.002
ADH_RANDOM_RANGE ?= 0.1
ADH_RANDOM_DMIN ?= -0.2
ADH_RANDOM_DMAX ?= 1
ADH_RANDOM_DSTEP ?= 0.05
ADH := $(BUILD)/adhesion
ADH_SPHERE := $(ADH)/sphere-N$(ADH_N)-R$(ADH_RADIUS)
adh_range = $(shell awk 'BEGIN { pi = atan2(0, -1); k = 4 * 8 / 9; \
  printf "%.6g", 2 * $(ADH_WORK) / $(1) * ($(ADH_RADIUS) / (pi * $(ADH_WORK) * k * k)) ^ (1 / 3) }')
# A path there and back: $(1) to $(2) in steps of $(3), then back to $(1), comma separated.
adh_path = $(shell seq -s, $(1) $(3) $(2)),$(shell seq -s, $(2) -$(3) $(1))
ADH_THEORY := $(ADH)/theory
ADH_RANDOM_SURF := $(BUILD)/surf/$(call surf,0.8,$(ADH_N),$(ADH_RANDOM_QS)).npy
ADH_RANDOM_RUN := $(ADH)/random-$(call surf,0.8,$(ADH_N),$(ADH_RANDOM_QS))-W$(ADH_RANDOM_WORK)-r$(ADH_RANDOM_RANGE)-tol$(ADH_TOL)

adhesion: $(foreach l,$(ADH_LAMBDAS),$(FIG)/adhesion-sphere-lambda$(l).png) $(FIG)/adhesion-pull-off.csv \
  $(FIG)/adhesion-random.png
	@column -s, -t $(FIG)/adhesion-pull-off.csv 2>/dev/null || cat $(FIG)/adhesion-pull-off.csv
# The random surface's path there and back alone.
adhesion-random: $(FIG)/adhesion-random.png

$(ADH_SPHERE).npy: | $(TOOLS)
	@mkdir -p $(@D)
	$(RUN) $(BIN)/gfmd-study paraboloid --n $(ADH_N) --radius $(ADH_RADIUS) -o $@
$(ADH_SPHERE)-W$(ADH_WORK)-tol$(ADH_TOL)-lambda%/path.csv: $(ADH_SPHERE).npy | $(TOOLS)
	@mkdir -p $(@D)
	$(RUN) $(BIN)/gfmd-relax $< --approach=$(call adh_path,$(ADH_DMIN),$(ADH_DMAX),$(ADH_DSTEP)) \
	  --adhesion dugdale --work $(ADH_WORK) --range $(call adh_range,$*) --tol $(ADH_TOL) -q -o $(@D)
$(ADH_SPHERE)-W$(ADH_WORK)-tol$(ADH_TOL)-lambda%/reduced.csv: $(ADH_SPHERE)-W$(ADH_WORK)-tol$(ADH_TOL)-lambda%/path.csv | $(TOOLS)
	$(BIN)/gfmd-study adhesion-reduce $< --radius $(ADH_RADIUS) --work $(ADH_WORK) --cell $(ADH_N) -o $@
$(ADH_THEORY)/%.csv: | $(TOOLS)
	@mkdir -p $(@D)
	$(BIN)/gfmd-study adhesion-theory $(if $(filter md-%,$*),--model maugis-dugdale --lambda $(patsubst md-%,%,$*),--model $*) --radius-max 2.4 -o $@
$(ADH_THEORY)/pull-off.csv: | $(TOOLS)
	@mkdir -p $(@D)
	$(BIN)/gfmd-study adhesion-pull-off --lambda $(subst $(space),$(comma),$(ADH_LAMBDAS)) -o $@
$(FIG)/adhesion-sphere-lambda%.png: $(ADH_SPHERE)-W$(ADH_WORK)-tol$(ADH_TOL)-lambda%/reduced.csv $(ADH_THEORY)/jkr.csv $(ADH_THEORY)/dmt.csv \
  $(ADH_THEORY)/md-%.csv | $(TOOLS)
	@mkdir -p $(@D)
	$(BIN)/plot-figure lines --input "GFMD $(ADH_N)² (loading, unloading)=$<" --join \
	  --curve "JKR=$(ADH_THEORY)/jkr.csv" --curve "DMT=$(ADH_THEORY)/dmt.csv" \
	  --curve "Maugis–Dugdale λ = $*=$(ADH_THEORY)/md-$*.csv" --x approach --y force --legend upper-left \
	  --title "Sphere, Dugdale law, λ = $*: force against approach" \
	  --x-label "approach δ / (π²W²R/K²)^(1/3), K = 4E'/3" --y-label "force F / (πWR)" -o $(FIG)/adhesion-sphere-lambda$*
$(FIG)/adhesion-pull-off.csv: $(foreach l,$(ADH_LAMBDAS),$(ADH_SPHERE)-W$(ADH_WORK)-tol$(ADH_TOL)-lambda$(l)/reduced.csv) $(ADH_THEORY)/pull-off.csv
	@mkdir -p $(@D)
	@{ echo "lambda,range,gfmd_pull_off,maugis_dugdale_pull_off,relative_difference"; \
	  $(foreach l,$(ADH_LAMBDAS),awk -F, -v l=$(l) -v r=$(call adh_range,$(l)) \
	    'NR == FNR && FNR > 1 && $$1 == l { md = $$2 } NR > FNR && FNR > 1 && (m == "" || $$3 < m) { m = $$3 } \
	     END { printf "%s,%s,%.6g,%.6g,%.3g\n", l, r, m, md, (m - md) / -md }' \
	    $(ADH_THEORY)/pull-off.csv $(ADH_SPHERE)-W$(ADH_WORK)-tol$(ADH_TOL)-lambda$(l)/reduced.csv;) } > $@.tmp && mv $@.tmp $@
$(ADH_RANDOM_RUN)/path.csv: $(ADH_RANDOM_SURF) | $(TOOLS)
	@mkdir -p $(@D)
	$(RUN) $(BIN)/gfmd-relax $< --approach=$(call adh_path,$(ADH_RANDOM_DMIN),$(ADH_RANDOM_DMAX),$(ADH_RANDOM_DSTEP)) \
	  --adhesion exp --work $(ADH_RANDOM_WORK) --range $(ADH_RANDOM_RANGE) --tol $(ADH_TOL) -q -o $(@D)
$(FIG)/adhesion-random.png: $(ADH_RANDOM_RUN)/path.csv | $(TOOLS)
	@mkdir -p $(@D)
	$(BIN)/plot-figure lines --input "GFMD $(ADH_N)² (loading, unloading)=$<" --join \
	  --x approach --y mean_pressure --y repulsive_fraction --y attractive_fraction --legend upper-left \
	  --title "Random surface (H = 0.8, q_s = $(ADH_RANDOM_QS), ḡ = $(SLOPE)), exponential law W = $(ADH_RANDOM_WORK), ρ = $(ADH_RANDOM_RANGE)" \
	  --x-label "approach d (lattice units a)" --y-label "mean pressure p̄ (lattice units, E' = 8/3)" \
	  --y-label "repulsive area A_rep / A0" --y-label "attractive area A_att / A0" -o $(FIG)/adhesion-random

# --- adhesion-refine: the sphere's pull-off at one λ as the grid is refined --------------------
# The sphere of `make adhesion` (R = 200, W = 0.226, E' = 8/3) with the Dugdale law at
# ADH_REFINE_LAMBDA, with every length scaled by s for each s of ADH_REFINE_SCALES: a cell of
# ADH_REFINE_CELL·s nodes, R = 200 s, W = 0.226 s (the range ρ follows), the same continuum
# problem on a grid of spacing 1/s. λ, a/L and the problem in Maugis' units stay fixed while
# Maugis' length (20 s nodes) and the cohesive zone grow in nodes. The default cell of 128 s
# nodes holds the contact at a/L = 0.17 at pull-off at λ = 3 (for λ ≤ 1 the attraction reaches
# further: ADH_REFINE_CELL=256). One unloading path per s, in
# the cell's approach in Maugis' unit (2 s lattice units) from ADH_REFINE_DTOP down to
# ADH_REFINE_DBOT in steps of ADH_REFINE_DSTEP. Writes $(FIG)/adhesion-refine-lambda<λ>.csv: per
# s the grid, the least force along the path (πWR), Maugis–Dugdale's pull-off, their relative
# difference, and at the least force the contact radius a and the cohesive zone c − a in nodes
# (from the repulsive area πa² and the attractive area π(c² − a²)). data/adhesion/README.md
# says how the committed data/adhesion/pull-off.csv came from this target (s = 4 is 512², about
# 45 CPU-seconds; ADH_REFINE_SCALES=8 ADH_REFINE_DBOT=-0.3 is 1024², about 200).
ADH_REFINE_LAMBDA ?= 3
ADH_REFINE_SCALES ?= 0.5 1 2 4
ADH_REFINE_CELL ?= 128
ADH_REFINE_DTOP ?= 0.1
ADH_REFINE_DBOT ?= -0.5
ADH_REFINE_DSTEP ?= 0.025
ADH_REFINE := $(ADH)/refine-lambda$(ADH_REFINE_LAMBDA)-cell$(ADH_REFINE_CELL)-d$(ADH_REFINE_DTOP)$(ADH_REFINE_DBOT)-step$(ADH_REFINE_DSTEP)-tol$(ADH_TOL)
# The grid, radius, work, range and approach unit at scale $(1).
adh_refine_n = $(shell awk 'BEGIN { printf "%d", $(ADH_REFINE_CELL) * $(1) }')
adh_refine_r = $(shell awk 'BEGIN { printf "%.10g", 200 * $(1) }')
adh_refine_w = $(shell awk 'BEGIN { printf "%.10g", 0.226 * $(1) }')
adh_refine_rho = $(shell awk -v w=$(call adh_refine_w,$(1)) -v r=$(call adh_refine_r,$(1)) 'BEGIN { \
  pi = atan2(0, -1); k = 4 * 8 / 9; printf "%.10g", 2 * w / $(ADH_REFINE_LAMBDA) * (r / (pi * w * k * k)) ^ (1 / 3) }')
adh_refine_path = $(shell awk -v w=$(call adh_refine_w,$(1)) -v r=$(call adh_refine_r,$(1)) 'BEGIN { \
  pi = atan2(0, -1); k = 4 * 8 / 9; u = (pi * pi * w * w * r / (k * k)) ^ (1 / 3); s = ""; \
  for (d = $(ADH_REFINE_DTOP); d > $(ADH_REFINE_DBOT) - 1e-9; d -= $(ADH_REFINE_DSTEP)) \
    s = s (s == "" ? "" : ",") sprintf("%.6g", d * u); print s }')

adhesion-refine: $(FIG)/adhesion-refine-lambda$(ADH_REFINE_LAMBDA).csv
	@column -s, -t $< 2>/dev/null || cat $<

$(ADH_REFINE)/s%/sphere.npy: | $(TOOLS)
	@mkdir -p $(@D)
	$(RUN) $(BIN)/gfmd-study paraboloid --n $(call adh_refine_n,$*) --radius $(call adh_refine_r,$*) -o $@
$(ADH_REFINE)/s%/path.csv: $(ADH_REFINE)/s%/sphere.npy | $(TOOLS)
	$(RUN) $(BIN)/gfmd-relax $< --approach=$(call adh_refine_path,$*) --adhesion dugdale \
	  --work $(call adh_refine_w,$*) --range $(call adh_refine_rho,$*) --tol $(ADH_TOL) -q -o $(@D)/run
	cp $(@D)/run/path.csv $@
$(ADH_REFINE)/s%/reduced.csv: $(ADH_REFINE)/s%/path.csv | $(TOOLS)
	$(BIN)/gfmd-study adhesion-reduce $< --radius $(call adh_refine_r,$*) --work $(call adh_refine_w,$*) \
	  --cell $(call adh_refine_n,$*) -o $@
$(ADH_REFINE)/pull-off.csv: | $(TOOLS)
	@mkdir -p $(@D)
	$(BIN)/gfmd-study adhesion-pull-off --lambda $(ADH_REFINE_LAMBDA) -o $@
# The least force's row of reduced.csv beside the same step's areas in path.csv, per scale;
# Maugis–Dugdale's zone c − a = (m − 1)a at its pull-off, m = sec θ from Maugis' equation for
# θ (bisection), in nodes.
$(FIG)/adhesion-refine-lambda$(ADH_REFINE_LAMBDA).csv: $(foreach s,$(ADH_REFINE_SCALES),$(ADH_REFINE)/s$(s)/reduced.csv) \
  $(ADH_REFINE)/pull-off.csv
	@mkdir -p $(@D)
	@{ echo "lambda,scale,n,radius,work,range,step,maugis_length_nodes,gfmd_pull_off,maugis_dugdale_pull_off,relative_difference,contact_radius_nodes,zone_nodes,maugis_dugdale_zone_nodes"; \
	  $(foreach s,$(ADH_REFINE_SCALES),awk -F, -v l=$(ADH_REFINE_LAMBDA) -v s=$(s) -v n=$(call adh_refine_n,$(s)) \
	    -v r=$(call adh_refine_r,$(s)) -v w=$(call adh_refine_w,$(s)) -v rho=$(call adh_refine_rho,$(s)) -v st=$(ADH_REFINE_DSTEP) \
	    'FILENAME ~ /pull-off/ { if (FNR == 2) { md = $$2; ma = $$3 }; next } \
	     FILENAME ~ /path.csv/ { if (FNR > 1) { rep[$$1] = $$4; att[$$1] = $$5 }; next } \
	     FNR > 1 && (m == "" || $$3 < m) { m = $$3; k = $$1 } \
	     END { pi = atan2(0, -1); a = sqrt(rep[k] / pi) * n; c = sqrt((rep[k] + att[k]) / pi) * n; \
	       len = (pi * w * r * r / (4 * 8 / 9)) ^ (1 / 3); lo = 0; hi = pi / 2; \
	       for (i = 0; i < 100; i++) { t = (lo + hi) / 2; sec = 1 / cos(t); tn = sin(t) * sec; \
	         f = l * ma * ma / 2 * (tn + (sec * sec - 2) * t) + 4 * l * l * ma / 3 * (tn * t - sec + 1) - 1; \
	         if (f < 0) lo = t; else hi = t } \
	       printf "%s,%s,%d,%s,%s,%s,%s,%.4g,%.6g,%.6g,%.3g,%.4g,%.3g,%.3g\n", l, s, n, r, w, rho, st, len, m, md, \
	         (m - md) / -md, a, c - a, (1 / cos((lo + hi) / 2) - 1) * ma * len }' \
	    $(ADH_REFINE)/pull-off.csv $(ADH_REFINE)/s$(s)/path.csv $(ADH_REFINE)/s$(s)/reduced.csv;) } > $@.tmp && mv $@.tmp $@

# --- a measured surface through the whole chain ---------------------------------------------
# make measured FILE=scan.x3p [PRESSURE=Pa] [MODULUS=Pa] [DETREND=plane] [TIP_RADIUS=m] [LOWPASS=m]
# [IMPORT_FLAGS="--format text --skip-header 3 --pixel-size 0.5 --unit um"]: import (undefined
# points filled, trend removed; scan lines aligned only if IMPORT_FLAGS says so, e.g.
# "--align-rows median", which import-surface's warning on scan-line offsets names; filtered at
# the tip's reliability cutoff with TIP_RADIUS, or below LOWPASS), relax on a free boundary,
# label without wrap-around, cluster table, Hertz fraction (too few clusters is reported, not
# fatal), a map of the clusters, and a short table of the results and the band they rest on.
# The user's values reach the recipes only through the environment ("$$MEASURED_FILE", …),
# never as shell text, and a value make itself would expand ($) is refused. The build folder
# and the figure are named by a hash of every value the result depends on.
PRESSURE ?= 1e6
MODULUS ?= 1e11
DETREND ?= plane
IMPORT_FLAGS ?=
TIP_RADIUS ?=
LOWPASS ?=
# Formats of scanning-probe (AFM, STM) instruments, whose maps hold scales the tip cannot resolve.
AFM_FORMATS := nanoscope ibw mi nid wsxm jpk park gwy bcr
ifneq ($(filter measured,$(MAKECMDGOALS)),)
lparen := (
rparen := )
$(foreach v,FILE PRESSURE MODULUS DETREND IMPORT_FLAGS TIP_RADIUS LOWPASS TOL,$(if $(findstring $$,$(value $(v))),\
  $(error make measured: $(v) holds a '$$', which make would expand: refused)))
$(if $(value FILE),,$(error make measured: give FILE=path/to/measurement))
$(if $(filter-out 1,$(words $(value FILE))),$(error make measured: FILE holds a space, which make cannot take in a file name: rename or link the file))
$(foreach c,: ; | $(lparen) $(rparen) * ? [ ] $(comma),$(if $(findstring $(c),$(value FILE)),\
  $(error make measured: FILE holds '$(c)', which make cannot take in a file name: rename or link the file)))
export MEASURED_FILE := $(value FILE)
export MEASURED_PRESSURE := $(value PRESSURE)
export MEASURED_MODULUS := $(value MODULUS)
export MEASURED_DETREND := $(value DETREND)
export MEASURED_FLAGS := $(value IMPORT_FLAGS)
export MEASURED_TIP_RADIUS := $(value TIP_RADIUS)
export MEASURED_LOWPASS := $(value LOWPASS)
export MEASURED_TOL := $(value TOL)
export MEASURED_AFM_FORMATS := $(AFM_FORMATS)
export MEASURED_TITLE := $(notdir $(value FILE)): contact at $(value PRESSURE) Pa, E' = $(value MODULUS) Pa
# The keys: written by make's own file function (no shell sees the values), then hashed.
$(shell mkdir -p $(BUILD)/measured)
$(file >$(BUILD)/measured/.import-key,file=$(abspath $(value FILE)) detrend=$(value DETREND) flags=$(value IMPORT_FLAGS) tip_radius=$(value TIP_RADIUS) lowpass=$(value LOWPASS))
$(file >$(BUILD)/measured/.run-key,pressure=$(value PRESSURE) modulus=$(value MODULUS) tol=$(value TOL))
$(file >$(BUILD)/measured/.name,$(basename $(notdir $(value FILE))))
MKEY := $(shell sha256sum < $(BUILD)/measured/.import-key | cut -c1-12)
RKEY := $(shell sha256sum < $(BUILD)/measured/.run-key | cut -c1-8)
MNAME := $(shell tr -c '[:alnum:]._\n-' '_' < $(BUILD)/measured/.name)
endif
MDIR := $(BUILD)/measured/$(MNAME)-$(MKEY)
MRUN := $(MDIR)/run-$(RKEY)
MFIG := $(FIG)/measured-$(MNAME)-$(MKEY)-$(RKEY)
measured: $(MFIG).png
	@scripts/measured-summary.sh $(MDIR) $(MRUN) $(MFIG).png
$(MDIR)/surf.npy: $(FILE) | $(TOOLS)
	@mkdir -p $(@D)
	set -f; $(RUN) $(BIN)/import-surface -o $@ --fill --detrend "$$MEASURED_DETREND" $$MEASURED_FLAGS \
	  $(if $(value LOWPASS),--lowpass "$$MEASURED_LOWPASS") $(if $(value TIP_RADIUS),--tip-radius "$$MEASURED_TIP_RADIUS" --reliable-only) \
	  -- "$$MEASURED_FILE"
$(MRUN)/pressure.npy: $(MDIR)/surf.npy | $(TOOLS)
	$(RUN) $(BIN)/gfmd-relax $< --boundary free --pressure "$$MEASURED_PRESSURE" --modulus "$$MEASURED_MODULUS" \
	  --tol "$$MEASURED_TOL" -o $(@D) -q
$(MRUN)/labels.npy: $(MRUN)/pressure.npy | $(TOOLS)
	$(RUN) $(BIN)/hk-label $< --open -o $@
$(MRUN)/clusters.csv: $(MRUN)/labels.npy | $(TOOLS)
	$(RUN) $(BIN)/cluster-stats $< $(MRUN)/pressure.npy --heights $(MDIR)/surf.npy -o $@
$(MRUN)/hertz.csv: $(MRUN)/clusters.csv | $(TOOLS)
	@$(BIN)/hertz-fraction $< -o $@ 2>$(@D)/hertz.log || : > $@
$(MFIG).png: $(MRUN)/clusters.csv $(MRUN)/hertz.csv | $(TOOLS)
	@mkdir -p $(@D)
	$(BIN)/plot-figure map --heights $(MDIR)/surf.npy --labels $(MRUN)/labels.npy -o $(MFIG) --title "$$MEASURED_TITLE"

# --- tests, gates, manual -----------------------------------------------------------------
# `make test`: the gates, then every test of the workspace, the MPI tests where `mpirun` is on
# the PATH and the Python module's tests where python3 can make a venv. Everything compiles
# once, in the `fast` profile (full optimisation, no LTO): the MPI build shares the compiled
# dependencies through cargo's build folder, and the Python module compiles only pyo3, numpy
# and itself on top. The last line tallies every suite's result lines, so that the total is
# the closing line. One test file after an edit: docs/pipeline.md#tests.
TEST_PROFILE ?= fast
TARGET_DIR := $(or $(CARGO_TARGET_DIR),$(CURDIR)/target)
# cargo-nextest runs the tests of every binary side by side, so that the long ones (the pipeline,
# the readers' fuzzing, the stability study) share the cores instead of queueing; the
# documentation's example runs beside it. Without nextest, `cargo test` runs them all.
NEXTEST := $(shell cargo nextest --version >/dev/null 2>&1 && echo yes)
ifeq ($(NEXTEST),yes)
RUN_TESTS = cargo nextest run --cargo-profile $(TEST_PROFILE) $(RUST_PACKAGES) --no-fail-fast \
  && cargo test --profile $(TEST_PROFILE) $(RUST_PACKAGES) --doc
else
RUN_TESTS = cargo test --profile $(TEST_PROFILE) $(RUST_PACKAGES) --no-fail-fast
endif
# The Python module is built by maturin alone (test-python), with pyo3's extension-module
# feature: built here too, pyo3 would compile twice.
RUST_PACKAGES := --workspace --exclude gfmd-py
# .ci/run installs Open MPI while the rest compiles and runs, and holds this file until it is done.
MPI_PENDING := $(BUILD)/mpi-install.pending
test: lint
	cargo build --profile $(TEST_PROFILE) $(RUST_PACKAGES) --quiet
	@mkdir -p $(BUILD)
	@set -o pipefail; ( $(RUN_TESTS) ) 2>&1 | tee $(BUILD)/test.log
	@while [ -e $(MPI_PENDING) ]; do sleep 2; done
	@if command -v mpirun >/dev/null; then set -o pipefail; $(MAKE) --no-print-directory test-mpi 2>&1 | tee -a $(BUILD)/test.log; \
	  else echo "MPI tests skipped: no mpirun (apt-get install libopenmpi-dev openmpi-bin libclang-dev)"; fi
	@if $(PYTHON) -m venv --help >/dev/null 2>&1; then set -o pipefail; $(MAKE) --no-print-directory test-python 2>&1 | tee -a $(BUILD)/test.log; \
	  else echo "Python tests skipped: $(PYTHON) cannot make a venv"; fi
	@awk -f scripts/test-tally.awk $(BUILD)/test.log

# The MPI build: the two tools that run on ranks, gfmd-relax and gen-surface, with `--features
# mpi` and without the others (`--no-default-features` leaves out the feature all-tools that
# they require, crates/cli/Cargo.toml), in a target folder of their own so that the default
# build never needs an MPI library and the two builds' binaries never replace each other; the
# dependencies they share compile once, in the default target's build folder. Run them with
# `mpirun -np R $(MPI_BIN)/gfmd-relax …`.
MPI_TARGET ?= target/mpi
MPI_FEATURES := --no-default-features --features mpi
MPI_BIN := $(MPI_TARGET)/release
SHARED_BUILD := --config 'build.build-dir="$(TARGET_DIR)"' --target-dir $(MPI_TARGET)
mpi:
	cargo build --release -p gfmd-cli $(MPI_FEATURES) $(SHARED_BUILD) --bin gfmd-relax --bin gen-surface
	@echo "MPI tools: $(MPI_BIN)/gfmd-relax $(MPI_BIN)/gen-surface"

# Clippy over what the feature changes: the two libraries' MPI code, the two tools that run on
# ranks and the MPI tests (the other tools' code is the same with and without it, and `make lint`
# has checked it). Open MPI refuses to run as root without the two variables (CI machines run as
# root).
MPI_CLIPPY_TARGETS := -p gfmd -p gfmd-cli --no-default-features --features gfmd-cli/mpi --lib --bin gfmd-relax --bin gen-surface \
  --test mpi
test-mpi:
	cargo clippy --profile $(TEST_PROFILE) $(MPI_CLIPPY_TARGETS) --quiet -- -D warnings
	OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 \
	  cargo test --profile $(TEST_PROFILE) -p gfmd-cli $(MPI_FEATURES) $(SHARED_BUILD) --test mpi

# The Python module: a venv of its own with maturin, pytest and numpy from PyPI, the module
# built into it by `maturin develop` with the test profile and the workspace's target folder
# (so only pyo3, numpy and the module itself are compiled beyond the tools), and pytest over
# tests/python, which compares every function with the tools in $(GFMD_BIN).
PY_VENV ?= $(BUILD)/venv
PYTHON ?= python3
GFMD_BIN ?= target/$(TEST_PROFILE)
test-python:
	cargo build --profile $(TEST_PROFILE) -p gfmd-cli --bins --quiet
	test -x $(PY_VENV)/bin/python || $(PYTHON) -m venv $(PY_VENV)
	$(PY_VENV)/bin/pip install --quiet --disable-pip-version-check maturin pytest numpy
	VIRTUAL_ENV=$(abspath $(PY_VENV)) $(PY_VENV)/bin/maturin develop --profile $(TEST_PROFILE) --quiet
	GFMD_BIN=$(abspath $(GFMD_BIN)) $(PY_VENV)/bin/python -m pytest -q tests/python

# The gates: formatting, clippy with every warning an error (missing docs of the libraries
# included), and the libraries' rustdoc with broken links an error; in the tests' profile, so
# that the build scripts and procedural macros they compile serve the tests' build too.
lint:
	cargo fmt --all --check
	cargo clippy --profile $(TEST_PROFILE) --workspace --all-targets --quiet -- -D warnings
	RUSTDOCFLAGS="-D warnings" cargo doc --profile $(TEST_PROFILE) -p gfmd -p gfmd-import --no-deps --quiet

# The tables in docs/ marked `<!-- table: FILE … -->` remade from their CSVs (`make test`
# fails while one differs).
docs:
	GFMD_UPDATE_DOCS=1 cargo test --profile $(TEST_PROFILE) -p gfmd-cli --test tools docs:: --quiet

# A man page per tool (and per subcommand) from its command-line definition.
MAN ?= man
man: $(TOOLS)
	@mkdir -p $(MAN)
	@for t in $(TOOLS); do GFMD_MAN_DIR=$(MAN) $$t || exit 1; done
	@ls $(MAN)

# The solver table (bccg and cg, 256² … BENCH_MAX², 5 % and 15 % contact), then every solver on the
# 1024² problem with the FFT floor, and the labelling throughput.
BENCH_MAX ?= 2048
bench: $(TOOLS)
	$(BIN)/gfmd-bench --table --table-max $(BENCH_MAX)
	$(BIN)/gfmd-bench --n 1024 --all-solvers --label-n 4096
	$(BIN)/gfmd-bench --parts 2048 --repeat 3
	$(BIN)/gfmd-bench --fresh-memory 512 --repeat 3

clean:
	rm -rf $(BUILD) $(FIG)
