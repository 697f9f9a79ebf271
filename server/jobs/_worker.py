"""What a worker process does for one synthesis job (no event loop here).

The worker talks to the database itself: it claims the job (queued → running),
writes progress at most every ``WRITE_EVERY`` seconds, and finishes it in one
transaction with the new policy. Every write is conditional on the job still being
``running`` for this worker's owner, so a worker that outlived its server (SIGKILL)
cannot overwrite what the next start decided.

Two watchdog threads look, whatever the job is doing (reading a large transcript set,
preprocessing, searching, evaluating): one every ``ORPHAN_POLL`` seconds at the parent,
exiting the process at once when the server is gone; ``_Watch`` every ``POLL_EVERY``
seconds at the job's row: when the job was cancelled, or taken over, it
interrupts the job's thread with ``SIGUSR1``, whose handler raises ``Stopped`` there, but
only while that thread computes (``_Job.computing``): never inside a database call, where an
exception could leave a connection half-way through a transaction; a write that was under
way raises ``Stopped`` as soon as it is done.
"""

from __future__ import annotations

import logging
import os
import signal
import threading
import time
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import fields
from types import FrameType
from typing import Any

from sqlalchemy import select

from dmpl_core import load_program
from dmpl_core.errors import DmplError, TranscriptError
from dmpl_core.synthesis import (
    NGramModel,
    NGramReplayer,
    Options,
    PolicyReplayer,
    Transcript,
    evaluate_summary,
    synthesize,
    transcript_from_json,
)
from server._core import validate
from server.db import policies as repo
from server.db import transcripts as stored_rows
from server.db.engine import Database
from server.db.models import JOBS, SynthesisJob, TranscriptSet, utcnow
from server.jobs._store import set_status

log = logging.getLogger("server.jobs")
WRITE_EVERY = 0.25  # seconds between progress writes
POLL_EVERY = 0.2  # seconds between looks at the job's row (cancel, interrupted)
ORPHAN_POLL = 0.1  # seconds between looks at the parent process
MAX_COSTS = 400  # best-cost points kept for the progress chart
READ_SHARE = 0.05  # of the progress bar: reading the transcripts; the search ends at 0.95
OPTION_NAMES = frozenset(f.name for f in fields(Options))


class Stopped(BaseException):
    """The job was cancelled, interrupted or taken over. A ``BaseException``, as
    ``KeyboardInterrupt`` is: the watchdog raises it anywhere in the job's thread, and no
    ``except Exception`` on the way (in the search, say) may swallow it."""


def transcripts_of(name: str, stored: list[dict[str, Any]]) -> list[Transcript]:
    """A page of stored rows back in the core model (they were stored as the core's JSON)."""
    return [transcript_from_json(d, f"{name}.json") for d in stored]


def options_for(given: dict[str, Any]) -> Options:
    """The request's options; absent ones (iterations included) as ``dmpl synth`` chooses them."""
    return Options(**{k: v for k, v in given.items() if k in OPTION_NAMES})


def scores(train: Iterable[Transcript], test: Iterable[Transcript], document: Any, seed: int
           ) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """Both metrics for the policy and the 4-gram baseline trained on ``train`` (each set
    read as a stream: only the sums are kept)."""
    mine = evaluate_summary(PolicyReplayer(load_program(document), seed=seed), test)
    base = evaluate_summary(NGramReplayer(NGramModel(train)), test)
    rows = [
        {"name": "next-action accuracy", "synthesized": mine["accuracy"],
         "baseline": base["accuracy"]},
        {"name": "free-run alignment", "synthesized": mine["alignment"],
         "baseline": base["alignment"]},
    ]
    return rows, {"synthesized": mine, "baseline": base}


class _StoredSet:
    """A stored transcript set of ``count`` transcripts as a stream, read a page at a time,
    anew on each iteration (synthesis reads its log more than once). With ``progress``, the
    first iteration is the job's reading: the progress bar counts the transcripts read. A set
    deleted meanwhile is an error, never a shorter set."""

    def __init__(self, job: _Job, set_id: int, name: str, count: int,
                 progress: bool = False) -> None:
        self.job, self.set_id, self.name, self.count = job, set_id, name, count
        self.progress = progress

    def __iter__(self) -> Iterator[Transcript]:
        job, done, shown = self.job, 0, self.progress
        while True:
            with job.quiet(), job.db.read() as s:
                page = stored_rows.page(s, self.set_id, done)
            if not page:
                break
            yield from transcripts_of(self.name, page)
            done += len(page)
            if shown:
                job.fraction = READ_SHARE * min(1.0, done / max(1, self.count))
                job.report(f"reading transcripts: {done} of {self.count}")
        if done != self.count:
            raise DmplError(f"the transcript set {self.name!r} was deleted while the job read it "
                            f"({done} of its {self.count} transcripts were left)")
        if shown:
            self.progress = False
            job.write("preparing the search")


_orphan_watch: threading.Thread | None = None


def _watch_parent(parent_pid: int) -> None:
    """Once per worker process: exit at once when the server is gone. A thread of its own,
    so that a slow look at the database can never hold it up."""
    global _orphan_watch

    def run() -> None:
        while True:
            time.sleep(ORPHAN_POLL)
            if os.getppid() != parent_pid:
                # The server is gone (SIGKILL, OOM): nobody will read what this computes,
                # and the next start decides what becomes of the job. No cleanup to wait for.
                os._exit(3)

    if _orphan_watch is None:
        _orphan_watch = threading.Thread(target=run, name="dmpl-orphan-watch", daemon=True)
        _orphan_watch.start()


class _Watch(threading.Thread):
    """Watches the job's row while the job runs (see the module's text)."""

    def __init__(self, job: _Job) -> None:
        super().__init__(name=f"dmpl-job-{job.id}-watch", daemon=True)
        self.job = job
        self.done = threading.Event()
        self.main = threading.main_thread().ident

    def run(self) -> None:
        while not self.done.wait(POLL_EVERY):
            try:
                reason = self.job.look()
            except Exception:  # the database is unreachable for a moment: look again
                log.warning("synthesis job %s: could not look at its row", self.job.id,
                            exc_info=True)
                continue
            if reason is not None and self.job.stop_reason is None:
                self.job.stop_reason = reason
                if self.main is not None and not self.done.is_set():
                    signal.pthread_kill(self.main, signal.SIGUSR1)
                return

    def stop(self) -> None:
        self.done.set()


class _Job:
    def __init__(self, db: Database, job_id: int, parent_pid: int, owner: int | None) -> None:
        self.db = db
        self.id = job_id
        self.parent_pid = parent_pid
        self.owner = owner
        self.costs: list[float] = []
        self.fraction = 0.0
        self.total = 1
        self._wrote = 0.0
        self.stop_reason: str | None = None
        self.claimed = False  # queued → running done: from then on only "running" is fine
        self.computing = False  # the watchdog may interrupt the job's thread now

    @contextmanager
    def quiet(self) -> Iterator[None]:
        """A database call inside the computation: not interrupted half-way."""
        was, self.computing = self.computing, False
        try:
            yield
        finally:
            self.computing = was
        if was and self.stop_reason is not None:
            raise Stopped(self.stop_reason)

    # -- progress and stopping (called from inside the search) --------------------
    def plan(self, total: int) -> None:
        self.total = max(1, total)

    def progress(self, iteration: int, best_cost: float, _rate: float) -> None:
        self.costs.append(float(best_cost))
        if len(self.costs) > MAX_COSTS:
            self.costs = self.costs[::2]
        # The search is most of the work; reading takes the first 5%, evaluation the last.
        self.fraction = READ_SHARE + (0.95 - READ_SHARE) * min(1.0, iteration / self.total)
        self.report(f"searching: iteration {iteration} of {self.total}")

    def report(self, message: str) -> None:
        """Write the progress, at most every ``WRITE_EVERY`` seconds."""
        now = time.monotonic()
        if now - self._wrote >= WRITE_EVERY:
            self._wrote = now
            self.write(message)

    def write(self, message: str, **values: Any) -> None:
        with self.quiet(), self.db.write() as s, s.begin():
            s.execute(JOBS.update().where(JOBS.c.id == self.id, JOBS.c.status == "running",
                                          JOBS.c.owner == self.owner)
                      .values(progress=self.fraction, best_costs=list(self.costs),
                              message=message, updated_at=utcnow(), **values))

    def should_stop(self) -> bool:
        """The search's own check: what the watchdog found (it does the looking)."""
        return self.stop_reason is not None

    def look(self) -> str | None:
        """Why the job should stop now, from its row; ``None``: go on."""
        with self.db.read() as s:
            row = s.execute(select(JOBS.c.status, JOBS.c.cancel_requested, JOBS.c.owner)
                            .where(JOBS.c.id == self.id)).first()
        if row is None:
            return "deleted"
        if row[2] != self.owner:
            return "taken over"  # another server claimed it after this one was lost
        if row[1]:
            return "cancelled"
        fine = ("running",) if self.claimed else ("queued", "running")
        return None if row[0] in fine else "interrupted"

    # -- the run --------------------------------------------------------------------
    def run(self) -> str:
        with self.db.write() as s, s.begin():
            job = s.get(SynthesisJob, self.id)
            if job is None or job.status != "queued":
                return job.status if job is not None else "deleted"
            params = dict(job.params)
            train_row = s.get(TranscriptSet, job.transcript_set_id)
            test_id = params.get("test_set_id")
            test_row = s.get(TranscriptSet, test_id) if test_id is not None else None
            if train_row is None or (test_id is not None and test_row is None):
                set_status(s, self.id, "failed", "the transcript set was deleted", when="queued",
                           owned_by=self.owner)
                return "failed"
            if not set_status(s, self.id, "running", "reading transcripts", when="queued",
                              owned_by=self.owner, attempts=JOBS.c.attempts + 1):
                return "taken over"
            sets = [(train_row.id, train_row.name, train_row.count)]
            if test_row is not None:
                sets.append((test_row.id, test_row.name, test_row.count))
            base = self._base(s, params.get("base"))
        # Only now, committed: until then the watchdog still reads "queued", and must not
        # take it for a job put back in the queue under this worker.
        self.claimed = True
        self.computing = True
        try:
            # Read in pages outside the claim's transaction, as a stream that synthesis
            # reads once per pass: neither writers nor the whole set wait on it, and no
            # pass holds more than a page of it.
            read = [_StoredSet(self, set_id, set_name, n, progress=i == 0)
                    for i, (set_id, set_name, n) in enumerate(sets)]
            name, train = sets[0][1], read[0]
            test = read[1] if len(read) > 1 else None
            seed = int(params.get("seed", 0))
            opts = options_for(params.get("options", {}))
            found = synthesize(train, seed=seed, options=opts, progress=self.progress,
                               should_stop=self.should_stop, on_plan=self.plan, base=base)
            if self.stop_reason is not None:
                raise Stopped(self.stop_reason)
            self.fraction = 0.95
            self.write("evaluating against the 4-gram baseline")
            table, evaluation = scores(train, test if test is not None else train,
                                       found.document, seed)
        finally:
            self.computing = False
        if self.stop_reason is not None:
            raise Stopped(self.stop_reason)
        report = {k: v for k, v in found.report.items() if k != "history"}
        report["evaluation"] = {"on": "test set" if test is not None else "training set",
                                **evaluation}
        checked = validate(found.document)
        if not checked["valid"]:
            first = checked["errors"][0]
            raise DmplError(f"the synthesized policy is invalid at {first['pointer']}: "
                            f"{first['message']}")
        return self._finish(name, found.document, table, report)

    def _base(self, s: Any, ref: dict[str, int] | None) -> dict[str, Any] | None:
        """The base policy's document (checked when the job was created), or None."""
        if ref is None:
            return None
        version = repo.get_version(s, ref["policy_id"], ref["version"])
        if version is None:
            raise DmplError(f"the base policy {ref['policy_id']} version {ref['version']} "
                            "was deleted")
        document: dict[str, Any] = version.document
        return document

    def _finish(self, name: str, document: Any, rows: list[dict[str, Any]],
                report: dict[str, Any]) -> str:
        """Job done and policy stored in one transaction, or neither."""
        with self.db.write() as s, s.begin():
            if not set_status(s, self.id, "done", "storing the policy", when="running",
                              owned_by=self.owner, progress=1.0, best_costs=list(self.costs)):
                return "stopped"  # cancelled or interrupted meanwhile: no policy
            policy_name = name
            n = 1
            while repo.by_name(s, policy_name) is not None:
                n += 1
                policy_name = f"{name} (job {self.id})" + ("" if n == 2 else f" {n}")
            policy = repo.create(s, policy_name, document, public=False,
                                 author="synthesis", message=f"synthesized by job {self.id}")
            s.flush()
            result = {"policy_id": policy.id, "version": 1, "report": report, "scores": rows}
            s.execute(JOBS.update().where(JOBS.c.id == self.id).values(
                result=result, message=f"done: policy {policy_name!r} version 1"))
        return "done"

    def stopped(self, reason: str) -> str:
        if reason == "cancelled":
            with self.db.write() as s, s.begin():
                s.execute(JOBS.update().where(JOBS.c.id == self.id,
                                              JOBS.c.status.in_(("queued", "running")),
                                              JOBS.c.owner == self.owner)
                          .values(status="cancelled", message="cancelled",
                                  progress=self.fraction, best_costs=list(self.costs),
                                  updated_at=utcnow()))
        return reason  # interrupted or taken over: whoever did that decides what follows

    def failed(self, message: str) -> str:
        with self.db.write() as s, s.begin():
            set_status(s, self.id, "failed", message, when=("queued", "running"),
                       owned_by=self.owner)
        return "failed"


def run_job(db_url: str, job_id: int, parent_pid: int, owner: int | None = None) -> str:
    """Run one job to its end; the final status (also written to the database)."""
    db = Database(db_url)
    job = _Job(db, job_id, parent_pid, owner)
    watch = _Watch(job)

    def interrupt(_signum: int, _frame: FrameType | None) -> None:
        if job.computing and not watch.done.is_set():
            raise Stopped(job.stop_reason or "interrupted")

    previous = signal.signal(signal.SIGUSR1, interrupt)
    _watch_parent(parent_pid)
    watch.start()
    try:
        try:
            return job.run()
        finally:
            watch.stop()  # no interruption after this point: the job's outcome is written
    except Stopped as exc:
        return job.stopped(str(exc))
    except TranscriptError as exc:
        where = "; ".join(f"{p.location()}: {p.reason}" for p in exc.problems[:5])
        return job.failed(f"bad transcripts: {where}")
    except DmplError as exc:
        return job.failed(str(exc))
    except Exception as exc:
        log.exception("synthesis job %s failed", job_id)
        return job.failed(f"internal error: {type(exc).__name__}: {exc}")
    finally:
        signal.signal(signal.SIGUSR1, previous)
        db.dispose()
