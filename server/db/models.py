"""The tables. The schema itself is owned by the Alembic migrations."""

from __future__ import annotations

from datetime import UTC, datetime
from typing import Any, ClassVar

from sqlalchemy import (
    JSON,
    BigInteger,
    Boolean,
    DateTime,
    Float,
    ForeignKey,
    Index,
    Integer,
    String,
    Table,
    Text,
    UniqueConstraint,
    false,
)
from sqlalchemy import text as sql_text
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column

MAX_ID = 2**31 - 1
"""The largest id, version number or log position: the columns are 32-bit ``INTEGER``."""


def utcnow() -> datetime:
    return datetime.now(UTC)


def iso(t: datetime) -> str:
    """ISO 8601 in UTC (SQLite hands timestamps back without their zone)."""
    return (t if t.tzinfo else t.replace(tzinfo=UTC)).isoformat()


class Base(DeclarativeBase):
    type_annotation_map: ClassVar[dict[Any, Any]] = {
        dict[str, Any]: JSON, list[Any]: JSON, Any: JSON
    }


class ApiToken(Base):
    """A generated API token, stored only as its SHA-256 hash."""

    __tablename__ = "api_tokens"
    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    token_hash: Mapped[str] = mapped_column(String(64), unique=True)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)


class Policy(Base):
    """A named policy; its documents live in immutable numbered versions."""

    __tablename__ = "policies"
    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    name: Mapped[str] = mapped_column(String(200), unique=True)
    public: Mapped[bool] = mapped_column(Boolean, default=False)
    latest_version: Mapped[int] = mapped_column(Integer, default=1)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)
    updated_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)


class PolicyVersion(Base):
    """One immutable version of a policy's document."""

    __tablename__ = "policy_versions"
    __table_args__ = (UniqueConstraint("policy_id", "number"),)
    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    policy_id: Mapped[int] = mapped_column(ForeignKey("policies.id", ondelete="CASCADE"))
    number: Mapped[int] = mapped_column(Integer)
    document: Mapped[Any] = mapped_column(JSON)
    content_hash: Mapped[str] = mapped_column(String(64))
    author: Mapped[str] = mapped_column(String(200), default="api")
    message: Mapped[str | None] = mapped_column(Text, nullable=True)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)


class DocumentRow(Base):
    """A document stored by its content hash (the drafts sessions run on)."""

    __tablename__ = "documents"
    hash: Mapped[str] = mapped_column(String(64), primary_key=True)
    document: Mapped[Any] = mapped_column(JSON)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)


class SessionRow(Base):
    """A conversation: its policy version, seed and the interpreter state (§9.2)."""

    __tablename__ = "sessions"
    __table_args__ = (UniqueConstraint("policy_id", "sender"),)
    id: Mapped[str] = mapped_column(String(64), primary_key=True)
    # Either a policy version (policy_id, version) or a draft (document_hash).
    policy_id: Mapped[int | None] = mapped_column(
        ForeignKey("policies.id", ondelete="CASCADE"), nullable=True
    )
    version: Mapped[int | None] = mapped_column(Integer, nullable=True)
    document_hash: Mapped[str | None] = mapped_column(
        ForeignKey("documents.hash", name="fk_sessions_document_hash"), nullable=True
    )
    seed: Mapped[int] = mapped_column(Integer, default=0)
    state: Mapped[Any] = mapped_column(JSON, nullable=True)
    status: Mapped[str] = mapped_column(String(20), default="new")
    sender: Mapped[str | None] = mapped_column(String(200), nullable=True)
    ack_mode: Mapped[bool] = mapped_column(Boolean, default=False)
    # Acts with seq <= settled_seq are acknowledged, cancelled or (without ack mode)
    # delivered in a response; later acts are pending and a new input cancels them.
    acked_seq: Mapped[int] = mapped_column(Integer, default=0)
    settled_seq: Mapped[int] = mapped_column(Integer, default=0)
    last_act_seq: Mapped[int] = mapped_column(Integer, default=0)
    turns: Mapped[int] = mapped_column(Integer, default=0)
    last_event: Mapped[int] = mapped_column(Integer, default=0)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)
    updated_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)


class InputRow(Base):
    """An input as received (committed before it is processed) and its outcome."""

    __tablename__ = "session_inputs"
    # Each turn looks up its session's oldest pending input (migration 0006).
    __table_args__ = (
        Index("ix_session_inputs_pending", "session_id",
              sqlite_where=sql_text("status = 'pending'"),
              postgresql_where=sql_text("status = 'pending'")),
    )
    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    session_id: Mapped[str] = mapped_column(
        ForeignKey("sessions.id", ondelete="CASCADE"), index=True
    )
    text: Mapped[str | None] = mapped_column(Text, nullable=True)
    intent: Mapped[str | None] = mapped_column(String(200), nullable=True)
    status: Mapped[str] = mapped_column(String(20), default="pending")
    outcome: Mapped[str | None] = mapped_column(String(20), nullable=True)
    first_event: Mapped[int | None] = mapped_column(Integer, nullable=True)
    last_event: Mapped[int | None] = mapped_column(Integer, nullable=True)
    received_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)
    done_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True), nullable=True)


class EventRow(Base):
    """One entry of a session's append-only log; ``id`` counts per session from 1."""

    __tablename__ = "session_events"
    session_id: Mapped[str] = mapped_column(
        ForeignKey("sessions.id", ondelete="CASCADE"), primary_key=True
    )
    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=False)
    input_id: Mapped[int | None] = mapped_column(Integer, nullable=True)
    type: Mapped[str] = mapped_column(String(20))
    seq: Mapped[int | None] = mapped_column(Integer, nullable=True)
    data: Mapped[dict[str, Any]] = mapped_column(JSON)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)


class TranscriptSet(Base):
    """A named set of transcripts (input of synthesis); its transcripts are rows of
    ``TranscriptRow``, and their figures are kept here so that a listing reads none of them."""

    __tablename__ = "transcript_sets"
    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    name: Mapped[str] = mapped_column(String(200), unique=True)
    count: Mapped[int] = mapped_column(Integer, default=0, server_default="0")
    turns: Mapped[int] = mapped_column(Integer, default=0, server_default="0")
    labelled: Mapped[bool] = mapped_column(
        Boolean, default=False, server_default=false(),
        doc="Some system turn has a real label: there is something to learn or score.")
    problem: Mapped[str | None] = mapped_column(
        Text, nullable=True, doc="Why the set cannot be read (migrated from a JSON column "
        "written before the upload's checks), or NULL.")
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)


class TranscriptRow(Base):
    """One transcript of a set, in the core's JSON form; ``position`` keeps the upload's
    order (the key that the job's pages follow)."""

    __tablename__ = "transcripts"
    set_id: Mapped[int] = mapped_column(
        ForeignKey("transcript_sets.id", ondelete="CASCADE", name="fk_transcripts_set_id"),
        primary_key=True)
    position: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=False)
    data: Mapped[dict[str, Any]] = mapped_column(JSON)


class SynthesisJob(Base):
    """A synthesis run over a transcript set, its progress and its outcome."""

    __tablename__ = "synthesis_jobs"
    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    transcript_set_id: Mapped[int | None] = mapped_column(
        ForeignKey("transcript_sets.id", ondelete="SET NULL"), nullable=True
    )
    status: Mapped[str] = mapped_column(String(20), default="queued")
    params: Mapped[dict[str, Any]] = mapped_column(JSON, default=dict)
    result: Mapped[Any] = mapped_column(JSON, nullable=True)
    error: Mapped[Any] = mapped_column(JSON, nullable=True)
    progress: Mapped[float] = mapped_column(Float, default=0.0, server_default="0")
    best_costs: Mapped[list[Any] | None] = mapped_column(JSON, nullable=True)
    message: Mapped[str | None] = mapped_column(Text, nullable=True)
    cancel_requested: Mapped[bool] = mapped_column(Boolean, default=False,
                                                   server_default=false())
    owner: Mapped[int | None] = mapped_column(BigInteger, nullable=True)
    # Runs begun: a job whose worker died goes back to the queue until MAX_ATTEMPTS.
    attempts: Mapped[int] = mapped_column(Integer, default=0, server_default="0")
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)
    updated_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)


# Core tables, for the hot path (bypasses the ORM's bulk machinery).
EVENTS: Table = EventRow.__table__  # type: ignore[assignment]
SESSIONS: Table = SessionRow.__table__  # type: ignore[assignment]
INPUTS: Table = InputRow.__table__  # type: ignore[assignment]
JOBS: Table = SynthesisJob.__table__  # type: ignore[assignment]
TRANSCRIPTS: Table = TranscriptRow.__table__  # type: ignore[assignment]


class PolicyTest(Base):
    """A saved test conversation of a policy: seed, opening acts and each input's acts."""

    __tablename__ = "policy_tests"
    __table_args__ = (
        UniqueConstraint("policy_id", "name", name="uq_policy_tests_policy_id_name"),
    )
    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    policy_id: Mapped[int] = mapped_column(
        ForeignKey("policies.id", ondelete="CASCADE", name="fk_policy_tests_policy_id")
    )
    name: Mapped[str] = mapped_column(String(200))
    seed: Mapped[int] = mapped_column(Integer)
    # {"start": [act, ...], "steps": [{"input": {"text"?, "intent"?}, "acts": [...]}, ...]}
    conversation: Mapped[dict[str, Any]] = mapped_column(JSON)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)
    updated_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)
