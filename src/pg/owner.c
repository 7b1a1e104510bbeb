/*
 * ppc PostgreSQL layer: who may write a map, and writing it.
 *
 * Ordinary roles hold only SELECT on ppc's tables (no INSERT, UPDATE,
 * DELETE, TRUNCATE: so no LOCK TABLE stronger than ACCESS SHARE either).
 * ppc's C entry points decide what the calling role may do with a map
 * name (ppc_map_claim) and then write as the extension's owner
 * (ppc_as_owner_begin/end), with a search_path of pg_catalog and pg_temp
 * only and as a security-restricted operation: the statements run there
 * are ppc's own, fully qualified, and no object of another role is
 * reached through a search_path.
 *
 * A map name is claimed for the rest of the transaction by a lock that
 * only ppc takes (an object lock tagged with ppc.map's OID, which no
 * catalog object has): a second build, drop or Voronoi map of the same
 * name waits (with a NOTICE) until the first one's transaction ends, and
 * then sees its result.
 */
#include "ppc_pg.h"

#include "access/genam.h"
#include "access/htup_details.h"
#include "access/table.h"
#include "catalog/indexing.h"
#include "catalog/namespace.h"
#include "catalog/pg_extension.h"
#include "catalog/pg_type.h"
#include "commands/extension.h"
#include "common/hashfn.h"
#include "executor/spi.h"
#include "miscadmin.h"
#include "storage/lmgr.h"
#include "storage/lock.h"
#include "utils/acl.h"
#include "utils/builtins.h"
#include "utils/fmgroids.h"
#include "utils/guc.h"
#include "utils/lsyscache.h"
#include "utils/rel.h"

/* Set while ppc itself writes a map's rows: the row-change trigger on
 * ppc.map_region (ppc_region_rows_changed) then has nothing to record. */
bool ppc_storing = false;

/* The owner and the schema of an installed extension (from pg_extension:
 * PostgreSQL 15 exports no function for the schema). */
static void extension_row(const char *name, Oid *owner, Oid *nsp) {
  Oid ext = get_extension_oid(name, true);
  Relation rel;
  ScanKeyData key;
  SysScanDesc scan;
  HeapTuple tup;
  bool found = false;
  if (!OidIsValid(ext))
    ereport(ERROR, (errcode(ERRCODE_UNDEFINED_OBJECT), errmsg("ppc: extension %s is not installed", name)));
  rel = table_open(ExtensionRelationId, AccessShareLock);
  ScanKeyInit(&key, Anum_pg_extension_oid, BTEqualStrategyNumber, F_OIDEQ, ObjectIdGetDatum(ext));
  scan = systable_beginscan(rel, ExtensionOidIndexId, true, NULL, 1, &key);
  tup = systable_getnext(scan);
  if (HeapTupleIsValid(tup)) {
    Form_pg_extension e = (Form_pg_extension)GETSTRUCT(tup);
    *owner = e->extowner;
    *nsp = e->extnamespace;
    found = true;
  }
  systable_endscan(scan);
  table_close(rel, AccessShareLock);
  if (!found) elog(ERROR, "ppc: extension %s has no catalog row", name);
}

Oid ppc_extension_owner(void) {
  Oid owner, nsp;
  extension_row("ppc", &owner, &nsp);
  return owner;
}

Oid ppc_postgis_namespace(void) {
  Oid owner, nsp;
  extension_row("postgis", &owner, &nsp);
  return nsp;
}

const char *ppc_postgis_schema(void) {
  char *name = get_namespace_name(ppc_postgis_namespace());
  if (name == NULL) elog(ERROR, "ppc: the schema of extension postgis does not exist");
  return quote_identifier(name);
}

void ppc_as_owner_begin(PpcAsOwner *s) {
  GetUserIdAndSecContext(&s->saved_user, &s->saved_sec);
  SetUserIdAndSecContext(ppc_extension_owner(),
                         s->saved_sec | SECURITY_LOCAL_USERID_CHANGE | SECURITY_RESTRICTED_OPERATION);
  s->guc_level = NewGUCNestLevel();
  (void)set_config_option("search_path", "pg_catalog, pg_temp", PGC_USERSET, PGC_S_SESSION, GUC_ACTION_SAVE, true,
                          0, false);
  s->active = true;
}

void ppc_as_owner_end(PpcAsOwner *s) {
  if (!s->active) return;
  AtEOXact_GUC(true, s->guc_level);
  SetUserIdAndSecContext(s->saved_user, s->saved_sec);
  s->active = false;
}

/* The lock tag of a map name. */
static void name_tag(LOCKTAG *tag, const char *map_name) {
  Oid map_rel = get_relname_relid("map", get_namespace_oid("ppc", false));
  uint32 h1 = hash_bytes((const unsigned char *)map_name, (int)strlen(map_name));
  uint32 h2 = hash_bytes_extended((const unsigned char *)map_name, (int)strlen(map_name), 0x70706321) & 0xffff;
  SET_LOCKTAG_OBJECT(*tag, MyDatabaseId, map_rel, h1, (uint16)h2);
}

void ppc_check_map_name(const char *map_name, const char *example) {
  size_t len = strlen(map_name);
  if (len == 0)
    ereport(ERROR, (errcode(ERRCODE_INVALID_PARAMETER_VALUE), errmsg("ppc: map_name must be a non-empty text"),
                    errhint("Name the map, e.g. map_name => '%s'.", example)));
  if (len > PPC_MAX_MAP_NAME)
    ereport(ERROR, (errcode(ERRCODE_NAME_TOO_LONG),
                    errmsg("ppc: map_name is %zu bytes long, at most %d are allowed", len, PPC_MAX_MAP_NAME),
                    errhint("Choose a shorter name, e.g. map_name => '%s'.", example)));
}

/* The owner of the stored map map_name (InvalidOid: none). Runs in SPI. */
static Oid stored_owner(const char *map_name, bool *exists) {
  Oid argtypes[1] = {TEXTOID};
  Datum values[1];
  bool isnull;
  Datum d;
  values[0] = CStringGetTextDatum(map_name);
  if (SPI_execute_with_args("SELECT m.owner FROM ppc.map m WHERE m.name OPERATOR(pg_catalog.=) $1", 1, argtypes,
                            values, NULL, false, 1) != SPI_OK_SELECT)
    elog(ERROR, "ppc: reading ppc.map failed");
  *exists = SPI_processed > 0;
  if (!*exists) return InvalidOid;
  d = SPI_getbinval(SPI_tuptable->vals[0], SPI_tuptable->tupdesc, 1, &isnull);
  return isnull ? InvalidOid : DatumGetObjectId(d);
}

static void require_own(const char *map_name, Oid owner, bool exists) {
  if (exists && !has_privs_of_role(GetUserId(), owner)) {
    char *who = GetUserNameFromId(owner, true);
    ereport(ERROR, (errcode(ERRCODE_INSUFFICIENT_PRIVILEGE),
                    who ? errmsg("ppc: map \"%s\" belongs to role %s", map_name, quote_identifier(who))
                        : errmsg("ppc: map \"%s\" belongs to a role that was dropped (OID %u)", map_name, owner),
                    who ? errhint("Choose another map_name, or ask its owner to drop it.")
                        : errhint("A superuser can drop it with ppc_drop_map('%s').", map_name)));
  }
}

bool ppc_map_claim(const char *map_name) {
  LOCKTAG tag;
  bool exists;
  Oid owner;
  /* Refuse another role's name before taking the lock, so that nobody can
   * hold up the owner's builds by asking for its names. */
  owner = stored_owner(map_name, &exists);
  require_own(map_name, owner, exists);
  name_tag(&tag, map_name);
  if (LockAcquire(&tag, ExclusiveLock, false, true) == LOCKACQUIRE_NOT_AVAIL) {
    ereport(NOTICE, (errmsg("ppc: waiting for another session's build or drop of map \"%s\" to finish", map_name)));
    (void)LockAcquire(&tag, ExclusiveLock, false, false);
  }
  /* What the other session did is committed (or undone) now. */
  CommandCounterIncrement();
  owner = stored_owner(map_name, &exists);
  require_own(map_name, owner, exists);
  return exists;
}

PPC_FUNCTION(ppc_drop_map);
PPC_FUNCTION(ppc_store_map);

/* Deletes a map as the extension's owner (the cascade trigger takes its
 * rows along). Runs in SPI. */
static void delete_map(const char *map_name) {
  PpcAsOwner s = {0};
  Oid types[1] = {TEXTOID};
  Datum values[1];
  values[0] = CStringGetTextDatum(map_name);
  PG_TRY();
  {
    ppc_as_owner_begin(&s);
    ppc_storing = true;
    if (SPI_execute_with_args("DELETE FROM ppc.map m WHERE m.name OPERATOR(pg_catalog.=) $1", 1, types, values, NULL,
                              false, 0) != SPI_OK_DELETE)
      elog(ERROR, "ppc: deleting from ppc.map failed");
  }
  PG_FINALLY();
  {
    ppc_storing = false;
    ppc_as_owner_end(&s);
  }
  PG_END_TRY();
}

/* ppc_drop_map(map_name, if_exists): true when the map existed and is
 * gone; a map that does not exist is an error, as for DROP TABLE, or false
 * with if_exists. */
Datum ppc_drop_map(PG_FUNCTION_ARGS) {
  char *map_name;
  bool existed, if_exists;
  if (PG_ARGISNULL(0))
    ereport(ERROR, (errcode(ERRCODE_NULL_VALUE_NOT_ALLOWED), errmsg("ppc: map_name must not be NULL")));
  if (PG_ARGISNULL(1))
    ereport(ERROR, (errcode(ERRCODE_NULL_VALUE_NOT_ALLOWED), errmsg("ppc: if_exists must not be NULL")));
  map_name = text_to_cstring(PG_GETARG_TEXT_PP(0));
  if_exists = PG_GETARG_BOOL(1);
  existed = false;
  if (strlen(map_name) <= PPC_MAX_MAP_NAME) { /* longer: no map has such a name */
    if (SPI_connect() != SPI_OK_CONNECT) elog(ERROR, "ppc: SPI_connect failed");
    existed = ppc_map_claim(map_name);
    if (existed) delete_map(map_name);
    SPI_finish();
  }
  if (!existed && !if_exists)
    ereport(ERROR, (errcode(ERRCODE_UNDEFINED_OBJECT), errmsg("ppc: there is no map \"%s\"", map_name),
                    errhint("ppc_drop_map(map_name, if_exists => true) drops a map only if it exists; stored maps "
                            "are in ppc.maps.")));
  PG_RETURN_BOOL(existed);
}

/* _ppc_store_map(map_name, srid, edges_table, parcels_table, parameters,
 * stats, q, faces, edges, regions, anomalies): stores a map that was made
 * in SQL (ppc_voronoi_map) from arrays of rows of ppc's tables, owned by the
 * caller, replacing the caller's map of that name. The rows are the
 * caller's: made with the caller's privileges, written here as the
 * extension's owner by ppc's own statements only. */
Datum ppc_store_map(PG_FUNCTION_ARGS) {
  char *map_name;
  Oid caller = GetUserId();
  PpcAsOwner s = {0};
  int i;
  static const char *const kinds[4] = {"map_face", "map_edge", "map_region", "map_anomaly"};
  for (i = 0; i < 7; ++i)
    if (PG_ARGISNULL(i))
      ereport(ERROR, (errcode(ERRCODE_NULL_VALUE_NOT_ALLOWED), errmsg("ppc: argument %d must not be NULL", i + 1)));
  map_name = text_to_cstring(PG_GETARG_TEXT_PP(0));
  ppc_check_map_name(map_name, "town voronoi");
  if (SPI_connect() != SPI_OK_CONNECT) elog(ERROR, "ppc: SPI_connect failed");
  (void)ppc_map_claim(map_name);
  PG_TRY();
  {
    Oid types[8] = {TEXTOID, OIDOID, INT4OID, TEXTOID, TEXTOID, JSONBOID, JSONBOID, FLOAT8OID};
    Datum values[8];
    ppc_as_owner_begin(&s);
    ppc_storing = true;
    values[0] = PG_GETARG_DATUM(0);
    values[1] = ObjectIdGetDatum(caller);
    for (i = 2; i < 8; ++i) values[i] = PG_GETARG_DATUM(i - 1);
    if (SPI_execute_with_args("DELETE FROM ppc.map m WHERE m.name OPERATOR(pg_catalog.=) $1", 1, types, values, NULL,
                              false, 0) != SPI_OK_DELETE ||
        SPI_execute_with_args("INSERT INTO ppc.map(name, owner, srid, edges_table, parcels_table, parameters, stats, q) "
                              "VALUES ($1, $2, $3, $4, $5, $6, $7, $8)",
                              8, types, values, NULL, false, 0) != SPI_OK_INSERT)
      elog(ERROR, "ppc: storing the map row failed");
    for (i = 0; i < 4; ++i) {
      int arg = 7 + i;
      Oid t[2] = {TEXTOID, get_fn_expr_argtype(fcinfo->flinfo, arg)};
      Datum v[2];
      /* every column as given except the map's name, which is this map's */
      const char *cols = i == 0   ? "face_id, parcel_id, source_face_id, origin, postcodes, iteration, q, area, "
                                    "region_id, geom"
                         : i == 1 ? "edge_id, left_face, right_face, kind, geom"
                         : i == 2 ? "region_id, postcode, postcodes, n_faces, n_addressed, n_assigned, n_parts, q, "
                                    "area, geom"
                                  : "kind, parcel_id, face_id, detail, geom";
      if (PG_ARGISNULL(arg)) continue;
      v[0] = PG_GETARG_DATUM(0);
      v[1] = PG_GETARG_DATUM(arg);
      if (SPI_execute_with_args(psprintf("INSERT INTO ppc.%s(map, %s) SELECT $1, %s FROM pg_catalog.unnest($2) r",
                                         kinds[i], cols, cols),
                                2, t, v, NULL, false, 0) != SPI_OK_INSERT)
        elog(ERROR, "ppc: storing the rows of ppc.%s failed", kinds[i]);
    }
  }
  PG_FINALLY();
  {
    ppc_storing = false;
    ppc_as_owner_end(&s);
  }
  PG_END_TRY();
  SPI_finish();
  PG_RETURN_VOID();
}
