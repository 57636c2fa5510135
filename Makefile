# The test command named in the README and called by .ci/run: every test of the repository,
# Rust, Python and browser alike (scripts/test installs what they need first, idempotently).
.PHONY: test
test:
	scripts/test
