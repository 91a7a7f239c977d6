# The two set-up commands: `make demo` runs the main job, `make test` runs the tests.
# Both create .venv and install the package from setup.cfg when it is missing.
PY := .venv/bin/python
STAMP := .venv/.installed

.PHONY: demo test lint format quick bench clean baselines

$(STAMP): setup.cfg pyproject.toml
	test -x $(PY) || python3 -m venv .venv
	$(PY) -m pip install --upgrade pip >/dev/null
	$(PY) -m pip install -e '.[test,cluster,gym]'
	touch $(STAMP)

demo: $(STAMP)
	$(PY) -m training demo

quick: $(STAMP)
	$(PY) -m training demo --quick

lint: $(STAMP)
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .

format: $(STAMP)
	$(PY) -m ruff format .
	$(PY) -m ruff check --fix .

test: lint
	$(PY) -m pytest -q tests

# The imitation library's baselines (baselines/, docs/training.md): their own venv, since
# imitation pins an older gymnasium and stable-baselines3 than ours. torch is shared with
# .venv (baselines/share_torch.py), which is made first when missing (not refreshed).
BPY := .venv-baselines/bin/python
BSTAMP := .venv-baselines/.installed

$(BSTAMP): baselines/requirements.txt baselines/share_torch.py
	test -x $(PY) || $(MAKE) $(STAMP)
	test -x $(BPY) || python3 -m venv .venv-baselines
	$(BPY) -m pip install --upgrade pip >/dev/null
	$(BPY) baselines/share_torch.py --from .venv --to .venv-baselines || test $$? -eq 3
	$(BPY) -m pip install -r baselines/requirements.txt -e .
	touch $(BSTAMP)

baselines: $(BSTAMP)

bench: $(STAMP)
	for f in bench/bench_*.py; do $(PY) $$f || exit 1; done

clean:
	rm -rf .venv .venv-baselines *.egg-info .pytest_cache .ruff_cache
