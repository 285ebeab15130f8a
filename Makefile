# vision_motion: `make demo` and `make test` set everything up on a fresh machine.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp
PYTEST_ARGS ?=

.PHONY: all install demo test test-all bench paper clean

all: test

$(STAMP): pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	@touch $(STAMP)

# The kernels compiled ahead of time (vision_motion/_aot_build, numba.pycc): commands that use them skip importing
# numba. Rebuilt when a kernel source changes; a failed build is a warning, not an error (numba's JIT runs the
# kernels instead, as on a fresh clone before the build).
AOT_STAMP := $(VENV)/.aot-stamp
AOT_SOURCES := $(wildcard vision_motion/*/_kernel.py) vision_motion/weights.py vision_motion/_aot.py

$(AOT_STAMP): $(STAMP) $(AOT_SOURCES)
	@echo "building the ahead-of-time kernels (python -m vision_motion._aot build; a few minutes)"
	@$(PY) -m vision_motion._aot build --quiet || \
	  echo "WARNING: the ahead-of-time kernel build failed; numba compiles the kernels on first use instead"
	@touch $(AOT_STAMP)

SETUP := $(STAMP) $(AOT_STAMP)

install: $(SETUP)

demo: $(SETUP)
	$(VENV)/bin/vision-motion demo

# The representative subset (everything but tests marked slow); pytest's exit
# code 5 ("no tests collected") is reported but not a failure, any other is.
test: $(SETUP)
	@$(PY) -m pytest -m "not slow" $(PYTEST_ARGS); rc=$$?; \
	  if [ $$rc -eq 5 ]; then echo "pytest collected no tests"; exit 0; fi; exit $$rc

test-all: $(SETUP)
	$(PY) -m pytest $(PYTEST_ARGS)

# The benchmark scripts in their quick modes (a few minutes in all), each writing
# its table to reports/bench_*; run a script without the quick flag for the full figures.
bench: $(SETUP)
	$(PY) scripts/bench_startup.py --repeat 3
	$(PY) scripts/bench_correspondence.py --quick
	$(PY) scripts/bench_recognition.py --quick
	$(PY) scripts/bench_tracking.py --quick
	$(PY) scripts/bench_patterns.py --quick
	$(PY) scripts/bench_symmetry.py --quick --part synthetic
	$(PY) scripts/bench_batch.py --clips 4

# The paper's figures and Table I in their quick modes (about 90 s in all when the machine is idle, most of it
# rendering and tracking the clips of Figs. 10 and 12), each writing its JSON and PNG to
# reports/<name>; run a script without --quick for the figures the README quotes.
PAPER := fig4_correspondence fig5_limp_warp table1_naturalness fig8_weights fig9_classification \
         fig10_video_classification fig11_view_angles fig12_direction fig13_march_degree

paper: $(SETUP)
	@for name in $(PAPER); do echo "== scripts/paper/$$name.py --quick"; \
	  $(PY) scripts/paper/$$name.py --quick || exit 1; done

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache vision_motion/_aot_build
