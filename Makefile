# One command per job: `make test`, `make figures`, `make check`, `make bench`, `make slips`.
# Every target installs what is missing first (scripts/install-deps.sh) and configures CMake.

BUILD      ?= build
SANITIZE   ?= build-sanitize
JOBS       ?= $(shell nproc 2>/dev/null || echo 2)
RESULTS    := $(BUILD)/results
FIGURES    := $(BUILD)/figures
GNUPLOT    := gnuplot -e "results='$(RESULTS)'; figures='$(FIGURES)'"
# Ninja keeps both cores busy (make waits for a whole library before compiling what uses it);
# make when Ninja is missing. Only a new build folder gets it: an existing one keeps its generator.
GENERATOR  ?= $(if $(shell command -v ninja 2>/dev/null),Ninja,Unix Makefiles)
generator   = $(if $(wildcard $(1)/CMakeCache.txt),,-G "$(GENERATOR)")

.PHONY: all deps configure build test test-sanitize figures check bench bench-peer clean \
        model gains fig2 fig3 fig5 fig6 fig7 compare slips scoreboard docs-tables format report

all: build

deps:
	@scripts/install-deps.sh

$(BUILD)/CMakeCache.txt: | deps
	cmake -S . -B $(BUILD) $(call generator,$(BUILD)) -DCMAKE_BUILD_TYPE=Release

configure: deps
	cmake -S . -B $(BUILD) $(call generator,$(BUILD)) -DCMAKE_BUILD_TYPE=Release

build: deps $(BUILD)/CMakeCache.txt
	cmake --build $(BUILD) -j $(JOBS)

# A failing run ends with the output of each failing test again, and keeps CTest's logs under
# $(BUILD)/Testing/failed-<time>/ (tests/print_failed_tests.sh).
FAILED_TESTS = { status=$$?; $(CURDIR)/tests/print_failed_tests.sh $(abspath $(1)); exit $$status; }

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS) || $(call FAILED_TESTS,$(BUILD))

# The same tests under AddressSanitizer and UndefinedBehaviorSanitizer, in a build of their own.
test-sanitize: deps
	cmake -S . -B $(SANITIZE) $(call generator,$(SANITIZE)) -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g1" -DCTOL_SANITIZE=ON \
	      -DCTOL_BUILD_BENCHMARKS=OFF
	cmake --build $(SANITIZE) -j $(JOBS)
	cd $(SANITIZE) && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
	      ctest --output-on-failure -j $(JOBS) || $(call FAILED_TESTS,$(SANITIZE))

# ---- experiments: data first, then the gnuplot script -----------------------------------------
model: build
	$(BUILD)/model

gains: build
	$(BUILD)/gains

fig2: build
	$(BUILD)/fig2
	$(GNUPLOT) paper_figures/fig2.gp

fig3: build
	$(BUILD)/fig2
	$(GNUPLOT) paper_figures/fig3.gp

fig5: build
	$(BUILD)/fig5
	$(GNUPLOT) paper_figures/fig5.gp

fig6: build
	$(BUILD)/fig6
	$(GNUPLOT) paper_figures/fig6.gp

fig7: build
	$(BUILD)/fig6
	$(GNUPLOT) paper_figures/fig7.gp

# The method comparison (docs/method-comparison.md): data, figure and table.
compare: build
	$(BUILD)/compare
	$(GNUPLOT) paper_figures/compare.gp

# Every scenario with every registered controller, judged by the scenario's specification
# (docs/scoreboard.md): results.csv/.json, table.md and the figure.
scoreboard: build
	$(BUILD)/scoreboard --scenario-folder scenarios --out $(RESULTS)/scoreboard
	$(GNUPLOT) paper_figures/scoreboard.gp

# The paper's printed equations on the controller side, the true plant (docs/printed-equations.md):
# data, the figure of the Fig 6 errors nearest the paper, and the table.
slips: build
	$(BUILD)/slips
	$(GNUPLOT) paper_figures/slips.gp

# The docs' copies of the generated tables (scripts/docs-tables.py): running a program writes its
# table under build/results/ only; this target runs the programs and pastes their tables into the
# pages. CTest's docs_tables and docs_tables.scoreboard check that the pages hold what the
# programs write.
DOCS_TABLES := $(shell scripts/docs-tables.py list | cut -d' ' -f1)

docs-tables: $(DOCS_TABLES)
	scripts/docs-tables.py refresh $(RESULTS) $(DOCS_TABLES)

FIGURE_PROGRAMS := $(filter $(patsubst paper_figures/%.gp,%,$(wildcard paper_figures/fig*.gp)),fig2 fig5 fig6)

figures: build
	@for program in $(FIGURE_PROGRAMS); do echo "== $$program"; $(BUILD)/$$program || exit 1; done
	@for script in paper_figures/fig*.gp; do echo "== $$script"; $(GNUPLOT) $$script || exit 1; done
	@ls -1 $(FIGURES)

check: build
	@for program in model gains $(FIGURE_PROGRAMS) slips; do $(BUILD)/$$program > /dev/null || exit 1; done
	$(BUILD)/check --paper paper_figures/paper_values.json --results $(RESULTS)

# Google Benchmark timings (repetitions interleaved at random, medians), then the work-precision
# data and diagram (build/figures/work_precision.png, .svg).
BENCH_FLAGS ?= --benchmark_repetitions=5 --benchmark_enable_random_interleaving=true \
               --benchmark_report_aggregates_only=true --benchmark_min_time=0.2

# The timed programs run on one CPU (BENCH_CPU, `taskset`): on a shared virtual machine the CPUs'
# speeds can differ by a third, so a process moved between them, or the two sides of the SciPy
# comparison run on different ones, would mix those speeds into one table. The batch on every
# core runs unpinned, into bench_all_cores.json.
# The default is the first CPU this process may run on ("pid N's current affinity list: 0,1").
BENCH_CPU ?= $(shell taskset -pc $$$$ 2>/dev/null | sed 's/.*: *//; s/[-,].*//')
PIN := $(if $(and $(BENCH_CPU),$(shell command -v taskset)),taskset -c $(BENCH_CPU),)

bench: build
	@mkdir -p $(RESULTS) $(FIGURES)
	@uptime
	$(PIN) $(BUILD)/ctol_bench --benchmark_filter=-BM_NoeBatch/all_cores $(BENCH_FLAGS) \
	  --benchmark_out=$(RESULTS)/bench.json --benchmark_out_format=json
	$(BUILD)/ctol_bench --benchmark_filter=BM_NoeBatch/all_cores $(BENCH_FLAGS) \
	  --benchmark_out=$(RESULTS)/bench_all_cores.json --benchmark_out_format=json
	$(PIN) $(BUILD)/ctol_work_precision $(RESULTS) 5
	$(GNUPLOT) bench/work_precision.gp
	@uptime

# The SciPy peer (Debian python3-scipy, installed only for this target) against the suite, both
# measured in this one run: build/results/bench_peer.json.
PEER_FILTER := ^(BM_ControlTransform|BM_CareLqr4x4|BM_StableInversionNoe|BM_FeedbackOnlyRun120s|BM_FeedbackOnlyRun120sMethod/(dop853|verner7)_equal_accuracy|BM_FeedbackOnlyTrajectory120s/verner7_equal_accuracy)$$

bench-peer: build
	@scripts/install-peer-deps.sh
	@mkdir -p $(RESULTS)/peer
	@uptime
	$(BUILD)/ctol_peer_values $(RESULTS)/peer
	$(PIN) $(BUILD)/ctol_bench --benchmark_filter='$(PEER_FILTER)' $(BENCH_FLAGS) \
	  --benchmark_out=$(RESULTS)/peer/bench_cpp.json --benchmark_out_format=json
	$(PIN) /usr/bin/python3 bench/peer/peer.py --inputs $(RESULTS)/peer/peer_inputs.json \
	  --reference $(RESULTS)/peer/peer_reference_feedback_only.csv \
	  --cpp $(RESULTS)/peer/bench_cpp.json --out $(RESULTS)/bench_peer.json \
	  --cpp-bench $(BUILD)/ctol_bench
	@uptime

format:
	clang-format -i core/include/ctol/*.hpp core/include/ctol/*/*.hpp core/src/*/*.hpp core/src/*/*.cpp \
	  experiments/*.cpp experiments/*.hpp tests/*.cpp $(wildcard tests/*.hpp) tests/consumer/*.cpp \
	  $(wildcard bench/*.cpp bench/*.hpp bench/peer/*.cpp) apps/*.cpp examples/*/*.cpp \
	  $(wildcard python/*.cpp python/*.hpp)

clean:
	rm -rf $(BUILD) $(SANITIZE)

# ---- studies at scale (docs/studies.md): sweeps on every core, in shards, over MPI ----
.PHONY: envelope robustness turbulence

envelope: build
	$(BUILD)/envelope
	$(BUILD)/envelope --inversion picard_then_collocation --out $(RESULTS)/envelope_collocation
	$(GNUPLOT) paper_figures/envelope.gp

robustness: build
	$(BUILD)/robustness
	$(GNUPLOT) paper_figures/robustness.gp

# How much preview the feedforward needs (docs/studies.md, Preview): data, figure and table.
.PHONY: preview
preview: build
	$(BUILD)/preview
	$(GNUPLOT) paper_figures/preview.gp

# The nonlinear MPC against its horizon and beside every method (docs/mpc.md).
.PHONY: mpc
mpc: build
	$(BUILD)/mpc
	$(GNUPLOT) paper_figures/mpc.gp

turbulence: build
	$(BUILD)/turbulence
	$(GNUPLOT) paper_figures/turbulence.gp

# The aircraft (docs/aircraft.md): every shipped aircraft's trim and modes beside the published
# ones, the paper's constants and zero dynamics, and every method on each aircraft's Fig 6 NOE.
.PHONY: aircraft
aircraft: build
	$(BUILD)/aircraft
	$(GNUPLOT) paper_figures/aircraft.gp

# Iterative learning control against the trial number (docs/iterative-learning.md): data, figure
# and table.
.PHONY: ilc
ilc: build
	$(BUILD)/ilc
	$(GNUPLOT) paper_figures/ilc.gp

# Falsification (docs/falsification.md): every problem of scenarios/falsification/ x every
# controller but the preview one x every falsifier, repeated from seeds, and the brute-force
# grids; results in $(RESULTS)/falsification, then the figures. FALSIFY_FLAGS pass options on,
# e.g. make falsify FALSIFY_FLAGS="--budget 100".
.PHONY: falsify
FALSIFY_FLAGS ?=

falsify: build
	$(BUILD)/falsify $(FALSIFY_FLAGS)
	$(GNUPLOT) paper_figures/falsification_convergence.gp
	$(GNUPLOT) paper_figures/falsification_rates.gp

# ---- the report (docs/report.md): every figure, table and verdict on one page ----------------
# Runs the target of each section whose results are missing (not bench or falsify), then
# writes $(BUILD)/report/index.html. REPORT_FLAGS=--no-run: only what is there, in seconds.
REPORT_FLAGS ?=

report:
	/usr/bin/python3 scripts/report.py --build $(BUILD) $(REPORT_FLAGS)
