"""Spatial robots: a floating base in 3-D with flexible links that bend in two planes and twist.

The model of a spatial robot, beside the planar one (docs/spatial.md):

- `spacerobot.model.spatial.description`: the TOML descriptions (§1);
- `spacerobot.model.spatial.model`: their constants as arrays (`SpatialModel`);
- `spacerobot.model.spatial.dynamics`: the compiled recursion (M, h, forward dynamics, RK4);
- `spacerobot.model.spatial.robot`: the facade, `SpatialRobot` (what ``spacerobot.Robot``
  gives for a spatial description);
- `spacerobot.model.spatial.pinocchio`: Pinocchio's model of a rigid chain (the reference).
- `spacerobot.model.spatial.urdf`: a description from a URDF, and an overlay making links
  flexible.

Above it: the closed loop with a law of one's own (`spacerobot.simulation.spatial`), the
shipped examples (`spacerobot.studies.spatial`), their figures (`spacerobot.plots.spatial`)
and command (`python -m spacerobot spatial`).
"""
