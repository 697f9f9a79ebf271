"""The service's configuration, read from environment variables."""

from __future__ import annotations

from pydantic import AliasChoices, Field
from pydantic_settings import BaseSettings, SettingsConfigDict


class Settings(BaseSettings):
    """Every knob of the service; environment variables are ``DMPL_<NAME>``."""

    model_config = SettingsConfigDict(env_prefix="DMPL_", extra="ignore", populate_by_name=True)

    database_url: str = Field(
        default="sqlite:///dmpl-studio.db",
        validation_alias=AliasChoices("DATABASE_URL", "DMPL_DATABASE_URL"),
        description="SQLAlchemy URL; a SQLite file is created on first start.",
    )
    api_token: str | None = Field(
        default=None, description="Bearer token; generated and stored hashed when unset."
    )
    api_tokens: str | None = Field(
        default=None,
        description="More accepted tokens, each with the display name history shows for its "
        "saves: 'name:token' pairs separated by commas or new lines (e.g. 'Ana:t1,Bo:t2').",
    )
    cors_origins: list[str] = Field(default_factory=list)
    default_policy: str | None = Field(
        default=None, description="Policy (id or name) of the chat channel when ?policy= is absent."
    )
    max_body_bytes: int = 2_000_000
    max_header_bytes: int = Field(
        default=16_384, ge=1024,
        description="A request line and headers longer than this are answered 431 (dmpl serve).")
    max_document_bytes: int = 1_000_000
    max_state_bytes: int = Field(
        default=1_048_576, ge=1024,
        description="A session's persisted state (JSON characters); a turn whose state would "
        "pass it ends with a state_too_large error and the session keeps its previous state.",
    )
    inputs_per_second: float = 20.0
    input_burst: int = 40
    # Per client address (429 with Retry-After); a rate of 0 turns that limit off.
    session_starts_per_minute: float = Field(default=300.0, ge=0)
    session_starts_burst: int = Field(default=100, ge=1)
    uploads_per_minute: float = Field(default=30.0, ge=0)
    uploads_burst: int = Field(default=10, ge=1)
    policy_writes_per_minute: float = Field(default=300.0, ge=0)
    policy_writes_burst: int = Field(default=100, ge=1)
    jobs_per_minute: float = Field(default=30.0, ge=0)
    jobs_burst: int = Field(default=10, ge=1)
    max_live_sessions_per_policy: int = Field(
        default=1000, ge=0, description="Live (loaded) sessions of one policy in one process; "
        "at the cap a start unloads the oldest idle one, and is 429 only when none is idle "
        "(0: no cap).")
    max_errors: int = Field(
        default=100, ge=1, description="Error lists in answers are cut to this many, with the "
        "whole count in 'error_count'.")
    nlu_embeddings: bool = Field(
        default=False, description="Let policies whose document asks for it (nlu.embedding) "
        "read inputs with the sentence-embedding reader (the 'embeddings' extra; about 0.3 s "
        "and 160 MiB when the first such policy loads, 5-15 ms a turn). Off: they read with "
        "characters and words alone.")
    idle_unload_seconds: float = 300.0
    slice_ms: float = 20.0
    inline_turn_ms: float = Field(
        default=2.0, ge=0.0,
        description="SQLite: an idle session's turn first runs on the event loop for up to this "
        "long, and commits there if the write lock is free; 0 sends every turn to the pool.",
    )
    turn_workers: int = 2
    io_workers: int = 4
    synthesis_workers: int = Field(default=1, description="Worker processes for synthesis jobs.")
    synthesis_max_attempts: int = Field(
        default=3, ge=1, description="Runs a synthesis job gets when its worker dies (the "
        "server stopped, or the process was killed) before it is marked failed.")
    max_transcript_bytes: int = Field(
        default=2_000_000, ge=1, description="A transcript upload's files together; more → 413.")
    max_transcript_turns: int = Field(
        default=20_000, ge=1, description="Turns in one transcript upload; more → 422.")
    web_dir: str | None = Field(
        default=None, description="Built studio served at /; unset: the one inside the package "
        "(or a checkout's web/dist)."
    )
    print_token: bool = True
    telemetry: bool = Field(
        default=False, description="FastAPI's OpenTelemetry spans, metrics and logs (when an "
        "OpenTelemetry SDK is configured); off by default."
    )
    access_log: bool = Field(
        default=False, description="Log every request (`dmpl serve --access-log` too)."
    )
    load: list[str] = Field(
        default_factory=list, description="Policy files loaded (created or updated) on start."
    )
