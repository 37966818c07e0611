"""The names every robot answers, planar or spatial, read from its description.

Descriptions of both kinds define the protocol of ``spacerobot.model.kinds``; a model and
the facade hold a description and answer its structure's key and the names of q, v, u
and the tip deflections through :class:`Described` (their sizes ``nq``, ``nv``, ``nu``,
``n_rigid`` are their own attributes). A model of either kind also names the body of
each speed for messages (``body_of(k)``), which :func:`check_rest_mass` reads.
"""

from __future__ import annotations

import numpy as np

from spacerobot.errors import ParameterError

__all__ = ["Described", "check_rest_mass", "check_fastest_mode", "FASTEST_MODE"]


class Described:
    """``key`` and the names of q, v, u and the tips, read from ``self.description``."""

    @property
    def key(self) -> str:
        """The structure's name: ``F5-F5-R``, ``S-R-F3.3-R``."""
        return self.description.key

    def coordinate_names(self):
        """Names of q."""
        return self.description.coordinate_names()

    def speed_names(self):
        """Names of v."""
        return self.description.speed_names()

    def input_names(self):
        """Names of u."""
        return self.description.input_names()

    def tip_names(self):
        """Names of the tip deflections."""
        return self.description.tip_names()


#: M is taken as singular when its smallest eigenvalue is below this times its largest
#: (a condition number beyond 1e13: Cholesky then works on rounding).
SINGULAR_M = 1e-13


def check_rest_mass(model, M):
    """Refuse a robot whose mass matrix at the zero configuration, `M`, is not finite or
    not positive definite: the equations of motion, the natural frequencies and every run
    need M^-1 (a point-mass end body on its joint's axis, positions of 1e200 m).

    `model` names the coordinate M fails along and its body (``model.body_of(k)``, k an
    index of v).

    Raises
    ------
    ParameterError
        E.g. ``"arm.toml: link 'hand' (mass = 2.0, centre = [0.0, 0.0, 0.0], inertia =
        [0.0, 0.0, 0.0]): the mass matrix M at the zero configuration is singular along
        th3d: expected bodies whose mass and inertia resist every motion"``.
    """
    M = np.asarray(M, dtype=np.float64)
    finite = np.isfinite(M)
    if not finite.all():
        k = int(np.argwhere(~finite)[0][0])
        why = f"holds {M[~finite].flat[0]} in the row of"
    else:
        w, V = np.linalg.eigh(0.5 * (M + M.T))
        if w[0] > SINGULAR_M * max(abs(w[-1]), np.finfo(float).tiny):
            return
        k = int(np.abs(V[:, 0]).argmax())
        why = "is singular along" if w[0] > -SINGULAR_M * abs(w[-1]) else "is indefinite along"
    d = model.description
    source = f"{d.source or d.name}: " if (d.source or d.name) else ""
    raise ParameterError(
        f"{source}{model.body_of(k)}: the mass matrix M at the zero configuration {why} "
        f"{model.speed_names()[k]}: expected bodies whose masses and inertias resist every "
        "motion (M finite and positive definite)"
    )


#: The fastest clamped mode a flexible link may have [rad/s]: RK4 resolves it with steps
#: of 0.5 / FASTEST_MODE = 5 ns, 2e5 steps a millisecond (``spacerobot.studies.spatial``'s
#: omega h = 0.5). Real links' modes are far below (a steel rod of 10 cm: 6e5 rad/s at
#: mode 8); beyond it a description asks for more steps than any run can take.
FASTEST_MODE = 1e8


def check_fastest_mode(who, K, M):
    """Refuse a flexible link whose fastest clamped mode (``K x = w^2 M x``, its modal
    stiffness and mass matrices) is beyond `FASTEST_MODE`, or whose modal mass matrix is not
    positive definite; `who` names the link and its inputs. The one rule of planar and
    spatial links.

    Raises
    ------
    ParameterError
    """
    import scipy.linalg

    try:
        w = float(np.sqrt(scipy.linalg.eigvalsh(K, M).max()))
    except (np.linalg.LinAlgError, ValueError):
        raise ParameterError(
            f"{who}: its modal mass matrix is not positive definite: expected a mass and "
            "length whose modes have mass"
        ) from None
    if not w <= FASTEST_MODE:
        raise ParameterError(
            f"{who}: its fastest clamped mode is {w:.3g} rad/s, which RK4 resolves only with "
            f"steps of 0.5 / w = {0.5 / w:.3g} s ({w * 1e-3 / 0.5:.3g} a millisecond): expected "
            f"modes up to {FASTEST_MODE:.0e} rad/s (a stiffness, mass or length of a real link)"
        )
