"""``python -m benchmarks.structure``: counts of the package's shape above the compiled loop.

Prints, each beside the command that measures it:

1. how often one run of a shipped Chapter 4 scenario builds a robot model (the planar
   ``Model``, the spatial ``SpatialModel``) and turns its robot into a description
   (``as_description``): ``python -m spacerobot.sim unknown-case1 --duration D --no-plots``,
   with and without a ``[plant]`` mismatch, run in this process and counted by a profile
   hook (a fresh model cache each time);
2. the facade: whether ``spacerobot.Robot`` on a spatial description is a ``Robot``, and the
   public methods whose positional arguments fall outside the one vocabulary;
3. the result and law types: the result classes of the package and whether each derives
   from ``simulation.result.Result``, the law types the two simulators take, and the
   simulator classes and whether they answer one API.

The import circles are counted by the test suite (``tests/test_layers.py``).
"""

from __future__ import annotations

import argparse
import inspect
import sys
import tempfile
import warnings


def _counting(targets):
    """A profile hook counting calls of the code objects of `targets` ({name: function})."""
    codes = {f.__code__: name for name, f in targets.items()}
    counts = dict.fromkeys(targets, 0)

    def hook(frame, event, arg):
        if event == "call":
            name = codes.get(frame.f_code)
            if name is not None:
                counts[name] += 1

    return hook, counts


def run_counts(duration=0.05, plant=None):
    """{name: calls} over one ``spacerobot.sim unknown-case1`` run in this process."""
    from spacerobot.cli import sim
    from spacerobot.model import kinds
    from spacerobot.model.description import as_description
    from spacerobot.model.planar import Model
    from spacerobot.model.spatial.model import SpatialModel

    kinds.forget_models()  # a run's own builds, not an earlier run's
    hook, counts = _counting(
        {
            "Model": Model.__init__,
            "SpatialModel": SpatialModel.__init__,
            "as_description": as_description,
        }
    )
    argv = ["unknown-case1", "--duration", str(duration), "--no-plots"]
    if plant:
        argv += ["--set", plant]
    with tempfile.TemporaryDirectory() as out:
        sys.setprofile(hook)
        try:
            code = sim.main(argv + ["--out", out])
        finally:
            sys.setprofile(None)
    return code, counts


def facade():
    """(type check, [(method, arguments outside the vocabulary)])."""
    import spacerobot
    from spacerobot.model.robot import Robot

    same = type(spacerobot.Robot(description="seven-joint-booms")) is spacerobot.Robot
    vocabulary = {"self", "q", "v", "u", "Q", "points", "locked"}
    deprecated = {"end_effector", "jacobian", "jacobian_bias", "joint_positions", "from_toml"}
    odd = []
    for name, member in inspect.getmembers(Robot, inspect.isfunction):
        if name.startswith("_") or name in deprecated:
            continue
        params = inspect.signature(member).parameters.values()
        positional = {p.name for p in params if p.kind is p.POSITIONAL_OR_KEYWORD}
        if positional - vocabulary:
            odd.append((name, sorted(positional - vocabulary)))
    return same, odd


def results_and_laws():
    """([(result class, derives from Result)], [law types], [(simulator, missing methods)])."""
    import spacerobot.simulation.simulator as planar
    import spacerobot.simulation.spatial as spatial
    from spacerobot.simulation.result import Result

    results = [(c.__name__, issubclass(c, Result)) for c in (planar.SimulationResult,
                                                            spatial.SpatialResult)]  # fmt: skip

    def law(t, meas, params, out):
        pass

    with warnings.catch_warnings():  # the planar bare function's FutureWarning
        warnings.simplefilter("ignore", FutureWarning)
        taken = [type(planar.as_law(law, spatial=False)), type(spatial.as_law(law, spatial=True))]
    laws = sorted({t.__name__ for t in taken})
    api = ("advance", "interrupt", "result")
    simulators = [
        (c.__name__, [m for m in api if not callable(getattr(c, m, None))])
        for c in (planar.Simulator, spatial.SpatialSimulator)
    ]
    return results, laws, simulators


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m benchmarks.structure")
    parser.add_argument("--duration", type=float, default=0.05, help="simulated seconds")
    args = parser.parse_args(argv)
    for label, plant in (("unknown-case1", None), ("unknown-case1 [plant]", "plant.EI=1.1")):
        code, counts = run_counts(args.duration, plant)
        shown = ", ".join(f"{k} {v}" for k, v in counts.items())
        print(f"{label}: exit {code}; built: {shown}")
    same, odd = facade()
    print(f"type(Robot(description='seven-joint-booms')) is Robot: {same}")
    print(f"public methods with arguments outside q, v, u: {odd or 'none'}")
    results, laws, simulators = results_and_laws()
    print("result types: " + ", ".join(f"{n} (a Result: {ok})" for n, ok in results))
    print(f"law types the simulators take: {', '.join(laws)}")
    print(
        "simulators: "
        + ", ".join(
            f"{n} (missing of advance/interrupt/result: {m or 'none'})" for n, m in simulators
        )
    )


if __name__ == "__main__":
    main()
