"""The schema's migrations: they keep existing data, and a checkout finds them."""

from __future__ import annotations

from datetime import UTC, datetime
from pathlib import Path

import pytest
from alembic.autogenerate import compare_metadata
from alembic.migration import MigrationContext
from sqlalchemy import JSON, inspect, select, text
from sqlalchemy import column as sa_column
from sqlalchemy import table as sa_table
from sqlalchemy.exc import IntegrityError

from server.db.engine import make_engine
from server.db.hot import HotSql
from server.db.migrate import downgrade, migrations_dir, upgrade
from server.db.models import TRANSCRIPTS, Base

ROOT = Path(__file__).resolve().parents[2]
NOW = datetime(2026, 1, 1, tzinfo=UTC)


def _count(conn: object, table: str) -> int:
    return int(conn.execute(text(f"SELECT count(*) FROM {table}")).scalar_one())  # type: ignore[attr-defined]


def test_upgrade_from_0001_keeps_sessions_and_their_log(db_url: str) -> None:
    engine = make_engine(db_url)
    try:
        upgrade(engine, "0001")
        with engine.begin() as conn:
            conn.execute(text(
                "INSERT INTO policies (id, name, public, latest_version, created_at, updated_at)"
                " VALUES (1, 'p', false, 1, :t, :t)"), {"t": NOW})
            conn.execute(text(
                "INSERT INTO sessions (id, policy_id, version, seed, status, ack_mode,"
                " acked_seq, settled_seq, last_act_seq, turns, last_event, created_at,"
                " updated_at) VALUES ('s1', 1, 1, 0, 'suspended', false, 0, 0, 1, 1, 2, :t, :t)"),
                {"t": NOW})
            for n in (1, 2):
                conn.execute(text(
                    "INSERT INTO session_events (session_id, id, type, data, created_at)"
                    " VALUES ('s1', :n, 'act', '{}', :t)"), {"n": n, "t": NOW})
            conn.execute(text("INSERT INTO synthesis_jobs (id, status, params, created_at,"
                              " updated_at) VALUES (1, 'done', '{}', :t, :t)"), {"t": NOW})
        upgrade(engine)
        with engine.connect() as conn:
            # Recreating `sessions` (SQLite's way to alter a column) must not cascade.
            assert _count(conn, "sessions") == 1 and _count(conn, "session_events") == 2
            row = conn.execute(text("SELECT policy_id, document_hash FROM sessions")).one()
            assert tuple(row) == (1, None)
            job = conn.execute(text("SELECT progress, cancel_requested FROM synthesis_jobs")).one()
            assert (float(job[0]), bool(job[1])) == (0.0, False)
        downgrade(engine, "0001")
        with engine.connect() as conn:
            assert _count(conn, "session_events") == 2
            columns = list(conn.execute(text("SELECT * FROM sessions")).keys())
            assert "document_hash" not in columns and "policy_id" in columns
    finally:
        engine.dispose()


def test_a_checkout_migrates_from_the_top_level_folder() -> None:
    # The repository keeps the history at the top level; the wheel ships it as
    # server/migrations (web/e2e/wheel.test.mjs migrates a fresh database from an installed
    # wheel, and checks the wheel's listing).
    assert migrations_dir() == ROOT / "migrations"
    assert not (ROOT / "server" / "migrations").exists()
    versions = sorted(p.name for p in (migrations_dir() / "versions").glob("0*.py"))
    assert versions[:3] == ["0001_initial_schema.py", "0002_drafts_and_jobs.py",
                            "0003_policy_tests.py"]
    assert (migrations_dir() / "env.py").is_file()


def _insert_test(conn: object, test_id: int, policy_id: int, name: str) -> None:
    conn.execute(text(  # type: ignore[attr-defined]
        "INSERT INTO policy_tests (id, policy_id, name, seed, conversation, created_at,"
        " updated_at) VALUES (:i, :p, :n, 0, :c, :t, :t)"),
        {"i": test_id, "p": policy_id, "n": name, "c": '{"start": [], "steps": []}', "t": NOW})


def test_0003_adds_policy_tests_and_takes_them_away(db_url: str) -> None:
    engine = make_engine(db_url)
    try:
        upgrade(engine, "0002")
        with engine.begin() as conn:
            for pid in (1, 2):
                conn.execute(text(
                    "INSERT INTO policies (id, name, public, latest_version, created_at,"
                    " updated_at) VALUES (:p, :n, false, 1, :t, :t)"), {"p": pid, "n": f"p{pid}",
                                                                       "t": NOW})
        assert "policy_tests" not in inspect(engine).get_table_names()
        upgrade(engine)
        with engine.connect() as conn:
            # The table is what the model says (columns, types, keys, constraints).
            diff = compare_metadata(MigrationContext.configure(conn), Base.metadata)
            assert [d for d in diff if "policy_tests" in repr(d)] == []
        with engine.begin() as conn:
            _insert_test(conn, 1, 1, "a")
            _insert_test(conn, 2, 1, "b")
            _insert_test(conn, 3, 2, "a")
        with pytest.raises(IntegrityError), engine.begin() as conn:
            _insert_test(conn, 4, 1, "a")
        with engine.begin() as conn:
            conn.execute(text("DELETE FROM policies WHERE id = 1"))
        with engine.connect() as conn:
            rows = conn.execute(text("SELECT id, policy_id FROM policy_tests")).all()
            assert [tuple(r) for r in rows] == [(3, 2)]
        downgrade(engine, "0002")
        assert "policy_tests" not in inspect(engine).get_table_names()
        with engine.connect() as conn:
            assert _count(conn, "policies") == 1
        upgrade(engine)
        with engine.connect() as conn:
            assert _count(conn, "policy_tests") == 0
    finally:
        engine.dispose()


def test_the_head_read_from_the_scripts_is_alembics(db_url: str) -> None:
    from alembic.script import ScriptDirectory

    from server.db.migrate import alembic_config, at_head, script_head

    assert script_head() == ScriptDirectory.from_config(alembic_config()).get_current_head()
    engine = make_engine(db_url)
    try:
        assert not at_head(engine)  # (a database with no schema yet)
        upgrade(engine, "0003")
        assert not at_head(engine)
        upgrade(engine)
        assert at_head(engine)
    finally:
        engine.dispose()


def test_a_start_on_a_database_at_head_does_not_import_alembic(tmp_path: Path) -> None:
    import subprocess
    import sys

    url = f"sqlite:///{tmp_path}/db.sqlite"
    check = ("import sys; from server.db.engine import make_engine; "
             "from server.db.migrate import upgrade; upgrade(make_engine(sys.argv[1])); "
             "print('alembic' in sys.modules)")
    runs = [subprocess.run([sys.executable, "-c", check, url], capture_output=True, text=True,
                           check=True, cwd=ROOT).stdout.strip() for _ in range(2)]
    assert runs == ["True", "False"]


_OLD_SETS = sa_table("transcript_sets", sa_column("id"), sa_column("name"),
                     sa_column("transcripts", JSON), sa_column("created_at"))
_GOOD = [{"id": f"t{k}", "meta": {"k": k}, "turns": [
    {"speaker": "user", "intent": None, "text": f"hi {k}"},
    {"speaker": "system", "intent": "greet", "text": "hello"}]} for k in range(1203)]
_UNLABELLED = [{"id": "u", "turns": [{"speaker": "user", "intent": None, "text": "hi"},
                                     {"speaker": "system", "intent": "custom", "text": "?"}]}]


def test_0005_moves_each_set_into_rows_and_back(db_url: str) -> None:
    engine = make_engine(db_url)
    try:
        upgrade(engine, "0004_alloc_job_attempts")
        old = {1: _GOOD, 2: _UNLABELLED, 3: "not a list", 4: [{"id": "t", "turns": "none"}]}
        with engine.begin() as conn:
            for set_id, data in old.items():
                conn.execute(_OLD_SETS.insert().values(id=set_id, name=f"s{set_id}",
                                                       transcripts=data, created_at=NOW))
            conn.execute(text("INSERT INTO synthesis_jobs (id, transcript_set_id, status, params,"
                              " created_at, updated_at) VALUES (1, 1, 'done', '{}', :t, :t)"),
                         {"t": NOW})
        upgrade(engine)
        with engine.connect() as conn:
            diff = compare_metadata(MigrationContext.configure(conn), Base.metadata)
            assert [d for d in diff if "transcript" in repr(d)] == []
            figures = conn.execute(text("SELECT id, count, turns, labelled, problem FROM"
                                        " transcript_sets ORDER BY id")).all()
            assert [(i, c, t, bool(lab), p) for i, c, t, lab, p in figures] == [
                (1, 1203, 2406, True, None), (2, 1, 2, False, None),
                (3, 0, 0, False, "the stored set is not a list of transcripts"),
                (4, 0, 0, False, "the stored set is not a list of transcripts")]
            rows = conn.execute(select(TRANSCRIPTS.c.set_id, TRANSCRIPTS.c.position,
                                       TRANSCRIPTS.c.data).order_by(TRANSCRIPTS.c.set_id,
                                                                    TRANSCRIPTS.c.position)).all()
            assert [(s, p) for s, p, _ in rows] == [(1, k) for k in range(1203)] + [(2, 0)]
            assert [d for _, _, d in rows] == _GOOD + _UNLABELLED
            assert conn.execute(text("SELECT transcript_set_id FROM synthesis_jobs")).scalar() == 1
        downgrade(engine, "0004_alloc_job_attempts")
        with engine.connect() as conn:
            back = conn.execute(select(_OLD_SETS.c.id, _OLD_SETS.c.transcripts)
                                .order_by(_OLD_SETS.c.id)).all()
            # An unreadable set comes back empty: its old value was not kept.
            assert [tuple(r) for r in back] == [(1, _GOOD), (2, _UNLABELLED), (3, []), (4, [])]
        assert "transcripts" not in inspect(engine).get_table_names()
    finally:
        engine.dispose()


def test_0006_indexes_the_pending_inputs_a_turn_looks_up(db_url: str) -> None:
    engine = make_engine(db_url)
    try:
        upgrade(engine, "0005_scale_transcript_rows")
        upgrade(engine)
        with engine.connect() as conn:
            diff = compare_metadata(MigrationContext.configure(conn), Base.metadata)
            assert [d for d in diff if "session_inputs" in repr(d)] == []
            indexes = {i["name"] for i in inspect(conn).get_indexes("session_inputs")}
            assert "ix_session_inputs_pending" in indexes
            if engine.dialect.name == "sqlite":  # the turn's own statement reads through it
                plan = conn.execute(text("EXPLAIN QUERY PLAN " + HotSql(False)._row),
                                    {"sid": "s"}).all()
                assert any("ix_session_inputs_pending" in str(row) for row in plan), plan
        downgrade(engine, "0005_scale_transcript_rows")
        with engine.connect() as conn:
            indexes = {i["name"] for i in inspect(conn).get_indexes("session_inputs")}
            assert "ix_session_inputs_pending" not in indexes
    finally:
        engine.dispose()
