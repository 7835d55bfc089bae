#!/bin/sh
# Makes the cluster at the first start: user $POSTGRES_USER (default covplan) with password
# $POSTGRES_PASSWORD, database $POSTGRES_DB (default covplan), scram-sha-256 from any address;
# then runs the server in the foreground (SIGTERM: a smart shutdown, SIGINT: a fast one).
set -eu
bin=/usr/lib/postgresql/15/bin
user=${POSTGRES_USER:-covplan}
db=${POSTGRES_DB:-covplan}
if [ ! -s "$PGDATA/PG_VERSION" ]; then
  pwfile=$(mktemp)
  printf '%s' "${POSTGRES_PASSWORD:?set POSTGRES_PASSWORD}" >"$pwfile"
  "$bin/initdb" -D "$PGDATA" -U "$user" --pwfile="$pwfile" -A scram-sha-256 -E UTF8 \
    --no-locale >/dev/null
  rm -f "$pwfile"
  echo "host all all 0.0.0.0/0 scram-sha-256" >>"$PGDATA/pg_hba.conf"
  echo "CREATE DATABASE \"$db\";" | "$bin/postgres" --single -D "$PGDATA" postgres >/dev/null
fi
exec "$bin/postgres" -D "$PGDATA" -c listen_addresses='*' -c unix_socket_directories=/tmp
