#!/usr/bin/env bash
# Starts and stops a throwaway PostgreSQL 15 cluster for the test suite.
#   pg_cluster.sh start DIR   initdb into DIR/data, start it, print its libpq URI (also in DIR/uri)
#   pg_cluster.sh restart DIR fast stop (clients lose their connections), then start it again
#   pg_cluster.sh stop DIR    stop it if it runs, then remove DIR
# Unix socket only (in DIR), password (SCRAM) authentication for the superuser "mocarc".
set -euo pipefail

bindir="${PG_BINDIR:-/usr/lib/postgresql/15/bin}"
marker=".pg_cluster"  # marks DIR as ours, so that stop never removes a directory it did not make

die() { echo "pg_cluster.sh: $*" >&2; exit 1; }
usage() { die "usage: pg_cluster.sh start|restart|stop DIR"; }

# PostgreSQL refuses to run as root: as root, the cluster belongs to and runs as "postgres".
is_root=false
[ "$(id -u)" -eq 0 ] && is_root=true
if $is_root; then
  getent passwd postgres >/dev/null || die "running as root, but there is no 'postgres' user to run PostgreSQL as"
  as_pg() { runuser -u postgres -- "$@"; }
else
  as_pg() { "$@"; }
fi

# Percent-encodes everything but unreserved characters and '/' (libpq takes '/' as is in the
# query part), so that any socket directory makes a valid URI.
uri_encode() {
  local s="$1" out="" c i
  for ((i = 0; i < ${#s}; i++)); do
    c="${s:i:1}"
    case "$c" in
      [A-Za-z0-9._~/-]) out+="$c" ;;
      *) out+="$(printf '%s' "$c" | od -An -tx1 | tr -d ' \n' | sed 's/\(..\)/%\1/g')" ;;
    esac
  done
  printf '%s' "$out"
}

# Starts the server of DIR/data, its socket in DIR and its log appended to DIR/server.log, and
# waits until it takes connections. pg_ctl's chatter goes to stderr: stdout is only the URI.
run_server() {
  local dir="$1"
  if ! (cd "$dir" && as_pg "$bindir/pg_ctl" -D "$dir/data" -w -l "$dir/server.log" \
          -o "-k $(printf '%q' "$dir") -c listen_addresses='' -c fsync=off -c max_connections=200" \
          start) >&2; then
    [ -f "$dir/server.log" ] && cat "$dir/server.log" >&2
    die "the server did not start (log above, in $dir/server.log)"
  fi
}

start() {
  local dir="$1" bin
  for bin in initdb pg_ctl psql; do
    [ -x "$bindir/$bin" ] || die "$bindir/$bin not found: install postgresql-15 (scripts/setup.sh) or set PG_BINDIR"
  done
  mkdir -p "$dir"
  dir="$(cd "$dir" && pwd -P)"  # -k and the URI need an absolute path
  [ -e "$dir/data" ] && die "$dir/data already exists"
  # The socket path (DIR/.s.PGSQL.5432) must fit in sun_path (108 bytes with its NUL).
  [ $((${#dir} + 14)) -le 107 ] || die "$dir is too long for a Unix socket path; use a shorter one"
  touch "$dir/$marker"
  if $is_root; then chown -R postgres: "$dir"; fi
  as_pg test -w "$dir" -a -x "$dir" || die "$dir is not writable by the user running PostgreSQL (are its parents searchable?)"

  local password
  password="$(od -An -tx1 -N12 /dev/urandom | tr -d ' \n')"
  # The password file only lives until initdb has read it.
  (umask 077 && printf '%s\n' "$password" >"$dir/pwfile")
  if $is_root; then chown postgres: "$dir/pwfile"; fi

  # Run from DIR: as "postgres", the caller's working directory may not be accessible.
  # --no-sync and fsync=off: a throwaway cluster need not survive a crash of the machine, and
  # skipping the flushes makes initdb and the tests much faster. No locale, so that sorting and
  # the like don't depend on the machine's environment.
  if ! (cd "$dir" && as_pg "$bindir/initdb" -D "$dir/data" -U mocarc --auth=scram-sha-256 \
          --pwfile="$dir/pwfile" --encoding=UTF8 --no-locale --no-sync) >"$dir/initdb.log" 2>&1; then
    rm -f "$dir/pwfile"
    cat "$dir/initdb.log" >&2
    die "initdb failed (log above, in $dir/initdb.log)"
  fi
  rm -f "$dir/pwfile"

  run_server "$dir"

  local uri
  uri="postgresql://mocarc:$password@/postgres?host=$(uri_encode "$dir")"
  # Prove the URI works before handing it out.
  "$bindir/psql" "$uri" -Atqc 'select 1' >/dev/null || die "the server runs, but $uri does not connect"
  (umask 077 && printf '%s\n' "$uri" >"$dir/uri")
  printf '%s\n' "$uri"
}

# For tests of clients whose server restarts. A server that is not running (stopped or killed
# by a test) is only started.
restart() {
  local dir="$1"
  [ -d "$dir" ] || die "$dir is not a directory"
  dir="$(cd "$dir" && pwd -P)"
  [ -e "$dir/$marker" ] && [ -d "$dir/data" ] || die "$dir is not a cluster made by pg_cluster.sh start"
  [ -x "$bindir/pg_ctl" ] || die "$bindir/pg_ctl not found: install postgresql-15 (scripts/setup.sh) or set PG_BINDIR"
  if (cd "$dir" && as_pg "$bindir/pg_ctl" -D "$dir/data" status) >/dev/null 2>&1; then
    (cd "$dir" && as_pg "$bindir/pg_ctl" -D "$dir/data" -m fast -w -t 30 stop) >&2 ||
      die "the server did not stop (see $dir/server.log)"
  fi
  run_server "$dir"
}

stop() {
  local dir="$1"
  [ -e "$dir" ] || return 0
  [ -d "$dir" ] || die "$dir is not a directory"
  dir="$(cd "$dir" && pwd -P)"
  if [ ! -e "$dir/$marker" ]; then
    # A start that failed before writing the marker leaves at most an empty directory.
    rmdir "$dir" 2>/dev/null || die "$dir was not made by pg_cluster.sh start; not removing it"
    return 0
  fi
  # Stop the server if there is one (a failed start may have left none, or a stale pid file);
  # if it won't stop, kill it outright rather than leave it running on a removed directory.
  if [ -f "$dir/data/postmaster.pid" ] && [ -x "$bindir/pg_ctl" ]; then
    (cd "$dir" && as_pg "$bindir/pg_ctl" -D "$dir/data" -m fast -w -t 30 stop) >&2 ||
      (cd "$dir" && as_pg "$bindir/pg_ctl" -D "$dir/data" -m immediate -w -t 10 stop) >/dev/null 2>&1 ||
      true
  fi
  rm -rf "$dir"
}

[ $# -eq 2 ] || usage
case "$1" in
  start) start "$2" ;;
  restart) restart "$2" ;;
  stop) stop "$2" ;;
  *) usage ;;
esac
