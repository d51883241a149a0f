# DexDrummer set-up: `make demo` runs the main job on its defaults, `make test` runs the tests.
# Both create .venv in the checkout and install into it when pyproject.toml or setup.py changed (idempotent).
# `make test-slurm` runs the SLURM sweep test on a one-node cluster of this machine (about 4 min).

PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# Installed first, only when no torch is in the venv yet. On this project's machines the pinned
# release is a CPU wheel on local disk; elsewhere PyPI's wheel for the same pin (CUDA on Linux).
# Override it, e.g. `make TORCH_SPEC='torch==2.13.0 --index-url https://download.pytorch.org/whl/cu128'`.
TORCH_SPEC ?= torch==2.13.0
PYTEST_ARGS ?= -n 2
EGL_PACKAGES := libegl1 libegl-mesa0 libgl1-mesa-dri
# The sound of a performance (played.wav, video.mp4's track): FluidSynth and a small GM soundfont.
# Without recommends: fluidsynth recommends qt6 and a desktop's audio stack, none of it needed here.
AUDIO_PACKAGES := fluidsynth timgm6mb-soundfont
BROWSER_PACKAGES := chromium

.PHONY: install demo test test-fast test-slurm sysdeps clean

install: $(STAMP) sysdeps

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

$(STAMP): pyproject.toml setup.py | $(BIN)/python
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -c "import torch" 2>/dev/null || $(BIN)/python -m pip install --quiet $(TORCH_SPEC)
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	touch $(STAMP)

# Offscreen rendering (MUJOCO_GL=egl) needs Mesa's EGL, a performance's sound FluidSynth and a GM
# soundfont, the test of report.html a headless Chromium. Each is installed when missing and we
# are root; otherwise one line says what to install.
sysdeps:
	@if ! ldconfig -p 2>/dev/null | grep -q libEGL_mesa; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	    echo "installing $(EGL_PACKAGES) for offscreen rendering"; \
	    (apt-get install -y -qq $(EGL_PACKAGES) >/dev/null 2>&1 || \
	     (apt-get update -qq >/dev/null 2>&1 && apt-get install -y -qq $(EGL_PACKAGES) >/dev/null)); \
	  else \
	    echo "warning: offscreen rendering needs $(EGL_PACKAGES) (install them as root)"; \
	  fi; \
	fi
	@if ! command -v fluidsynth >/dev/null || [ ! -e /usr/share/sounds/sf2/TimGM6mb.sf2 -a ! -e /usr/share/sounds/sf2/default-GM.sf2 ]; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	    echo "installing $(AUDIO_PACKAGES) for the sound of performances"; \
	    (apt-get install -y -qq --no-install-recommends $(AUDIO_PACKAGES) >/dev/null 2>&1 || \
	     (apt-get update -qq >/dev/null 2>&1 && apt-get install -y -qq --no-install-recommends $(AUDIO_PACKAGES) >/dev/null)); \
	  else \
	    echo "warning: the sound of performances needs $(AUDIO_PACKAGES) (install them as root); videos stay silent"; \
	  fi; \
	fi
	@if ! command -v chromium >/dev/null && ! command -v chromium-browser >/dev/null; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	    echo "installing $(BROWSER_PACKAGES) for the test that opens report.html in a headless browser"; \
	    (apt-get install -y -qq --no-install-recommends $(BROWSER_PACKAGES) >/dev/null 2>&1 || \
	     (apt-get update -qq >/dev/null 2>&1 && apt-get install -y -qq --no-install-recommends $(BROWSER_PACKAGES) >/dev/null)); \
	  else \
	    echo "warning: the test of report.html needs $(BROWSER_PACKAGES) (install it as root); that test fails without it"; \
	  fi; \
	fi

# The main job on its defaults: an Easy song performed by the planner, written to runs/demo.
demo: install
	MUJOCO_GL=egl $(BIN)/dexdrummer play out=runs/demo

test: install
	MUJOCO_GL=egl $(BIN)/python -m pytest $(PYTEST_ARGS)

test-fast: install
	MUJOCO_GL=egl $(BIN)/python -m pytest $(PYTEST_ARGS) -m "not slow"

# A sweep through hydra's submitit SLURM launcher on a real scheduler: scripts/slurm/local_cluster.sh
# installs (root, apt) and starts slurmctld, slurmd and munged on this machine, the test cancels a
# job mid-run and relaunches the sweep; the cluster is stopped afterwards unless it was already up.
# Its key lines: runs/test-slurm.log.
SLURM_CLUSTER := scripts/slurm/local_cluster.sh
test-slurm: install
	@up=0; $(SLURM_CLUSTER) status >/dev/null 2>&1 && up=1; \
	$(SLURM_CLUSTER) start || exit 1; \
	mkdir -p runs; rm -f runs/test-slurm.log; \
	eval "$$($(SLURM_CLUSTER) env)"; \
	DEXDRUMMER_SLURM_TEST_LOG=runs/test-slurm.log MUJOCO_GL=egl $(BIN)/python -m pytest -m slurm -p no:xdist -s tests/test_slurm.py; \
	rc=$$?; [ $$up = 1 ] || $(SLURM_CLUSTER) stop; exit $$rc

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis
