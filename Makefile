# Two commands set everything up on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
# pyproject.toml takes a range of torch; every install here pins the CPU build that the tests
# run on (the range alone would let pip fetch a CUDA build of several GB).
CONSTRAINTS ?= constraints/dev.txt
PIP_INSTALL = -m pip install -q -c $(CONSTRAINTS)

.PHONY: demo test docs browser lint lint-imports format bench peers figs figs-quick clean

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) $(PIP_INSTALL) --upgrade pip

# The distribution was once named `morl`, which on the package index is an unrelated project;
# an old editable install of that name would shadow this one, so it goes first.
define drop_old_name
	$(PY) -m pip uninstall -y -q morl >/dev/null 2>&1 || true
endef

# Reinstall only when the project's metadata or the pinned versions change.
$(VENV)/.installed-base: pyproject.toml $(CONSTRAINTS) | $(PY)
	$(drop_old_name)
	$(PY) $(PIP_INSTALL) -e .
	touch $@

$(VENV)/.installed-dev: pyproject.toml $(CONSTRAINTS) | $(PY)
	$(drop_old_name)
	$(PY) $(PIP_INSTALL) -e '.[dev]'
	touch $@ $(VENV)/.installed-base

$(VENV)/.installed-bench: pyproject.toml $(CONSTRAINTS) | $(PY)
	$(drop_old_name)
	$(PY) $(PIP_INSTALL) -e '.[dev,bench]'
	touch $@ $(VENV)/.installed-dev $(VENV)/.installed-base

$(VENV)/.installed-figs: pyproject.toml $(CONSTRAINTS) | $(PY)
	$(drop_old_name)
	$(PY) $(PIP_INSTALL) -e '.[figs]'
	touch $@ $(VENV)/.installed-base

# morl-baselines (benchmarks/envelope_peer.py) in a venv of its own, beside morl.
PEERS_VENV ?= .venv-peers
peers: $(PEERS_VENV)/.installed
$(PEERS_VENV)/.installed: pyproject.toml $(CONSTRAINTS)
	$(PYTHON) -m venv $(PEERS_VENV)
	$(PEERS_VENV)/bin/python $(PIP_INSTALL) --upgrade pip
	$(PEERS_VENV)/bin/python $(PIP_INSTALL) -e '.[peers]'
	touch $@

# The published figures and tables beside ours (paper_figs/REPORT.md, paper_figs/out/).
FIGS := thesis thesis_ablation tutorial cleanrl course_report cleanrl_ddpg
figs: $(VENV)/.installed-figs
	set -e; for script in $(FIGS); do $(PY) paper_figs/$$script.py; done; $(PY) paper_figs/report.py
figs-quick: $(VENV)/.installed-figs
	set -e; for script in $(FIGS); do $(PY) paper_figs/$$script.py --quick; done; $(PY) paper_figs/report.py

demo: $(VENV)/.installed-base
	$(VENV)/bin/morl study studies/quickstart.yaml

test: $(VENV)/.installed-dev browser
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(PY) .ci/lint_imports.py
	cd build/import-layers && $(abspath $(VENV))/bin/mypy --config-file $(CURDIR)/pyproject.toml
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict --quiet --site-dir site
	$(PY) -m pytest

# The documentation site, into site/ (ignored by git); a broken link or reference fails it.
docs: $(VENV)/.installed-dev
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict --site-dir site

# Debian's chromium for the explorer's browser test (Playwright drives it; it downloads no
# browser of its own). Installed where apt-get can (CI runs as root); elsewhere the test says
# why it skips.
browser:
	@command -v chromium >/dev/null 2>&1 || { [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1 \
		&& { apt-get update -q >/dev/null; DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium >/dev/null; } \
		|| echo "make browser: no chromium, and it cannot be installed here (the explorer's browser test will skip)"; }

# The import layers (ARCHITECTURE.md), checked by import-linter; make test runs it too.
lint-imports: $(VENV)/.installed-dev
	$(PY) .ci/lint_imports.py

format: $(VENV)/.installed-dev
	$(VENV)/bin/ruff check --fix .
	$(VENV)/bin/ruff format .

bench: $(VENV)/.installed-bench
	@echo "See benchmarks/RESULTS.md for each benchmark's command."

clean:
	rm -rf $(VENV) build dist *.egg-info results
