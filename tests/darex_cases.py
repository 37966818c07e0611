"""The DAREX benchmark collection of discrete-time algebraic Riccati equations.

Every example of

    P. Benner, A. J. Laub, V. Mehrmann, "A collection of benchmark examples for
    the numerical solution of algebraic Riccati equations II: discrete-time
    case", Tech. Rep. SPC 95_23, TU Chemnitz-Zwickau, 1995,

with its default parameters, as a :class:`Case`. The DARE is::

    0 = A' X A - X - (A' X B + S) (R + B' X B)^-1 (B' X A + S') + Q

with E = I throughout (the collection has no E matrix).

Numbering and sources
---------------------
Two numberings are in use and both are given per case:

* ``darex #k``, k = 1..15: the order of the 1995 collection as listed (with
  the report as reference) in scipy's ``scipy/linalg/tests/test_solvers.py``,
  ``TestSolveDiscreteAre.cases`` (test cases 4..18 there are darex #1..#15).
* ``BB02AD g.k``: the group and number NR = (g, k) of SLICOT's generator
  ``src/BB02AD.f`` (SLICOT-Reference), which implements the revised
  collection, J. Abels and P. Benner, "DAREX - a collection of benchmark
  examples for discrete-time algebraic Riccati equations (version 2.0)",
  SLICOT Working Note 1999-16; it reads some matrices from
  ``benchmark_data/BB02<g><kk>.dat``.

The data are transcribed from BB02AD.f and its data files (the entries of
the data files are copied verbatim below, in Fortran D notation); where
scipy's transcription differs, a comment says so, and a difference that
changes the problem is kept as a second case. Four examples of version 2.0
that are not among scipy's 15 (BB02AD 1.4, 1.11, 1.12, 1.13) are included
too and marked ``in_1995 = False``.

Q is formed as C' Q0 C where BB02AD gives it factored (Eq. (I) of BB02AD.f),
and packed symmetric storage of BB02AD (lower triangle by columns) is
unpacked to full matrices.

``python tests/darex_cases.py`` prints the table of the solver's results.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

#: Why the doubling of :func:`spacerobot.control.riccati.dare` does not apply to a case,
#: which dare then solves by scipy's pencil (QZ) method.
SINGULAR_R = "singular R"


@dataclass(frozen=True)
class Case:
    """One DAREX example.

    Attributes
    ----------
    name : str
        Short identifier (used as the test id).
    A, B, Q, R : ndarray
        Coefficients, shapes (n, n), (n, m), (n, n), (m, m).
    S : ndarray or None
        Cross term (n, m), None if zero.
    source : str
        Example numbers and the file the data are transcribed from.
    doubling : bool
        Whether the project's own method (SDA + Newton-Hewer, which needs R
        invertible) applies; where it does not, ``dare`` takes scipy's pencil
        (QZ) method.
    reason : str or None
        Why not, if it does not.
    X_exact : ndarray or None
        The exact solution where BB02AD gives one (evaluated in floating
        point from BB02AD's formula).
    in_1995 : bool
        Whether the example is one of the 15 of the 1995 collection.
    scipy_rtol : float
        Bound on :func:`max_rel_diff` between X and scipy's X (looser only
        where scipy's X is the less accurate one, see the note).
    exact_rtol : float
        Bound on :func:`max_rel_diff` between X and X_exact.
    note : str
        Free text: discrepancies between sources, conditioning.
    darex : int or None
        Number k of ``darex #k`` (1995 collection, scipy's numbering).
    bb02ad : str or None
        BB02AD's NR as "g.k".
    """

    name: str
    A: np.ndarray
    B: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    S: np.ndarray | None
    source: str
    doubling: bool = True
    reason: str | None = None
    X_exact: np.ndarray | None = None
    in_1995: bool = True
    scipy_rtol: float = 1e-10
    exact_rtol: float = 1e-10
    note: str = ""
    darex: int | None = None
    bb02ad: str | None = None

    @property
    def n(self):
        return self.A.shape[0]

    @property
    def m(self):
        return self.B.shape[1]


# ---------------------------------------------------------------------------
# helpers for transcription
# ---------------------------------------------------------------------------


def fortran_numbers(text):
    """The numbers of a list-directed Fortran data file, in order (D exponents allowed)."""
    return np.array([float(t.replace("D", "E").replace("d", "e")) for t in text.split()])


def read_rows(numbers, start, rows, cols):
    """Read a (rows, cols) matrix row by row from a number stream, as BB02AD's
    ``READ (1, *) (A(I,J), J = 1, cols)`` loops do; returns it and the next position."""
    stop = start + rows * cols
    return numbers[start:stop].reshape(rows, cols), stop


def unpack_lower(packed, n):
    """Full symmetric matrix from BB02AD's lower packed storage: entry (i, j), j <= i
    (1-based), at position i + (2 n - j)(j - 1)/2."""
    M = np.zeros((n, n))
    p = 0
    for j in range(n):
        for i in range(j, n):
            M[i, j] = M[j, i] = packed[p]
            p += 1
    return M


def packed(n, entries):
    """Lower packed vector of length n(n+1)/2 with 1-based positions set from a dict."""
    q = np.zeros(n * (n + 1) // 2)
    for pos, value in entries.items():
        q[pos - 1] = value
    return q


# ---------------------------------------------------------------------------
# data files of BB02AD (SLICOT-Reference, benchmark_data/), verbatim
# ---------------------------------------------------------------------------

BB02105_DAT = """
 .998D+00  .670D-01  .000D+00  .000D+00
-.670D-01  .998D+00  .000D+00  .000D+00
 .000D+00  .000D+00  .998D+00  .153D+00
 .000D+00  .000D+00 -.153D+00  .998D+00
 .330D-02  .200D-01
 .100D+00 -.700D-03
 .400D-01  .730D-02
-.280D-02  .100D+00
"""

BB02106_DAT = """
 .98475D+00 -.79903D-01  .90540D-03 -.10765D-02
 .41588D-01  .99899D+00 -.35855D-01  .12684D-01
-.54662D+00  .44916D-01 -.32991D+00  .19318D+00
 .26624D+01 -.10045D+00 -.92455D+00 -.26325D+00
 .37112D-02  .73610D-03
-.87051D-01  .93411D-05
-.119844D+01 -.41378D-03
-.31927D+01 .92535D-03
"""

BB02107_DAT = """
-.6000D+00 -.2200D+01 -.3600D+01 -.5400018D+01
 .1000D+01  .6000D+00  .8000D+00  .3399982D+01
 .0000D+00  .1000D+01  .1800D+01  .3799982D+01
 .0000D+00  .0000D+00  .0000D+00 -.999982D+00
 .1000D+01 -.1000D+01 -.1000D+01 -.1000D+01
 .0000D+00  .1000D+01 -.1000D+01 -.1000D+01
 .0000D+00  .0000D+00  .1000D+01 -.1000D+01
 .0000D+00  .0000D+00  .0000D+00  .1000D+01
"""

BB02108_DAT = """
 .95407D+00  .19643D-01  .35970D-02  .67300D-03  .19000D-03
 .40849D+00  .41317D+00  .16084D+00  .44679D-01  .11971D-01
 .12217D+00  .26326D+00  .36149D+00  .15930D+00  .12383D+00
 .41118D-01  .12858D+00  .27209D+00  .21442D+00  .40976D+00
 .13050D-02  .58080D-02  .18750D-01  .36162D-01  .94280D+00
 .43400D-03 -.12200D-03
 .26606D-01 -.10453D-01
 .37530D-01 -.55100D-01
 .36076D-01 -.66000D-01
 .46170D-02 -.91480D-02
"""

BB02110_DAT = """
   8.701D-1   1.350D-1   1.159D-2   5.014D-4  -3.722D-2   3.484D-4
0.000D0   4.242D-3   7.249D-3
   7.655D-2   8.974D-1   1.272D-2   5.504D-4  -4.016D-2   3.743D-4
0.000D0   4.530D-3   7.499D-3
  -1.272D-1   3.575D-1   8.170D-1   1.455D-3  -1.028D-1   9.870D-4
0.000D0   1.185D-2   1.872D-2
  -3.635D-1   6.339D-1   7.491D-2   7.966D-1  -2.735D-1   2.653D-3
0.000D0   3.172D-2   4.882D-2
  -9.600D-1   1.6459D0  -1.289D-1  -5.597D-3   7.142D-2   7.108D-3
0.000D0   8.452D-2   1.259D-1
  -6.644D-1   1.1296D-1  -8.889D-2  -3.854D-3   8.447D-2   1.360D-2
0.000D0   1.443D-1   1.016D-1
  -4.102D-1   6.930D-1  -5.471D-2  -2.371D-3   6.649D-2   1.249D-2
1.063D-4   9.997D-2   6.967D-2
  -1.799D-1   3.017D-1  -2.393D-2  -1.035D-3   6.059D-2   2.216D-2
0.000D0   2.139D-1   3.554D-2
  -3.451D-1   5.804D-1  -4.596D-2  -1.989D-3   1.056D-1   1.986D-2
0.000D0   2.191D-1   2.152D-1
   4.760D-4  -5.701D-5  -8.368D-3
   8.790D-5  -4.773D-4  -2.730D-4
   1.482D-4  -1.312D-3   8.876D-4
   3.892D-4  -3.513D-3   2.480D-3
   1.034D-3  -9.275D-3   6.680D-3
   7.203D-4  -6.159D-3   3.834D-3
   4.454D-4  -3.683D-3   2.029D-3
   1.971D-4  -1.554D-3   6.937D-4
   3.773D-4  -3.028D-3   1.469D-3
"""

BB02111_DAT = """
.0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00
.1000D+01 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00
.0000D+00 .1000D+01 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00
.0000D+00 .0000D+00 .1000D+01 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00
.0000D+00 .0000D+00 .0000D+00 .1000D+01 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00
.0000D+00 .0000D+00 .0000D+00 .0000D+00 .2220D+00 .7780D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00
.0000D+00 .0000D+00 .0000D+00 .0000D+00 .4000D+00 .0000D+00 .6000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00
.0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .1372D+01 -.470000D+00 .0000D+00 .0000D+00
.0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .1000D+01 .0000D+00 .0000D+00 .0000D+00
.0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 -.1500D+02 .0000D+00 .0000D+00 .0000D+00 .1000D+01 .0000D+00
.0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 -.7000D+01 .5357D+01 .3943D+01 .0000D+00 .1000D+01
.1000D+01 .0000D+00
.0000D+00 .0000D+00
.0000D+00 .0000D+00
.0000D+00 .0000D+00
.0000D+00 .0000D+00
.0000D+00 .0000D+00
.0000D+00 .0000D+00
.0000D+00 .0980D+00
.0000D+00 .0000D+00
.0000D+00 .0000D+00
.0000D+00 .0000D+00
"""

BB02113_DAT = """
.0000D+00 -.4607D+00 .0000D+00 .0045D+00 .0000D+00 .1304D+00 .0000D+00 .0731D+00 .0000D+00 .0608D+00 .0000D+00 .0178D+00 .0000D+00 .0067D+00 .0000D+00 -.0090D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00
.1000D+01 .14269D+01 .0000D+00 .0034D+00 .0000D+00 -.1702D+00 .0000D+00 -.0728D+00 .0000D+00 -.0527D+00 .0000D+00 -.0595D+00 .0000D+00 .0011D+00 .0000D+00 .0065D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00
.0000D+00 .0179D+00 .0000D+00 -.1242D+00 .0000D+00 -.1065D+00 .0000D+00 -.0351D+00 .0000D+00 -.0603D+00 .0000D+00 -.0939D+00 .0000D+00 .0004D+00 .0000D+00 .0693D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00
.0000D+00 -.0090D+00 .1000D+01 .10126D+01 .0000D+00 .2113D+00 .0000D+00 .0411D+00 .0000D+00 .0543D+00 .0000D+00 .0521D+00 .0000D+00 .0013D+00 .0000D+00 -.0728D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00
.0000D+00 .0406D+00 .0000D+00 -.2096D+00 .0000D+00 -.0777D+00 .0000D+00 .0492D+00 .0000D+00 -.0334D+00 .0000D+00 -.0421D+00 .0000D+00 -.0082D+00 .0000D+00 -.1448D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00
.0000D+00 -.0431D+00 .0000D+00 .1458D+00 .1000D+01 .11320D+01 .0000D+00 -.0392D+00 .0000D+00 .0343D+00 .0000D+00 .0290D+00 .0000D+00 .0002D+00 .0000D+00 .1535D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00
.0000D+00 .1253D+00 .0000D+00 .1610D+00 .0000D+00 .0953D+00 .0000D+00 -.6278D+00 .0000D+00 -.0066D+00 .0000D+00 .0144D+00 .0000D+00 .0047D+00 .0000D+00 .1116D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00
.0000D+00 -.1222D+00 .0000D+00 -.2340D+00 .0000D+00 -.0159D+00 .1000D+01 .15797D+01 .0000D+00 .0551D+00 .0000D+00 -.0192D+00 .0000D+00 -.0004D+00 .0000D+00 -.1173D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00
.0000D+00 .0086D+00 .0000D+00 -.1020D+00 .0000D+00 -.1038D+00 .0000D+00 .0057D+00 .0000D+00 .1812D+00 .0000D+00 -.0301D+00 .0000D+00 .0048D+00 .0000D+00 -.0517D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00
.0000D+00 -.0094D+00 .0000D+00 .1284D+00 .0000D+00 .0851D+00 .0000D+00 -.0079D+00 .1000D+01 .7771D+00 .0000D+00 .0253D+00 .0000D+00 .0081D+00 .0000D+00 .0529D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00
.0000D+00 .0095D+00 .0000D+00 -.0669D+00 .0000D+00 -.0342D+00 .0000D+00 .0658D+00 .0000D+00 -.0341D+00 .0000D+00 .2095D+00 .0000D+00 .0107D+00 .0000D+00 .0923D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00
.0000D+00 .0237D+00 .0000D+00 .0813D+00 .0000D+00 .0268D+00 .0000D+00 -.0848D+00 .0000D+00 .0164D+00 .1000D+01 .6173D+00 .0000D+00 -.0138D+00 .0000D+00 -.0945D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00
.0000D+00 .0189D+00 .0000D+00 -.3275D+00 .0000D+00 -.1496D+00 .0000D+00 .0689D+00 .0000D+00 -.1201D+00 .0000D+00 .1359D+00 .0000D+00 .3119D+00 .0000D+00 -.0085D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00
.0000D+00 -.0059D+00 .0000D+00 .2417D+00 .0000D+00 .1944D+00 .0000D+00 -.0739D+00 .0000D+00 .3157D+00 .0000D+00 .1776D+00 .1000D+01 .3995D+00 .0000D+00 .0516D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00
.0000D+00 -.0373D+00 .0000D+00 .0986D+00 .0000D+00 -.1332D+00 .0000D+00 .0657D+00 .0000D+00 -.0546D+00 .0000D+00 .0440D+00 .0000D+00 -.0111D+00 .0000D+00 -.0391D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00
.0000D+00 .0610D+00 .0000D+00 -.0931D+00 .0000D+00 .1297D+00 .0000D+00 -.0714D+00 .0000D+00 .0254D+00 .0000D+00 -.0848D+00 .0000D+00 .0055D+00 .1000D+01 0.10233D+01 .0000D+00 .0000D+00 .0000D+00 .0000D+00
.0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 -.1228D+00 .0000D+00 .20351D+01
.0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .1000D+01  .8965D+00 .0000D+00 .30747D+01
.0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 -.0041D+00 .0000D+00 .2600D+00
.0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00 .0000D+00  .0042D+00 .1000D+01 .1704D+00

 -.0026D+00  .1205D+00 -.0022D+00 -.0603D+00  .0091D+00 -.0362D+00
  .0010D+00 -.0096D+00  .0038D+00 -.0378D+00  .0004D+00  .0019D+00
 -.0025D+00  .0800D+00 -.0014D+00 -.0647D+00  .0188D+00  .0001D+00
 -.0011D+00  .0399D+00  .0034D+00 -.0165D+00  .0057D+00  .0087D+00
 -.0014D+00  .0547D+00 -.0205D+00 -.0001D+00  .0070D+00 -.0005D+00
 -.0004D+00  .0105D+00  .0056D+00 -.0131D+00 -.0014D+00  .0023D+00
 -.0086D+00  .0656D+00  .0191D+00 -.0307D+00 -.0617D+00  .0095D+00
 -.0101D+00  .2088D+00 -.0095D+00 -.0300D+00  .0038D+00  .0086D+00
 -.0033D+00 -.0021D+00 -.0294D+00 -.0086D+00  .0035D+00 -.0007D+00
  .0013D+00  .0050D+00  .0187D+00 -.0022D+00 -.0013D+00  .0002D+00
  .0081D+00  .0446D+00 -.0092D+00  .0964D+00  .0258D+00 -.0081D+00
  .0244D+00  .1400D+00  .0039D+00 -.5574D+00 -.0419D+00  .0152D+00
  .0147D+00 -.1752D+00 -.0013D+00 -.12201D+01 -.0057D+00 -.0014D+00
  .0103D+00  .2547D+00  .0006D+00 .19353D+01 -.0402D+00  .0117D+00
  .0008D+00  .1287D+00  .0077D+00 -.1102D+00  .0106D+00  .0075D+00
  .0006D+00  .0210D+00  .0002D+00  .0126D+00  .0066D+00  .0004D+00
  .0000D+00  .0901D+00 -.0152D+00  .0000D+00 -.2026D+00  .0000D+00
  .0000D+00  .0810D+00  .0026D+00  .0000D+00 -.0255D+00  .0000D+00
  .0000D+00  .0544D+00  .0011D+00  .0000D+00 -.0037D+00  .0000D+00
  .0000D+00 -.0668D+00 -.0035D+00  .0000D+00  .0039D+00  .0000D+00

.000D+00 .100D+01 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00
.000D+00 .000D+00 .000D+00 .100D+01 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00
.000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .100D+01 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00
.000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .100D+01 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00
.000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .100D+01 .000D+00 .000D+00 .000D+00 .000D+00
.000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .000D+00 .100D+01 .000D+00 .000D+00
.200D+01
.100D+01
.300D+01
.300D+01
.400D+01
.100D+01
.100D+00
.100D+00
.100D+02
.100D+00
.100D+02
.100D+01
"""


# ---------------------------------------------------------------------------
# the cases, in the order of BB02AD; (i, j) in comments are BB02AD's 1-based indices
# ---------------------------------------------------------------------------


def _bb02ad_1_1():
    # darex #3 = BB02AD 1.1 (Van Dooren 1981, Ex. II: "singular R matrix"), BB02AD.f:
    # A(1,1) = 2, A(2,1) = 1, A(1,2) = -1; B(1,1) = 1; Q0 = 1, C(1,2) = 1 (p = 1);
    # R = 0; exact X = I.
    A = np.array([[2.0, -1.0], [1.0, 0.0]])
    B = np.array([[1.0], [0.0]])
    C = np.array([[0.0, 1.0]])
    return Case(
        "bb02ad_1_1",
        A,
        B,
        C.T @ C,
        np.zeros((1, 1)),
        None,
        "darex #3; BB02AD 1.1 (Van Dooren 1981, Ex. II); src/BB02AD.f",
        doubling=False,
        reason=SINGULAR_R,
        X_exact=np.eye(2),
        note="R = 0; scipy (darex #3, its test case 6) solves it with the same data",
    )


def _bb02ad_1_2():
    # darex #4 = BB02AD 1.2 (Ionescu/Weiss 1992: "singular R matrix, nonzero S matrix"):
    # A(1,2) = 1, A(2,2) = -1; B(1,1) = 1, B(2,1) = 2, B(2,2) = 1;
    # R packed (9, 3, 1) = [[9, 3], [3, 1]] (det 0); Q packed (-4, -4, 7) / 11 (C = I);
    # S(1,1) = 3, S(2,1) = -1, S(1,2) = 1, S(2,2) = 7.
    A = np.array([[0.0, 1.0], [0.0, -1.0]])
    B = np.array([[1.0, 0.0], [2.0, 1.0]])
    R = unpack_lower([9.0, 3.0, 1.0], 2)
    Q = unpack_lower([-4.0, -4.0, 7.0], 2) / 11.0
    S = np.array([[3.0, 1.0], [-1.0, 7.0]])
    return Case(
        "bb02ad_1_2",
        A,
        B,
        Q,
        R,
        S,
        "darex #4; BB02AD 1.2 (Ionescu/Weiss 1992); src/BB02AD.f",
        doubling=False,
        reason=SINGULAR_R,
        note="scipy's darex #4 (its test case 7) leaves out S ('skipped the gen. Ric. "
        "term S'); here S is kept, and scipy is compared on the full problem",
    )


def _bb02ad_1_3():
    # darex #5 = BB02AD 1.3 (Jonckheere 1981: "(A,B) controllable, no solution X <= 0"):
    # A(1,2) = 1; B(2,1) = 1; Q packed (1, 2, 4) (C = I); R = I;
    # exact X = [[1, 2], [2, 2 + sqrt(5)]].
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    Q = unpack_lower([1.0, 2.0, 4.0], 2)
    X = np.array([[1.0, 2.0], [2.0, 2.0 + math.sqrt(5.0)]])
    return Case(
        "bb02ad_1_3",
        A,
        B,
        Q,
        np.eye(1),
        None,
        "darex #5; BB02AD 1.3 (Jonckheere 1981); src/BB02AD.f",
        X_exact=X,
    )


def _bb02ad_1_4():
    # BB02AD 1.4 (Sun 1998: "R singular, Q non-definite"), version 2.0 only:
    # A(1,2) = 0.1, A(2,3) = 0.01; B(1,1) = 1, B(3,2) = 1; R packed (0, 0, 1);
    # Q packed positions 1, 4, 6 = 1e5, 1e3, -10 (C = I); exact X = diag(1e5, 1e3, 0).
    # BB02AD disagrees with itself here: for diagonal X the (3,3) entry of the DARE
    # reads X33 = 1e-4 X22 + Q33, so with Q33 = -10 the solution is diag(1e5, 1e3, -9.9)
    # (which scipy returns), and the stated X33 = 0 would need Q33 = -0.1. The data
    # (Q33 = -10) are kept; X_exact is the stated one (see test_darex.py).
    A = np.zeros((3, 3))
    A[0, 1], A[1, 2] = 0.1, 0.01
    B = np.zeros((3, 2))
    B[0, 0] = B[2, 1] = 1.0
    R = unpack_lower(packed(2, {3: 1.0}), 2)
    Q = unpack_lower(packed(3, {1: 1e5, 4: 1e3, 6: -10.0}), 3)
    return Case(
        "bb02ad_1_4",
        A,
        B,
        Q,
        R,
        None,
        "BB02AD 1.4 (Sun 1998), DAREX 2.0 only; src/BB02AD.f",
        doubling=False,
        reason=SINGULAR_R,
        X_exact=np.diag([1e5, 1e3, 0.0]),
        in_1995=False,
        note="R = diag(0, 1); BB02AD's stated X does not solve its "
        "data, whose solution is diag(1e5, 1e3, -9.9)",
    )


def _bb02ad_1_5():
    # darex #6 = BB02AD 1.5 (Ackerson/Fu 1970: satellite control); A, B from
    # benchmark_data/BB02105.dat; Q packed positions 1, 4, 5, 6, 8, 10 =
    # 1.87, -0.244, 0.744, 0.205, 0.589, 1.048 (C = I); R = I. Agrees with scipy.
    nums = fortran_numbers(BB02105_DAT)
    A, k = read_rows(nums, 0, 4, 4)
    B, _ = read_rows(nums, k, 4, 2)
    Q = unpack_lower(packed(4, {1: 1.87, 4: -0.244, 5: 0.744, 6: 0.205, 8: 0.589, 10: 1.048}), 4)
    return Case(
        "bb02ad_1_5",
        A,
        B,
        Q,
        np.eye(2),
        None,
        "darex #6; BB02AD 1.5 (Ackerson/Fu 1970); benchmark_data/BB02105.dat",
    )


def _bb02ad_1_6():
    # darex #7 = BB02AD 1.6 (Litkouhi 1983: slow and fast modes); A, B from
    # benchmark_data/BB02106.dat; Q = 0.01 I (packed 1, 5, 8, 10; C = I); R = I.
    # Agrees with scipy.
    nums = fortran_numbers(BB02106_DAT)
    A, k = read_rows(nums, 0, 4, 4)
    B, _ = read_rows(nums, k, 4, 2)
    Q = unpack_lower(packed(4, {1: 0.01, 5: 0.01, 8: 0.01, 10: 0.01}), 4)
    return Case(
        "bb02ad_1_6",
        A,
        B,
        Q,
        np.eye(2),
        None,
        "darex #7; BB02AD 1.6 (Litkouhi 1983); benchmark_data/BB02106.dat",
    )


def _bb02ad_1_7():
    # darex #8 = BB02AD 1.7 (Lu/Lin 1993, Ex. 4.3); A, B from benchmark_data/BB02107.dat;
    # C = upper triangle of ones with C(1,3) = 2, C(1,4) = 4, C(2,4) = 2 (p = 4);
    # Q0 packed positions 1, 2, 5, 6, 8 = 2, -1, 2, -1, 2; Q = C' Q0 C; R = I.
    # scipy gives Q = C' Q0 C already multiplied out; it agrees (checked in tests).
    nums = fortran_numbers(BB02107_DAT)
    A, k = read_rows(nums, 0, 4, 4)
    B, _ = read_rows(nums, k, 4, 4)
    C = np.triu(np.ones((4, 4)))
    C[0, 2], C[0, 3], C[1, 3] = 2.0, 4.0, 2.0
    Q0 = unpack_lower(packed(4, {1: 2.0, 2: -1.0, 5: 2.0, 6: -1.0, 8: 2.0}), 4)
    return Case(
        "bb02ad_1_7",
        A,
        B,
        C.T @ Q0 @ C,
        np.eye(4),
        None,
        "darex #8; BB02AD 1.7 (Lu/Lin 1993, Ex. 4.3); benchmark_data/BB02107.dat",
    )


def _bb02ad_1_8():
    # darex #9 = BB02AD 1.8 (Gajic/Shen 1993, Sec. 2.7.4: chemical plant); A, B from
    # benchmark_data/BB02108.dat; Q = I, R = I (IDENT = '0111'). scipy writes A and B as
    # 0.01 times the data's entries: the same numbers.
    nums = fortran_numbers(BB02108_DAT)
    A, k = read_rows(nums, 0, 5, 5)
    B, _ = read_rows(nums, k, 5, 2)
    return Case(
        "bb02ad_1_8",
        A,
        B,
        np.eye(5),
        np.eye(2),
        None,
        "darex #9; BB02AD 1.8 (Gajic/Shen 1993); benchmark_data/BB02108.dat",
    )


def _bb02ad_1_9():
    # darex #10 = BB02AD 1.9 (Davison/Wang 1974: "nonzero S matrix"):
    # A(1,2) = A(2,3) = A(4,5) = A(5,6) = 1; B(3,1) = B(6,2) = 1;
    # C(1,1) = C(1,2) = 1, C(2,4) = 1, C(2,5) = -1, Q0 = I (p = 2); R packed (3, 0, 1);
    # S(1,1) = S(2,1) = S(4,1) = 1, S(5,1) = -1.
    A = np.zeros((6, 6))
    A[0, 1] = A[1, 2] = A[3, 4] = A[4, 5] = 1.0
    B = np.zeros((6, 2))
    B[2, 0] = B[5, 1] = 1.0
    C = np.zeros((2, 6))
    C[0, 0] = C[0, 1] = C[1, 3] = 1.0
    C[1, 4] = -1.0
    S = np.zeros((6, 2))
    S[0, 0] = S[1, 0] = S[3, 0] = 1.0
    S[4, 0] = -1.0
    R = unpack_lower([3.0, 0.0, 1.0], 2)
    return Case(
        "bb02ad_1_9",
        A,
        B,
        C.T @ C,
        R,
        S,
        "darex #10; BB02AD 1.9 (Davison/Wang 1974); src/BB02AD.f",
        note="scipy's darex #10 (its test case 13) leaves out S; here S is kept",
    )


def _bb02ad_1_10(scipy_b=False):
    # darex #11 = BB02AD 1.10 (Patnaik et al. 1980: tubular ammonia reactor); A, B from
    # benchmark_data/BB02110.dat (each row of A spans two lines); C(1,1) = C(2,5) = 1,
    # Q0 packed (50, 0, 50), so Q = diag(50 e1 + 50 e5); R = I.
    # Sources disagree: scipy's B (its test case 14) is 10 times the data file's
    # (scipy 4.7600e-3 where BB02110.dat has 4.760D-4, and so on for every entry);
    # A and Q agree. The data file is the primary case; scipy's B is a second case.
    nums = fortran_numbers(BB02110_DAT)
    A, k = read_rows(nums, 0, 9, 9)
    B, _ = read_rows(nums, k, 9, 3)
    C = np.zeros((2, 9))
    C[0, 0] = C[1, 4] = 1.0
    Q = C.T @ np.diag([50.0, 50.0]) @ C
    if scipy_b:
        return Case(
            "darex_11_scipy_b",
            A,
            10.0 * B,
            Q,
            np.eye(3),
            None,
            "darex #11 with B as in scipy/linalg/tests/test_solvers.py (test case 14)",
            note="B = 10 x BB02110.dat's B, as scipy transcribes it",
        )
    return Case(
        "bb02ad_1_10",
        A,
        B,
        Q,
        np.eye(3),
        None,
        "darex #11; BB02AD 1.10 (Patnaik et al. 1980); benchmark_data/BB02110.dat",
        note="scipy's B is 10 x this B (see case darex_11_scipy_b)",
    )


def _paper_machine_q_r(n):
    # Q0 packed (p = 4) positions 1, 5, 8, 10 = 0.5, 5, 0.5, 5; R packed (400, 0, 700).
    Q0 = unpack_lower(packed(4, {1: 0.5, 5: 5.0, 8: 0.5, 10: 5.0}), 4)
    R = unpack_lower([400.0, 0.0, 700.0], 2)
    return Q0, R


def _bb02ad_1_11():
    # BB02AD 1.11 (Sima 1996, Sec. 1.2.2: paper machine model error integrators),
    # DAREX 2.0 only; A (11 x 11), B (11 x 2) from benchmark_data/BB02111.dat, then
    # A(10,10) = A(11,11) = 1; C(1,6) = 15, C(2,7) = 7, C(2,8) = -5.357, C(2,9) = -3.943,
    # C(3,10) = C(4,11) = 1 (p = 4).
    nums = fortran_numbers(BB02111_DAT)
    A, k = read_rows(nums, 0, 11, 11)
    B, _ = read_rows(nums, k, 11, 2)
    A = A.copy()
    A[9, 9] = A[10, 10] = 1.0
    C = np.zeros((4, 11))
    C[0, 5], C[1, 6], C[1, 7], C[1, 8] = 15.0, 7.0, -5.357, -3.943
    C[2, 9] = C[3, 10] = 1.0
    Q0, R = _paper_machine_q_r(11)
    return Case(
        "bb02ad_1_11",
        A,
        B,
        C.T @ Q0 @ C,
        R,
        None,
        "BB02AD 1.11 (Sima 1996, Sec. 1.2.2), DAREX 2.0 only; benchmark_data/BB02111.dat",
        in_1995=False,
    )


def _bb02ad_1_12():
    # BB02AD 1.12 (Sima 1996, Ex. 2.6: paper machine model with disturbances),
    # DAREX 2.0 only, n = 13, m = 2, p = 4: A(i,i+1) = 1 for i = 1..10 except
    # A(6,7) = A(8,9) = 0; A(12,12) = A(13,13) = 1; A(12,1) = -3.318, A(13,1) = -1.5484,
    # A(6,6) = .7788, A(8,7) = -.4724, A(13,7) = .3981, A(8,8) = 1.3746, A(13,8) = .5113,
    # A(13,9) = 5.7865, A(11,11) = .8071; B(6,1) = B(8,2) = 1;
    # C(1,1) = 3.318, C(2,1) = 1.5484, C(2,7) = -.3981, C(2,8) = -.5113, C(2,9) = -5.7865,
    # C(3,12) = C(4,13) = 1; Q0 and R as in 1.11.
    A = np.zeros((13, 13))
    for i in range(10):
        A[i, i + 1] = 1.0
    A[5, 6] = A[7, 8] = 0.0
    A[11, 11] = A[12, 12] = 1.0
    for (i, j), v in {
        (12, 1): -3.318,
        (13, 1): -1.5484,
        (6, 6): 0.7788,
        (8, 7): -0.4724,
        (13, 7): 0.3981,
        (8, 8): 1.3746,
        (13, 8): 0.5113,
        (13, 9): 5.7865,
        (11, 11): 0.8071,
    }.items():
        A[i - 1, j - 1] = v
    B = np.zeros((13, 2))
    B[5, 0] = B[7, 1] = 1.0
    C = np.zeros((4, 13))
    for (i, j), v in {
        (1, 1): 3.318,
        (2, 1): 1.5484,
        (2, 7): -0.3981,
        (2, 8): -0.5113,
        (2, 9): -5.7865,
        (3, 12): 1.0,
        (4, 13): 1.0,
    }.items():
        C[i - 1, j - 1] = v
    Q0, R = _paper_machine_q_r(13)
    return Case(
        "bb02ad_1_12",
        A,
        B,
        C.T @ Q0 @ C,
        R,
        None,
        "BB02AD 1.12 (Sima 1996, Ex. 2.6), DAREX 2.0 only; src/BB02AD.f",
        in_1995=False,
    )


def _bb02ad_1_13():
    # BB02AD 1.13 (power plant model, Katayama et al. 1985), DAREX 2.0 only, n = 26,
    # m = 6, p = 12. From benchmark_data/BB02113.dat: A(1:20,1:20), B(1:20,1:6),
    # C(1:6,1:20), then the diagonal Q0(7,7)..Q0(12,12) (packed positions 58, 64, 69,
    # 73, 76, 78) and the diagonal of R (packed positions 1, 7, 12, 16, 19, 21).
    # Then A(20+i,20+i) = 1, C(6+i,20+i) = 1 and A(20+i,j) = -C(i,j), i = 1..6, j = 1..20
    # (error integrators); Q0(1:6,1:6) = 0.
    nums = fortran_numbers(BB02113_DAT)
    A20, k = read_rows(nums, 0, 20, 20)
    B20, k = read_rows(nums, k, 20, 6)
    C20, k = read_rows(nums, k, 6, 20)
    q0_diag = nums[k : k + 6]
    r_diag = nums[k + 6 : k + 12]
    assert k + 12 == nums.size
    A = np.zeros((26, 26))
    A[:20, :20] = A20
    B = np.zeros((26, 6))
    B[:20] = B20
    C = np.zeros((12, 26))
    C[:6, :20] = C20
    for i in range(6):
        A[20 + i, 20 + i] = 1.0
        C[6 + i, 20 + i] = 1.0
    A[20:26, :20] = -C[:6, :20]
    Q0 = np.diag(np.r_[np.zeros(6), q0_diag])
    return Case(
        "bb02ad_1_13",
        A,
        B,
        C.T @ Q0 @ C,
        np.diag(r_diag),
        None,
        "BB02AD 1.13 (Katayama et al. 1985, power plant), DAREX 2.0 only; "
        "benchmark_data/BB02113.dat",
        in_1995=False,
    )


def _bb02ad_2_1(r):
    # BB02AD 2.1 (Laub 1979, Ex. 2: uncontrollable-unobservable data): A = [[4, 3],
    # [-4.5, -3.5]], B = (1, -1)', Q packed (9, 6, 4) (C = I), R = r;
    # exact X = (1 + sqrt(1 + 4 r)) / 2 * Q.
    # darex #1 in scipy (its test case 4) has R = 1; BB02AD's default is r = 1e6.
    A = np.array([[4.0, 3.0], [-4.5, -3.5]])
    B = np.array([[1.0], [-1.0]])
    Q = unpack_lower([9.0, 6.0, 4.0], 2)
    X = (1.0 + math.sqrt(1.0 + 4.0 * r)) / 2.0 * Q
    if r == 1.0:
        return Case(
            "darex_1",
            A,
            B,
            Q,
            np.array([[r]]),
            None,
            "darex #1 (r = 1, as in scipy/linalg/tests/test_solvers.py test case 4); "
            "BB02AD 2.1 (Laub 1979, Ex. 2) with DPAR(1) = 1",
            X_exact=X,
        )
    return Case(
        "bb02ad_2_1",
        A,
        B,
        Q,
        np.array([[r]]),
        None,
        "BB02AD 2.1 (Laub 1979, Ex. 2), default DPAR(1) = 1e6; src/BB02AD.f",
        X_exact=X,
        in_1995=False,
        scipy_rtol=1e-8,
        note="the 2.0 default r = 1e6; darex #1 is this example with r = 1. "
        "scipy's X is off the exact one by ~3e-10 (relative), X here by ~1e-12",
    )


def _bb02ad_2_2(eps):
    # BB02AD 2.2 (Laub 1979, Ex. 3: increasingly ill-conditioned R): A = diag(.9512,
    # .9048), B = [[4.877, 4.877], [-1.1895, 3.569]], R = diag(1/(3 eps), 3 eps),
    # Q = diag(.005, .02) (C = I).
    # darex #2 in scipy (its test case 5) has R = diag(1/3, 3), i.e. eps = 1; BB02AD's
    # default is eps = 1e6.
    A = np.diag([0.9512, 0.9048])
    B = np.array([[4.877, 4.877], [-1.1895, 3.569]])
    R = np.diag([1.0 / (3.0 * eps), 3.0 * eps])
    Q = np.diag([0.005, 0.02])
    if eps == 1.0:
        return Case(
            "darex_2",
            A,
            B,
            Q,
            R,
            None,
            "darex #2 (eps = 1, as in scipy test case 5); BB02AD 2.2 (Laub 1979, "
            "Ex. 3) with DPAR(1) = 1",
        )
    return Case(
        "bb02ad_2_2",
        A,
        B,
        Q,
        R,
        None,
        "BB02AD 2.2 (Laub 1979, Ex. 3), default DPAR(1) = 1e6; src/BB02AD.f",
        in_1995=False,
        note="the 2.0 default eps = 1e6 (cond R = 9e12); darex #2 has eps = 1",
    )


def _bb02ad_2_3():
    # darex #12 = BB02AD 2.3 ("increasingly bad scaled system as eps -> oo"), default
    # eps = 1e6: A(1,2) = eps; B(2,1) = 1; Q = I, R = I (IDENT = '0111');
    # exact X = diag(1, 1 + eps^2).
    eps = 1e6
    A = np.array([[0.0, eps], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    return Case(
        "bb02ad_2_3",
        A,
        B,
        np.eye(2),
        np.eye(1),
        None,
        "darex #12; BB02AD 2.3, default DPAR(1) = 1e6; src/BB02AD.f",
        X_exact=np.diag([1.0, 1.0 + eps**2]),
        note="scipy calls it the numerically least accurate example; its own test "
        "allows an absolute residual of 2e-2 (X_22 = 1e12)",
    )


def _bb02ad_2_4():
    # darex #13 = BB02AD 2.4 (Petkov et al. 1989: "increasingly bad scaling"), default
    # eps = 1e6: V = I - (2/3) ones(3) (C = V), A = V diag(0, 1, 3) V, B = I, R = eps I,
    # Q = C' (eps I) C = eps I (V is an orthogonal reflection);
    # exact X = V diag(eps, eps (1 + sqrt 5)/2, eps (9 + sqrt 85)/2) V.
    # scipy (its test case 16) writes A = [[16, 10, -2], [10, 13, -8], [-2, -8, 7]] / 9,
    # Q = R = 1e6 I: the same (checked in tests).
    eps = 1e6
    V = np.eye(3) - 2.0 / 3.0 * np.ones((3, 3))
    A = V @ np.diag([0.0, 1.0, 3.0]) @ V
    X = V @ np.diag([eps, eps * (1 + math.sqrt(5.0)) / 2, eps * (9 + math.sqrt(85.0)) / 2]) @ V
    return Case(
        "bb02ad_2_4",
        A,
        np.eye(3),
        V.T @ (eps * np.eye(3)) @ V,
        eps * np.eye(3),
        None,
        "darex #13; BB02AD 2.4 (Petkov et al. 1989), default DPAR(1) = 1e6; src/BB02AD.f",
        X_exact=X,
    )


def _bb02ad_2_5():
    # darex #14 = BB02AD 2.5 (Pappas et al. 1980: paper machine process control), default
    # tau = 1e8, D = 1, K = 1, r = 0.25: alpha = 1 - D/tau, beta = K D/tau;
    # A(1,1) = alpha, A(i+1,i) = 1; B(1,1) = beta; C(1,4) = 1, Q0 = 1; R = r;
    # exact X = I except X(1,1) = (t + sqrt(t^2 + 4 beta^2 r)) / (2 beta^2) with
    # t = r (alpha + 1)(alpha - 1) + beta^2.
    tau, D, K, r = 1e8, 1.0, 1.0, 0.25
    temp = D / tau
    beta, alpha = K * temp, 1.0 - temp
    A = np.zeros((4, 4))
    A[0, 0] = alpha
    A[1, 0] = A[2, 1] = A[3, 2] = 1.0
    B = np.array([[beta], [0.0], [0.0], [0.0]])
    C = np.array([[0.0, 0.0, 0.0, 1.0]])
    X = np.eye(4)
    b2 = beta * beta
    t = r * (alpha + 1.0) * (alpha - 1.0) + b2
    X[0, 0] = (t + math.sqrt(t * t + 4.0 * b2 * r)) / 2.0 / b2
    return Case(
        "bb02ad_2_5",
        A,
        B,
        C.T @ C,
        np.array([[r]]),
        None,
        "darex #14; BB02AD 2.5 (Pappas et al. 1980), default DPAR = (1e8, 1, 1, .25); src/BB02AD.f",
        X_exact=X,
        scipy_rtol=1e-7,
        exact_rtol=1e-8,
        note="closed loop rho = 1 - 2.2e-8, so X is known only to about "
        "eps / (1 - rho^2) = 5e-9 relative; scipy's X is off the exact one "
        "by ~2e-8, X here by ~2e-9",
    )


def _bb02ad_4_1(n=100):
    # darex #15 = BB02AD 4.1 (Pappas et al. 1980, Ex. 3), default n = 100, r = 1:
    # A(i,i+1) = 1; B(n,1) = 1; Q = I (C = I, Q0 = I); R = r; exact X = diag(1, ..., n).
    A = np.eye(n, k=1)
    B = np.zeros((n, 1))
    B[n - 1, 0] = 1.0
    return Case(
        "bb02ad_4_1",
        A,
        B,
        np.eye(n),
        np.eye(1),
        None,
        "darex #15; BB02AD 4.1 (Pappas et al. 1980, Ex. 3), default n = 100; src/BB02AD.f",
        X_exact=np.diag(np.arange(1.0, n + 1.0)),
    )


#: case name: (darex #k of the 1995 collection or None, BB02AD's NR), as in the comments above.
NUMBERS = {
    "bb02ad_1_1": (3, "1.1"),
    "bb02ad_1_2": (4, "1.2"),
    "bb02ad_1_3": (5, "1.3"),
    "bb02ad_1_4": (None, "1.4"),
    "bb02ad_1_5": (6, "1.5"),
    "bb02ad_1_6": (7, "1.6"),
    "bb02ad_1_7": (8, "1.7"),
    "bb02ad_1_8": (9, "1.8"),
    "bb02ad_1_9": (10, "1.9"),
    "bb02ad_1_10": (11, "1.10"),
    "darex_11_scipy_b": (11, None),
    "bb02ad_1_11": (None, "1.11"),
    "bb02ad_1_12": (None, "1.12"),
    "bb02ad_1_13": (None, "1.13"),
    "darex_1": (1, "2.1"),
    "bb02ad_2_1": (None, "2.1"),
    "darex_2": (2, "2.2"),
    "bb02ad_2_2": (None, "2.2"),
    "bb02ad_2_3": (12, "2.3"),
    "bb02ad_2_4": (13, "2.4"),
    "bb02ad_2_5": (14, "2.5"),
    "bb02ad_4_1": (15, "4.1"),
}


def all_cases():
    """Every case, in BB02AD order (the variants after the example they vary)."""
    cases = [
        _bb02ad_1_1(),
        _bb02ad_1_2(),
        _bb02ad_1_3(),
        _bb02ad_1_4(),
        _bb02ad_1_5(),
        _bb02ad_1_6(),
        _bb02ad_1_7(),
        _bb02ad_1_8(),
        _bb02ad_1_9(),
        _bb02ad_1_10(),
        _bb02ad_1_10(scipy_b=True),
        _bb02ad_1_11(),
        _bb02ad_1_12(),
        _bb02ad_1_13(),
        _bb02ad_2_1(1.0),
        _bb02ad_2_1(1e6),
        _bb02ad_2_2(1.0),
        _bb02ad_2_2(1e6),
        _bb02ad_2_3(),
        _bb02ad_2_4(),
        _bb02ad_2_5(),
        _bb02ad_4_1(),
    ]
    return [replace(c, darex=NUMBERS[c.name][0], bb02ad=NUMBERS[c.name][1]) for c in cases]


CASES = all_cases()


# ---------------------------------------------------------------------------
# measures and the table
# ---------------------------------------------------------------------------


def cross(case):
    """S, or zeros (n, m) where the case has none."""
    return np.zeros_like(case.B) if case.S is None else case.S


def gain(case, X):
    """K = (R + B' X B)^-1 (B' X A + S'), the gain of X for the case's DARE."""
    XB = X @ case.B
    return np.linalg.solve(case.R + case.B.T @ XB, XB.T @ case.A + cross(case).T)


def relative_residual(case, X):
    """||A' X A - X - (A' X B + S) K + Q||_1 / ||X||_1 with K = gain(case, X)."""
    A, B = case.A, case.B
    res = A.T @ X @ A - X - (A.T @ X @ B + cross(case)) @ gain(case, X) + case.Q
    return np.linalg.norm(res, 1) / np.linalg.norm(X, 1)


def spectral_radius(M):
    return float(max(abs(np.linalg.eigvals(M))))


def closed_loop_radius(case, K):
    """Spectral radius of A - B K."""
    return spectral_radius(case.A - case.B @ K)


def max_rel_diff(X, Y):
    """max_ij |X - Y|_ij / max_ij |Y|_ij."""
    return float(np.max(np.abs(X - Y)) / np.max(np.abs(Y)))


def solve(case):
    """X, K, info of :func:`spacerobot.control.riccati.dare` for the case."""
    from spacerobot.control.riccati import dare

    return dare(case.A, case.B, case.Q, case.R, S=case.S)


def solve_scipy(case):
    """scipy.linalg.solve_discrete_are's X for the case (with its S)."""
    import scipy.linalg

    return scipy.linalg.solve_discrete_are(case.A, case.B, case.Q, case.R, s=case.S)


def markdown_table(cases=None):
    """The results of the solver on every case, as a Markdown table (runs the solvers)."""
    from spacerobot.errors import SolverError

    cases = CASES if cases is None else cases
    lines = [
        "| case | darex # (1995) | BB02AD | n | m | solved? | relative residual "
        "| rho(A - B K) | max rel. diff. to scipy | max rel. diff. to exact X |",
        "| --- | ---: | ---: | ---: | ---: | --- | ---: | ---: | ---: | ---: |",
    ]
    for case in cases:
        darex = "-" if case.darex is None else str(case.darex)
        if case.name == "darex_11_scipy_b":
            darex += " (scipy's B)"
        head = f"| {case.name} | {darex} | {case.bb02ad or '-'} | {case.n} | {case.m} |"
        try:
            X, K, info = solve(case)
        except SolverError as err:
            why = str(err).split(": ", 1)[-1].split(";")[0]
            lines.append(f"{head} no ({why}) | - | - | - | - |")
            continue
        how = "yes" if info["method"] != "qz" else f"yes, by QZ ({case.reason})"
        exact = "-" if case.X_exact is None else f"{max_rel_diff(X, case.X_exact):.1e}"
        lines.append(
            f"{head} {how} | {relative_residual(case, X):.1e} | "
            f"{closed_loop_radius(case, K):.10g} | "
            f"{max_rel_diff(X, solve_scipy(case)):.1e} | {exact} |"
        )
    return "\n".join(lines)


if __name__ == "__main__":
    print(markdown_table())
