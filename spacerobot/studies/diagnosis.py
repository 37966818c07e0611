"""Why a closed loop of Sec. 4 diverges: the spectrum of the sampled-data loop and the gain
of the measured-acceleration loop.

The controller of Sec. 4.1-4.2 is designed on a model (the decoupled tracking law on
the rigid rows, the LQR on the elastic rows of Eq. 4.55 or 4.53), but it runs on the
full nonlinear plant. Two measures say whether that closed loop is stable near a
state and why not:

:func:`loop_spectrum`
    The eigenvalues of the **sampled-data loop**: the map of one sample,
    ``z_k = [q_k; qd_k; a_k] -> z_k+1`` (a: the accelerations measured under
    the input held before the sample; control, the plant over the period T,
    then the measurement at the new state), linearised by central finite
    differences of the compiled sample map itself, with the ``sgn(z_i)``
    terms of Eq. (4.30) held at their values at that sample (they switch; a
    derivative across a switch means nothing). An eigenvalue of modulus above
    one grows by that factor every sample. Beside it: the spectrum of the
    design model's closed loop ``eig(Ad - Bd Kd)`` (Eqs. 4.45-4.48) at the same
    sample, and the leading eigenvector: how it splits between rigid and
    elastic coordinates, and how far its elastic part lies along the
    near-null vector of each arm's mass matrix ``E_i = rho int Phi Phi^T``,
    the direction in which the five shape functions of Eq. (2.11) nearly
    repeat each other.

:func:`acceleration_loop_gain`
    The gain of the algebraic loop that measured accelerations close within a
    sample: the tip accelerations of the ``[J_u qdd_u]`` term of Eq. (4.30)
    (and, with the naive vibration control, the rigid accelerations of Eq.
    4.43) are measured under the held input, set the next input, which sets
    the next measured accelerations. The loop matrix ``L = S D`` multiplies
    ``S = d(accelerations)/dQ`` (the plant's M^-1) by ``D = dQ/d(accelerations)``
    through every path of the controller: ``M_r u_r`` (Eq. 4.17), ``M_er u_r``
    (Eq. 4.50), and the LQR gain ``Kd(u_r)``, which depends on u_r through
    ``K_e(qdd*)`` and ``K_re(qdd*)`` (Eqs. 4.54c, C.10). Its spectral radius
    above one makes the loop diverge in a few samples whatever T. ``D``
    through the gain comes from the derivative of the discrete algebraic
    Riccati equation (a Stein equation) and the Frechet derivative of the
    zero-order-hold exponential; ``method="fd"`` differentiates the compiled
    controller and measurement instead (the two agree, tests/test_diagnosis.py).

Both run the scenario's own simulation up to the times asked (``Simulator``)
and leave it as they found it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from spacerobot.codes import STATUS_MESSAGES, Status, VibrationLaw
from spacerobot.errors import ParameterError, SolverError
from spacerobot.simulation import bound, loop
from spacerobot.simulation.scenario import Scenario
from spacerobot.simulation.simulator import Simulator

__all__ = [
    "LoopSpectrum",
    "AccelerationLoopGain",
    "loop_spectrum",
    "spectra_at",
    "jacobian_spectrum",
    "advance_to",
    "diagnosed",
    "acceleration_loop_gain",
    "near_null_vectors",
    "format_spectrum",
]

#: Relative step of the central finite differences (the map's inputs are scaled by 1 + |z_j|).
FD_STEP = 1e-6

# Parts of the workspace that carry the loop from one sample to the next (restored after a
# diagnosis): (part, buffers); every buffer of LoopState and Report.
_CARRIED = (
    ("state", None),
    ("report", None),
    ("faults", None),
    ("riccati", ("Kd",)),
    ("tracking", ("u_r",)),
)


def _carried(w):
    for part, names in _CARRIED:
        tup = getattr(w, part)
        for name in names or tup._fields:
            yield (part, name), getattr(tup, name)


@dataclass
class LoopSpectrum:
    """The linearised sampled-data loop at one sample.

    Attributes
    ----------
    t : float
        Time of the sample [s]; ``sample`` its index k.
    eigenvalues : (2n + n_r + f,) complex ndarray
        Of the Jacobian of ``[q; qd; a] -> next``, by decreasing modulus (a:
        the measured rigid and tip accelerations; the entries the laws do not
        use give zero eigenvalues).
    radius : float
        Their largest modulus (per sample); ``growth_rate`` = ln(radius) / T [1/s].
    design_eigenvalues : (4N,) complex ndarray
        Of ``Ad - Bd Kd``, the closed loop the LQR was designed for, by
        decreasing modulus; ``design_radius`` their largest modulus.
    vector : (2n,) complex ndarray
        The leading eigenvector's state part ``[q; qd]``, unit norm.
    rigid_share, elastic_share : float
        Norms of its rigid and elastic position parts over the norm of its
        position part (their squares add up to one).
    null_alignment : float
        Norm of the projection of its elastic position part on the near-null
        vectors of E_1 and E_2 (each in its arm's block) over the norm of
        that part: 1 when the mode lies along them. ``null_alignment_arms``
        the cosine per arm.
    E_condition : (f,) float
        Condition numbers of E_1, E_2.
    elastic_eigenvalue : complex
        The largest eigenvalue whose eigenvector's positions are more elastic
        than rigid (the vibration loop; the leading one is often a nearly
        neutral rigid motion, such as the prescribed coordinates of Eq. 4.32,
        whose accelerations are fixed); ``elastic_null_alignment`` its
        alignment with E's near-null vectors.
    fd_change : float
        Change of ``radius`` between finite-difference steps h and 2h: the
        accuracy of the linearisation.
    status : int
        0 diagnosed; 1 the run stopped before this time (``message`` says why).
    """

    t: float
    sample: int
    status: int
    message: str
    eigenvalues: np.ndarray = field(default_factory=lambda: np.zeros(0, complex), repr=False)
    radius: float = math.nan
    growth_rate: float = math.nan
    design_eigenvalues: np.ndarray = field(default_factory=lambda: np.zeros(0, complex), repr=False)
    design_radius: float = math.nan
    vector: np.ndarray = field(default_factory=lambda: np.zeros(0, complex), repr=False)
    rigid_share: float = math.nan
    elastic_share: float = math.nan
    null_alignment: float = math.nan
    null_alignment_arms: tuple = (math.nan, math.nan)
    E_condition: tuple = (math.nan, math.nan)
    fd_change: float = math.nan
    elastic_eigenvalue: complex = complex(math.nan)
    elastic_null_alignment: float = math.nan

    @property
    def elastic_radius(self):
        return abs(self.elastic_eigenvalue)

    @property
    def success(self):
        return self.status == 0

    def to_dict(self, eigenvalues=8):
        """Plain numbers for JSON (the `eigenvalues` largest of each spectrum as [re, im])."""
        pairs = lambda z: [[float(v.real), float(v.imag)] for v in z[:eigenvalues]]  # noqa: E731
        return {
            "t": self.t,
            "sample": self.sample,
            "status": self.status,
            "message": self.message,
            "radius": self.radius,
            "growth_rate_per_s": self.growth_rate,
            "eigenvalues": pairs(self.eigenvalues),
            "design_radius": self.design_radius,
            "design_eigenvalues": pairs(self.design_eigenvalues),
            "rigid_share": self.rigid_share,
            "elastic_share": self.elastic_share,
            "null_alignment": self.null_alignment,
            "null_alignment_arms": list(self.null_alignment_arms),
            "E_condition": list(self.E_condition),
            "fd_change": self.fd_change,
            "elastic_eigenvalue": [self.elastic_eigenvalue.real, self.elastic_eigenvalue.imag],
            "elastic_radius": self.elastic_radius,
            "elastic_null_alignment": self.elastic_null_alignment,
        }


@dataclass
class AccelerationLoopGain:
    """The algebraic loop of the measured accelerations at one sample.

    Attributes
    ----------
    t : float
        Time of the sample [s].
    channels : tuple of str
        The measured accelerations in the loop (``u12_dd``, ``u23_dd`` for
        the tip term of Eq. 4.30; ``x0_dd`` ... ``th3_dd`` for the naive
        vibration control, Eq. 4.43); empty when the laws use none.
    gain : float
        Spectral radius of ``L = S D`` (every path through the controller).
    gain_without_lqr : float
        The same without the path through the LQR gain Kd(u_r) (the paths
        ``M_r u_r`` and ``M_er u_r`` alone).
    matrix : ndarray
        L, (len(channels), len(channels)).
    S, D : ndarray
        ``d(accelerations)/dQ`` (len(channels), n) and ``dQ/d(accelerations)`` (n, len(channels)).
    method : str
        "analytic" or "fd".
    """

    t: float
    channels: tuple
    gain: float
    gain_without_lqr: float
    matrix: np.ndarray = field(repr=False)
    S: np.ndarray = field(repr=False)
    D: np.ndarray = field(repr=False)
    method: str = "analytic"

    def to_dict(self):
        return {
            "t": self.t,
            "channels": list(self.channels),
            "gain": self.gain,
            "gain_without_lqr": self.gain_without_lqr,
            "method": self.method,
        }


def near_null_vectors(model):
    """Unit eigenvectors of the smallest eigenvalue of E_1 and E_2, with cond(E_1), cond(E_2)."""
    out, cond = [], []
    for arm in model.arms:
        vals, vecs = np.linalg.eigh(arm.mass_matrix)
        out.append(vecs[:, 0])
        cond.append(float(vals[-1] / vals[0]))
    return out, tuple(cond)


# ---------------------------------------------------------------------------
# the simulator, stepped to a sample and evaluated there
# ---------------------------------------------------------------------------


class _Probe:
    """A Simulator of the scenario, advanced to a sample and evaluated there without noise.

    ``w`` is the run's workspace; ``base`` and ``frozen`` share its buffers with
    settings for the evaluations: no noise, every Riccati solve converged to
    the doubling tolerance, and sgn(z) computed (``base``) or held (``frozen``).
    """

    def __init__(self, scenario: Scenario):
        if not isinstance(scenario, Scenario):
            raise ParameterError(
                f"scenario = {scenario!r}: expected a Chapter 4 Scenario "
                "(spacerobot.simulation.load_scenario)"
            )
        self.sim = Simulator(scenario)
        self.w = w = self.sim.w
        st = w.settings._replace(noise=False, newton_tol=w.settings.riccati_tol)
        self.base = w._replace(settings=st._replace(freeze_sgn=False))
        self.frozen = w._replace(settings=st._replace(freeze_sgn=True))
        self.T = scenario.simulation.period
        self.n = self.sim.model.n

    def sample_of(self, t):
        if not (math.isfinite(t) and t >= 0.0):
            raise ParameterError(f"t = {t!r}: expected a time >= 0 [s]")
        k = int(round(t / self.T))
        if k > self.sim.n_samples:
            raise ParameterError(
                f"t = {t!r}: expected a time within the scenario's duration "
                f"{self.sim.n_samples * self.T:g} s"
            )
        return k

    def reach(self, k):
        """Advance the run to sample k; None, or the message of the run's stop before it."""
        return advance_to(self.sim, k)

    def save(self):
        return {key: value.copy() for key, value in _carried(self.w)}

    def restore(self, saved):
        for key, value in _carried(self.w):
            value[...] = saved[key]

    def entry(self, name):
        """loop.entry(name) taking the LoopWorkspace itself (held at every call)."""
        f = loop.entry(name)
        if name == "measure":
            return lambda kern, w: f(kern, bound.hold(w))
        ctl = self.sim.control
        return lambda kern, w, *args: f(kern, bound.hold(w), ctl, *args)


def advance_to(sim, k):
    """Advance a simulator (planar or spatial) to sample k; None, or its message if the run
    stopped before."""
    if k > sim.k and sim.status == Status.RUNNING:
        sim.advance(k - sim.k)
    if sim.status == Status.RUNNING and sim.k == k:
        return None
    return sim.message()


def jacobian_spectrum(J1, J2):
    """(eigenvalues of J1 by decreasing modulus, their eigenvectors as columns, the spectral
    radius, and its change to J2's): J1 and J2 the loop's Jacobians by finite differences of
    steps h and 2h, the change the linearisation's accuracy."""
    vals, vecs = np.linalg.eig(J1)
    order = np.argsort(-np.abs(vals), kind="stable")
    radius = float(np.abs(vals[order[0]]))
    change = abs(float(np.abs(np.linalg.eigvals(J2)).max()) - radius)
    return vals[order], vecs[:, order], radius, change


def _fd_jacobian(f, z0, step):
    """Central differences of f at z0 with steps step * (1 + |z0_j|)."""
    cols = []
    for j in range(z0.shape[0]):
        h = step * (1.0 + abs(z0[j]))
        zp, zm = z0.copy(), z0.copy()
        zp[j] += h
        zm[j] -= h
        cols.append((f(zp) - f(zm)) / (2.0 * h))
    return np.column_stack(cols)


def _by_modulus(values):
    return values[np.argsort(-np.abs(values), kind="stable")]


def _accelerations(w):
    nr = w.model.n_rigid[0]
    return np.concatenate([w.measurement.qdd[:nr], w.measurement.udd])


def _load(w, acc, X0, have_X):
    """Set the measured accelerations [qdd_r; udd] and the Riccati warm start of a point."""
    nr = w.model.n_rigid[0]
    w.measurement.qdd[:nr] = acc[:nr]
    w.measurement.udd[:] = acc[nr:]
    w.state.X[:] = X0
    w.state.have_X[0] = have_X
    w.state.have_X_older[0] = 0  # the warm start is X0 itself


def _message(code):
    return STATUS_MESSAGES.get(Status(code), str(code))


def _spectrum_at(probe, k, nulls, E_condition):
    w, n = probe.base, probe.n
    kern = probe.sim.kernels
    sample_map = probe.entry("map")
    state = w.state
    if probe.entry("measure")(kern, w) != Status.RUNNING:
        return None, f"the mass matrix is singular at t = {k * probe.T:.4f} s"
    z0 = np.concatenate([state.x, _accelerations(w)])
    code = sample_map(kern, w, k, k == 0)
    if code != Status.RUNNING:
        return None, f"the sample map failed at t = {k * probe.T:.4f} s: {_message(code)}"
    X0, have_X = state.X.copy(), int(state.have_X[0])
    rb = w.riccati
    design = (
        np.linalg.eigvals(rb.Ad - rb.Bd @ rb.Kd)
        if w.settings.vibration != VibrationLaw.NONE
        else np.zeros(0)
    )
    frozen = probe.frozen

    def f(z):
        state.x[:] = z[: 2 * n]
        _load(w, z[2 * n :], X0, have_X)
        c = sample_map(kern, frozen, k, False)
        if c != Status.RUNNING:
            raise SolverError(
                f"the sample map failed near t = {k * probe.T:.4f} s while "
                f"linearising: {_message(c)}"
            )
        return np.concatenate([state.x, _accelerations(w)])

    vals, vecs, radius, fd_change = jacobian_spectrum(
        _fd_jacobian(f, z0, FD_STEP), _fd_jacobian(f, z0, 2 * FD_STEP)
    )
    slices = list(probe.sim.model.chain.elastic_slices().values())
    parts = [_split(vecs[: 2 * n, i], n, slices, nulls) for i in range(vals.shape[0])]
    elastic = [i for i, p in enumerate(parts) if p[2] > p[1]]
    e = elastic[0] if elastic else None
    _, _, _, align, arms = parts[0]
    return LoopSpectrum(
        **diagnosed(k * probe.T, k, probe.T, vals, radius, fd_change, design, parts, e),
        null_alignment=align,
        null_alignment_arms=arms,
        E_condition=E_condition,
        elastic_null_alignment=parts[e][3] if e is not None else math.nan,
    ), None


def diagnosed(t, k, T, vals, radius, fd_change, design, parts, e):
    """The fields of a diagnosed LoopSpectrum that a planar and a spatial loop share: at time
    t (sample k, period T), the loop's eigenvalues `vals` by decreasing modulus, its radius
    and fd_change (:func:`jacobian_spectrum`), the design model's eigenvalues `design`,
    `parts` per eigenvector (unit state part, rigid share, elastic share, ...) and `e` the
    index of the leading elastic one (None for none)."""
    v, rigid, el = parts[0][:3]
    return dict(
        t=t,
        sample=k,
        status=0,
        message="diagnosed",
        eigenvalues=vals,
        radius=radius,
        growth_rate=math.log(radius) / T if radius > 0 else -math.inf,
        design_eigenvalues=_by_modulus(design),
        design_radius=float(np.abs(design).max()) if design.size else math.nan,
        vector=v,
        rigid_share=rigid,
        elastic_share=el,
        fd_change=fd_change,
        elastic_eigenvalue=vals[e] if e is not None else complex(math.nan),
    )


def _split(v, n, slices, nulls):
    """(unit v, rigid share, elastic share, alignment with E's near-null vectors, per arm);
    `slices` are the flexible links' blocks of q (``Chain.elastic_slices``)."""
    v = v / (np.linalg.norm(v) or 1.0)
    pos = v[:n]
    npos = np.linalg.norm(pos) or 1.0
    nr = slices[0].start if slices else n
    ne = np.linalg.norm(pos[nr:]) or 1.0
    blocks = [pos[sl] for sl in slices]
    p = [abs(np.vdot(null, a)) for null, a in zip(nulls, blocks, strict=True)]
    arms = tuple(float(pa / (np.linalg.norm(a) or 1.0)) for pa, a in zip(p, blocks, strict=True))
    return (
        v,
        float(np.linalg.norm(pos[:nr]) / npos),
        float(np.linalg.norm(pos[nr:]) / npos),
        float(math.hypot(*p) / ne),
        arms,
    )


def loop_spectrum(scenario: Scenario, times=(0.0,)):
    """The linearised sampled-data loop of a scenario at each of `times`.

    Parameters
    ----------
    scenario : Scenario
        Its own laws are used (a law of one's own is not diagnosed).
    times : sequence of float
        Times [s] within the scenario's duration; each is rounded to a sample.

    Returns
    -------
    list of LoopSpectrum
        One per time, in increasing order. Where the run stopped before a
        time, that entry has status 1 and the run's message.

    Examples
    --------
    >>> from spacerobot.simulation.scenario import load_scenario
    >>> sc = load_scenario("unknown-case2").override("vibration.modification", "mass")
    >>> [s.radius for s in loop_spectrum(sc, [0.5])]      # doctest: +SKIP
    """
    probe = _Probe(scenario)
    nulls, cond = near_null_vectors(probe.sim.model)
    asked = sorted(float(t) for t in times)
    samples = [probe.sample_of(t) for t in asked]
    return spectra_at(probe, asked, samples, lambda k: _spectrum_at(probe, k, nulls, cond))


def spectra_at(probe, asked, samples, spectrum, record=LoopSpectrum):
    """The spectra of a probe's run at `samples` (rounded from the times `asked`), in order.

    `probe` runs the scenario (``reach(k)``: None, or why the run stopped before sample k;
    ``save()``, ``restore(saved)``: the loop's carried buffers; ``T``: the period);
    ``spectrum(k)`` linearises at sample k and returns (a record, None) or (None, why it
    failed); `record` makes the entries of status 1 (the planar or the spatial record).
    The probe is restored after each linearisation.
    """
    out = []
    for t, k in zip(asked, samples, strict=True):
        stopped = probe.reach(k)
        if stopped is not None:
            message = f"the run stopped before t = {t:g} s: {stopped}"
            out.append(record(t=k * probe.T, sample=k, status=1, message=message))
            continue
        saved = probe.save()
        try:
            spec, failure = spectrum(k)
        finally:
            probe.restore(saved)
        out.append(
            spec if spec is not None else record(t=k * probe.T, sample=k, status=1, message=failure)
        )
    return out


# ---------------------------------------------------------------------------
# the measured-acceleration loop
# ---------------------------------------------------------------------------


def _channels(sc, model):
    """(names, indices into [qdd_r (n_r); udd (f)]) of the measured accelerations the laws
    use."""
    names, idx, nr = [], [], model.n_rigid
    if sc.vibration.law == "naive":
        names += [f"{c}_dd" for c in model.coordinates[:nr]]
        idx += list(range(nr))
    if sc.tracking.law == "modified" and sc.tracking.tip_acceleration == "measured":
        tips = model.description.tip_names()  # u12, u23
        names += [f"{u}_dd" for u in tips]
        idx += [nr + k for k in range(len(tips))]
    return tuple(names), np.array(idx, dtype=int)


def _tip_rows(model):
    """(f, n): row a maps q to the tip deflection of flexible link a (Eq. 2.9)."""
    slices = model.chain.elastic_slices()
    T = np.zeros((len(model.arms), model.n))
    for a, (i, arm) in enumerate(model.integrals.items()):
        T[a, slices[i]] = arm.tip
    return T


def _dare_gain_derivative(w, dA):
    """d Kd for a change dA of the continuous elastic system (B fixed), Eqs. (4.45)-(4.48).

    Ad, Bd = blocks of expm([[A, B], [0, 0]] T); their change is the Frechet
    derivative in the direction [[dA T, 0], [0, 0]]. X of the DARE changes by
    the solution of the Stein equation
    ``dX = Acl' dX Acl + Acl' X dAcl + dAcl' X Acl``, ``dAcl = dAd - dBd Kd``
    (the terms in dKd cancel at the optimum), and Kd = (R + Bd'XBd)^-1 Bd'XAd.
    """
    T = w.settings.period
    A, B, X, Kd, R = w.vibration.A, w.vibration.B, w.state.X, w.riccati.Kd, w.model.Rw
    nx, m = B.shape
    Z = np.zeros((nx + m, nx + m))
    Z[:nx, :nx], Z[:nx, nx:] = A * T, B * T
    E = np.zeros_like(Z)
    E[:nx, :nx] = dA * T
    ex, dex = scipy.linalg.expm_frechet(Z, E)
    Ad, Bd = ex[:nx, :nx], ex[:nx, nx:]
    dAd, dBd = dex[:nx, :nx], dex[:nx, nx:]
    Acl = Ad - Bd @ Kd
    dAcl = dAd - dBd @ Kd
    rhs = Acl.T @ X @ dAcl
    dX = scipy.linalg.solve_discrete_lyapunov(Acl.T, rhs + rhs.T)
    H = R + Bd.T @ X @ Bd
    dH = dBd.T @ X @ Bd + Bd.T @ dX @ Bd + Bd.T @ X @ dBd
    dG = dBd.T @ X @ Ad + Bd.T @ dX @ Ad + Bd.T @ X @ dAd
    return np.linalg.solve(H, dG - dH @ Kd)


def _analytic(probe, idx):
    """S and D of the loop by the chain rule through the controller's matrices at the sample."""
    w, model = probe.base, probe.sim.model
    tr, vb, ms = w.tracking, w.vibration, w.measurement
    sc = probe.sim.scenario
    kern, n, nr = model.kernels, model.n, model.n_rigid
    m, na = n - nr, nr + len(model.arms)  # na: the accelerations measured, [qdd_r; udd]
    x = w.state.x
    q_r, qd_r = x[:nr].copy(), x[n : n + nr].copy()
    # S: accelerations measured under Q; qdd = M^-1 (Q - ...), M the plant's own (its
    # kernels and constants: a stiffened plant's differ from the controller's model's)
    plant = probe.sim.plant
    M = np.zeros((n, n))
    plant.kernels.mass_matrix(np.ascontiguousarray(x[:n]), plant.p, M)
    Minv = np.linalg.inv(M)
    rows = np.vstack([np.eye(nr, n), _tip_rows(model)])
    S_full = rows @ Minv  # (na, n)
    # du_r / d(accelerations): Eq. (4.32) with the prescribed components fixed
    du = np.zeros((nr, na))
    if sc.tracking.law == "modified":
        free = w.model.free
        du[free, nr:] = np.linalg.solve(tr.J_r[:, free], -tr.J_u)
    law = w.settings.vibration
    dqs = np.zeros((nr, na))  # d qdd* / d(accelerations)
    if law == VibrationLaw.NAIVE:
        dqs[:, :nr] = np.eye(nr)
    elif law == VibrationLaw.MODIFIED:
        dqs = du
    D_mass = np.zeros((n, na))
    D_mass[:nr] = tr.M_r @ du  # Q_r = M_r u_r + C_r qd_r
    D_lqr = np.zeros((n, na))
    if law != VibrationLaw.NONE:
        D_mass[nr:] = vb.M_er @ dqs  # Q_er = M_er qdd* + C_er qd_r
        qs = (ms.qdd[:nr] if law == VibrationLaw.NAIVE else tr.u_r).copy()
        Me, Ce, Ke0 = np.zeros((m, m)), np.zeros((m, m)), np.zeros((m, m))
        bufs = [
            np.zeros((nr, m)),
            np.zeros((m, nr)),
            np.zeros((nr, m)),
            np.zeros((nr, m)),
            np.zeros((m, nr)),
        ]
        kern.partition_elastic(q_r, qd_r, qs, model.p, Me, Ce, Ke0)
        kern.partition_coupling(q_r, qd_r, qs, model.p, *bufs)
        Kre0 = bufs[3].copy()
        full = law == VibrationLaw.MODIFIED and w.settings.full_modification
        Y = np.linalg.solve(tr.M_r, vb.M_re) if law == VibrationLaw.MODIFIED else None
        xe = np.concatenate([x[nr:n], x[n + nr :]])
        dKd_xe = np.zeros((m, nr))
        for j in range(nr):
            if not dqs[j].any():
                continue
            e = qs.copy()
            e[j] += 1.0  # K_e and K_re are affine in qdd*
            Ke1 = np.zeros((m, m))
            kern.partition_elastic(q_r, qd_r, e, model.p, Me, Ce, Ke1)
            kern.partition_coupling(q_r, qd_r, e, model.p, *bufs)
            dKs = Ke1 - Ke0
            if full:
                dKs = dKs - Y.T @ (bufs[3] - Kre0)
            dA = np.zeros_like(vb.A)
            dA[m:, :m] = -np.linalg.solve(vb.Ms, dKs)
            dKd_xe[:, j] = _dare_gain_derivative(w, dA) @ xe
        D_lqr[nr:] = -dKd_xe @ dqs  # Q_ec = -Kd(qdd*) x_e
    return S_full[idx], (D_mass + D_lqr)[:, idx], D_mass[:, idx]


def _finite_differences(probe, k, idx):
    """S and D by central differences of the compiled measurement and controller."""
    w = probe.frozen
    state = w.state
    kern = probe.sim.kernels
    measure, control = probe.entry("measure"), probe.entry("control")
    n = probe.n
    X0, have_X = state.X.copy(), int(state.have_X[0])
    Q0 = state.Q.copy()
    acc0 = _accelerations(w)

    def measured(Q):
        state.Q[:] = Q
        measure(kern, w)
        return _accelerations(w)[idx]

    def controlled(acc):
        _load(w, acc, X0, have_X)
        code = control(kern, w, k, False)
        if code != Status.RUNNING:
            raise SolverError(
                f"the controller failed near t = {k * probe.T:.4f} s: {_message(code)}"
            )
        return state.Q.copy()

    Sm = _fd_jacobian(measured, Q0, FD_STEP).reshape(len(idx), n)
    state.Q[:] = Q0
    cols = []
    for i in idx:
        h = 1e-4 * (1.0 + abs(acc0[i]))
        ap, am = acc0.copy(), acc0.copy()
        ap[i] += h
        am[i] -= h
        cols.append((controlled(ap) - controlled(am)) / (2 * h))
    state.Q[:] = Q0
    return Sm, np.column_stack(cols) if cols else np.zeros((n, 0))


def acceleration_loop_gain(scenario: Scenario, t=0.0, method="analytic"):
    """Gain of the loop that the measured accelerations close within one sample.

    Parameters
    ----------
    scenario : Scenario
    t : float
        Time [s] of the sample (the run is simulated up to it).
    method : {"analytic", "fd"}
        The chain rule through the controller's matrices, or central finite
        differences of the compiled measurement and controller.

    Returns
    -------
    AccelerationLoopGain

    Raises
    ------
    SolverError
        If the run stops before `t`.
    """
    if method not in ("analytic", "fd"):
        raise ParameterError(f"method = {method!r}: expected 'analytic' or 'fd'")
    probe = _Probe(scenario)
    model = probe.sim.model
    names, idx = _channels(scenario, model)
    k = probe.sample_of(float(t))
    stopped = probe.reach(k)
    if stopped is not None:
        raise SolverError(f"the run stopped before t = {t:g} s: {stopped}")
    w, kern = probe.base, probe.sim.kernels
    # measure under the held input, then the controller's matrices at this sample
    if (
        probe.entry("measure")(kern, w) != Status.RUNNING
        or probe.entry("control")(kern, w, k, k == 0) != Status.RUNNING
    ):
        raise SolverError(f"the controller failed at t = {k * probe.T:.4f} s")
    if not len(idx):
        z = np.zeros((0, 0))
        return AccelerationLoopGain(
            k * probe.T, names, 0.0, 0.0, z, np.zeros((0, model.n)), np.zeros((model.n, 0)), method
        )
    if method == "analytic":
        Sm, D, D_mass = _analytic(probe, idx)
    else:
        Sm, D = _finite_differences(probe, k, idx)
        _, _, D_mass = _analytic(probe, idx)
    L = Sm @ D
    radius = lambda a: float(np.abs(np.linalg.eigvals(a)).max())  # noqa: E731
    return AccelerationLoopGain(
        k * probe.T, names, radius(L), radius(Sm @ D_mass), L, Sm, D, method
    )


def format_spectrum(spec: LoopSpectrum, gain: AccelerationLoopGain | None = None, label=""):
    """A few lines describing a diagnosis, for the CLI (a spatial one's too,
    ``spatial_diagnosis.SpatialLoopSpectrum``: without the alignments with E's near-null
    vectors, which it does not have)."""
    head = f"{label + ' ' if label else ''}at t = {spec.t:.4f} s (sample {spec.sample})"
    if not spec.success:
        return f"{head}: {spec.message}"
    lead = spec.eigenvalues[0]
    kind = (
        "real"
        if abs(lead.imag) <= 1e-9 * max(abs(lead), 1.0)
        else f"complex, {abs(np.angle(lead)):.3g} rad per sample"
    )
    arms = ", ".join(f"arm {a} {v:.3f}" for a, v in enumerate(spec.null_alignment_arms, 1))
    planar = not math.isnan(spec.null_alignment)  # E's near-null vectors: the planar arms'
    lines = [
        head + ":",
        f"  sampled-data loop: spectral radius {spec.radius:.6f} per sample "
        f"(growth rate {spec.growth_rate:+.3g} 1/s), leading eigenvalue {lead.real:.6f}"
        f"{lead.imag:+.2e}j ({kind}); finite-difference accuracy {spec.fd_change:.1e}",
        f"  design model eig(Ad - Bd Kd): spectral radius {spec.design_radius:.6f}",
        f"  leading eigenvector (positions): rigid {spec.rigid_share:.3f}, elastic "
        f"{spec.elastic_share:.3f}"
        + (
            f"; along E's near-null vectors {spec.null_alignment:.3f} ({arms}; "
            f"cond E = {spec.E_condition[0]:.2g})"
            if planar
            else ""
        ),
        f"  leading elastic eigenvalue: {spec.elastic_eigenvalue.real:.6f}"
        f"{spec.elastic_eigenvalue.imag:+.2e}j (modulus {spec.elastic_radius:.6f})"
        + (f", along E's near-null vectors {spec.elastic_null_alignment:.3f}" if planar else ""),
    ]
    if gain is not None:
        if gain.channels:
            lines.append(
                f"  measured-acceleration loop ({', '.join(gain.channels)}): gain "
                f"{gain.gain:.3f} ({gain.gain_without_lqr:.3f} without the path through "
                "the LQR gain)"
            )
        else:
            lines.append(
                "  measured-acceleration loop: none (the laws use no measured accelerations)"
            )
    return "\n".join(lines)
