-- A QuadLab data file of schema version 1 (the first gain-set schema), as that version wrote
-- it: no controllers/scenario columns. `quadlab-v1.db` is this script run by sqlite3:
--   sqlite3 tests/server/data/quadlab-v1.db < tests/server/data/quadlab-v1.sql
-- The sets hold what an older or foreign version could have saved: a key unknown today
-- ("adrc.roll.legacy_gain"), a key out of today's range (adrc.pitch.k1 = 500 > 200), a plant key
-- (not a gain) and only a few of today's keys (the others take their defaults).
CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE gainsets(
  name TEXT PRIMARY KEY,
  note TEXT NOT NULL DEFAULT '',
  created INTEGER NOT NULL,
  updated INTEGER NOT NULL);
CREATE TABLE gainset_values(
  set_name TEXT NOT NULL REFERENCES gainsets(name) ON DELETE CASCADE,
  key TEXT NOT NULL,
  value REAL NOT NULL,
  PRIMARY KEY(set_name, key)) WITHOUT ROWID;
PRAGMA application_id = 1363430466;
PRAGMA user_version = 1;
INSERT INTO meta VALUES('last_open', '2026-11-02T10:00:00.000Z');
INSERT INTO gainsets VALUES('stiff roll', 'beta1 doubled', 1762077600000, 1762081200000);
INSERT INTO gainset_values VALUES('stiff roll', 'adrc.roll.beta1', 60.0);
INSERT INTO gainset_values VALUES('stiff roll', 'adrc.roll.k1', 7.5);
INSERT INTO gainset_values VALUES('stiff roll', 'pid.x.kp', 0.8);
INSERT INTO gainsets VALUES('old.format', 'from an older build', 1762077600000, 1762077600000);
INSERT INTO gainset_values VALUES('old.format', 'adrc.roll.legacy_gain', 3.0);
INSERT INTO gainset_values VALUES('old.format', 'adrc.pitch.k1', 500.0);
INSERT INTO gainset_values VALUES('old.format', 'plant.m', 2.0);
INSERT INTO gainset_values VALUES('old.format', 'smc.M', 12.0);
