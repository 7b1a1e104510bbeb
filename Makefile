# ppc: a thin wrapper around CMake and the scripts in scripts/.
#   make               build the extension and the town generator (build/)
#   make install       install into the PostgreSQL that PG_CONFIG names (root or sudo)
#   make installcheck  pg_regress + pgTAP against the installed extension in a running
#                      cluster (libpq environment: PGHOST, PGPORT, PGUSER; a superuser)
#   make test          everything on a throwaway cluster: unit tests (ASan/UBSan),
#                      installcheck, reliability, fuzzing; ends with "N passed, N failed"
#   make demo          generate a town, build its map, write pictures (out/demo/)
#   make realdata      load ../shared/data and run the real-data checks
#   make bench         benchmarks (bench/), numbers for the README
#   make bench-scale   the scale bench: 100k and 1M parcels serial, partitioned, 2 workers, 2 data nodes
# None of them installs packages: scripts/install-deps.sh does (apt, as root or with sudo).
PG_CONFIG ?= pg_config
export PG_CONFIG

.PHONY: all install test installcheck check demo realdata bench bench-scale clean

all:
	scripts/build.sh

install: all
	scripts/install.sh

installcheck:
	scripts/installcheck.sh

test check:
	scripts/test.sh

demo:
	scripts/demo.sh

realdata: install
	scripts/realdata.sh

bench: install
	bench/run.sh

bench-scale: install
	bench/scale.sh

clean:
	rm -rf build build-asan build-fuzz out
