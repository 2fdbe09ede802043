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

# sim-to-real (docs/sim2real.md; needs ../shared/data; ~65 min on 2 cores): play 84 games with the shipped
# fitted styles, train the dnn and the joint, score them on the real games with compare-beliefs (make
# ship-pretrained ships them);
# make styles refits the two styles from the public real games
SHARED ?= ../shared/data/helios_games
SR ?= out/sim2real
SR_CMD = ss2d generate --games 48 --teams style:helios-base,style:helios-base --out $(SR)/hh --seed 0; \
	ss2d generate --games 24 --teams style:cyrus2dbase,style:helios-base --out $(SR)/ch --seed 1000; \
	ss2d generate --games 12 --teams style:helios-base,style:cyrus2dbase --out $(SR)/hc --seed 2000; \
	python benchmarks/merge_episodes.py $(SR)/mix $(SR)/hh $(SR)/ch $(SR)/hc; \
	ss2d train --estimator dnn --data $(SR)/mix --out $(SR)/ck/dnn --observers l_5,l_9,l_10,r_5,r_9,r_10,l_7,r_7 \
	--epochs 10 --patience 3 --model-config '{\"reach\": true}'; \
	ss2d train --estimator joint --data $(SR)/mix --out $(SR)/ck/joint --observers l_5,l_9,l_10,r_5,r_9,r_10,l_7,r_7 \
	--epochs 8 --patience 3 --sample-every 4 --model-config '{\"reach\": true}'
.PHONY: sim2real styles ship-pretrained
styles: install
	$(BIN)/ss2d style fit $(SHARED)/game0 $(SHARED)/game1 --team helios-base --out ss2d_env/core/data/styles/helios-base.json
	$(BIN)/ss2d style fit $(SHARED)/game7 --team Cyrus2DBase --out ss2d_env/core/data/styles/cyrus2dbase.json

sim2real: install
	$(BIN)/ss2d generate --games 48 --teams style:helios-base,style:helios-base --out $(SR)/hh --seed 0
	$(BIN)/ss2d generate --games 24 --teams style:cyrus2dbase,style:helios-base --out $(SR)/ch --seed 1000
	$(BIN)/ss2d generate --games 12 --teams style:helios-base,style:cyrus2dbase --out $(SR)/hc --seed 2000
	rm -rf $(SR)/mix && $(BIN)/python benchmarks/merge_episodes.py $(SR)/mix $(SR)/hh $(SR)/ch $(SR)/hc
	$(BIN)/ss2d train --estimator dnn --data $(SR)/mix --out $(SR)/ck/dnn --observers l_5,l_9,l_10,r_5,r_9,r_10,l_7,r_7 \
		--epochs 10 --patience 3 --model-config '{"reach": true}'
	$(BIN)/ss2d train --estimator joint --data $(SR)/mix --out $(SR)/ck/joint --observers l_5,l_9,l_10,r_5,r_9,r_10,l_7,r_7 \
		--epochs 8 --patience 3 --sample-every 4 --model-config '{"reach": true}'
	$(BIN)/python benchmarks/real_games_table.py --games $(SHARED)/game0 $(SHARED)/game1 $(SHARED)/game7 \
		--checkpoint-dir $(SR)/ck --estimators dnn,dnn_online,joint --out $(SR)/real

ship-pretrained: install
	$(BIN)/python benchmarks/ship_pretrained.py $(SR)/ck $(SR)/hh $(SR)/ch $(SR)/hc --names dnn,joint --command "$(SR_CMD)"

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
