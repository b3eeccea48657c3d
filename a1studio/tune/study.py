"""Optuna studies of a battery: the storage, the trial budget, the worker processes, stopping and resuming.

Storage: an Optuna RDB storage URL, by default an SQLite file on this machine
(`DEFAULT_STORAGE`); `postgresql://user:password@host:port/database` puts the
study on a PostgreSQL server that any number of machines can join.

The budget: a study of N trials is a queue of N trials. The command that finds
fewer than N trials (complete, pruned, running or waiting) enqueues the rest as
waiting trials, the first of them the starting preset's values; each worker
claims one waiting trial at a time (a compare-and-set of its state in the
storage, row-locked on PostgreSQL) until the queue is empty, so however many
workers on however many machines join, the study runs exactly N trials and
none twice. Processes count, top up and claim one at a time
(`study_lock`). Every worker samples with its own TPE sampler (constant
liar: it knows what the running trials are trying) under the constraints of
a1studio.tune.cost (falls and tilt are infeasible) and prunes a trial whose
cost after the first scenarios is worse than the median of the finished trials
at the same run (the starting trial is never pruned).

Stopping: SIGINT or SIGTERM (Ctrl-C, or a kill of the command alone: it passes
the request on to its workers) stops a worker within half a second of
simulated time; its trial is marked failed and queued again with the same values, so the same command
continues where it stopped. A worker killed outright stops its heartbeat;
after `GRACE_PERIOD_S` the next worker to claim a trial fails it and queues it
again (Optuna's RetryHeartbeatStaleTrialCallback).
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import multiprocessing
import os
import signal
import socket
import threading
import time
import warnings
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from multiprocessing.connection import wait
from pathlib import Path
from typing import Any

import optuna
import sqlalchemy
from optuna.storages import RDBStorage, RetryHeartbeatStaleTrialCallback, fail_stale_trials
from optuna.trial import FrozenTrial, TrialState

from a1studio.params import Value
from a1studio.scenarios import Scenario, run_scenario
from a1studio.tune.battery import Battery, load_battery
from a1studio.tune.cost import RunScore, battery_cost, constraints
from a1studio.tune.evaluate import RunFunction, SettingRefused, refused_scores, score_runs
from a1studio.tune.space import SearchDimension

DEFAULT_STORAGE = "sqlite:///out/tune/studies.sqlite3"
HEARTBEAT_S = 10
GRACE_PERIOD_S = 60
MAX_RETRIES = 3
OPEN_ATTEMPTS = 3
LIVE_STATES = (TrialState.COMPLETE, TrialState.PRUNED, TrialState.RUNNING, TrialState.WAITING)
FINISHED_STATES = (TrialState.COMPLETE, TrialState.PRUNED)
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)  # Ctrl-C, and a polite kill of the command or of one worker
CONSTRAINTS = ("falls", "tilt_over_limit_deg")  # a1studio.tune.cost.constraints, <= 0: feasible
with warnings.catch_warnings():
    warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
    RETRY = RetryHeartbeatStaleTrialCallback(max_retry=MAX_RETRIES)  # queues a failed trial's values again


class StudyError(ValueError):
    """A study that cannot be run as asked (storage unreachable, another battery or parameters): one line."""


@dataclass(frozen=True)
class StudySpec:
    """What every worker needs to run trials of one study (picklable)."""

    study: str
    storage: str
    battery: str  # name (presets/batteries/) or path
    space: tuple[SearchDimension, ...]
    trials: int  # the study's total
    prune_after: int = 2  # scenarios every trial runs before it may be pruned (0: never prune)
    seed: int | None = None  # of the samplers (worker i: seed + i); None: fresh randomness

    def attrs(self, battery: Battery) -> dict[str, Any]:
        """What a study is made of, stored with it: a later command must match it to continue it."""
        return {
            "battery": battery.name,
            "preset": battery.preset,
            "world": battery.world,
            "params": [d.describe() for d in self.space],
        }


def display_url(url: str) -> str:
    """The storage URL without its password."""
    from sqlalchemy.engine import make_url

    try:
        return make_url(url).render_as_string(hide_password=True)
    except Exception:  # not a URL SQLAlchemy can parse: shown as given
        return url


def _first_line(err: BaseException) -> str:
    text = str(getattr(err, "orig", None) or err).strip()
    return text.splitlines()[0] if text else type(err).__name__


def open_storage(url: str) -> RDBStorage:
    """The Optuna storage at `url`, with heartbeats; StudyError (one line) when it cannot be opened."""
    connect_args: dict[str, object] = {}
    if url.startswith("sqlite:///"):
        database = url.removeprefix("sqlite:///")
        if database and database != ":memory:":
            Path(database).parent.mkdir(parents=True, exist_ok=True)
        connect_args["timeout"] = 60.0  # seconds a writer waits for the others' locks
    elif url.startswith("postgresql"):
        connect_args["connect_timeout"] = 10
    attempt = 0
    while True:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
                return RDBStorage(
                    url,
                    engine_kwargs={"connect_args": connect_args},
                    heartbeat_interval=HEARTBEAT_S,
                    grace_period=GRACE_PERIOD_S,
                    heartbeat_stale_trial_callback=RETRY,
                )
        except Exception as err:  # SQLAlchemy's and the drivers' errors have no common base worth naming
            # Two machines opening a new database at once both create Optuna's tables; one of them fails
            # (PostgreSQL: a duplicate key in pg_type) and finds the tables on the next attempt.
            attempt += 1
            if attempt == OPEN_ATTEMPTS or isinstance(err, ImportError | ValueError):
                raise StudyError(
                    f"--storage {display_url(url)}: cannot open the storage ({_first_line(err)})"
                ) from None
            time.sleep(attempt)


def make_sampler(spec: StudySpec, worker: int) -> optuna.samplers.BaseSampler:
    """The TPE sampler of one worker (constrained: it reads the constraints the trials set)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        return optuna.samplers.TPESampler(
            constant_liar=True,
            multivariate=True,
            n_startup_trials=min(10, max(3, spec.trials // 4)),
            seed=None if spec.seed is None else spec.seed + worker,
        )


def make_pruner(spec: StudySpec, battery: Battery) -> optuna.pruners.BasePruner:
    """Median pruning from the last run of the first `prune_after` scenarios on."""
    if spec.prune_after <= 0:
        return optuna.pruners.NopPruner()
    return optuna.pruners.MedianPruner(
        n_startup_trials=4, n_warmup_steps=max(battery.runs_of_first(spec.prune_after) - 1, 0)
    )


def prepare_study(spec: StudySpec, battery: Battery, start: Mapping[str, Value]) -> optuna.Study:
    """Create the study or load it (it must be of the same battery and parameters), then top up its queue to
    `spec.trials` trials, the starting values first."""
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    storage = open_storage(spec.storage)
    attrs = spec.attrs(battery)
    try:
        study = optuna.create_study(study_name=spec.study, storage=storage, direction="minimize")
        for key, value in attrs.items():
            study.set_user_attr(key, value)
    except optuna.exceptions.DuplicatedStudyError:
        study = optuna.load_study(study_name=spec.study, storage=storage)
        for _ in range(50):  # a study another command has just created gets its attributes a moment later
            if "params" in study.user_attrs:
                break
            time.sleep(0.1)
        stored = study.user_attrs
        different = [key for key, value in attrs.items() if stored.get(key) != value]
        if different:
            raise StudyError(
                f"--study {spec.study}: the study in {display_url(spec.storage)} has another "
                + "; ".join(f"{k} ({stored.get(k)})" for k in different)
                + "; give another --study name"
            ) from None
    with study_lock(storage, spec):
        live = study.get_trials(deepcopy=False, states=LIVE_STATES)
        missing = spec.trials - len(live)
        if missing > 0 and not any(t.user_attrs.get("start") for t in live):
            study.enqueue_trial({d.name: float(start[d.name]) for d in spec.space}, user_attrs={"start": True})
            missing -= 1
        for _ in range(max(missing, 0)):
            study.enqueue_trial({})
    return study


@contextlib.contextmanager
def study_lock(storage: RDBStorage, spec: StudySpec) -> Iterator[None]:
    """One process at a time counts, tops up or claims from a study's queue: a PostgreSQL advisory lock (every
    machine), a lock file beside an SQLite database (this machine: SQLite has no row locks, so two workers could
    otherwise both see a trial waiting and both take it); other databases rely on their row locks alone."""
    if storage.engine.dialect.name == "postgresql":
        key = int.from_bytes(hashlib.sha1(spec.study.encode()).digest()[:8], "big", signed=True)
        with storage.engine.connect() as connection:
            connection.execute(sqlalchemy.text("SELECT pg_advisory_lock(:key)"), {"key": key})
            try:
                yield
            finally:
                connection.execute(sqlalchemy.text("SELECT pg_advisory_unlock(:key)"), {"key": key})
    elif storage.engine.dialect.name == "sqlite" and storage.engine.url.database not in (None, "", ":memory:"):
        with open(f"{storage.engine.url.database}.lock", "w") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)
            yield
    else:
        yield


def claim_trial(study: optuna.Study, storage: RDBStorage, spec: StudySpec) -> tuple[optuna.Trial, int] | None:
    """Take one waiting trial (and its id) while the study has fewer than `spec.trials` finished or running; None
    when there is none left. Never creates a trial: a trial is only ever taken from the queue."""
    with study_lock(storage, spec):
        study_id = storage.get_study_id_from_name(study.study_name)
        every = study.get_trials(deepcopy=False)  # through the study: its storage's cache learns the waiting trials
        if sum(t.state in (TrialState.COMPLETE, TrialState.PRUNED, TrialState.RUNNING) for t in every) >= spec.trials:
            return None
        for frozen in every:
            if frozen.state != TrialState.WAITING:
                continue
            trial_id = storage.get_trial_id_from_study_id_trial_number(study_id, frozen.number)
            try:
                if storage.set_trial_state_values(trial_id, TrialState.RUNNING):
                    return optuna.Trial(study, trial_id), trial_id
            except optuna.exceptions.UpdateFinishedTrialError:
                continue  # another worker took and finished it
    return None


class _Pruned(Exception):
    def __init__(self, scores: list[RunScore]):
        self.scores = scores


def run_trial(
    study: optuna.Study, trial: optuna.Trial, battery: Battery, spec: StudySpec, run: RunFunction = run_scenario
) -> FrozenTrial:
    """Suggest the trial's values, score them on the battery run by run (reporting, maybe pruning), store the
    runs and constraints with the trial and tell the study."""
    values = {d.name: trial.suggest_float(d.name, d.lo, d.hi, log=d.log) for d in spec.space}
    trial.set_user_attr("worker", f"{socket.gethostname()}:{os.getpid()}")
    runs = battery.runs()
    prunable = not trial.user_attrs.get("start")

    def after_run(scores: list[RunScore]) -> None:
        trial.report(battery_cost(scores), len(scores) - 1)
        if prunable and len(scores) < len(runs) and trial.should_prune():
            raise _Pruned(scores)

    state = TrialState.COMPLETE
    try:
        scores = score_runs(runs, values, battery.cost, run, after_run)
    except _Pruned as pruned:
        scores, state = pruned.scores, TrialState.PRUNED
    except SettingRefused as err:
        scores = refused_scores(runs, battery.cost)
        trial.set_user_attr("refused", str(err))
    trial.set_user_attr("runs", [s.as_dict() for s in scores])
    for key, value in zip(CONSTRAINTS, constraints(scores, battery.max_tilt_deg), strict=True):
        trial.set_constraint(key, value)
    if state == TrialState.PRUNED:
        return study.tell(trial, state=state)
    return study.tell(trial, battery_cost(scores))


class StopSignal:
    """SIGINT and SIGTERM request a stop; `run` abandons its scenario at the next check (every half second of
    simulated time: its progress callback raises KeyboardInterrupt), never in the middle of a storage call."""

    def __init__(self) -> None:
        self.requested = False
        for number in STOP_SIGNALS:
            signal.signal(number, self._handle)

    def _handle(self, _signum: int, _frame: object) -> None:
        self.requested = True

    def check(self, _fraction: float = 0.0) -> None:
        """Raise KeyboardInterrupt once a stop was requested."""
        if self.requested:
            raise KeyboardInterrupt

    def run(self, scenario: Scenario) -> dict:
        """`run_scenario`, abandoned on a stop request."""
        self.check()
        return run_scenario(scenario, progress=self.check)


class Heartbeat:
    """Records the trial's heartbeat every HEARTBEAT_S while it runs (a thread)."""

    def __init__(self, storage: RDBStorage, trial_id: int):
        self._storage, self._trial_id = storage, trial_id
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._beat, name="a1studio-heartbeat", daemon=True)

    def _beat(self) -> None:
        while not self._stop.wait(HEARTBEAT_S):
            self._storage.record_heartbeat(self._trial_id)

    def __enter__(self) -> Heartbeat:
        self._storage.record_heartbeat(self._trial_id)
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()


def work(spec: StudySpec, worker: int) -> None:
    """One worker process: claim and run trials until the queue is empty or a stop is requested."""
    stop = StopSignal()
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)  # heartbeats, constant liar
    battery = load_battery(spec.battery)
    storage = open_storage(spec.storage)
    study = optuna.load_study(
        study_name=spec.study, storage=storage, sampler=make_sampler(spec, worker), pruner=make_pruner(spec, battery)
    )
    while not stop.requested:
        fail_stale_trials(study)
        claimed = claim_trial(study, storage, spec)
        if claimed is None:
            return
        trial, trial_id = claimed
        with Heartbeat(storage, trial_id):
            try:
                run_trial(study, trial, battery, spec, stop.run)
            except KeyboardInterrupt:
                RETRY(study, study.tell(trial, state=TrialState.FAIL))
                return
            except BaseException:
                study.tell(trial, state=TrialState.FAIL)
                raise


@dataclass(frozen=True)
class StudyProgress:
    """Where a study stands: trials finished (of them pruned) of the total, the best and the starting cost."""

    finished: int
    pruned: int
    trials: int
    best_cost: float | None
    start_cost: float | None


def feasible(trial: FrozenTrial) -> bool:
    """No fall and no tilt beyond the limit."""
    return bool(trial.constraints) and all(c <= 0 for c in trial.constraints.values())


def best_trial(trials: list[FrozenTrial]) -> FrozenTrial | None:
    """The lowest-cost feasible complete trial, or the lowest-cost complete trial when none is feasible."""
    complete = [t for t in trials if t.state == TrialState.COMPLETE and t.value is not None]
    pool = [t for t in complete if feasible(t)] or complete
    return min(pool, key=lambda t: t.value) if pool else None  # type: ignore[arg-type, return-value]


def start_trial(trials: list[FrozenTrial]) -> FrozenTrial | None:
    """The complete trial of the starting values."""
    return next((t for t in trials if t.state == TrialState.COMPLETE and t.user_attrs.get("start")), None)


def progress_of(study: optuna.Study, total: int) -> StudyProgress:
    """The study's progress read from its storage."""
    trials = study.get_trials(deepcopy=False)
    best, start = best_trial(trials), start_trial(trials)
    return StudyProgress(
        sum(t.state in FINISHED_STATES for t in trials),
        sum(t.state == TrialState.PRUNED for t in trials),
        total,
        best.value if best else None,
        start.value if start else None,
    )


def run_workers(
    spec: StudySpec,
    study: optuna.Study,
    workers: int,
    on_progress: Callable[[StudyProgress], None] = lambda _: None,
    stop: threading.Event | None = None,
    poll_s: float = 1.0,
) -> bool:
    """Run `workers` worker processes on this machine while the queue has trials for them, then wait for the
    trials other machines still run; True if stopped (`stop` set, or SIGINT / SIGTERM when called from the main
    thread: the workers are asked to stop too), in which case the same study continues later. Raises RuntimeError
    when a worker failed."""
    stop = stop or threading.Event()
    main = threading.current_thread() is threading.main_thread()
    previous = {s: signal.signal(s, lambda *_: stop.set()) for s in STOP_SIGNALS} if main else {}
    try:
        while not stop.is_set():
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
                fail_stale_trials(study)  # a dead worker's trial goes back into the queue
            trials = study.get_trials(deepcopy=False)
            taken = sum(t.state in (TrialState.COMPLETE, TrialState.PRUNED, TrialState.RUNNING) for t in trials)
            on_progress(progress_of(study, spec.trials))
            if taken < spec.trials and any(t.state == TrialState.WAITING for t in trials):
                _run_processes(spec, study, workers, on_progress, stop, poll_s)
            elif any(t.state == TrialState.RUNNING for t in trials):
                stop.wait(poll_s)  # trials other machines run
            else:
                return False
        return True
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)


def _run_processes(
    spec: StudySpec,
    study: optuna.Study,
    workers: int,
    on_progress: Callable[[StudyProgress], None],
    stop: threading.Event,
    poll_s: float,
) -> None:
    context = multiprocessing.get_context("spawn")  # no fork of a process that runs threads (the studio)
    processes = [context.Process(target=work, args=(spec, i), name=f"a1studio-tune-{i}") for i in range(workers)]
    for process in processes:
        process.start()
    interrupted = False
    while any(p.is_alive() for p in processes):
        if stop.is_set() and not interrupted:
            interrupted = True
            _interrupt(processes)
        on_progress(progress_of(study, spec.trials))
        wait([p.sentinel for p in processes if p.is_alive()], timeout=poll_s)
    failed = [p.name for p in processes if p.exitcode != 0]
    if failed and not interrupted:
        raise RuntimeError(f"worker process(es) {', '.join(failed)} failed (see above)")


def _interrupt(processes: list) -> None:
    for process in processes:
        if process.is_alive() and process.pid is not None:
            os.kill(process.pid, signal.SIGINT)
