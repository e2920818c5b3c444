# One-command setup: `make demo` and `make test` work on a fresh Debian machine (run as root).
PY      ?= python3
VENV    ?= .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.installed
APT_PKGS := mona

# Optional: llama.cpp's OpenAI-compatible server + Gemma 3 270M for the slow real-model planner
# test (tests/test_planner_llama.py skips without them). Built from source (~8 min on 2 cores),
# portably: -march=native emits AMX code that a VM may advertise but not enable (ldtilecfg
# faults), so the CPU features are named instead.
LLM_APT_PKGS := g++ cmake
LLAMA_CMAKE_ARGS ?= -DGGML_NATIVE=OFF -DGGML_AVX=ON -DGGML_AVX2=ON -DGGML_FMA=ON -DGGML_F16C=ON \
	-DGGML_AVX512=OFF -DGGML_AMX_TILE=OFF -DGGML_AMX_INT8=OFF -DGGML_AMX_BF16=OFF

.PHONY: setup demo test lint bench clean apt setup-llm

setup: $(STAMP)

apt:
	@missing=""; for p in $(APT_PKGS); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing) >/dev/null; \
	fi

$(STAMP): pyproject.toml | apt
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip setuptools wheel
	$(BIN)/python -m pip install -q -e '.[dev]'
	touch $(STAMP)

setup-llm: setup
	@missing=""; for p in $(LLM_APT_PKGS); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing) >/dev/null; fi
	CMAKE_ARGS="$(LLAMA_CMAKE_ARGS)" $(BIN)/python -m pip install -q -e '.[llm-server]'

demo: setup
	$(BIN)/macoplanner lint --summary --audit specs/
	$(BIN)/macoplanner fmt --check specs/
	$(BIN)/macoplanner test specs/ --coverage-threshold 100 | tail -n 3
	$(BIN)/macoplanner check examples/generator_stop.json --specs specs/
	@# the paper's example: OFF pressed under load is rejected (exit 1 is the expected answer)
	$(BIN)/macoplanner check examples/generator_stop_with_load.json --specs specs/ || test $$? -eq 1
	$(BIN)/macoplanner reach examples/generator_task.json --specs specs/

test: setup
	$(BIN)/ruff check src tests benchmarks
	@# pytest exits 5 when it collected no test: that is a failure, never a silent success.
	@# One worker per core (`-n auto`); worksteal evens out the long hypothesis properties.
	HYPOTHESIS_PROFILE=$${HYPOTHESIS_PROFILE:-ci} $(BIN)/python -m pytest -q -p no:cacheprovider \
	  -n auto --dist worksteal; \
	rc=$$?; if [ $$rc -eq 5 ]; then echo "pytest ran no test" >&2; exit 1; fi; exit $$rc

lint: setup
	$(BIN)/ruff check src tests benchmarks

bench: setup
	@for b in benchmarks/*_bench.py; do echo "== $$b"; $(BIN)/python $$b; done

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .ruff_cache .hypothesis
