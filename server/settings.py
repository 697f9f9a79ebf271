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
    cors_origins: list[str] = Field(default_factory=list)
    default_policy: str | None = Field(
        default=None, description="Policy (id or name) of the chat channel when ?policy= is absent."
    )
    max_body_bytes: int = 2_000_000
    max_document_bytes: int = 1_000_000
    max_state_bytes: int = Field(
        default=1_048_576, ge=1024,
        description="A session's persisted state (JSON characters); a turn whose state would "
        "pass it ends with a state_too_large error and the session keeps its previous state.",
    )
    inputs_per_second: float = 20.0
    input_burst: int = 40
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
    web_dir: str | None = Field(default=None, description="Built studio served at / when set.")
    print_token: bool = True
    load: list[str] = Field(
        default_factory=list, description="Policy files loaded (created or updated) on start."
    )
