# Fresh-machine commands (README): `make demo` and `make test`. Both create .venv/ on first use.
.PHONY: demo test build lint bench

demo:
	bash tools/demo.sh

test:
	bash tools/test.sh

build:
	bash tools/build.sh

lint:
	bash -c 'source tools/matrix.sh && ensure_env "$$CORE_ENV"' && .venv/core/bin/ruff check .

bench:
	bash benchmarks/run.sh
