/*
 * ppc PostgreSQL layer: map names, the map catalog (ppc.map), and storing,
 * retiring and dropping a map's tables.
 *
 * A map is named like a table (schema.name or a name found through
 * search_path) and its rows are four tables of its own in that schema,
 * created, filled and indexed by the calling role (so PostgreSQL checks
 * CREATE on the schema, and the caller owns them). ppc.map, one row per
 * map, is written only by the extension's owner (ppc_as_owner_begin/end:
 * pg_catalog and pg_temp as search_path, a security-restricted operation,
 * ppc's own fully qualified statements); everybody may read it.
 *
 * A map name is claimed for the rest of the transaction by a lock that
 * only ppc takes (an object lock tagged with ppc.map's OID, which no
 * catalog object has), and only by a role that may create in the schema:
 * a second build, drop or Voronoi map of the same name waits (with a
 * NOTICE) until the first one's transaction ends, and then sees its result.
 *
 * A replaced or dropped map's tables are retired (ppc.retired), not
 * dropped: a lookup whose snapshot still sees the old catalog row reads
 * them. They are dropped (ppc_vacuum_retired) once the oldest snapshot of
 * this database is younger than the retiring transaction, and only when
 * their lock is free at once, so nobody ever waits for the drop.
 */
#include "ppc_pg.h"

#include "access/genam.h"
#include "access/htup_details.h"
#include "access/table.h"
#include "access/transam.h"
#include "access/xact.h"
#include "catalog/catalog.h"
#include "catalog/dependency.h"
#include "catalog/indexing.h"
#include "catalog/pg_collation.h"
#include "catalog/pg_depend.h"
#include "catalog/namespace.h"
#include "catalog/pg_extension.h"
#include "catalog/pg_type.h"
#include "commands/extension.h"
#include "commands/trigger.h"
#include "common/hashfn.h"
#include "executor/spi.h"
#include "mb/pg_wchar.h"
#include "miscadmin.h"
#include "parser/scansup.h"
#include "storage/lmgr.h"
#include "storage/procarray.h"
#include "storage/lock.h"
#include "utils/acl.h"
#include "utils/builtins.h"
#include "utils/fmgroids.h"
#include "utils/guc.h"
#include "utils/lsyscache.h"
#include "portability/instr_time.h"
#include "utils/inval.h"
#include "utils/memutils.h"
#include "utils/rel.h"
#include "utils/snapmgr.h"
#include "utils/resowner.h"
#include "utils/syscache.h"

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

Oid ppc_extension_namespace(void) {
  Oid owner, nsp;
  extension_row("ppc", &owner, &nsp);
  return nsp;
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

Oid ppc_geometry_type(void) {
  Oid t = GetSysCacheOid2(TYPENAMENSP, Anum_pg_type_oid, CStringGetDatum("geometry"),
                          ObjectIdGetDatum(ppc_postgis_namespace()));
  if (!OidIsValid(t)) elog(ERROR, "ppc: PostGIS's type geometry was not found");
  return t;
}

/* ---- map names ---- */

void ppc_parse_map_name(const char *given, PpcMapName *out) {
  const char *p = given;
  char *parts[3];
  int n = 0;
  if (given == NULL || given[0] == '\0')
    ereport(ERROR, (errcode(ERRCODE_INVALID_PARAMETER_VALUE), errmsg("ppc: map_name must be a non-empty text"),
                    errhint("Name the map like a table, e.g. map_name => 'town_2026' or 'postcodes.town_2026'.")));
  for (;;) {
    StringInfoData b;
    initStringInfo(&b);
    while (scanner_isspace(*p)) ++p;
    if (*p == '"') {
      ++p;
      for (;;) {
        if (*p == '\0') goto bad;
        if (*p == '"') {
          if (p[1] != '"') break;
          ++p;
        }
        appendStringInfoChar(&b, *p++);
      }
      ++p;
      if (b.len == 0) goto bad;
    } else {
      const char *s = p;
      while (*p && *p != '.' && *p != '"' && !scanner_isspace(*p)) ++p;
      if (p == s) goto bad;
      appendStringInfoString(&b, downcase_identifier(s, (int)(p - s), false, false));
    }
    if (b.len > PPC_MAX_MAP_NAME)
      ereport(ERROR, (errcode(ERRCODE_NAME_TOO_LONG),
                      errmsg("ppc: map_name \"%s\" has a part of %d bytes, at most %d are allowed", given, b.len,
                             PPC_MAX_MAP_NAME),
                      errhint("Map and schema names are identifiers, as table names are: at most %d bytes.",
                              PPC_MAX_MAP_NAME)));
    if (n == 2) goto bad;
    parts[n++] = b.data;
    while (scanner_isspace(*p)) ++p;
    if (*p == '\0') break;
    if (*p != '.') goto bad;
    ++p;
  }
  out->schema = n == 2 ? parts[0] : NULL;
  out->name = parts[n - 1];
  return;
bad:
  ereport(ERROR, (errcode(ERRCODE_INVALID_NAME), errmsg("ppc: map_name \"%s\" is not a valid map name", given),
                  errhint("A map is named like a table: town_2026, \"Town 2026\" in double quotes, or with its "
                          "schema: postcodes.town_2026.")));
}

char *ppc_map_qualified(Oid nsp, const char *name) {
  char *schema = get_namespace_name(nsp);
  return quote_qualified_identifier(schema ? schema : "?", name);
}

/* ppc.map read directly through its name index (a lookup reads it on
 * every call: an index scan costs a few microseconds, an SPI query ten
 * times that). Its OIDs and column numbers, checked when they change. */
typedef struct MapCatalog {
  Oid rel, idx;
  AttrNumber id, name, table[4], srid, rows;
} MapCatalog;
static MapCatalog cat;

static AttrNumber catalog_column(Relation r, const char *col, Oid type) {
  TupleDesc td = RelationGetDescr(r);
  int k;
  for (k = 0; k < td->natts; ++k) {
    Form_pg_attribute a = TupleDescAttr(td, k);
    if (!a->attisdropped && strcmp(NameStr(a->attname), col) == 0) {
      if (a->atttypid != type) break;
      return a->attnum;
    }
  }
  ereport(ERROR, (errcode(ERRCODE_DATA_CORRUPTED), errmsg("ppc: ppc.map has no column %s of the expected type", col),
                  errhint("The catalog was altered by hand: reinstall the extension.")));
  return InvalidAttrNumber; /* not reached */
}

static Relation catalog_open(void) {
  Oid nsp = get_namespace_oid("ppc", false);
  Oid rel = get_relname_relid("map", nsp), idx = get_relname_relid("map_name_idx", nsp);
  Relation r;
  if (!OidIsValid(rel) || !OidIsValid(idx)) elog(ERROR, "ppc: the catalog ppc.map or its index is missing");
  r = table_open(rel, AccessShareLock);
  if (rel != cat.rel || idx != cat.idx) {
    static const char *const tcols[4] = {"face_table", "edge_table", "region_table", "anomaly_table"};
    int k;
    cat.id = catalog_column(r, "id", INT8OID);
    cat.name = catalog_column(r, "name", TEXTOID);
    for (k = 0; k < 4; ++k) cat.table[k] = catalog_column(r, tcols[k], REGCLASSOID);
    cat.srid = catalog_column(r, "srid", INT4OID);
    cat.rows = catalog_column(r, "rows_changed", INT8OID);
    cat.rel = rel;
    cat.idx = idx;
  }
  return r;
}

/* The map `name` in schema nsp, or in the first schema of the caller's
 * search_path that has one (nsp invalid). latest: read the catalog with a
 * new snapshot (what committed meanwhile), else with the statement's. */
static bool map_find_in(Oid nsp, const char *name, bool latest, PpcMap *m) {
  Relation r = catalog_open();
  ScanKeyData key;
  SysScanDesc scan;
  HeapTuple tup;
  PpcMap found[16];
  int n = 0, k;
  bool hit = false;
  Snapshot snap = latest || !ActiveSnapshotSet() ? GetLatestSnapshot() : GetActiveSnapshot();
  List *path;
  ListCell *lc;
  ScanKeyEntryInitialize(&key, 0, cat.name, BTEqualStrategyNumber, InvalidOid, C_COLLATION_OID, F_TEXTEQ,
                         CStringGetTextDatum(name));
  scan = systable_beginscan(r, cat.idx, true, snap, 1, &key);
  while (HeapTupleIsValid(tup = systable_getnext(scan))) {
    TupleDesc td = RelationGetDescr(r);
    bool isnull;
    PpcMap *f;
    Oid regions = DatumGetObjectId(heap_getattr(tup, cat.table[PPC_REGIONS], td, &isnull));
    Oid where = isnull ? InvalidOid : get_rel_namespace(regions);
    if (!OidIsValid(where) || (OidIsValid(nsp) && where != nsp)) continue; /* elsewhere, or its tables are gone */
    if (n == (int)lengthof(found)) break; /* a name in more than 16 schemas: the first 16 found */
    f = &found[n++];
    f->nsp = where;
    f->id = DatumGetInt64(heap_getattr(tup, cat.id, td, &isnull));
    for (k = 0; k < 4; ++k) f->table[k] = DatumGetObjectId(heap_getattr(tup, cat.table[k], td, &isnull));
    f->srid = DatumGetInt32(heap_getattr(tup, cat.srid, td, &isnull));
    f->rows_changed = DatumGetInt64(heap_getattr(tup, cat.rows, td, &isnull));
  }
  systable_endscan(scan);
  table_close(r, AccessShareLock);
  if (n == 0) return false;
  path = OidIsValid(nsp) ? list_make1_oid(nsp) : fetch_search_path(false);
  foreach (lc, path) {
    for (k = 0; k < n && !hit; ++k)
      if (found[k].nsp == lfirst_oid(lc)) {
        *m = found[k];
        strlcpy(m->name, name, sizeof m->name);
        hit = true;
      }
    if (hit) break;
  }
  list_free(path);
  return hit;
}

bool ppc_map_find(const char *given, PpcMap *m) {
  PpcMapName n;
  Oid nsp = InvalidOid;
  ppc_parse_map_name(given, &n);
  if (n.schema) {
    nsp = get_namespace_oid(n.schema, true);
    if (!OidIsValid(nsp)) return false;
  }
  return map_find_in(nsp, n.name, false, m);
}

void ppc_map_find_or_error(const char *given, PpcMap *m) {
  if (!ppc_map_find(given, m))
    ereport(ERROR, (errcode(ERRCODE_UNDEFINED_OBJECT), errmsg("ppc: there is no map \"%s\"", given),
                    errhint("Build one with ppc_build_map(edges, parcels, map_name => ...); the maps you can read "
                            "are in ppc.maps (an unqualified name is looked up through search_path).")));
}

Oid ppc_map_create_target(const char *given, char **name) {
  PpcMapName n;
  Oid nsp;
  AclResult acl;
  ppc_parse_map_name(given, &n);
  if (n.schema) {
    nsp = get_namespace_oid(n.schema, true);
    if (!OidIsValid(nsp))
      ereport(ERROR, (errcode(ERRCODE_UNDEFINED_SCHEMA),
                      errmsg("ppc: schema \"%s\" of map \"%s\" does not exist", n.schema, given),
                      errhint("Create the schema first (CREATE SCHEMA %s), or name a map in an existing one.",
                              quote_identifier(n.schema))));
  } else {
    List *path = fetch_search_path(false);
    if (path == NIL)
      ereport(ERROR, (errcode(ERRCODE_UNDEFINED_SCHEMA),
                      errmsg("ppc: no schema has been selected to create map \"%s\" in", given),
                      errhint("Name the map with its schema, e.g. map_name => 'postcodes.%s', or set search_path.",
                              n.name)));
    nsp = linitial_oid(path);
  }
  if (isAnyTempNamespace(nsp) || IsCatalogNamespace(nsp) || IsToastNamespace(nsp))
    ereport(ERROR, (errcode(ERRCODE_INVALID_SCHEMA_NAME),
                    errmsg("ppc: a map cannot be made in schema %s", quote_identifier(get_namespace_name(nsp))),
                    errhint("Name the map with an ordinary schema, e.g. map_name => 'public.%s'.", n.name)));
  acl = pg_namespace_aclcheck(nsp, GetUserId(), ACL_CREATE);
  if (acl != ACLCHECK_OK)
    ereport(ERROR, (errcode(ERRCODE_INSUFFICIENT_PRIVILEGE),
                    errmsg("ppc: permission denied to create map \"%s\" in schema %s", given,
                           quote_identifier(get_namespace_name(nsp))),
                    errhint("A map is made of tables: it needs CREATE on its schema (GRANT CREATE ON SCHEMA %s TO "
                            "...), or name a map in a schema of yours.",
                            quote_identifier(get_namespace_name(nsp)))));
  *name = n.name;
  return nsp;
}

/* The lock tag of a map name in a schema. */
static void name_tag(LOCKTAG *tag, Oid nsp, const char *name) {
  Oid map_rel = get_relname_relid("map", get_namespace_oid("ppc", false));
  uint32 h1 = (uint32)hash_bytes_extended((const unsigned char *)name, (int)strlen(name), nsp);
  uint32 h2 = (uint32)(hash_bytes_extended((const unsigned char *)name, (int)strlen(name), 0x70706321ULL + nsp) &
                       0xffff);
  SET_LOCKTAG_OBJECT(*tag, MyDatabaseId, map_rel, h1, (uint16)h2);
}

static void require_own(const char *given, const PpcMap *m) {
  Oid owner;
  HeapTuple tup = SearchSysCache1(RELOID, ObjectIdGetDatum(m->table[PPC_REGIONS]));
  if (!HeapTupleIsValid(tup)) return; /* its tables are gone: a broken map anybody may replace */
  owner = ((Form_pg_class)GETSTRUCT(tup))->relowner;
  ReleaseSysCache(tup);
  if (!has_privs_of_role(GetUserId(), owner)) {
    char *who = GetUserNameFromId(owner, true);
    ereport(ERROR, (errcode(ERRCODE_INSUFFICIENT_PRIVILEGE),
                    errmsg("ppc: map \"%s\" belongs to role %s", given, who ? quote_identifier(who) : "?"),
                    errhint("Choose another map_name, or ask its owner to drop it.")));
  }
}

bool ppc_map_claim(Oid nsp, const char *name, const char *given, PpcMap *existing) {
  LOCKTAG tag;
  /* Only a role that may create in the schema gets here (checked by the
   * caller), so nobody else can hold up the owner's builds by asking for
   * its names; another role's map is refused before the lock too. */
  if (map_find_in(nsp, name, true, existing)) require_own(given, existing);
  name_tag(&tag, nsp, name);
  if (LockAcquire(&tag, ExclusiveLock, false, true) == LOCKACQUIRE_NOT_AVAIL) {
    ereport(NOTICE, (errmsg("ppc: waiting for another session's build or drop of map \"%s\" to finish", given)));
    (void)LockAcquire(&tag, ExclusiveLock, false, false);
  }
  /* What the other session did is committed (or undone) now: see it,
   * also in the catalog caches (its new tables' pg_class rows). */
  AcceptInvalidationMessages();
  CommandCounterIncrement();
  if (!map_find_in(nsp, name, true, existing)) return false;
  require_own(given, existing);
  return true;
}

/* ---- statements ---- */

uint64 ppc_exec_own(const char *sql, int nargs, Oid *types, Datum *values, const char *nulls, int expect) {
  int rc = SPI_execute_with_args(sql, nargs, types, values, nulls, false, 0);
  if (rc != expect) elog(ERROR, "ppc: storing the map failed (%s): %s", SPI_result_code_string(rc), sql);
  return SPI_processed;
}

int ppc_fixed_search_path_begin(const char *path) {
  int level = NewGUCNestLevel();
  (void)set_config_option("search_path", path, PGC_USERSET, PGC_S_SESSION, GUC_ACTION_SAVE, true, 0, false);
  return level;
}

void ppc_fixed_search_path_end(int level) { AtEOXact_GUC(true, level); }

static const char *const kind_names[4] = {"faces", "edges", "regions", "anomalies"};

/* The columns of the per-map tables (geometry type and SRID filled in). */
static const char *table_columns(int k, const char *pgis, int32 srid) {
  switch (k) {
    case PPC_FACES:
      return psprintf("face_id integer NOT NULL, parcel_id text, source_face_id integer NOT NULL, "
                      "origin text NOT NULL CHECK (origin IN ('addressed', 'unaddressed', 'infrastructure', 'no_parcel')), "
                      "postcodes text[], iteration integer, q float8 NOT NULL, "
                      "area float8 NOT NULL, region_id integer, geom %s.geometry(Geometry,%d) NOT NULL",
                      pgis, srid);
    case PPC_EDGES:
      return psprintf("edge_id integer NOT NULL, left_face integer NOT NULL, right_face integer NOT NULL, "
                      "kind text NOT NULL CHECK (kind IN ('boundary', 'skeleton', 'split')), geom %s.geometry(Geometry,%d) NOT NULL",
                      pgis, srid);
    case PPC_REGIONS:
      return psprintf("region_id integer NOT NULL, postcode text, postcodes text[], n_faces integer NOT NULL, "
                      "n_addressed integer NOT NULL, n_assigned integer NOT NULL, n_parts integer NOT NULL, "
                      "q float8 NOT NULL, area float8 NOT NULL, geom %s.geometry(Geometry,%d) NOT NULL",
                      pgis, srid);
    default:
      return psprintf("kind text NOT NULL, parcel_id text, face_id integer, detail text, geom %s.geometry",
                      pgis);
  }
}

/* The privileges granted on an old table, granted again on its successor
 * (as CREATE OR REPLACE keeps them). Runs in SPI as the caller. */
static void copy_grants(Oid from, const char *to) {
  Oid t[1] = {OIDOID};
  Datum v[1];
  uint64 i, n;
  SPITupleTable *tt;
  v[0] = ObjectIdGetDatum(from);
  ppc_exec_own("SELECT a.grantee, a.privilege_type, a.is_grantable FROM pg_catalog.pg_class c, "
           "pg_catalog.aclexplode(c.relacl) a WHERE c.oid OPERATOR(pg_catalog.=) $1 "
           "AND a.grantee OPERATOR(pg_catalog.<>) c.relowner",
           1, t, v, NULL, SPI_OK_SELECT);
  tt = SPI_tuptable;
  n = SPI_processed;
  for (i = 0; i < n; ++i) {
    bool isnull;
    Oid grantee = DatumGetObjectId(SPI_getbinval(tt->vals[i], tt->tupdesc, 1, &isnull));
    char *priv = SPI_getvalue(tt->vals[i], tt->tupdesc, 2);
    bool grantable = DatumGetBool(SPI_getbinval(tt->vals[i], tt->tupdesc, 3, &isnull));
    const char *who = grantee == InvalidOid ? "PUBLIC" : GetUserNameFromId(grantee, true);
    if (who == NULL || priv == NULL || strspn(priv, "ABCDEFGHIJKLMNOPQRSTUVWXYZ ") != strlen(priv)) continue;
    ppc_exec_own(psprintf("GRANT %s ON %s TO %s%s", priv, to, grantee == InvalidOid ? who : quote_identifier(who),
                      grantable ? " WITH GRANT OPTION" : ""),
             0, NULL, NULL, NULL, SPI_OK_UTILITY);
  }
}

/* The next build's number (the sequence is the extension owner's). */
static int64 next_map_id(void) {
  PpcAsOwner s = {0};
  volatile int64 id = 0;
  PG_TRY();
  {
    bool isnull;
    ppc_as_owner_begin(&s);
    ppc_exec_own("SELECT pg_catalog.nextval('ppc.map_id_seq')", 0, NULL, NULL, NULL, SPI_OK_SELECT);
    id = DatumGetInt64(SPI_getbinval(SPI_tuptable->vals[0], SPI_tuptable->tupdesc, 1, &isnull));
  }
  PG_CATCH();
  {
    ppc_as_owner_end(&s);
    PG_RE_THROW();
  }
  PG_END_TRY();
  ppc_as_owner_end(&s);
  return id;
}

void ppc_map_store(Oid nsp, const char *name, const PpcMap *old, const PpcMapMeta *meta, const PpcRowSource src[4],
                   uint64 counts[4], PpcMap *out) {
  const char *pgis = ppc_postgis_schema();
  const char *ext = quote_identifier(get_namespace_name(ppc_extension_namespace()));
  char *qualified[4], *rels[4];
  char base[40];
  int k, level;
  int64 id;
  PpcAsOwner s = {0};
  instr_time t0, t1, t2, t3;

  id = next_map_id();

  /* the tables, as the caller, with ppc's own statements only */
  INSTR_TIME_SET_CURRENT(t0);
  strlcpy(base, name, pg_mbcliplen(name, (int)strlen(name), 28) + 1);
  level = ppc_fixed_search_path_begin("pg_catalog, pg_temp");
  for (k = 0; k < 4; ++k) {
    char *rel = psprintf("%s_ppc" INT64_FORMAT "_%s", base, id, kind_names[k]);
    qualified[k] = ppc_map_qualified(nsp, rel);
    if (OidIsValid(get_relname_relid(rel, nsp)))
      ereport(ERROR, (errcode(ERRCODE_DUPLICATE_TABLE),
                      errmsg("ppc: cannot store map \"%s\": relation %s already exists", name, qualified[k]),
                      errhint("ppc names a map's tables <map>_ppc<build number>_<kind>; rename that relation or build "
                              "again (the next build gets another number).")));
    ppc_exec_own(psprintf("CREATE TABLE %s (%s)", qualified[k], table_columns(k, pgis, meta->srid)), 0, NULL, NULL,
             NULL, SPI_OK_UTILITY);
    if (src[k].direct) {
      Relation r = table_open(get_relname_relid(rel, nsp), RowExclusiveLock);
      counts[k] = src[k].direct(r, k, meta->srid);
      table_close(r, NoLock);
      CommandCounterIncrement();
    } else {
      Oid t[1] = {src[k].argtype};
      Datum v[1] = {src[k].arg};
      counts[k] = ppc_exec_own(psprintf("INSERT INTO %s %s", qualified[k], src[k].sql), src[k].nargs, t, v,
                           src[k].isnull ? "n" : NULL, SPI_OK_INSERT);
    }
    rels[k] = rel;
    CHECK_FOR_INTERRUPTS();
  }
  INSTR_TIME_SET_CURRENT(t1);
  /* indexes in bulk, after the rows (PostGIS sorts a GiST build). The
   * edges get no GiST index: no lookup searches them by location, and at
   * 1M parcels (4.9M edges) it would cost about 13 s of the storing */
  ppc_exec_own(psprintf("ALTER TABLE %s ADD PRIMARY KEY (face_id)", qualified[PPC_FACES]), 0, NULL, NULL, NULL,
           SPI_OK_UTILITY);
  ppc_exec_own(psprintf("CREATE INDEX ON %s USING gist (geom)", qualified[PPC_FACES]), 0, NULL, NULL, NULL,
           SPI_OK_UTILITY);
  ppc_exec_own(psprintf("ALTER TABLE %s ADD PRIMARY KEY (edge_id)", qualified[PPC_EDGES]), 0, NULL, NULL, NULL,
           SPI_OK_UTILITY);
  ppc_exec_own(psprintf("ALTER TABLE %s ADD PRIMARY KEY (region_id)", qualified[PPC_REGIONS]), 0, NULL, NULL, NULL,
           SPI_OK_UTILITY);
  ppc_exec_own(psprintf("CREATE INDEX ON %s USING gist (geom)", qualified[PPC_REGIONS]), 0, NULL, NULL, NULL,
           SPI_OK_UTILITY);
  ppc_exec_own(psprintf("CREATE INDEX ON %s USING gin (postcodes)", qualified[PPC_REGIONS]), 0, NULL, NULL, NULL,
           SPI_OK_UTILITY);
  INSTR_TIME_SET_CURRENT(t2);
  /* the tables lookups read; autovacuum analyzes the others soon */
  ppc_exec_own(psprintf("ANALYZE %s, %s", qualified[PPC_FACES], qualified[PPC_REGIONS]), 0, NULL, NULL, NULL,
           SPI_OK_UTILITY);
  INSTR_TIME_SET_CURRENT(t3);
  out->store_seconds[0] = INSTR_TIME_GET_DOUBLE(t1) - INSTR_TIME_GET_DOUBLE(t0);
  out->store_seconds[1] = INSTR_TIME_GET_DOUBLE(t2) - INSTR_TIME_GET_DOUBLE(t1);
  out->store_seconds[2] = INSTR_TIME_GET_DOUBLE(t3) - INSTR_TIME_GET_DOUBLE(t2);
  ppc_exec_own(psprintf("CREATE TRIGGER ppc_rows_changed AFTER INSERT OR UPDATE OR DELETE OR TRUNCATE ON %s "
                    "FOR EACH STATEMENT EXECUTE FUNCTION %s._ppc_region_rows_changed()",
                    qualified[PPC_REGIONS], ext),
           0, NULL, NULL, NULL, SPI_OK_UTILITY);
  for (k = 0; k < 4; ++k) {
    char *what = psprintf("the %s of ppc map %s (build " INT64_FORMAT "); see ppc.maps", kind_names[k],
                          ppc_map_qualified(nsp, name), id);
    ppc_exec_own(psprintf("COMMENT ON TABLE %s IS %s", qualified[k], quote_literal_cstr(what)), 0, NULL, NULL, NULL,
             SPI_OK_UTILITY);
    if (old) copy_grants(old->table[k], qualified[k]);
    out->table[k] = get_relname_relid(rels[k], nsp);
    if (!OidIsValid(out->table[k])) elog(ERROR, "ppc: the new table %s is not there", qualified[k]);
  }
  ppc_fixed_search_path_end(level);

  /* the catalog row points at them; the old tables are retired */
  PG_TRY();
  {
    Oid types[15] = {INT8OID, TEXTOID, OIDOID, OIDOID, OIDOID, OIDOID, INT4OID, TEXTOID, TEXTOID, JSONBOID, JSONBOID,
                     FLOAT8OID, meta->extent_type, FLOAT8OID, INT8OID};
    Datum values[15];
    char nulls[16] = "               ";
    const char *pgis_fn = pgis;
    ppc_as_owner_begin(&s);
    values[0] = Int64GetDatum(id);
    values[1] = CStringGetTextDatum(name);
    for (k = 0; k < 4; ++k) values[2 + k] = ObjectIdGetDatum(out->table[k]);
    values[6] = Int32GetDatum(meta->srid);
    values[7] = meta->edges_table;
    values[8] = meta->parcels_table;
    values[9] = meta->parameters;
    values[10] = meta->stats;
    values[11] = Float8GetDatum(meta->q);
    values[12] = meta->extent;
    if (!meta->has_extent) nulls[12] = 'n';
    values[13] = Float8GetDatum(meta->snap > 0 ? meta->snap : 0);
    values[14] = Int64GetDatum(old ? old->id : 0);
    if (old) {
      uint64 n = ppc_exec_own(
          psprintf("UPDATE ppc.map m SET id = $1, name = $2, face_table = $3::pg_catalog.oid::pg_catalog.regclass, "
                   "edge_table = $4::pg_catalog.oid::pg_catalog.regclass, "
                   "region_table = $5::pg_catalog.oid::pg_catalog.regclass, "
                   "anomaly_table = $6::pg_catalog.oid::pg_catalog.regclass, srid = $7, built_at = pg_catalog.now(), "
                   "edges_table = $8, parcels_table = $9, parameters = $10, stats = $11, q = $12, rows_changed = 0, "
                   "extent = CASE WHEN $14 OPERATOR(pg_catalog.>) 0 THEN %s.st_snaptogrid($13, $14) ELSE $13 END "
                   "WHERE m.id OPERATOR(pg_catalog.=) $15",
                   pgis_fn),
          15, types, values, nulls, SPI_OK_UPDATE);
      if (n != 1)
        ereport(ERROR, (errcode(ERRCODE_T_R_SERIALIZATION_FAILURE),
                        errmsg("ppc: could not replace map \"%s\": it was changed by a concurrent transaction", name),
                        errhint("Build it again.")));
      for (k = 0; k < 4; ++k) {
        Oid rt[3] = {OIDOID, INT8OID, TEXTOID};
        Datum rv[3];
        if (!SearchSysCacheExists1(RELOID, ObjectIdGetDatum(old->table[k]))) continue;
        rv[0] = ObjectIdGetDatum(old->table[k]);
        rv[1] = Int64GetDatum(old->id);
        rv[2] = CStringGetTextDatum(name);
        ppc_exec_own("INSERT INTO ppc.retired(relid, map_id, map_name, retired_xid) VALUES "
                 "($1::pg_catalog.oid::pg_catalog.regclass, $2, $3, pg_catalog.pg_current_xact_id()) "
                 "ON CONFLICT (relid) DO NOTHING",
                 3, rt, rv, NULL, SPI_OK_INSERT);
      }
    } else
      ppc_exec_own(psprintf("INSERT INTO ppc.map(id, name, face_table, edge_table, region_table, anomaly_table, srid, "
                        "edges_table, parcels_table, parameters, stats, q, extent) VALUES ($1, $2, "
                        "$3::pg_catalog.oid::pg_catalog.regclass, $4::pg_catalog.oid::pg_catalog.regclass, "
                        "$5::pg_catalog.oid::pg_catalog.regclass, $6::pg_catalog.oid::pg_catalog.regclass, $7, $8, $9, "
                        "$10, $11, $12, CASE WHEN $14 OPERATOR(pg_catalog.>) 0 THEN %s.st_snaptogrid($13, $14) ELSE "
                        "$13 END) ",
                        pgis_fn),
               14, types, values, nulls, SPI_OK_INSERT);
  }
  PG_CATCH();
  {
    ppc_as_owner_end(&s);
    PG_RE_THROW();
  }
  PG_END_TRY();
  ppc_as_owner_end(&s);
  out->id = id;
  out->nsp = nsp;
  strlcpy(out->name, name, sizeof out->name);
  out->srid = meta->srid;
  out->rows_changed = 0;
}

void ppc_map_retire(const PpcMap *m) {
  PpcAsOwner s = {0};
  PG_TRY();
  {
    int k;
    Oid t1[1] = {INT8OID};
    Datum v1[1];
    ppc_as_owner_begin(&s);
    for (k = 0; k < 4; ++k) {
      Oid rt[3] = {OIDOID, INT8OID, TEXTOID};
      Datum rv[3];
      if (!SearchSysCacheExists1(RELOID, ObjectIdGetDatum(m->table[k]))) continue;
      rv[0] = ObjectIdGetDatum(m->table[k]);
      rv[1] = Int64GetDatum(m->id);
      rv[2] = CStringGetTextDatum(m->name);
      ppc_exec_own("INSERT INTO ppc.retired(relid, map_id, map_name, retired_xid) VALUES "
               "($1::pg_catalog.oid::pg_catalog.regclass, $2, $3, pg_catalog.pg_current_xact_id()) "
               "ON CONFLICT (relid) DO NOTHING",
               3, rt, rv, NULL, SPI_OK_INSERT);
    }
    v1[0] = Int64GetDatum(m->id);
    ppc_exec_own("DELETE FROM ppc.map m WHERE m.id OPERATOR(pg_catalog.=) $1", 1, t1, v1, NULL, SPI_OK_DELETE);
  }
  PG_CATCH();
  {
    ppc_as_owner_end(&s);
    PG_RE_THROW();
  }
  PG_END_TRY();
  ppc_as_owner_end(&s);
}

/* ---- dropping retired tables ---- */

/* Whether every snapshot of this database sees transaction `retired` as
 * finished: it precedes the oldest xmin (and xid) of every backend here. */
static bool invisible_to_all(FullTransactionId retired, TransactionId horizon) {
  FullTransactionId next = ReadNextFullTransactionId();
  TransactionId xid;
  if (U64FromFullTransactionId(retired) >= U64FromFullTransactionId(next)) return true; /* from another cluster (restored) */
  if (U64FromFullTransactionId(next) - U64FromFullTransactionId(retired) >= ((uint64)1 << 31)) return true;
  xid = XidFromFullTransactionId(retired);
  if (TransactionIdIsCurrentTransactionId(xid)) return false;
  return TransactionIdIsNormal(horizon) && TransactionIdPrecedes(xid, horizon);
}

/* Drops table relid now if nobody holds a lock on it; false (and a note)
 * if it cannot be dropped now. Runs in SPI, as the extension's owner. */
static bool drop_retired(Oid relid, char **note) {
  MemoryContext mcxt = CurrentMemoryContext;
  ResourceOwner owner = CurrentResourceOwner;
  volatile bool dropped = false;
  *note = NULL;
  BeginInternalSubTransaction(NULL);
  MemoryContextSwitchTo(mcxt);
  PG_TRY();
  {
    if (ConditionalLockRelationOid(relid, AccessExclusiveLock)) {
      char *rel = get_rel_name(relid);
      Oid nsp = get_rel_namespace(relid);
      if (rel && OidIsValid(nsp))
        ppc_exec_own(psprintf("DROP TABLE %s", ppc_map_qualified(nsp, rel)), 0, NULL, NULL, NULL, SPI_OK_UTILITY);
      dropped = true;
    } else
      *note = "in use";
    ReleaseCurrentSubTransaction();
    MemoryContextSwitchTo(mcxt);
    CurrentResourceOwner = owner;
  }
  PG_CATCH();
  {
    ErrorData *e;
    MemoryContextSwitchTo(mcxt);
    e = CopyErrorData();
    FlushErrorState();
    RollbackAndReleaseCurrentSubTransaction();
    MemoryContextSwitchTo(mcxt);
    CurrentResourceOwner = owner;
    if (e->sqlerrcode == ERRCODE_QUERY_CANCELED) ReThrowError(e);
    *note = e->message ? e->message : "error";
    dropped = false;
  }
  PG_END_TRY();
  return dropped;
}

int ppc_vacuum_retired(int limit) {
  PpcAsOwner s = {0};
  volatile int dropped = 0;
  PG_TRY();
  {
    Relation rel;
    TransactionId horizon;
    uint64 i, n;
    SPITupleTable *tt;
    ppc_as_owner_begin(&s);
    /* maps whose tables were dropped by hand: their remaining tables go too */
    /* Rows another transaction has locked (its own vacuum deleting or
     * noting them, a rebuild updating a map) are skipped, not waited for:
     * nobody waits for a vacuum. */
    ppc_exec_own("WITH gone AS (DELETE FROM ppc.map m WHERE m.id OPERATOR(pg_catalog.=) ANY (ARRAY(SELECT x.id "
             "FROM ppc.map x WHERE 4 OPERATOR(pg_catalog.<>) (SELECT pg_catalog.count(*) "
             "FROM pg_catalog.pg_class c WHERE c.oid OPERATOR(pg_catalog.=) ANY (ARRAY[x.face_table, x.edge_table, "
             "x.region_table, x.anomaly_table]::pg_catalog.oid[])) FOR UPDATE OF x SKIP LOCKED)) RETURNING m.*) "
             "INSERT INTO ppc.retired(relid, map_id, map_name, retired_xid) "
             "SELECT t.relid, g.id, g.name, pg_catalog.pg_current_xact_id() FROM gone g, "
             "LATERAL (VALUES (g.face_table), (g.edge_table), (g.region_table), (g.anomaly_table)) t(relid) "
             "WHERE EXISTS (SELECT 1 FROM pg_catalog.pg_class c WHERE c.oid OPERATOR(pg_catalog.=) t.relid::pg_catalog.oid) "
             "ON CONFLICT (relid) DO NOTHING",
             0, NULL, NULL, NULL, SPI_OK_INSERT);
    /* tables of ppc's (they depend on the extension) that no catalog row
     * names: their map's row was deleted or truncated by hand */
    {
      Oid t[1] = {OIDOID};
      Datum v[1];
      v[0] = ObjectIdGetDatum(get_extension_oid("ppc", false));
      ppc_exec_own("INSERT INTO ppc.retired(relid, map_id, map_name, retired_xid) "
               "SELECT d.objid::pg_catalog.regclass, 0, c.relname, pg_catalog.pg_current_xact_id() "
               "FROM pg_catalog.pg_depend d JOIN pg_catalog.pg_class c ON c.oid OPERATOR(pg_catalog.=) d.objid "
               "WHERE d.classid OPERATOR(pg_catalog.=) 'pg_catalog.pg_class'::pg_catalog.regclass "
               "AND d.refclassid OPERATOR(pg_catalog.=) 'pg_catalog.pg_extension'::pg_catalog.regclass "
               "AND d.refobjid OPERATOR(pg_catalog.=) $1 AND d.deptype OPERATOR(pg_catalog.=) 'n' "
               "AND NOT EXISTS (SELECT 1 FROM ppc.map m WHERE d.objid OPERATOR(pg_catalog.=) ANY (ARRAY[m.face_table, "
               "m.edge_table, m.region_table, m.anomaly_table]::pg_catalog.oid[])) "
               "AND NOT EXISTS (SELECT 1 FROM ppc.retired r WHERE r.relid::pg_catalog.oid OPERATOR(pg_catalog.=) d.objid) "
               "ON CONFLICT (relid) DO NOTHING",
               1, t, v, NULL, SPI_OK_INSERT);
    }
    ppc_exec_own(psprintf("SELECT r.relid::pg_catalog.oid, r.retired_xid::pg_catalog.text FROM ppc.retired r "
                      "ORDER BY r.retired_at, r.relid::pg_catalog.oid LIMIT %d FOR UPDATE OF r SKIP LOCKED",
                      limit),
             0, NULL, NULL, NULL, SPI_OK_SELECT);
    tt = SPI_tuptable;
    n = SPI_processed;
    rel = table_open(get_relname_relid("retired", get_namespace_oid("ppc", false)), AccessShareLock);
    horizon = GetOldestNonRemovableTransactionId(rel);
    table_close(rel, AccessShareLock);
    for (i = 0; i < n; ++i) {
      bool isnull;
      Oid relid = DatumGetObjectId(SPI_getbinval(tt->vals[i], tt->tupdesc, 1, &isnull));
      char *xtext = SPI_getvalue(tt->vals[i], tt->tupdesc, 2);
      FullTransactionId fx = FullTransactionIdFromU64(xtext ? strtou64(xtext, NULL, 10) : 0);
      char *note = NULL;
      Oid t[2] = {OIDOID, TEXTOID};
      Datum v[2];
      bool gone;
      CHECK_FOR_INTERRUPTS();
      if (!invisible_to_all(fx, horizon)) continue;
      gone = !SearchSysCacheExists1(RELOID, ObjectIdGetDatum(relid));
      if (!gone && drop_retired(relid, &note)) {
        gone = true;
        ++dropped;
      }
      v[0] = ObjectIdGetDatum(relid);
      if (gone)
        ppc_exec_own("DELETE FROM ppc.retired r WHERE r.relid::pg_catalog.oid OPERATOR(pg_catalog.=) $1", 1, t, v, NULL,
                 SPI_OK_DELETE);
      else {
        v[1] = CStringGetTextDatum(note ? note : "");
        ppc_exec_own("UPDATE ppc.retired r SET note = $2 WHERE r.relid::pg_catalog.oid OPERATOR(pg_catalog.=) $1", 2, t,
                 v, NULL, SPI_OK_UPDATE);
      }
    }
  }
  PG_CATCH();
  {
    ppc_as_owner_end(&s);
    PG_RE_THROW();
  }
  PG_END_TRY();
  ppc_as_owner_end(&s);
  return dropped;
}

/* ---- SQL-callable ---- */

PPC_FUNCTION(ppc_drop_map);
PPC_FUNCTION(ppc_store_map);
PPC_FUNCTION(ppc_vacuum_maps);
PPC_FUNCTION(ppc_map_id);
PPC_FUNCTION(ppc_qualify_map);
PPC_FUNCTION(ppc_qualify_new_map);
PPC_FUNCTION(ppc_check_new_map);

Datum ppc_map_id(PG_FUNCTION_ARGS) {
  PpcMap m;
  if (PG_ARGISNULL(0))
    ereport(ERROR, (errcode(ERRCODE_NULL_VALUE_NOT_ALLOWED), errmsg("ppc: map_name must not be NULL")));
  if (SPI_connect() != SPI_OK_CONNECT) elog(ERROR, "ppc: SPI_connect failed");
  ppc_map_find_or_error(text_to_cstring(PG_GETARG_TEXT_PP(0)), &m);
  SPI_finish();
  PG_RETURN_INT64(m.id);
}

Datum ppc_qualify_map(PG_FUNCTION_ARGS) {
  PpcMap m;
  char *q;
  if (PG_ARGISNULL(0)) PG_RETURN_NULL();
  if (SPI_connect() != SPI_OK_CONNECT) elog(ERROR, "ppc: SPI_connect failed");
  ppc_map_find_or_error(text_to_cstring(PG_GETARG_TEXT_PP(0)), &m);
  SPI_finish();
  q = ppc_map_qualified(m.nsp, m.name);
  PG_RETURN_TEXT_P(cstring_to_text(q));
}

/* _ppc_check_new_map(map_name): the qualified name, when the caller may
 * make a map of that name (CREATE on its schema) and replace the one there
 * is (its owner); else the error a build would give when storing. Takes no
 * lock: a build about to start long work calls it to fail early. */
Datum ppc_check_new_map(PG_FUNCTION_ARGS) {
  char *name, *given;
  Oid nsp;
  PpcMap m;
  if (PG_ARGISNULL(0))
    ereport(ERROR, (errcode(ERRCODE_INVALID_PARAMETER_VALUE), errmsg("ppc: map_name must be a non-empty text")));
  given = text_to_cstring(PG_GETARG_TEXT_PP(0));
  nsp = ppc_map_create_target(given, &name);
  if (map_find_in(nsp, name, true, &m)) require_own(given, &m);
  PG_RETURN_TEXT_P(cstring_to_text(ppc_map_qualified(nsp, name)));
}

Datum ppc_qualify_new_map(PG_FUNCTION_ARGS) {
  char *name;
  Oid nsp;
  if (PG_ARGISNULL(0)) PG_RETURN_NULL();
  nsp = ppc_map_create_target(text_to_cstring(PG_GETARG_TEXT_PP(0)), &name);
  PG_RETURN_TEXT_P(cstring_to_text(ppc_map_qualified(nsp, name)));
}

/* ppc_drop_map(map_name, if_exists): true when the map existed and is
 * gone; a map that does not exist is an error, as for DROP TABLE, or false
 * with if_exists. Its tables are retired. */
Datum ppc_drop_map(PG_FUNCTION_ARGS) {
  char *given;
  bool existed = false, if_exists;
  PpcMap m;
  if (PG_ARGISNULL(0))
    ereport(ERROR, (errcode(ERRCODE_NULL_VALUE_NOT_ALLOWED), errmsg("ppc: map_name must not be NULL")));
  if (PG_ARGISNULL(1))
    ereport(ERROR, (errcode(ERRCODE_NULL_VALUE_NOT_ALLOWED), errmsg("ppc: if_exists must not be NULL")));
  given = text_to_cstring(PG_GETARG_TEXT_PP(0));
  if_exists = PG_GETARG_BOOL(1);
  if (SPI_connect() != SPI_OK_CONNECT) elog(ERROR, "ppc: SPI_connect failed");
  (void)ppc_vacuum_retired(PPC_VACUUM_PER_CALL);
  if (ppc_map_find(given, &m)) {
    Oid nsp = m.nsp;
    char name[NAMEDATALEN];
    strlcpy(name, m.name, sizeof name);
    /* only its owner may drop it (and so wait for its name) */
    require_own(given, &m);
    existed = ppc_map_claim(nsp, name, given, &m);
    if (existed) ppc_map_retire(&m);
  } else {
    /* Not there yet for this statement; it may be being built: a role
     * that may create maps where it would be waits for that build (as for
     * the name's lock) and then drops what it made. */
    PpcMapName n;
    Oid nsp;
    ppc_parse_map_name(given, &n);
    if (n.schema)
      nsp = get_namespace_oid(n.schema, true);
    else {
      List *path = fetch_search_path(false);
      nsp = path != NIL ? linitial_oid(path) : InvalidOid;
    }
    if (OidIsValid(nsp) && pg_namespace_aclcheck(nsp, GetUserId(), ACL_CREATE) == ACLCHECK_OK) {
      existed = ppc_map_claim(nsp, n.name, given, &m);
      if (existed) ppc_map_retire(&m);
    }
  }
  SPI_finish();
  if (!existed && !if_exists)
    ereport(ERROR, (errcode(ERRCODE_UNDEFINED_OBJECT), errmsg("ppc: there is no map \"%s\"", given),
                    errhint("ppc_drop_map(map_name, if_exists => true) drops a map only if it exists; the maps you "
                            "can read are in ppc.maps.")));
  PG_RETURN_BOOL(existed);
}

Datum ppc_vacuum_maps(PG_FUNCTION_ARGS) {
  int n;
  (void)fcinfo;
  if (SPI_connect() != SPI_OK_CONNECT) elog(ERROR, "ppc: SPI_connect failed");
  n = ppc_vacuum_retired(1000000);
  SPI_finish();
  PG_RETURN_INT32(n);
}

/* _ppc_store_map(map_name, srid, edges_table, parcels_table, parameters,
 * stats, q, faces, edges, regions, anomalies): stores a map that was made
 * in SQL (ppc_voronoi_map) from arrays of rows, owned by the caller,
 * replacing the caller's map of that name (map_name qualified). */
Datum ppc_store_map(PG_FUNCTION_ARGS) {
  char *given, *name;
  Oid nsp;
  int i;
  PpcMap old, out;
  bool exists;
  PpcMapMeta meta;
  PpcRowSource src[4];
  uint64 counts[4];
  static const char *const cols[4] = {
      "SELECT r.face_id, r.parcel_id, r.source_face_id, r.origin, r.postcodes, r.iteration, r.q, r.area, "
      "r.region_id, r.geom FROM pg_catalog.unnest($1) r",
      "SELECT r.edge_id, r.left_face, r.right_face, r.kind, r.geom FROM pg_catalog.unnest($1) r",
      "SELECT r.region_id, r.postcode, r.postcodes, r.n_faces, r.n_addressed, r.n_assigned, r.n_parts, r.q, r.area, "
      "r.geom FROM pg_catalog.unnest($1) r",
      "SELECT r.kind, r.parcel_id, r.face_id, r.detail, r.geom FROM pg_catalog.unnest($1) r"};
  for (i = 0; i < 7; ++i)
    if (PG_ARGISNULL(i))
      ereport(ERROR, (errcode(ERRCODE_NULL_VALUE_NOT_ALLOWED), errmsg("ppc: argument %d must not be NULL", i + 1)));
  given = text_to_cstring(PG_GETARG_TEXT_PP(0));
  nsp = ppc_map_create_target(given, &name);
  if (SPI_connect() != SPI_OK_CONNECT) elog(ERROR, "ppc: SPI_connect failed");
  (void)ppc_vacuum_retired(PPC_VACUUM_PER_CALL);
  exists = ppc_map_claim(nsp, name, given, &old);
  memset(&meta, 0, sizeof meta);
  meta.srid = PG_GETARG_INT32(1);
  meta.edges_table = PG_GETARG_DATUM(2);
  meta.parcels_table = PG_GETARG_DATUM(3);
  meta.parameters = PG_GETARG_DATUM(4);
  meta.stats = PG_GETARG_DATUM(5);
  meta.q = PG_GETARG_FLOAT8(6);
  meta.extent_type = ppc_geometry_type();
  meta.has_extent = false;
  for (i = 0; i < 4; ++i) {
    src[i].sql = cols[i];
    src[i].nargs = 1;
    src[i].argtype = get_fn_expr_argtype(fcinfo->flinfo, 7 + i);
    src[i].arg = PG_ARGISNULL(7 + i) ? (Datum)0 : PG_GETARG_DATUM(7 + i);
    src[i].isnull = PG_ARGISNULL(7 + i);
    src[i].direct = NULL;
  }
  ppc_storing = true;
  PG_TRY();
  { ppc_map_store(nsp, name, exists ? &old : NULL, &meta, src, counts, &out); }
  PG_FINALLY();
  { ppc_storing = false; }
  PG_END_TRY();
  SPI_finish();
  PG_RETURN_VOID();
}

/* ---- the per-map tables depend on the extension ---- */

PPC_FUNCTION(ppc_map_depends);

/* Records that table relid depends on extension ext (normal dependency:
 * DROP EXTENSION ppc refuses while maps exist, CASCADE drops them), unless
 * it does already. */
static void depend_on_extension(Oid relid, Oid ext) {
  Relation dep;
  ScanKeyData key[2];
  SysScanDesc scan;
  HeapTuple tup;
  bool found = false;
  ObjectAddress self, ref;
  if (!OidIsValid(relid) || !SearchSysCacheExists1(RELOID, ObjectIdGetDatum(relid))) return;
  dep = table_open(DependRelationId, AccessShareLock);
  ScanKeyInit(&key[0], Anum_pg_depend_classid, BTEqualStrategyNumber, F_OIDEQ, ObjectIdGetDatum(RelationRelationId));
  ScanKeyInit(&key[1], Anum_pg_depend_objid, BTEqualStrategyNumber, F_OIDEQ, ObjectIdGetDatum(relid));
  scan = systable_beginscan(dep, DependDependerIndexId, true, NULL, 2, key);
  while (!found && HeapTupleIsValid(tup = systable_getnext(scan))) {
    Form_pg_depend d = (Form_pg_depend)GETSTRUCT(tup);
    if (d->refclassid == ExtensionRelationId && d->refobjid == ext) found = true;
  }
  systable_endscan(scan);
  table_close(dep, AccessShareLock);
  if (found) return;
  ObjectAddressSet(self, RelationRelationId, relid);
  ObjectAddressSet(ref, ExtensionRelationId, ext);
  recordDependencyOn(&self, &ref, DEPENDENCY_NORMAL);
}

/* Trigger on ppc.map and ppc.retired (AFTER INSERT OR UPDATE FOR EACH
 * ROW): the tables a row names depend on the extension. So also after
 * pg_restore, which recreates the tables without that dependency and then
 * the catalog's rows. */
Datum ppc_map_depends(PG_FUNCTION_ARGS) {
  TriggerData *td = (TriggerData *)fcinfo->context;
  static const char *const cols[] = {"face_table", "edge_table", "region_table", "anomaly_table", "relid"};
  TupleDesc desc;
  HeapTuple row;
  Oid ext;
  int k;
  if (!CALLED_AS_TRIGGER(fcinfo) || !TRIGGER_FIRED_FOR_ROW(td->tg_event))
    elog(ERROR, "ppc: ppc_map_depends is a row trigger function");
  desc = td->tg_relation->rd_att;
  row = TRIGGER_FIRED_BY_UPDATE(td->tg_event) ? td->tg_newtuple : td->tg_trigtuple;
  ext = get_extension_oid("ppc", false);
  for (k = 0; k < (int)lengthof(cols); ++k) {
    int att = SPI_fnumber(desc, cols[k]);
    bool isnull;
    Datum d;
    if (att <= 0) continue;
    d = heap_getattr(row, att, desc, &isnull);
    if (!isnull) depend_on_extension(DatumGetObjectId(d), ext);
  }
  return PointerGetDatum(NULL);
}
