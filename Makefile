# The two commands of the README. Both run the idempotent set-up first.
.PHONY: setup demo test bench

setup:
	@bash scripts/setup.sh

demo: setup
	.venv/bin/gnc run scenarios/hover_demo.yaml

test: setup
	.venv/bin/python -m pytest -q -p no:cacheprovider

bench: setup
	.venv/bin/gnc bench
