#!/usr/bin/env bash
# The README's getting-started runs verbatim on an empty database.
#
#   test/readme_example.sh [README]
#
# Takes the first ```sql block after the line "## Getting started" of
# README.md, creates a fresh database (PPC_README_DB, default ppc_readme),
# runs CREATE EXTENSION ppc CASCADE there and then the block with
# psql -X -v ON_ERROR_STOP=1, and drops the database again. Prints
# "ok 1 - README getting-started runs" or "not ok 1 - ..." with the error.
# libpq environment variables (PGHOST, PGPORT, PGUSER) name the server;
# the role must be allowed to create databases and the extension.
set -uo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
readme=${1:-$top/README.md}
db=${PPC_README_DB:-ppc_readme}
name="README getting-started runs"
tmp=$(mktemp -d /tmp/ppc-readme.XXXXXX)
trap 'psql -qX -d postgres -c "DROP DATABASE IF EXISTS \"$db\"" >/dev/null 2>&1; rm -rf "$tmp"' EXIT

notok() { echo "not ok 1 - $name: $1"; [ -s "$tmp/err" ] && sed 's/^/# /' "$tmp/err"; exit 1; }

[ -r "$readme" ] || notok "cannot read $readme"
awk '/^## Getting started[[:space:]]*$/ { in_section = 1; next }
     in_section && !in_block && /^```sql[[:space:]]*$/ { in_block = 1; next }
     in_block && /^```[[:space:]]*$/ { exit }
     in_block { print }' "$readme" >"$tmp/example.sql"
[ -s "$tmp/example.sql" ] || notok "no \`\`\`sql block after \"## Getting started\" in $readme"

psql -qX -d postgres -c "DROP DATABASE IF EXISTS \"$db\"" >/dev/null 2>"$tmp/err" &&
  psql -qX -d postgres -c "CREATE DATABASE \"$db\"" >/dev/null 2>"$tmp/err" ||
  notok "cannot create database $db"
psql -qX -v ON_ERROR_STOP=1 -d "$db" -c "CREATE EXTENSION IF NOT EXISTS ppc CASCADE" >/dev/null 2>"$tmp/err" ||
  notok "CREATE EXTENSION ppc CASCADE failed"
if ! psql -X -v ON_ERROR_STOP=1 -d "$db" -f "$tmp/example.sql" >"$tmp/out" 2>"$tmp/err"; then
  grep -q 'ERROR' "$tmp/err" && grep -E 'ERROR|DETAIL|HINT|LINE' "$tmp/err" >"$tmp/err.short" && mv "$tmp/err.short" "$tmp/err"
  notok "the block failed"
fi
echo "ok 1 - $name"
