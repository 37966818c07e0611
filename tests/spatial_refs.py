"""Random spatial descriptions and states to check the spatial model on (tests/test_spatial.py);
Pinocchio's model of a rigid chain is `spacerobot.model.spatial.pinocchio`."""

import numpy as np

from spacerobot.model.spatial.description import (
    Bending,
    Joint,
    SpatialBase,
    SpatialDescription,
    SpatialLink,
    Torsion,
)


def random_inertia(rng, scale):
    """A physical inertia tensor about the mass centre: principal moments with the triangle
    inequality, turned at random."""
    a, b = rng.uniform(0.3, 1.0, 2) * scale
    c = rng.uniform(abs(a - b) + 0.05 * scale, a + b)
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return Q @ np.diag([a, b, c]) @ Q.T


def random_joint(rng, parent_flexible, position=True):
    axis = rng.normal(size=3)
    return Joint(
        axis=tuple(axis / np.linalg.norm(axis)),
        position=None if parent_flexible or not position else tuple(rng.normal(size=3)),
        rpy=tuple(rng.uniform(-np.pi, np.pi, 3)),
    )


def random_rigid_chain(rng, n_links):
    """A rigid chain with arbitrary axes, offsets, joint frames, mass centres and tensors."""
    base = SpatialBase(mass=rng.uniform(20, 60), centre=tuple(rng.normal(size=3) * 0.3),
                       inertia=random_inertia(rng, 20.0))  # fmt: skip
    links = []
    for k in range(n_links):
        links.append(
            SpatialLink(
                False, rng.uniform(1, 10), rng.uniform(0.5, 3), random_joint(rng, False),
                centre=tuple(rng.normal(size=3)), inertia=random_inertia(rng, 2.0),
                name=f"r{k + 1}",
            )
        )  # fmt: skip
    return SpatialDescription(base=base, links=tuple(links), name="random rigid")


def random_flexible_chain(rng, torsion=True):
    """Rigid, flexible (both planes and torsion), flexible (both planes, and torsion of the
    linear family), rigid, with arbitrary joints."""
    base = SpatialBase(mass=40.0, centre=tuple(rng.normal(size=3) * 0.2),
                       inertia=random_inertia(rng, 30.0))  # fmt: skip
    tor = Torsion(GJ=2e3, inertia=0.3, modes=2) if torsion else None
    links = (
        SpatialLink(False, 3.0, 1.0, random_joint(rng, False), centre=(0.4, 0.1, -0.1),
                    inertia=random_inertia(rng, 0.5), name="shoulder"),
        SpatialLink(True, 20.0, 5.0, random_joint(rng, False),
                    bending_y=Bending(EI=3e3, modes=3), bending_z=Bending(EI=5e3, modes=2),
                    torsion=tor, name="boom 1"),
        SpatialLink(True, 15.0, 4.0, random_joint(rng, True),
                    bending_y=Bending(EI=2e3, modes=2, shapes="clamped-free"),
                    bending_z=Bending(EI=2e3, modes=2, shapes="orthonormal"),
                    torsion=Torsion(GJ=1.5e3, inertia=0.2, modes=2, shapes="linear")
                    if torsion else None, name="boom 2"),
        SpatialLink(False, 4.0, 1.0, random_joint(rng, True), centre=(0.5, 0.0, 0.1),
                    inertia=random_inertia(rng, 0.6), name="hand"),
    )  # fmt: skip
    return SpatialDescription(base=base, links=links, name="random flexible")


def random_state(rng, robot, rate=1.0, deflection=0.05):
    q = robot.zero_configuration()
    q[:3] = rng.normal(size=3)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    L = robot.model.n_links
    q[7 : 7 + L] = rng.uniform(-np.pi, np.pi, L)
    q[7 + L :] = rng.normal(size=robot.nq - 7 - L) * deflection
    nu = rng.normal(size=robot.nv) * rate
    return q, nu


from spacerobot.model.spatial.pinocchio import rigid_model as pinocchio_model  # noqa: E402, F401
from spacerobot.model.spatial.pinocchio import to_pinocchio  # noqa: E402, F401
