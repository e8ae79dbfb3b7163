# rynn: the two commands a newcomer needs are `make demo` and `make test`; each runs `make setup` first.
SHELL := /bin/bash
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
DEB_PACKAGES := libavdevice59 libegl1 libegl-mesa0 libgl1-mesa-dri
export MUJOCO_GL ?= egl
export HF_HUB_OFFLINE := 1
export TOKENIZERS_PARALLELISM := false

# A Python >= 3.12 interpreter: $(PYTHON) if given, else the first 3.12+ found on PATH or under pyenv.
find_python = $(shell for p in $(PYTHON) python3.13 python3.12 python3 $$HOME/.pyenv/versions/3.1[2-9]*/bin/python3 /usr/local/bin/python3.1[2-9] /usr/bin/python3.1[2-9]; do \
	command -v $$p >/dev/null 2>&1 && $$p -c 'import sys; sys.exit(sys.version_info < (3, 12))' 2>/dev/null && { echo $$p; break; }; done)

.PHONY: setup system-deps test test-fast demo bench gpu-check clean

setup: $(STAMP)

system-deps:
	@missing=""; for p in $(DEB_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
		if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
			echo "installing Debian packages:$$missing"; apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing; \
		else echo "warning: missing Debian packages:$$missing (install them with apt-get; rynn falls back where it can)"; fi; \
	fi

$(STAMP): pyproject.toml
	@$(MAKE) --no-print-directory system-deps
	@py="$(call find_python)"; if [ -z "$$py" ]; then echo "error: no Python >= 3.12 found; set PYTHON=/path/to/python3.12"; exit 1; fi; \
	echo "using $$py ($$($$py --version))"; [ -x $(PY) ] || $$py -m venv $(VENV)
	$(PY) -m pip install -q --no-cache-dir --upgrade pip
	@# no wheel cache: torch's CUDA build and its libraries are ~4.5 GB installed, and a cached copy of the wheels
	@# on top of that has filled a small disk before (CI: "No space left on device")
	$(PY) -m pip install -q --no-cache-dir -e '.[dev]'
	@touch $(STAMP)

test: setup
	$(PY) -m pytest -q

test-fast: setup
	$(PY) -m pytest -q -m "not slow"

demo: setup
	$(VENV)/bin/rynn-pipeline recipes/demo.yaml

# The speed and memory figures, each measured side by side in one run (a few minutes in all). The other scripts in
# benchmarks/ are measurements of a trained run or of the suite (a checkpoint argument, or tens of minutes); each
# says how to run it in its docstring, and the doc that quotes it names the command.
BENCH := mask_speed tokenizer_speed train_speed inference_speed decode_passes imagine_speed sim_speed gpu_check
bench: setup
	@for b in $(BENCH); do echo "== benchmarks/$$b.py"; $(PY) -m benchmarks.$$b || exit 1; done

# The GPU check (benchmarks/gpu_check.py, at most 10 minutes): training speed and MFU of base-gpu in bf16, the
# flex_attention path, DDP on 2 GPUs and the chameleon-7b sizes under FSDP where the GPUs allow; without a GPU it
# says so and exits 0.
gpu-check: setup
	$(PY) benchmarks/gpu_check.py

clean:
	rm -rf runs .pytest_cache
