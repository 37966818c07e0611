"""Compile what a run needs before it runs: independent parts in parallel processes.

A run's compiled code falls into parts that Numba compiles independently of
each other, because they meet only through first-class function types and
the held workspace's type: the closed loop (``loop.entry("run")``, which
takes the kernels and the controller as arguments), the controller
(``loop.CONTROL``), the kernels of one chain as the loop calls
them (``bound.bind``), the held workspace (``bound.hold``) and, for Chapter 3,
the planner and the perturbation kernels (``spacerobot.studies.known_target``).
On a cold cache :func:`ensure` compiles the parts a run needs in worker
processes, as many at once as the machine has cores, into Numba's shared
on-disk cache; the run then loads them. Each part leaves a stamp in the cache
folder (keyed by the package's sources, like the folder itself), so a warm
cache costs a few file checks. A part that fails to compile here is left to
the run, which compiles it (and reports any error) itself.

``python -m spacerobot warmup`` runs it for chosen scenarios; ``python -m
spacerobot.sim`` does it by itself before its first run; the sweeps do it on
each Dask worker (``spacerobot.studies.sweep``).
"""

from __future__ import annotations

import contextlib
import json
import os
import time
from dataclasses import dataclass, field

from spacerobot import cache

__all__ = [
    "Part",
    "WarmupResult",
    "loop_parts",
    "plant_parts",
    "chain_key",
    "ensure",
    "pending",
    "compile_part",
    "estimate",
    "derivations",
    "spatial_parts",
    "spatial_law_parts",
    "spatial_chapter4_parts",
    "articulated_part",
    "schedule",
]

#: Seconds each kind of part takes to compile on the project's 2-core machine, two parts at a
#: time (the lines of ``python -m spacerobot warmup case1``, with an empty cache); once this
#: machine has compiled a part of a kind, its own time replaces the figure.
ESTIMATES = {
    "loop": 25.0,
    "control": 12.0,
    "gain": 36.0,
    "kernels": 20.0,
    "perturbation": 22.0,
    "planner": 16.0,
    "hold": 11.0,
    "spatial-recursion": 41.0,
    "spatial-loop": 45.0,
    "spatial-chapter4": 35.0,
    "spatial-controller": 90.0,
    "spatial-articulated": 45.0,
}


#: Seconds of compiling below which a part's time is not kept as an estimate (it loaded).
RECORD_ABOVE = 1.0


@dataclass(frozen=True)
class Part:
    """One independently compiled part of what a run needs.

    Attributes
    ----------
    key : str
        Names the part and what it is compiled for (``"kernels F5-F5-R"``).
    kind : str
        A key of :data:`ESTIMATES`.
    what : str
        For people: ``"the closed loop"``.
    target : str
        ``"module:function"`` that compiles it, called with `args` (in a worker process:
        both must be importable and picklable).
    args : tuple
    after : tuple of str
        Keys of parts that compile what this one calls too: among worker processes it
        starts when they are done, and loads their code from the cache instead of
        compiling it at the same time as they do; unless a process has nothing else to
        do, which then compiles it at once (waiting would idle a core).
    """

    key: str
    kind: str
    what: str
    target: str
    args: tuple = ()
    after: tuple = ()


@dataclass
class WarmupResult:
    """What :func:`ensure` did.

    Attributes
    ----------
    compiled : dict of str to float
        Part key -> seconds it took (in its worker).
    compiling : dict of str to float
        Part key -> seconds of those Numba spent compiling (0: it loaded from the cache).
    failed : dict of str to str
        Part key -> why it could not be compiled ahead (the run compiles it).
    wall : float
        Seconds from start to end.
    """

    compiled: dict
    failed: dict
    wall: float
    compiling: dict = field(default_factory=dict)

    @property
    def success(self):
        return not self.failed

    @property
    def message(self):
        """One line: what compiled, and what could not (as every result: success, message)."""
        done = f"{len(self.compiled)} parts ready in {self.wall:.0f} s"
        if not self.failed:
            return done
        return (
            done
            + "; not compiled ahead: "
            + "; ".join(f"{key}: {why}" for key, why in self.failed.items())
        )


def loop_parts(robot):
    """The parts of a Chapter 4 run on `robot` (a Description)."""
    chain = chain_key(robot)
    here = "spacerobot.simulation.warmup"
    return [
        Part("loop", "loop", "the closed loop", f"{here}:compile_loop"),
        Part("control", "control", "the controller", f"{here}:compile_control"),
        Part("gain", "gain", "the controller's gain update", f"{here}:compile_gain"),
        Part("hold", "hold", "the held workspace", f"{here}:compile_hold"),
        Part(
            f"kernels {chain}",
            "kernels",
            f"the kernels of the chain {chain}",
            f"{here}:compile_loop_kernels",
            (robot,),
        ),
    ]


def plant_parts(plant, robot):
    """The part a Chapter 4 run adds when its simulated `plant` (a Description) has other
    equations than the controller's `robot` (the stiffening, ``[plant]``): the plant's mass
    matrix and velocity term as the loop takes them, the only kernels the loop reads of it
    (``bound.bind``). None for a plant of the robot's chain (its numbers alone differ)."""
    chain = chain_key(plant)
    if chain == chain_key(robot):
        return []
    return [
        Part(
            f"plant kernels {chain}",
            "kernels",
            f"the plant's kernels of the chain {chain}",
            "spacerobot.simulation.warmup:compile_plant_kernels",
            (plant, robot),
        )
    ]


def spatial_parts():
    """The parts of a spatial closed-loop run (``simulation.spatial``): the recursion the
    facade calls and the loop; one compilation serves every spatial robot. The loops and
    the controller call the recursion's M and h (``dynamics.mass_and_bias``, about 27 s of
    compiling): they start after it; the controller also after the planar gain update
    (:func:`loop_parts`) where both compile, for the DARE solvers they share."""
    here = "spacerobot.simulation.warmup"
    recursion = "spatial recursion"
    return [
        Part(
            recursion,
            "spatial-recursion",
            "the spatial recursion",
            f"{here}:compile_spatial_recursion",
        ),
        Part(
            "spatial loop",
            "spatial-loop",
            "the spatial loop",
            f"{here}:compile_spatial_loop",
            after=(recursion,),
        ),
        Part(
            "spatial chapter 4",
            "spatial-chapter4",
            "the spatial Chapter 4 loop",
            f"{here}:compile_spatial_chapter4",
            after=(recursion,),
        ),
        Part(
            "spatial controller",
            "spatial-controller",
            "the spatial Chapter 4 controller",
            f"{here}:compile_spatial_controller",
            after=(recursion, "gain"),  # and the planar gain update's DARE, when both compile
        ),
    ]


def spatial_law_parts():
    """The parts of a spatial run under a law (``python -m spacerobot spatial``): the
    recursion and the loop."""
    return [p for p in spatial_parts() if p.kind in ("spatial-recursion", "spatial-loop")]


def spatial_chapter4_parts():
    """The parts of a spatial Chapter 4 run (``python -m spacerobot.sim`` of a spatial
    scenario): the recursion, the loop and its controller."""
    return [p for p in spatial_parts() if p.kind != "spatial-loop"]


def articulated_part():
    """The articulated-body recursion (``articulated.FORWARD_ARTICULATED``): no run calls it;
    the benchmarks and the tests do."""
    here = "spacerobot.simulation.warmup"
    return Part(
        "articulated recursion",
        "spatial-articulated",
        "the articulated-body recursion",
        f"{here}:compile_articulated",
    )


def compile_spatial_recursion():
    """What a spatial robot's facade calls: M, forward dynamics, the frequencies, frames,
    Jacobians, momentum and the tip deflections, and an RK4 step (on the smallest robot)."""
    import numpy as np

    from spacerobot.model.robot import Robot
    from spacerobot.model.spatial import dynamics
    from spacerobot.simulation.spatial import smallest_description

    robot = Robot(description=smallest_description())
    q, v, u = robot.zero_configuration(), np.zeros(robot.nv), np.zeros(robot.nu)
    robot.forward_dynamics(q, v, u)
    robot.natural_frequencies(q, locked=False)
    robot.frames(q)
    robot.frame_jacobian(q)
    robot.frame_jacobian_bias(q, v)
    robot.momentum(q, v)
    robot.tip_deflections(q)
    dynamics.rk4_step(robot.state(q, v), u, 1e-3, robot.model.arrays, robot.data)


def compile_spatial_loop():
    """The spatial closed loop's entry (``simulation.spatial._loop``), for any law."""
    from spacerobot.simulation import spatial

    spatial.compile_loop()


def compile_spatial_chapter4():
    """The spatial Chapter 4 loop (``simulation.spatial`` with a ``control.pose``
    controller), compiled for the argument types of every spatial robot (read off a
    one-link flexible robot; nothing runs)."""
    from spacerobot.simulation import spatial

    spatial.compile_pose_loop()


def compile_spatial_controller():
    """The spatial Chapter 4 controller the loop calls through a pointer
    (``simulation.spatial.POSE_COMMAND``)."""
    from spacerobot.simulation import spatial

    spatial.compile_pose_command()


def compile_articulated():
    """``articulated.forward_articulated`` for every spatial robot (its signature's types are
    the same for all), as a call from Python or through a pointer reaches it."""
    from spacerobot.model.spatial import articulated

    articulated.FORWARD_ARTICULATED.dispatcher  # noqa: B018 (compiles it, or loads it)


def chain_key(robot):
    """The chain key of a scenario's robot (a Description): ``F5-F5-R``."""
    return robot.chain.key


def compile_loop():
    """The loop's entry point (``loop.entry("run")``): measurement, plant, logs and faults."""
    from spacerobot.simulation import loop

    loop.entry("run")


def compile_control():
    """The controller the loop calls through a pointer (``loop.CONTROL``)."""
    from spacerobot.simulation import loop

    return loop.CONTROL.dispatcher


def compile_gain():
    """The controller's gain update, behind a pointer of its own (``loop.GAIN``)."""
    from spacerobot.simulation import loop

    return loop.GAIN.dispatcher


def compile_hold():
    """Holding a LoopWorkspace (``bound.hold``): one type for every run."""
    from spacerobot.simulation import bound, loop

    bound.hold(loop.smallest_workspace())


def compile_loop_kernels(robot):
    """The kernels the loop calls, compiled as the loop takes them (``bound.bind``), and the
    output map."""
    from spacerobot.control.controller import no_law
    from spacerobot.simulation import bound
    from spacerobot.simulation.simulator import model_of

    kernels = model_of(robot).kernels
    bound.bind(kernels, no_law)
    kernels.compile_for_python("end_effector", "jacobian")  # the run's measures call these


def compile_plant_kernels(plant, robot):
    """The plant's kernels the loop calls (`plant_parts`), bound as the loop binds them."""
    from spacerobot.control.controller import no_law
    from spacerobot.simulation import bound
    from spacerobot.simulation.simulator import model_of

    bound.bind(model_of(robot).kernels, no_law, plant=model_of(plant).kernels)


# -- stamps and estimates --


def _stamp_folder():
    """``warm/`` in the Numba cache folder (NUMBA_CACHE_DIR if set, else the package's)."""
    folder = os.environ.get("NUMBA_CACHE_DIR") or cache.configure_numba()
    if folder is None:
        return None
    from pathlib import Path

    return Path(folder) / "warm"


def _stamp(part):
    folder = _stamp_folder()
    if folder is None:
        return None
    name = "".join(c if c.isalnum() or c in "-." else "_" for c in part.key)
    return folder / f"{name}-{cache.source_digest()}.json"


def pending(parts):
    """The parts whose stamp is missing (all of them where there is no cache folder)."""
    out = []
    for p in _unique(parts):
        stamp = _stamp(p)
        if stamp is None or not stamp.is_file():
            out.append(p)
    return out


def _times_file():
    return cache.cache_root() / "compile-times.json"


def _measured():
    try:
        return json.loads(_times_file().read_text())
    except (OSError, ValueError):
        return {}


def _record(times):
    """Keep the measured seconds per kind (the largest of this warmup) for later estimates."""
    with contextlib.suppress(OSError, ValueError):
        known = _measured()
        known.update(times)
        path = _times_file()
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(json.dumps(known, indent=1, sort_keys=True) + "\n")
        os.replace(tmp, path)


def derivations(parts):
    """{chain key: estimated seconds} of the chains whose kernels the first use of `parts`
    derives (``spacerobot.model.build``): those of its kernels parts neither shipped nor
    built yet. Reads the file system only."""
    from spacerobot.model import build

    out = {}
    for p in _unique(parts):
        if p.kind == "kernels" and p.args and hasattr(p.args[0], "chain"):
            chain = p.args[0].chain
            seconds = build.derivation_seconds(chain) if build.needs_derivation(chain) else 0.0
            if p.target.endswith(":compile_loop_kernels") and build.needs_later(chain):
                seconds += build.derivation_seconds(chain, later=True)  # its partitions
            if seconds:
                out[chain.key] = seconds
    return out


def estimate(parts, workers):
    """(seconds, source): the wall time to compile `parts` on `workers` processes.

    Each part's time is the one last measured on this machine for its kind, else
    :data:`ESTIMATES`, plus the derivation of its chain where its first use derives one
    (`derivations`); the parts go longest first to the least loaded process.
    """
    measured = _measured()
    derived = derivations(parts)

    def seconds(p):
        chain = getattr(p.args[0], "chain", None) if p.kind == "kernels" and p.args else None
        extra = derived.get(chain.key, 0.0) if chain is not None else 0.0
        return measured.get(p.kind, ESTIMATES.get(p.kind, 20.0)) + extra

    times = sorted((seconds(p) for p in parts), reverse=True)
    loads = [0.0] * max(1, workers)
    for t in times:
        loads[loads.index(min(loads))] += t
    source = "this machine" if all(p.kind in measured for p in parts) else "a 2-core machine"
    return max(loads), source


def compile_part(part):
    """Compile one part in this process and leave its stamp.

    Returns (seconds, compiling): the part's wall time, and the seconds of it Numba spent
    compiling (0 when everything loaded from the cache).
    """
    import importlib
    import warnings

    from spacerobot.compiling import CompileLog

    warnings.filterwarnings("ignore", message="First-class function type feature is experimental")
    start = time.perf_counter()
    module, _, name = part.target.partition(":")
    with CompileLog() as log:
        getattr(importlib.import_module(module), name)(*part.args)
    seconds = time.perf_counter() - start
    stamp = _stamp(part)
    if stamp is not None:
        with contextlib.suppress(OSError):
            stamp.parent.mkdir(parents=True, exist_ok=True)
            stamp.write_text(json.dumps({"key": part.key, "seconds": seconds}) + "\n")
    return seconds, log.total


def workers_for(parts):
    """Processes to compile `parts` with: one per core, at most one per part."""
    return max(1, min(len(parts), os.cpu_count() or 1))


def ensure(parts, report=None, progress=None, heartbeat=10.0, parallel=True):
    """Compile the parts of `parts` that are not in the cache yet.

    Parameters
    ----------
    parts : list of Part
    report : callable, optional
        Called with a line of text: what compiles, about how long it takes and
        where it is cached before it starts, each part as it is done, and every
        `heartbeat` seconds while nothing else was said.
    progress : callable(done, total), optional
    parallel : bool
        One worker process per core (spawned); False compiles in this process.

    Returns
    -------
    WarmupResult
    """
    start = time.perf_counter()
    todo = pending(parts)
    result = WarmupResult({}, {}, 0.0)
    if not todo:
        return result
    say = report or (lambda line: None)
    workers = workers_for(todo) if parallel else 1
    seconds, source = estimate(todo, workers)
    folder = _stamp_folder()
    where = f"; cached in {folder.parent}" if folder is not None else ""
    how = f"{workers} processes" if workers > 1 else "1 process"
    derived = derivations(todo)
    first = f"deriving the chain {', '.join(derived)} first; " if derived else ""
    say(
        f"compiling {_listing(todo)} (first use; {first}about {_duration(seconds)} on "
        f"{source}, {how}){where}"
    )
    if progress:
        progress(0, len(todo))
    if workers == 1:
        for part in todo:
            _run_here(part, result, say)
            if progress:
                progress(len(result.compiled) + len(result.failed), len(todo))
    else:
        try:
            _run_parallel(todo, workers, result, say, progress, heartbeat, start)
        except OSError as exc:  # no worker processes here (no semaphores, a process limit)
            say(f"cannot start worker processes ({exc}): compiling in this process")
            for part in todo:
                if part.key not in result.compiled and part.key not in result.failed:
                    _run_here(part, result, say)
    result.wall = time.perf_counter() - start
    kinds = {}  # the parts that compiled (not those that loaded) estimate the next ones
    for part in todo:
        if result.compiling.get(part.key, 0.0) >= RECORD_ABOVE:
            kinds[part.kind] = max(kinds.get(part.kind, 0.0), result.compiled[part.key])
    _record(kinds)
    return result


def _unique(parts):
    seen, out = set(), []
    for p in parts:
        if p.key not in seen:
            seen.add(p.key)
            out.append(p)
    return out


def _listing(parts):
    names = [p.what for p in parts]
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]


def _duration(seconds):
    if seconds < 90:
        return f"{10 * max(1, round(seconds / 10))} s"
    return f"{max(2, round(seconds / 60))} min"


def _run_here(part, result, say):
    from spacerobot.compiling import CompileLog

    try:  # said once: by an open log of the command's, or by this one
        with CompileLog(report=None if CompileLog.reporting else say):
            result.compiled[part.key], result.compiling[part.key] = compile_part(part)
    except Exception as exc:  # the run compiles it and reports the error
        result.failed[part.key] = f"{type(exc).__name__}: {exc}"
        say(f"could not compile {part.what} ahead ({result.failed[part.key]}); the run will")


def schedule(parts):
    """`parts` in the order worker processes take them: by the estimated time of the
    longest chain each starts (its own, then that of the parts that wait for it, `after`),
    longest first, so that a short part that a long one waits for goes first."""
    keys = {p.key for p in parts}

    def chain(p):
        return ESTIMATES.get(p.kind, 20.0) + max(
            (chain(d) for d in parts if p.key in d.after and d.key in keys), default=0.0
        )

    return sorted(parts, key=lambda p: -chain(p))


def _ready(part, queue, running, futures):
    """Whether none of the parts `part` waits for is queued or compiling still."""
    busy = {p.key for p in queue} | {futures[f].key for f in running}
    return not busy.intersection(part.after)


def _run_parallel(todo, workers, result, say, progress, heartbeat, start):
    import concurrent.futures as cf

    from spacerobot.workers import spawn_pool

    queue = schedule(todo)
    with spawn_pool(workers) as pool:
        futures, waiting = {}, set()

        def submit():  # as many as there are processes, the first ready ones in queue order
            while len(waiting) < workers and queue:
                part = next((p for p in queue if _ready(p, queue, waiting, futures)), None)
                if part is None:  # a process would idle: compile beside, rather than wait
                    part = queue[0]
                queue.remove(part)
                f = pool.submit(compile_part, part)
                futures[f] = part
                waiting.add(f)

        submit()
        last = time.perf_counter()
        while waiting:
            done, waiting = cf.wait(waiting, timeout=1.0, return_when=cf.FIRST_COMPLETED)
            now = time.perf_counter()
            for f in done:
                part = futures[f]
                try:
                    result.compiled[part.key], result.compiling[part.key] = f.result()
                    say(
                        f"compiled {part.what} in {result.compiled[part.key]:.0f} s "
                        f"({len(result.compiled) + len(result.failed)}/{len(todo)})"
                    )
                except Exception as exc:
                    result.failed[part.key] = f"{type(exc).__name__}: {exc}"
                    say(
                        f"could not compile {part.what} ahead ({result.failed[part.key]}); "
                        "the run will"
                    )
                last = now
                if progress:
                    progress(len(result.compiled) + len(result.failed), len(todo))
            submit()
            if waiting and now - last >= heartbeat:
                # in the order submitted (waiting is a set: its order is not the same twice)
                running = [part for f, part in futures.items() if f in waiting and f.running()]
                running = running or [part for f, part in futures.items() if f in waiting]
                names = _listing(running)
                say(f"still compiling {names} ({now - start:.0f} s so far)")
                last = now
