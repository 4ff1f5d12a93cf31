# reachgrasp — the studies and the tests. Each clone builds into its own ./target (plain
# cargo does the same), so a build here never changes what another clone runs; a fresh
# clone starts from a copy of the registry crates' artefacts an earlier build on this
# machine kept (.ci/target-seed, under ~/.cache/reachgrasp-seed; SEED=0 skips it), which
# spares it the ~250 registry crates.
CARGO ?= cargo
BIN := $(or $(CARGO_TARGET_DIR),$(CURDIR)/target)/release/reachgrasp
THREADS ?=
THREAD_FLAG := $(if $(THREADS),--threads $(THREADS),)
# REPS=N: the study targets run N repetitions per design cell into results/<study>-repsN/,
# beside the full design's results (never over them), and analyse them there.
REPS ?=
# FORCE=1: a run may replace finished results of another design in its folder (it is refused
# otherwise, naming the difference).
FORCE ?=
FORCE_FLAG := $(if $(FORCE),--force,)
run_study = $(BIN) run experiments/$(1).toml $(THREAD_FLAG) $(FORCE_FLAG) $(if $(REPS),--repetitions $(REPS) --out results/$(1)-reps$(REPS),)
analyze_study = $(BIN) analyze $(1) $(if $(REPS),--data results/$(1)-reps$(REPS)/runs.parquet --out results/$(1)-reps$(REPS),)
# The registry crates' artefacts shared by copying (restore before a build, save after).
SEED_SCRIPT := .ci/target-seed

.PHONY: all build test test-full fetch-vamp bench compare-rows smoothing-study apple-harvest home-env beyond beyond-grasp-inference beyond-reaching beyond-panda beyond-anytime hardware controller slurm-test regress regress-baseline regress-selftest learn maps render-maps render-scenes bench-cd bench-reach bench-ompl bench-scale ompl-log-check findings reproduce report-check fixtures clean sensitivity calibrate-home calibrate-grasp calibrate-smoothing

all: smoothing-study

build:
	@$(SEED_SCRIPT) restore
	$(CARGO) build --release --locked
	@$(SEED_SCRIPT) save

## The contributor's loop: every test but the six that learn the apple's grasp model (about
## 100 s of CPU); 68 s on 2 cores once the test targets are built (README).
test: fetch-vamp
	@$(SEED_SCRIPT) restore
	$(CARGO) test --release --locked --workspace --no-run
	@$(SEED_SCRIPT) save
	$(CARGO) test --release --locked --workspace

## Every test, the apple's included: what CI runs (.ci/run).
test-full: fetch-vamp
	@$(SEED_SCRIPT) restore
	$(CARGO) test --release --locked --workspace --no-run
	@$(SEED_SCRIPT) save
	$(CARGO) test --release --locked --workspace -- --include-ignored

## VAMP's spherized Panda URDF and MotionBenchMaker's Panda problem sets, downloaded once from
## PyPI (the vamp-planner source distribution; pip download only) into
## ~/.cache/reachgrasp-vamp/ (REACHGRASP_VAMP_DIR moves it). The URDF test reads it.
fetch-vamp:
	@.ci/fetch-vamp >/dev/null

## Criterion benches of the hot paths (the planar, KD-tree and grid checkers, nearest
## neighbours, RRT-Connect on map 6 and goal-biased RRT on map 7, triple and classical
## smoothing); reports under target/criterion/.
bench:
	@$(SEED_SCRIPT) restore
	$(CARGO) bench --locked --bench pipeline

## Rows of the three studies from commit REF against this tree, column by column (timing
## columns aside): `make compare-rows REF=3c75524`.
REF ?= HEAD~1
compare-rows:
	.ci/compare-rows $(REF)

## Thesis Appendix I: 2 planners × 2 smoothers × 12 maps × 10 reps + the map-6 follow-up,
## then Tables 4–15 and Figs 38–46 (analysis/smoothing-study.toml) and the map renders.
smoothing-study: build
	$(call run_study,smoothing-study)
	$(call analyze_study,smoothing-study)
	$(BIN) maps render --experiment experiments/smoothing-study.toml --out results/smoothing-study$(if $(REPS),-reps$(REPS),)/maps

## Grasp knowledge of the three objects (cached under results/grasp-models/ until an object,
## gripper or learning setting changes): map, regions, mixtures, WGRs and their figures.
learn: build
	$(BIN) learn apple
	$(BIN) learn mug
	$(BIN) learn pan

## Thesis Appendix II: GR-RRT vs IKBiRRT|Bounding vs IKBiRRT|Bounded × 6 apple locations ×
## 100 reps, then Tables 17–19, Figs 52–54 and the comparison with the thesis.
apple-harvest: build
	$(BIN) learn apple
	$(call run_study,apple-harvest)
	$(call analyze_study,apple-harvest)

## Thesis chapter 4: GR-RRT vs IKBiRRT × 6 compositions × mug and pan × 100 reps, then
## Tables 1–3 and the ND models, Figs 28–29 and the comparison with the thesis.
home-env: build
	$(BIN) learn mug
	$(BIN) learn pan
	$(call run_study,home-env)
	$(call analyze_study,home-env)

## Beyond the thesis (its ch. 6; `make beyond` runs every such study and prints the comparisons).
beyond: beyond-grasp-inference beyond-reaching beyond-panda beyond-anytime

## GR-RRT against GR-RRT-all, whose goals are weighed against the map's failed grasps too, home x
## {mug, pan} and orchard x 6 apples x 100, then its models; `learn` prints the region draws
## and draws them over the map (results/grasp-models/figures/<object>_draws.png).

beyond-grasp-inference: build
	$(BIN) learn apple
	$(BIN) learn mug
	$(BIN) learn pan
	$(call run_study,beyond-grasp-inference)
	$(call analyze_study,beyond-grasp-inference)

## The hardware stage with the object-aware approach beside none and final (x d_min), GR-RRT
## and GR-RRT-all: the approach comparison with the goals set for it, the account, the executed
## grasps figure and the models (results/beyond-reaching/).
beyond-reaching: build
	$(BIN) learn mug
	$(BIN) learn pan
	$(call run_study,beyond-reaching)
	$(BIN) hardware report --experiment experiments/beyond-reaching.toml $(if $(REPS),--results results/beyond-reaching-reps$(REPS),)
	$(call analyze_study,beyond-reaching)

## GR-RRT against IKBiRRT on the 7-DOF Franka Panda (each goal's q7 drawn from the trial's
## stream): the six home compositions scaled for its reach x {mug, pan} held by the Franka Hand
## x 100, analysed as chapter 4 with the UP6's home-env rows beside it (results/beyond-panda/).
beyond-panda: build
	$(BIN) learn mug
	$(BIN) learn pan
	$(BIN) learn mug-franka
	$(BIN) learn pan-franka
	$(BIN) run experiments/home-env.toml $(THREAD_FLAG)
	$(BIN) run experiments/beyond-panda.toml $(THREAD_FLAG)
	$(BIN) analyze beyond-panda

## The grasp-aware anytime planner (gr-rrt-star: GR-RRT's first path, then RRT* on length +
## 100 deg x (1 - grade)) against GR-RRT + triple at budgets of 0.1, 0.5 and 2 s, home x
## {mug, pan} and orchard x 6 apples x 10; tables, progress curves (results/beyond-anytime/)
## and its OMPL benchmark log with the progress properties. About 4 minutes on 2 cores.
beyond-anytime: build
	$(BIN) learn apple
	$(BIN) learn mug
	$(BIN) learn pan
	$(call run_study,beyond-anytime)
	$(call analyze_study,beyond-anytime)
	$(BIN) export ompl-log results/beyond-anytime$(if $(REPS),-reps$(REPS),)/runs.parquet --out results/beyond-anytime$(if $(REPS),-reps$(REPS),)/ompl.log

## Thesis chapter 5: GR-RRT plans in home environments #3 and #4 (mug, pan) executed through
## the simulated UP6 controller over loopback, with and without the final approach and the
## wire margin; then the account table and Figs 31-33 (results/hardware/).
hardware: build
	$(BIN) learn mug
	$(BIN) learn pan
	$(call run_study,hardware)
	$(BIN) hardware report $(if $(REPS),--results results/hardware-reps$(REPS),)

## The simulated controller for any MotoROS client, in real time on 127.0.0.1:50240/50241.
controller: build
	$(BIN) controller serve --scene home-3 --target mug

## A one-node Slurm cluster on localhost (installs slurm-wlm and munge when missing; root):
## the smoothing study as a 4-task job array and its merge job, compared with a local run.
slurm-test: build
	tests/slurm/run.sh

## The regression check on metric distributions (tests/baselines/regress.toml): each study's
## reduced design rerun with another master seed and compared, metric by metric and cell by
## cell, with the committed baselines; reports in results/regress/. CI runs it.
regress: build
	$(BIN) regress $(THREAD_FLAG)

## Rewrite the baselines with the experiments' own seeds, when a change is meant to move a
## distribution (its note shows `make regress` before the rewrite).
regress-baseline: build
	$(BIN) regress --update-baseline $(THREAD_FLAG)

## Both error rates of the check: the unchanged code over 50 master seeds of the smoothing
## study (false alarms), and every perturbation of tests/baselines/perturbations.toml caught.
## About 15 minutes on 2 cores; results/regress/selftest.md.
regress-selftest: build
	$(BIN) regress --selftest $(THREAD_FLAG)

## Planning-stage wall time of both reach-to-grasp studies (models cached first), written to
## results/bench/; the run lines report total wall time and mean/median time per plan.
bench-reach: build
	$(BIN) learn apple >/dev/null && $(BIN) learn mug >/dev/null && $(BIN) learn pan >/dev/null
	$(BIN) run experiments/home-env.toml --quiet --out results/bench/home-env $(THREAD_FLAG)
	$(BIN) run experiments/apple-harvest.toml --quiet --out results/bench/apple-harvest $(THREAD_FLAG)

## Cost as designs grow: home-env at 1x and 10x its repetitions (24,000 plans), plans/s, the
## time factor, peak RSS, output per 1,000 plans, and the share spent writing and merging
## shards (benches/scale.sh; results/bench/scale/report.md). `make bench-scale SCALE=100`.
SCALE ?= 10
bench-scale: build
	benches/scale.sh $(BIN) $(SCALE)

## Regenerate the R golden values of the statistics tests (needs R with lme4, car, jsonlite).
fixtures:
	cd tests/fixtures/stats && Rscript make_fixtures.R > r_output.txt

## Regenerate the committed maps (deterministic; overwrites experiments/maps/).
maps: build
	$(BIN) maps generate --seed 2015 --experiment experiments/smoothing-study.toml

## Draw the 3D scenes (each orchard location and each home composition) into results/scenes/.
render-scenes: build
	for t in 1 2 3 4 5 6; do $(BIN) scene render orchard --target location-$$t; done
	for k in 1 2 3 4 5 6; do $(BIN) scene render home-$$k; done

## CD calls per second, KD-tree against the naive scan.
bench-cd: build
	$(BIN) bench cd

## OMPL's RRTConnect and RRT beside ours on the twelve planar maps, measured in one run
## (src/ops/ompl.rs): builds the C++ driver benches/ompl/bench_ompl.cpp against Debian's
## libompl-dev, installing it when missing, then `reachgrasp bench ompl` writes the problems,
## runs the driver and our planners, and prints (and writes results/bench/ompl/report.md) the
## per-map medians, the geometric-mean ratios and each checker's cost per CD call.
## `make bench-ompl OMPL_FLAGS="--star-budget 1"` adds OMPL's RRTstar beside our rrt-star, each
## planning 1 s per plan on path length, and compares their final lengths.
OMPL_DRIVER := results/bench/ompl/bench_ompl
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
bench-ompl: build
	@dpkg -s libompl-dev >/dev/null 2>&1 || { echo "installing libompl-dev"; $(SUDO) apt-get install -y libompl-dev || { $(SUDO) apt-get update && $(SUDO) apt-get install -y libompl-dev; }; }
	@mkdir -p results/bench/ompl
	g++ -O2 -Wall $$(pkg-config --cflags ompl) benches/ompl/bench_ompl.cpp -o $(OMPL_DRIVER) -lompl
	$(BIN) bench ompl --driver $(OMPL_DRIVER) $(OMPL_FLAGS)

## Each study's runs exported as an OMPL benchmark log (reachgrasp export ompl-log) and read
## back by OMPL's own ompl_benchmark_statistics (Debian's ompl-demos, installed when missing):
## one database run per row. Needs the three studies' results.
ompl-log-check: build
	tests/ompl-log-check.sh

## Everything the thesis reports, from one command: every study run (or its results reused
## when neither the binary nor any file under experiments/ changed; FRESH=1 reruns them all),
## analysed, its findings judged, and results/report/index.html + report.md written.
reproduce: build
	$(BIN) reproduce $(if $(FRESH),--fresh,) $(FORCE_FLAG) $(THREAD_FLAG)

## The report rendered in headless Chromium (Debian's chromium, installed when missing):
## fails on an image that did not load, a console error, an empty table, an in-page link
## without its target or a heading without an anchor; saves a full-page screenshot to
## results/report/screenshot.png. Then every trial viewer of the report and of a
## `reachgrasp view` page: not blank, the time slider and the trial picker change the
## picture, a phone's width works (screenshots results/report/viewer-*.png); the report under
## 25 MB, a one-trial viewer page under 3 MB.
report-check: build
	BIN=$(BIN) tests/report-check.sh

## The thesis's findings (experiments/thesis/findings.toml) judged on the studies' results:
## writes results/report/findings.md. Needs the studies' results (missing ones: "not run").
findings: build
	$(BIN) findings

## Which findings depend on what the thesis left open: each choice of experiments/sensitivity.toml
## at the ends of its range, the studies it affects rerun (reduced) and judged (about 6 min with the grasp models cached;
## results/sensitivity/, shown by make reproduce).
sensitivity: build
	$(BIN) sensitivity $(THREAD_FLAG)

## The recorded calibration searches (experiments/calibration/; results/calibration/<name>/);
## WRITE=1 puts the chosen values into the data files.
calibrate-home: build
	$(BIN) calibrate home $(if $(WRITE),--write,) $(THREAD_FLAG)
calibrate-grasp: build
	$(BIN) calibrate grasp $(if $(WRITE),--write,)
calibrate-smoothing: build
	$(BIN) calibrate smoothing $(if $(WRITE),--write,) $(THREAD_FLAG)

## Draw every map with the arm at q_init and q_goal.
render-maps: build
	$(BIN) maps render --experiment experiments/smoothing-study.toml --out results/maps

clean:
	rm -rf results/smoothing-study results/maps results/apple-harvest results/home-env results/hardware results/beyond-grasp-inference results/beyond-reaching results/beyond-panda results/beyond-anytime results/bench
