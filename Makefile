# ss2d-vision: `make demo` runs the main job (generate games, train, benchmark), `make test` the tests.
# Both create .venv and install the project first (CPU PyTorch from the local wheel cache).
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: install demo test bench fidelity clean example-rllib

$(BIN)/ss2d: pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	# torch first, pinned, so that no multi-GB CUDA build is pulled in by stable-baselines3
	$(BIN)/pip install -q torch==2.13.0
	$(BIN)/pip install -q -e ".[dev,render,rl,torch]"
	touch $(BIN)/ss2d

install: $(BIN)/ss2d

demo: install
	$(BIN)/ss2d pipeline --out out/pipeline

test: install
	$(BIN)/ruff check .
	$(BIN)/python -m pytest -q tests --doctest-modules ss2d_env estimators

bench: install
	$(BIN)/ss2d bench env --profile --json
	$(BIN)/python -m pytest -q benchmarks --benchmark-columns=mean,stddev,ops

fidelity: install
	$(BIN)/ss2d fidelity score ../shared/data/rcssserver/see_public.jsonl.gz

# mutation score per module (slow, outside CI): one module at a time, niced, 1 worker, <= 10 min each
.PHONY: mutation
mutation: install
	$(BIN)/pip install -q "mutmut>=3.3,<4"
	$(BIN)/python benchmarks/mutation_report.py run --stage after --minutes 10 --workers 1

# the RLlib multi-agent example in a venv of its own: ray pins gymnasium 1.2.2 (the main venv has 1.4)
example-rllib:
	$(PY) -m venv .venv-ray
	.venv-ray/bin/pip install -q torch==2.13.0
	.venv-ray/bin/pip install -q -e ".[rl]" "ray[rllib]"
	.venv-ray/bin/python docs/examples/rllib_ppo.py --iterations 1

clean:
	rm -rf $(VENV) .venv-ray out .pytest_cache
