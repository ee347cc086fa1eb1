"""One executor for embarrassingly parallel jobs: serial (the default) or Ray.

A job is a function named by a dotted path (``"package.module:function"``) applied to
each of a list of picklable items. Workers import the function by name, so nothing
unpicklable (a Drake diagram, say) ever crosses a process boundary: the item carries a
spec and the function rebuilds what it needs from it.

    config = ExecutorConfig(backend="ray", workers=2)
    fn = "w2s_drake.oracles.oracle_episode:run_oracle_episode"
    for item, outcome in map_unordered(fn, specs, config=config, progress=True):
        if outcome.ok:
            use(outcome.value)
        else:
            print(item, outcome.error)

Failure semantics (the same for both backends, where they apply):
- an exception raised by the function is caught in the worker and comes back as a
  failed outcome whose ``error`` is ``"<ExceptionType>: <message>"``; the run goes on;
- under Ray, a worker process that dies (killed, segfault, ``os._exit``) loses only the
  item it was running; that item is resubmitted up to ``max_retries`` times, then
  comes back as failed with ``error`` starting ``"worker died"``. No item is dropped;
- ``KeyboardInterrupt`` (and other ``BaseException``) is not caught: it stops the run.
"""

import dataclasses as dc
import importlib
import importlib.util
import os
import sys
import time
from collections.abc import Callable, Iterable, Iterator
from typing import Any, Optional

BACKENDS = ("serial", "ray")


def add_executor_arguments(parser) -> None:
    """The --workers, --backend and --ray-address options of every command that runs
    through the executor (an argparse parser); read back by ``from_arguments``."""
    parser.add_argument("--workers", type=int, default=1, help="parallel episodes")
    parser.add_argument(
        "--backend", default="serial", help=f"one of {', '.join(BACKENDS)}"
    )
    parser.add_argument(
        "--ray-address", default=None, help="existing Ray cluster address"
    )


@dc.dataclass
class ExecutorConfig:
    """How to run parallel jobs. Round-trips through YAML (``yaml_dump_typed``)."""

    # "serial": in this process, in item order; "ray": Ray tasks, unordered.
    backend: str = "serial"
    # Jobs running at once (Ray); serial always runs one.
    workers: int = 1
    # Ray cluster to connect to (e.g. "ray://head:10001" or "auto"); None starts a
    # local Ray with num_cpus=workers for the duration of the run.
    ray_address: Optional[str] = None
    # Times an item whose worker process died is resubmitted before it is reported
    # as failed. Exceptions raised by the function are never retried.
    max_retries: int = 2

    @classmethod
    def from_arguments(cls, args) -> "ExecutorConfig":
        """The config of parsed ``add_executor_arguments`` options."""
        return cls(
            backend=args.backend, workers=args.workers, ray_address=args.ray_address
        )

    def __post_init__(self):
        if self.backend not in BACKENDS:
            raise ValueError(
                f"ExecutorConfig.backend: {self.backend!r} is not one of {BACKENDS}"
            )
        if not isinstance(self.workers, int) or self.workers < 1:
            raise ValueError(
                f"ExecutorConfig.workers: must be >= 1, got {self.workers!r}"
            )
        if not isinstance(self.max_retries, int) or self.max_retries < 0:
            raise ValueError(
                f"ExecutorConfig.max_retries: must be >= 0, got {self.max_retries!r}"
            )
        if self.backend == "ray" and importlib.util.find_spec("ray") is None:
            raise ValueError(
                "ExecutorConfig.backend: 'ray' needs the ray package "
                "(pip install 'w2s_drake[scale]')"
            )
        if self.ray_address is not None and (
            not isinstance(self.ray_address, str) or not self.ray_address.strip()
        ):
            raise ValueError(
                "ExecutorConfig.ray_address: must be None or a non-empty address, "
                f"got {self.ray_address!r}"
            )
        if self.ray_address is not None and self.backend != "ray":
            raise ValueError(
                f"ExecutorConfig.ray_address: {self.ray_address!r} given but backend "
                f"is {self.backend!r}, not 'ray'"
            )


@dc.dataclass(frozen=True)
class Outcome:
    """What became of one item."""

    # True iff the function returned; ``value`` is what it returned.
    ok: bool
    value: Any = None
    # Empty when ok; otherwise "<ExceptionType>: <message>" or "worker died ...".
    error: str = ""
    # Times the item was started (1 + retries after worker deaths).
    attempts: int = 1
    # Wall-clock seconds of the last attempt, measured in the worker (0 if it died).
    seconds: float = 0.0


def resolve(fn_path: str) -> Callable[[Any], Any]:
    """Imports ``"package.module:function"`` and returns the function.

    Raises:
        ValueError: the path is malformed, the module does not import, or it has no
            such callable (the message names which).
    """
    if not isinstance(fn_path, str) or fn_path.count(":") != 1:
        raise ValueError(f"function path {fn_path!r} is not 'package.module:function'")
    module_name, name = fn_path.split(":")
    if not module_name or not name:
        raise ValueError(f"function path {fn_path!r} is not 'package.module:function'")
    try:
        module = importlib.import_module(module_name)
    except ImportError as e:
        raise ValueError(f"function path {fn_path!r}: cannot import: {e}") from e
    fn = getattr(module, name, None)
    if not callable(fn):
        raise ValueError(f"function path {fn_path!r}: {module_name} has no {name}()")
    return fn


def call_caught(fn: Callable[[Any], Any], item: Any) -> Outcome:
    """Calls ``fn(item)``; an Exception becomes a failed Outcome with its message."""
    t0 = time.perf_counter()
    try:
        value = fn(item)
    except Exception as e:  # noqa: BLE001 - reported, not swallowed
        return Outcome(
            ok=False,
            error=f"{type(e).__name__}: {e}",
            seconds=time.perf_counter() - t0,
        )
    return Outcome(ok=True, value=value, seconds=time.perf_counter() - t0)


def map_unordered(
    fn_path: str,
    items: Iterable[Any],
    *,
    config: ExecutorConfig | None = None,
    progress: bool = False,
    desc: str = "",
) -> Iterator[tuple[Any, Outcome]]:
    """Applies the function at ``fn_path`` to every item; yields ``(item, outcome)``.

    Results are yielded as they finish (item order for serial). Every item is yielded
    exactly once. The function's module must be importable in the workers (a local
    Ray gets this process's ``sys.path``).

    Args:
        fn_path: ``"package.module:function"``, called as ``function(item)``.
        items: picklable items (consumed up front).
        config: backend and workers; serial when None.
        progress: show a tqdm progress bar on stderr.
        desc: the progress bar's label.

    Raises:
        ValueError: ``fn_path`` does not name an importable function.
    """
    config = config or ExecutorConfig()
    items = list(items)
    fn = resolve(fn_path)  # fail fast, in this process, on a bad path
    if not items:
        return  # (and start no Ray for nothing)
    from tqdm import tqdm

    with tqdm(total=len(items), desc=desc or None, disable=not progress) as bar:
        if config.backend == "serial":
            results = ((item, call_caught(fn, item)) for item in items)
        else:
            results = _map_ray(fn_path, items, config)
        for item, outcome in results:
            bar.update(1)
            yield item, outcome


# ---------------------------------------------------------------------------- Ray

# Functions imported in this (worker) process, by path.
_FUNCTIONS: dict[str, Callable[[Any], Any]] = {}


def _call_by_path(fn_path: str, item: Any, sys_path: list[str]) -> Outcome:
    """Runs in a Ray worker: imports the function (once per process) and calls it."""
    fn = _FUNCTIONS.get(fn_path)
    if fn is None:
        for entry in reversed(sys_path):
            if entry not in sys.path and os.path.isdir(entry):
                sys.path.insert(0, entry)
        try:
            fn = resolve(fn_path)
        except ValueError as e:
            return Outcome(ok=False, error=f"ValueError: {e}")
        _FUNCTIONS[fn_path] = fn
    return call_caught(fn, item)


def _map_ray(
    fn_path: str, items: list[Any], config: ExecutorConfig
) -> Iterator[tuple[Any, Outcome]]:
    """Ray backend: at most ``config.workers`` tasks in flight; dead workers retried."""
    import ray

    started_here = not ray.is_initialized()
    if started_here:
        if config.ray_address is None:
            ray.init(
                num_cpus=config.workers,
                include_dashboard=False,
                log_to_driver=False,
                configure_logging=False,
            )
        else:
            ray.init(address=config.ray_address, log_to_driver=False)
    # Ray's own retries are off: we resubmit, so we can count and report them.
    remote = ray.remote(num_cpus=1, max_retries=0)(_call_by_path)
    sys_path = [p for p in sys.path if p]
    pending = list(enumerate(items))[::-1]  # popped from the end: item order
    attempts = [0] * len(items)
    in_flight: dict[Any, int] = {}  # ObjectRef -> item position

    def submit() -> None:
        while pending and len(in_flight) < config.workers:
            k, item = pending.pop()
            attempts[k] += 1
            in_flight[remote.remote(fn_path, item, sys_path)] = k

    try:
        submit()
        while in_flight:
            (ref,), _ = ray.wait(list(in_flight), num_returns=1)
            k = in_flight.pop(ref)
            try:
                outcome = ray.get(ref)
            except ray.exceptions.RayTaskError as e:
                # Raised outside the function's own try (e.g. unpicklable result).
                outcome = Outcome(ok=False, error=f"{type(e).__name__}: {e}")
            except ray.exceptions.RayError as e:
                # The worker process (or its node) died: only this item is lost.
                if attempts[k] <= config.max_retries:
                    pending.append((k, items[k]))
                    submit()
                    continue
                outcome = Outcome(
                    ok=False,
                    error=f"worker died {attempts[k]} times ({type(e).__name__})",
                )
            # Refill before handing the result over, so no worker idles while the
            # caller processes it (writes a shard, say).
            submit()
            yield items[k], dc.replace(outcome, attempts=attempts[k])
    finally:
        for ref in in_flight:
            ray.cancel(ref, force=True)
        if started_here:
            ray.shutdown()
