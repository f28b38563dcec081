# sandswim: `make demo` and `make test` work on a fresh Debian machine with only Rust installed.
# Both first install the system packages the build needs (OpenCV and clang for its bindings,
# HDF5 for SLEAP's files, headless Chromium for the report's test, a font for the PNG charts).

CARGO ?= cargo
APT_PACKAGES := libopencv-dev clang libclang-dev pkg-config libhdf5-dev chromium fonts-dejavu-core
DEMO_OUT ?= target/demo
# Commit subjects are held to 72 characters from this commit on (two earlier ones were longer).
SUBJECTS_SINCE := b261811

.PHONY: demo test lint deps bench bench-dem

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

# House style, as CI checks it after the tests: rustfmt (rustfmt.toml), clippy with warnings as
# errors, the API docs without warnings (installs the rustup components when missing), and
# commit subjects of 72 characters or fewer.
lint: deps
	@for c in rustfmt clippy; do rustup component list --installed 2>/dev/null | grep -q "^$$c" || rustup component add $$c; done
	$(CARGO) fmt --all --check
	$(CARGO) clippy --workspace --all-targets --locked -- -D warnings
	RUSTDOCFLAGS="-D warnings" $(CARGO) doc --workspace --no-deps --locked
	@if git cat-file -e $(SUBJECTS_SINCE) 2>/dev/null; then \
		git log --format=%s $(SUBJECTS_SINCE)..HEAD | awk 'length > 72 { print "commit subject over 72 characters: " $$0; bad = 1 } END { exit bad }'; \
	else echo "make lint: $(SUBJECTS_SINCE) not in this clone's history; commit subjects not checked"; fi

# The built-in demo: `sandswim demo` renders a small study (sandfish at three frequencies in two
# packings with different true η, one overhead robot run), processes it grouped by packing, and
# writes summary.csv, groups.csv and figures (η slope, a mid-line overlay, a kymograph).
demo: deps
	$(CARGO) build --locked
	./target/debug/sandswim demo --out $(DEMO_OUT)

# Benchmarks that print their figures (optimised release build).
bench: deps
	$(CARGO) build --release --locked
	./target/release/sandswim bench ingest
	./target/release/sandswim bench render

# The DEM engine against LIGGGHTS on the shared benchmark bed, in one go (installs LIGGGHTS when
# missing); ROUNDS=5 make bench-dem for more rounds (3 by default). See docs/dem-performance.md.
bench-dem: deps
	$(CARGO) build --release --locked
	./bench/dem-vs-liggghts.sh
