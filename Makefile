# sandswim: `make demo` and `make test` work on a fresh Debian machine with only Rust installed.
# Both first install the system packages the build needs (OpenCV and clang for its bindings).

CARGO ?= cargo
APT_PACKAGES := libopencv-dev clang libclang-dev pkg-config
DEMO_IN ?= target/demo/runs
DEMO_OUT ?= target/demo/out

.PHONY: demo test deps bench

deps:
	@missing=""; \
	for p in $(APT_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
		echo "make: installing system packages needed to build sandswim:$$missing"; \
		if [ "$$(id -u)" -eq 0 ]; then sudo=""; else sudo="sudo"; fi; \
		$$sudo apt-get update -qq && \
		DEBIAN_FRONTEND=noninteractive $$sudo apt-get install -y -qq --no-install-recommends $$missing; \
	fi

# The whole test suite (unit, property, integration tests on written and rendered runs).
test: deps
	$(CARGO) test --workspace --locked

# The built-in demo: render the shipped scenes (with ground truth) and write sample runs in
# every format (plus damaged and broken ones), then process them all. `process` exits 1
# because the broken sample runs fail, as they should.
demo: deps
	$(CARGO) build --locked
	rm -rf $(DEMO_IN)
	./target/debug/sandswim simulate scenes/sandfish-kinematic.toml --out $(DEMO_IN)/simulated
	./target/debug/sandswim simulate scenes/robot-kinematic.toml --out $(DEMO_IN)/simulated
	./target/debug/sandswim sample-runs --out $(DEMO_IN)/samples
	./target/debug/sandswim process $(DEMO_IN) --out $(DEMO_OUT) --force; \
	code=$$?; [ $$code -le 1 ] || exit $$code
	@echo "per run: $(DEMO_OUT)/<run>/ (midlines.csv or markers.csv, overlay/, tracking.json, ingest.json)"

# Benchmarks that print their figures (optimised release build).
bench: deps
	$(CARGO) build --release --locked
	./target/release/sandswim bench ingest
	./target/release/sandswim bench render
