# armlab: the two commands a newcomer needs.
#   make run    installs what the build needs, builds in release mode, starts the console
#               on the simulator
#   make test   formatting, lints, and every test
CARGO ?= cargo

.PHONY: run test deps test-deps build bench fmt clean check-behaviour

deps:
	@bash scripts/install-deps.sh

test-deps:
	@bash scripts/install-deps.sh --test
	@bash scripts/setup-sdk-venv.sh

build: deps
	$(CARGO) build --release

run: build
	./target/release/armlab $(ARGS)

test: test-deps
	$(CARGO) fmt --check
	$(CARGO) clippy --workspace --all-targets -- -D warnings
	ARMLAB_REQUIRE_TMUX=1 ARMLAB_REQUIRE_SDK=1 $(CARGO) test --workspace

bench: deps
	$(CARGO) bench

fmt:
	$(CARGO) fmt

clean:
	$(CARGO) clean

# A refactor keeps behaviour: the headless reports against tests/behaviour/baseline/.
check-behaviour: deps
	bash scripts/check-behaviour.sh
