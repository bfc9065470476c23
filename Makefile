# qwidget: `make lessons` opens the lessons, `make test` runs every check CI runs.
# Everything is installed into .venv; the only system packages are Debian's chromium and its
# colour emoji font. The widget draws no emoji (its glyphs are shapes, its words plain text); the
# font is for the lessons' printed marks (✅ ❌ 🔒), which `python -m qwidget doctor` checks and
# tests/test_cli_doctor.py expects this machine to have.

PYTHON   ?= python3
VENV     := .venv
BIN      := $(VENV)/bin
CHROMIUM := /usr/bin/chromium
EMOJI_FONT := /usr/share/fonts/truetype/noto/NotoColorEmoji.ttf
SUDO     := $(if $(filter 0,$(shell id -u)),,sudo)
# JupyterLab settings: no news/update toasts, and widget messages on the kernel's main shell, not
# on subshells (JupyterLab's default, which the widget handles too; but after a kernel restart the
# page did not start, JupyterLab 4.6 sends them to a subshell the new kernel does not have, so they
# are dropped). README.md tells hub admins the same. The browser tests bring their own settings.
OVERRIDES := $(VENV)/share/jupyter/lab/settings/overrides.json
NOTIFICATIONS := {"@jupyterlab/apputils-extension:notification": \
	{"fetchNews": "false", "checkForUpdates": false}, \
	"@jupyterlab/apputils-extension:kernels-settings": {"commsOverSubshells": "disabled"}}

export PIP_DISABLE_PIP_VERSION_CHECK := 1

.DELETE_ON_ERROR:
.PHONY: lessons app test test-oldest bench format clean chromium

# Open the lessons in JupyterLab (JupyterLab refuses root unless told --allow-root).
lessons: $(VENV)/.stamp-lab $(OVERRIDES)
	$(BIN)/jupyter lab $(if $(SUDO),,--allow-root) notebooks/

# Serve the widget alone (no code) with Voilà, e.g. for a projector: http://localhost:8866
app: $(VENV)/.stamp-lab
	$(BIN)/voila notebooks/app.ipynb

# Lint, format check, unit/property/browser tests, the lesson notebooks with nbval, then the
# engine and widget tests and the lessons again at the oldest versions the package claims.
test: $(VENV)/.stamp-test $(OVERRIDES) chromium
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/pytest tests
	@if find notebooks -name '*.ipynb' -not -path '*/.ipynb_checkpoints/*' | grep -q .; then \
		echo "$(BIN)/pytest --nbval --nbval-current-env notebooks/"; \
		$(BIN)/pytest --nbval --nbval-current-env notebooks/; \
	else \
		echo "nbval: notebooks/ has no .ipynb files yet, nothing to check"; \
	fi
	$(MAKE) --no-print-directory test-oldest

# The oldest versions the package claims: pyproject.toml's lower bounds pinned exactly
# (tools/lowest_pins.py), in a second venv with Python 3.10 where the machine has one; there
# the engine and widget tests, then the lessons under strict nbval.
OLDEST       := .venv-oldest
OLDEST_BIN   := $(OLDEST)/bin
OLDEST_TOOLS := "pytest>=8" "nbval>=0.11" "hypothesis>=6" "matplotlib>=3.7" "pillow>=10" \
	ipykernel nbconvert "gymnasium>=1.0"
# Python 3.10 on PATH, or one pyenv installed (its shim alone may not run it).
PYTHON_OLDEST ?= $(firstword $(foreach p,$(shell command -v python3.10) \
	$(wildcard $(HOME)/.pyenv/versions/3.10*/bin/python3.10), \
	$(if $(shell $(p) -c 'import sys; print(sys.version_info[:2] == (3, 10))' 2>/dev/null \
	| grep True),$(p))))
NO_PYTHON_310 = printf '%s\n' "" \
	"!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!" \
	"!!! NO PYTHON 3.10 ON THIS MACHINE: the oldest-versions job runs on $$(python3 --version)." \
	"!!! Python 3.10 itself is NOT tested. Install one (e.g. pyenv install 3.10) and run again." \
	"!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!" ""

test-oldest: $(OLDEST)/.stamp
	@$(OLDEST_BIN)/python -c 'import sys, numpy, ipywidgets, ipycanvas; \
		print("oldest versions: Python", sys.version.split()[0], "numpy", numpy.__version__, \
		"ipywidgets", ipywidgets.__version__, "ipycanvas", ipycanvas.__version__)'
	@$(OLDEST_BIN)/python -c 'import sys; sys.exit(sys.version_info[:2] != (3, 10))' \
		|| $(NO_PYTHON_310)
	$(OLDEST_BIN)/python -m pytest -p no:cacheprovider -q -m "not nbgrader" -W ignore::DeprecationWarning \
		tests/engine tests/widget
	$(OLDEST_BIN)/python -m pytest -p no:cacheprovider -q --nbval --nbval-current-env notebooks/

$(OLDEST)/.stamp: pyproject.toml tools/lowest_pins.py | $(BIN)/python
	rm -rf $(OLDEST)
	@$(if $(PYTHON_OLDEST),echo "oldest versions: Python 3.10 is $(PYTHON_OLDEST)",$(NO_PYTHON_310))
	$(or $(PYTHON_OLDEST),python3) -m venv $(OLDEST)
	$(OLDEST_BIN)/python -m pip install -q --upgrade pip
	$(OLDEST_BIN)/pip install -q $$($(BIN)/python tools/lowest_pins.py) $(OLDEST_TOOLS)
	$(OLDEST_BIN)/pip install -q --no-deps -e .
	touch $@

# Run the benchmarks.
bench: $(VENV)/.stamp-test
	$(BIN)/python -m benchmarks

# Reformat and autofix lint (developer convenience).
format: $(VENV)/.stamp-test
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

# Remove the virtualenv, caches and test artifacts.
clean:
	rm -rf $(VENV) $(OLDEST) .pytest_cache .ruff_cache .hypothesis tests/browser/artifacts build dist
	find . -name __pycache__ -type d -prune -exec rm -rf {} +

# The virtualenv, with an up-to-date pip.
$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade pip

# Installs, redone only when pyproject.toml changes.
$(VENV)/.stamp-lab: pyproject.toml | $(BIN)/python
	$(BIN)/pip install -e ".[lab,gym]"
	touch $@

$(VENV)/.stamp-test: pyproject.toml | $(BIN)/python
	$(BIN)/pip install -e ".[test,lab,gym]"
	touch $@

$(OVERRIDES): Makefile | $(BIN)/python
	mkdir -p $(@D)
	echo '$(NOTIFICATIONS)' > $@

# Debian's chromium for the browser tests (Playwright cannot download its own browser here),
# with the emoji font of the lessons' marks (the doctor's font test looks for it; the widget's
# own no-emoji test starts a Chromium whose fontconfig rejects it).
chromium:
	@test -x $(CHROMIUM) && test -f $(EMOJI_FONT) || { \
		$(SUDO) apt-get update && \
		$(SUDO) env DEBIAN_FRONTEND=noninteractive apt-get install -y chromium fonts-noto-color-emoji; }
