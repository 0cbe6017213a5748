#!/usr/bin/env bash
# Start a PostgreSQL server on localhost for the shared-storage tune tests (Debian's package).
# Prints the URL the tests read from SB3_MAGAC_TEST_POSTGRES. Needs root (apt-get, pg_ctlcluster).
set -euo pipefail
if ! ls /usr/lib/postgresql/*/bin/postgres >/dev/null 2>&1; then
  apt-get update -qq >&2
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq postgresql >&2
fi
version=$(ls /usr/lib/postgresql | sort -V | tail -1)
pg_lsclusters -h | awk '{print $1, $2}' | grep -q "^$version main$" || pg_createcluster "$version" main >&2
pg_ctlcluster "$version" main start >&2 2>/dev/null || pg_ctlcluster "$version" main status >/dev/null 2>&1
for _ in $(seq 30); do pg_isready -q -h 127.0.0.1 >&2 && break; sleep 1; done
su postgres -c "psql -q -v ON_ERROR_STOP=1" >&2 <<'SQL'
DO $$ BEGIN
  IF NOT EXISTS (SELECT FROM pg_roles WHERE rolname = 'sb3magac') THEN
    CREATE ROLE sb3magac LOGIN PASSWORD 'sb3magac' CREATEDB;
  END IF;
END $$;
SQL
echo "postgresql://sb3magac:sb3magac@127.0.0.1:5432/postgres"
