-- A listing of everything extension ppc consists of, one line per fact,
-- sorted: two databases hold the same extension objects when their
-- listings are equal (test/reliability/upgrade.sh compares a database
-- updated from 0.1.0 with a fresh install). Role names, not OIDs; ACLs as
-- grantor/grantee/privilege lines (a NULL ACL as the owner's defaults).
WITH ext AS (SELECT oid, extowner FROM pg_catalog.pg_extension WHERE extname = 'ppc'),
mem AS (
  SELECT d.classid, d.objid, pg_catalog.pg_describe_object(d.classid, d.objid, 0) AS obj
  FROM pg_catalog.pg_depend d, ext
  WHERE d.refclassid = 'pg_catalog.pg_extension'::pg_catalog.regclass AND d.refobjid = ext.oid AND d.deptype = 'e'),
acl(classid, objid, acl, owner, kind) AS (
  SELECT m.classid, m.objid, p.proacl, p.proowner, 'f'::"char" FROM mem m JOIN pg_catalog.pg_proc p ON p.oid = m.objid
  WHERE m.classid = 'pg_catalog.pg_proc'::pg_catalog.regclass
  UNION ALL
  SELECT m.classid, m.objid, c.relacl, c.relowner, CASE WHEN c.relkind = 'S' THEN 's' ELSE 'r' END::"char"
  FROM mem m JOIN pg_catalog.pg_class c ON c.oid = m.objid WHERE m.classid = 'pg_catalog.pg_class'::pg_catalog.regclass
  UNION ALL
  SELECT m.classid, m.objid, t.typacl, t.typowner, 'T'::"char" FROM mem m JOIN pg_catalog.pg_type t ON t.oid = m.objid
  WHERE m.classid = 'pg_catalog.pg_type'::pg_catalog.regclass
  UNION ALL
  SELECT m.classid, m.objid, n.nspacl, n.nspowner, 'n'::"char" FROM mem m JOIN pg_catalog.pg_namespace n ON n.oid = m.objid
  WHERE m.classid = 'pg_catalog.pg_namespace'::pg_catalog.regclass),
role(oid, name) AS (SELECT 0::oid, 'PUBLIC'::text UNION ALL SELECT r.oid, r.rolname::text FROM pg_catalog.pg_roles r),
-- the columns of a relation (a table, a view, a composite type)
cols(relid, line) AS (
  SELECT a.attrelid, pg_catalog.format('column %s %s %s%s%s%s', a.attnum, a.attname,
           pg_catalog.format_type(a.atttypid, a.atttypmod), CASE WHEN a.attnotnull THEN ' NOT NULL' ELSE '' END,
           coalesce(' DEFAULT ' || pg_catalog.pg_get_expr(ad.adbin, ad.adrelid), ''),
           CASE WHEN a.attcollation <> 0 AND a.attcollation <> t.typcollation
                THEN ' COLLATE ' || (SELECT co.collname FROM pg_catalog.pg_collation co WHERE co.oid = a.attcollation) ELSE '' END)
  FROM pg_catalog.pg_attribute a JOIN pg_catalog.pg_type t ON t.oid = a.atttypid
  LEFT JOIN pg_catalog.pg_attrdef ad ON ad.adrelid = a.attrelid AND ad.adnum = a.attnum
  WHERE a.attnum > 0 AND NOT a.attisdropped),
facts(obj, fact) AS (
  SELECT m.obj, 'member' FROM mem m
  UNION ALL
  -- functions: the whole definition, settings, comment
  SELECT m.obj, 'def ' || CASE WHEN p.prokind = 'a' THEN 'aggregate' ELSE pg_catalog.pg_get_functiondef(p.oid) END
  FROM mem m JOIN pg_catalog.pg_proc p ON p.oid = m.objid WHERE m.classid = 'pg_catalog.pg_proc'::pg_catalog.regclass
  UNION ALL
  SELECT m.obj, 'proconfig ' || coalesce(p.proconfig::text, '-')
  FROM mem m JOIN pg_catalog.pg_proc p ON p.oid = m.objid WHERE m.classid = 'pg_catalog.pg_proc'::pg_catalog.regclass
  UNION ALL
  -- relations: kind, options, columns, constraints, indexes, triggers, view definitions
  SELECT m.obj, pg_catalog.format('relkind %s persistence %s options %s', c.relkind, c.relpersistence, coalesce(c.reloptions::text, '-'))
  FROM mem m JOIN pg_catalog.pg_class c ON c.oid = m.objid WHERE m.classid = 'pg_catalog.pg_class'::pg_catalog.regclass
  UNION ALL
  SELECT m.obj, x.line FROM mem m JOIN cols x ON x.relid = m.objid WHERE m.classid = 'pg_catalog.pg_class'::pg_catalog.regclass
  UNION ALL
  SELECT m.obj, 'constraint ' || co.conname || ' ' || pg_catalog.pg_get_constraintdef(co.oid)
  FROM mem m JOIN pg_catalog.pg_constraint co ON co.conrelid = m.objid WHERE m.classid = 'pg_catalog.pg_class'::pg_catalog.regclass
  UNION ALL
  SELECT m.obj, 'index ' || pg_catalog.pg_get_indexdef(i.indexrelid)
  FROM mem m JOIN pg_catalog.pg_index i ON i.indrelid = m.objid WHERE m.classid = 'pg_catalog.pg_class'::pg_catalog.regclass
  UNION ALL
  SELECT m.obj, 'trigger ' || pg_catalog.pg_get_triggerdef(tg.oid)
  FROM mem m JOIN pg_catalog.pg_trigger tg ON tg.tgrelid = m.objid WHERE m.classid = 'pg_catalog.pg_class'::pg_catalog.regclass
  UNION ALL
  SELECT m.obj, 'view ' || pg_catalog.pg_get_viewdef(m.objid)
  FROM mem m JOIN pg_catalog.pg_class c ON c.oid = m.objid
  WHERE m.classid = 'pg_catalog.pg_class'::pg_catalog.regclass AND c.relkind IN ('v', 'm')
  UNION ALL
  SELECT m.obj, pg_catalog.format('sequence %s %s %s %s %s %s %s', s.seqtypid::pg_catalog.regtype, s.seqstart, s.seqincrement,
                                  s.seqmax, s.seqmin, s.seqcache, s.seqcycle)
  FROM mem m JOIN pg_catalog.pg_sequence s ON s.seqrelid = m.objid WHERE m.classid = 'pg_catalog.pg_class'::pg_catalog.regclass
  UNION ALL
  -- types: kind and, for a composite type, its attributes
  SELECT m.obj, pg_catalog.format('type %s %s', t.typtype, t.typcategory)
  FROM mem m JOIN pg_catalog.pg_type t ON t.oid = m.objid WHERE m.classid = 'pg_catalog.pg_type'::pg_catalog.regclass
  UNION ALL
  SELECT m.obj, x.line FROM mem m JOIN pg_catalog.pg_type t ON t.oid = m.objid JOIN cols x ON x.relid = t.typrelid
  WHERE m.classid = 'pg_catalog.pg_type'::pg_catalog.regclass
  UNION ALL
  -- owners, comments, privileges and the privileges pg_dump takes as initial
  SELECT m.obj, 'owner ' || CASE WHEN a.owner = (SELECT extowner FROM ext) THEN 'the extension owner' ELSE (SELECT r.name FROM role r WHERE r.oid = a.owner) END
  FROM mem m JOIN acl a USING (classid, objid)
  UNION ALL
  SELECT m.obj, 'comment ' || d.description
  FROM mem m JOIN pg_catalog.pg_description d ON d.classoid = m.classid AND d.objoid = m.objid AND d.objsubid = 0
  UNION ALL
  SELECT m.obj, pg_catalog.format('grant %s to %s by %s%s', x.privilege_type, (SELECT r.name FROM role r WHERE r.oid = x.grantee),
                                  (SELECT r.name FROM role r WHERE r.oid = x.grantor), CASE WHEN x.is_grantable THEN ' with grant option' ELSE '' END)
  FROM mem m JOIN acl a USING (classid, objid),
       LATERAL pg_catalog.aclexplode(coalesce(a.acl, pg_catalog.acldefault(a.kind, a.owner))) x
  UNION ALL
  SELECT m.obj, pg_catalog.format('init privilege (%s) %s %s to %s by %s', ip.privtype, ip.objsubid, x.privilege_type,
                                  (SELECT r.name FROM role r WHERE r.oid = x.grantee), (SELECT r.name FROM role r WHERE r.oid = x.grantor))
  FROM mem m JOIN pg_catalog.pg_init_privs ip ON ip.classoid = m.classid AND ip.objoid = m.objid,
       LATERAL pg_catalog.aclexplode(ip.initprivs) x
  UNION ALL
  -- the extension itself: version, schema, configuration tables
  SELECT 'extension ppc', pg_catalog.format('version %s schema %s relocatable %s', e.extversion, e.extnamespace::pg_catalog.regnamespace, e.extrelocatable)
  FROM pg_catalog.pg_extension e WHERE e.extname = 'ppc'
  UNION ALL
  SELECT 'extension ppc', pg_catalog.format('config table %s condition %L', c.t::pg_catalog.regclass, c.cond)
  FROM pg_catalog.pg_extension e, LATERAL unnest(e.extconfig, e.extcondition) c(t, cond) WHERE e.extname = 'ppc'
  UNION ALL
  -- init privileges recorded for objects of no extension (pg_dump would skip their GRANTs)
  SELECT 'not a member: ' || pg_catalog.pg_describe_object(ip.classoid, ip.objoid, ip.objsubid), 'init privilege ' || ip.initprivs::text
  FROM pg_catalog.pg_init_privs ip
  WHERE ip.privtype = 'e' AND NOT EXISTS (SELECT 1 FROM pg_catalog.pg_depend d
                                          WHERE d.classid = ip.classoid AND d.objid = ip.objoid AND d.deptype = 'e')
)
SELECT obj || ' | ' || fact FROM facts ORDER BY obj COLLATE "C", fact COLLATE "C";
