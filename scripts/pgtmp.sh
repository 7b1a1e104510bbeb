#!/usr/bin/env bash
# A throwaway PostgreSQL 15 cluster in a directory of its own.
#
#   scripts/pgtmp.sh start DIR   # initdb + start; prints the env to source
#   scripts/pgtmp.sh stop DIR    # stop and remove DIR
#
# The server listens only on a Unix socket inside DIR (no TCP), so it can
# never collide with a cluster the user already runs. PostgreSQL refuses to
# run as root: as root the server runs as the `postgres` OS user.
set -euo pipefail
PGBIN=${PGBIN:-$(${PG_CONFIG:-pg_config} --bindir 2>/dev/null || echo /usr/lib/postgresql/15/bin)}
[ -x "$PGBIN/postgres" ] || PGBIN=/usr/lib/postgresql/15/bin
cmd=${1:?usage: pgtmp.sh start|stop DIR}
dir=${2:?usage: pgtmp.sh start|stop DIR}

as_owner() {
  if [ "$(id -u)" -eq 0 ]; then
    su postgres -s /bin/sh -c "$*"
  else
    sh -c "$*"
  fi
}

case "$cmd" in
  start)
    mkdir -p "$dir"
    dir=$(cd "$dir" && pwd)
    if [ "$(id -u)" -eq 0 ]; then chown postgres: "$dir"; chmod 700 "$dir"; fi
    port=${PGTMP_PORT:-5499}
    user=$([ "$(id -u)" -eq 0 ] && echo postgres || id -un)
    as_owner "'$PGBIN/initdb' -D '$dir/data' --auth=trust --username='$user' --encoding=UTF8 --locale=C.UTF-8 >'$dir/initdb.log' 2>&1"
    cat >>"$dir/data/postgresql.conf" <<CONF
listen_addresses = ''
unix_socket_directories = '$dir'
port = $port
fsync = off
synchronous_commit = off
full_page_writes = off
shared_buffers = 512MB
max_wal_size = 4GB
work_mem = 64MB
maintenance_work_mem = 512MB
log_min_messages = warning
CONF
    as_owner "'$PGBIN/pg_ctl' -D '$dir/data' -l '$dir/server.log' -w -t 60 start >/dev/null"
    cat >"$dir/env" <<ENV
export PGHOST='$dir' PGPORT=$port PGUSER='$user' PGDATABASE=postgres
ENV
    echo "$dir/env"
    ;;
  stop)
    [ -d "$dir/data" ] && as_owner "'$PGBIN/pg_ctl' -D '$dir/data' -m immediate -w stop >/dev/null 2>&1" || true
    rm -rf "$dir"
    ;;
  *) echo "usage: pgtmp.sh start|stop DIR" >&2; exit 2 ;;
esac
