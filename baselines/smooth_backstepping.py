"""An anti-chattering backstepping law for ``S_eff`` tracking (``backstepping-smooth``).

The paper's tracking law (:mod:`baselines.laws`) chatters and flings the satellite for
three reasons: (i) its reference reaches the ends of the area range, where ``G`` vanishes
(the ``S_eff`` maximum) or jumps (the minimum is a kink: the end face on the flow);
(ii) ``G`` and ``G'`` switch at every face-visibility change, and ``xi = G^+ a`` and the
``I xi'`` feed-forward switch with them; (iii) near ``G = 0`` the damped ``G^+`` still
asks for rates up to ``|a| / (2 eps)`` (4 rad/s). This law changes the three places
where they enter, keeping the paper's backstepping structure and its Lyapunov function.

Notation as in :mod:`baselines.laws`: ``S' = G w``, ``v^b' = v^b x w``,
``I w' = (I w) x w + tau``, ``z1 = w - xi``.

1. Reference governor (keep the reference inside the range it can be tracked in)
   ------------------------------------------------------------------------------
   ``S_r = l(u(S_d))`` with the smooth clamps (``sp(y) = log(1 + e^y)``, width ``b``)
   ``u(x) = S_hi - b sp((S_hi - x) / b)`` and ``l(y) = S_lo + b sp((y - S_lo) / b)``,
   ``S_hi = ceiling(v) - margin_high``, ``S_lo = floor(v) + margin_low``, where
   ``floor(v)`` and ``ceiling(v)`` are the areas at the bottom and top of the current
   flow direction's basins of steepest descent and ascent (:mod:`baselines.basins`;
   ``S_min`` and ``S_max`` in the main basins). A gradient law cannot leave a basin:
   asking it for less than the floor of a local minimum (paper CubeSat: 153 cm^2 with a
   side face on the flow) only pins it at that minimum's kink, where it chatters.
   ``S_r = S_d`` up to ``b e^{-d/b}`` at a distance ``d`` inside the band, and
   ``S_lo < S_r < S_hi`` always.
   ``S_r'`` and ``S_r''`` follow by the chain rule (exact). The margins keep the target
   away from the ``S_eff`` maximum, where ``|G| -> 0`` (near a smooth maximum
   ``|G| ~ sqrt(2 kappa margin)``), and from the minimum's kink; the error to the raw
   reference is then at most the margin where the reference enters them.

2. Boundary layer on the face switching (a mollified ``G``)
   ---------------------------------------------------------
   The virtual control uses ``G_delta``, the central difference of ``S_eff`` over
   rotations by ``+-delta`` about each body axis,
   ``G_delta,j = [S(R_j(-delta) v) - S(R_j(delta) v)] / (2 delta)``,
   i.e. the average of the directional derivative over an arc of ``2 delta``: equal to
   ``G`` up to ``O(delta^2)`` away from kinks, and blending the two one-sided gradients
   linearly across a layer of width ``2 delta`` around every switching surface. Its rate
   is exact: for ``u = R v`` (``R`` constant), ``u' = u x (R w)`` so
   ``d/dt S(u) = G(u) . (R w)``, and
   ``G_delta,j' = [G(u_j-) . (R_j(-delta) w) - G(u_j+) . (R_j(delta) w)] / (2 delta)``
   (finite everywhere, at most ``|Delta G| |w| / (2 delta)`` inside a layer).

   *Hysteresis.* A boundary layer alone lets the state slide *along* a valley crease
   (``S ~ A |v . n|``, a face of normal ``n`` edge-on): the mollified flow settles on the
   crease and the visibility mode flips at every wiggle. So the stencil is centred at a
   point pulled towards every nearby crease by ``h`` (``hysteresis``):
   ``v_c = normalize(v - h phi(|v . n|) sign(v . n) n)`` summed over the satellite's face
   normals ``n``, ``phi = 1`` within ``h + delta`` of the crease, fading (cosine) to 0 at
   twice that. In one dimension, ``S = A |x|``: the mollified valley then lies at
   ``x = +-h`` on the side the state is on, and ``x = 0`` repels; the mode changes only
   when the state is driven through the crease by the reference, not by sliding. With
   ``R`` the rotation taking ``v`` to ``v_c`` the gradient at ``v`` is
   ``G_h = R^T G_delta(v_c)`` and its rate ``R^T G_delta'(v_c; R w)`` (the rate of the
   shift itself, non-zero only in the fading band, is neglected in ``xi'``).

3. Bounded virtual rate (the singularity treatment)
   -------------------------------------------------
   ``xi0 = G_delta^+ a`` with the damped inverse ``G_delta^+ = G_delta^T / (|G_delta|^2 +
   eps^2)`` and ``a = S_r' + k_e e_r``, ``e_r = S_r - S_eff``; then
   ``xi = c xi0``, ``c = (1 + (|xi0| / w_max)^4)^{-1/4}`` in ``(0, 1]``, so ``|xi| < w_max``
   everywhere, also at ``G = 0``: the law never asks for more than ``w_max``.
   ``xi' = c xi0' + c' xi0`` with ``c' = -(1 + (r / w_max)^4)^{-5/4} r^2 (xi0 . xi0') /
   w_max^4``, ``r = |xi0|``, and ``xi0' = G_delta^+ a' + (G_delta^+)' a``.

The torque keeps the paper's form, with the *true* ``G`` in the cross term:
``tau = I xi' - S(I w) w - K_z z1 + G^T e_r``.

Lyapunov argument
-----------------
``V = 1/2 e_r^2 + 1/2 z1^T I z1``. With ``w = xi + z1``,
``e_r' = S_r' - G xi - G z1`` and ``G_delta xi = c rho a`` (``rho = |G_delta|^2 /
(|G_delta|^2 + eps^2)``). Write ``Delta = G - G_delta`` and ``gamma = c rho`` in (0, 1):

    V' = -gamma k_e e_r^2 + e_r [(1 - gamma) S_r' - Delta xi] - z1^T K_z z1

(the torque's ``G^T e_r`` cancels ``-e_r G z1`` and ``I z1' = -K_z z1 + G^T e_r`` holds
exactly, as in the paper's proof). Hence **V decreases wherever**

    |e_r| > |(1 - gamma) S_r' - Delta xi| / (gamma k_e),

so the error is uniformly ultimately bounded: outside the boundary layers (``Delta =
O(delta^2)``) and away from saturation (``c ~ 1``) the bound is ``(1 - rho) |S_r'| /
(rho k_e)``, a few cm^2 with the defaults where ``|G| >= 100`` cm^2/rad. What does not
hold: (a) inside a boundary layer ``Delta xi`` is of the size of the jump of ``G`` times
``|xi|``, so there is only boundedness, no convergence (as with any boundary-layer
sliding-mode design); (b) near ``G = 0`` (``gamma -> 0``) there is no decrease at all:
the governor keeps the *target* away from the maximum, but a state that sits at the
maximum stays an (unstable) equilibrium of the virtual rate; (c) the argument assumes the
torque is applied: the environment clips it at its limit, and then nothing is proven;
(d) the governor's band jumps where the flow direction crosses a basin boundary (a ridge
of ``S_eff``), so ``S_r`` is only piecewise smooth and ``V`` can jump there.
The governed error ``e_r`` differs from ``e_e = S_d - S_eff`` by ``S_d - S_r``: about 0
inside the band, otherwise the distance from ``S_d`` to the band (within ``b``).

The Sun-pointing variant adds the paper's Sun term ``xi_s = -k_s e_s H^T`` to ``xi0``
before the saturation and ``-k_s e_s H^T`` to the cross term (paper Theorem), with
``V = 1/2 e_r^2 + 1/2 k_s e_s^2 + 1/2 z1^T I z1``; as in the paper, ``e_s' = H w`` holds
only for rotations about the flow (:mod:`baselines.laws`, "the gap"), so for it only the
area part of the argument above is proven.

Implementation: :mod:`baselines.smooth_kernel` computes the law (compiled, one call per
decision); this module holds its derivation, its gains, the helpers that expose its parts
and the SB3 policy, :class:`BacksteppingSmooth`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from baselines.backstepping import BacksteppingTracking, check_reference_features
from baselines.basins import basin_map
from baselines.laws import (
    LawTerms,
    TrackingGains,
    check_positive_gain,
    unit_vector,
)
from baselines.smooth_kernel import (
    BAD_DIRECTION,
    BAD_STATE,
    EMPTY_BAND,
    LAW,
    OK,
    TERMS,
    crease_rotation_kernel,
    governed_reference_kernel,
    kernels_for,
)
from seff_gym.envs.attitude.layout import widths

BASIN_CELLS: int = 25
"""Cube-map resolution of the governor's basin table (:mod:`baselines.basins`)."""

__all__ = [
    "BASIN_CELLS",
    "SmoothGains",
    "SmoothTerms",
    "BacksteppingSmooth",
    "governed_reference",
    "mollified_gradient",
    "face_normals",
    "crease_rotation",
]


@dataclass(frozen=True)
class SmoothGains(TrackingGains):
    """Gains and shaping of :class:`BacksteppingSmooth` (module docstring).

    Attributes
    ----------
    k_e : float
        Area-error gain [1/s].
    k_z : float or array_like
        ``K_z`` [N m s].
    k_s : float
        Sun-error gain [1/s] (Sun variant only; 0 ignores the Sun).
    margin_low, margin_high : float
        Governor margins above ``S_min`` and below ``S_max`` [m^2].
    blend : float
        Width ``b`` of the governor's smooth clamps [m^2].
    layer : float
        Half-width ``delta`` of the boundary layer [rad].
    hysteresis : float
        Pull ``h`` of the stencil towards a nearby crease [rad] (0: plain boundary layer).
    pinv_eps : float
        Damping ``eps`` of ``G_delta^+`` [m^2/rad].
    w_max : float
        Bound of the virtual rate ``|xi|`` [rad/s].
    """

    _nonnegative: ClassVar[tuple[str, ...]] = ("k_e", "k_s", "margin_low", "margin_high")

    k_e: float = 1.0
    k_z: float | tuple[float, ...] = 0.05
    k_s: float = 0.0
    margin_low: float = 25e-4
    margin_high: float = 20e-4
    blend: float = 4e-4
    layer: float = 0.2
    hysteresis: float = 0.015
    pinv_eps: float = 3e-3
    w_max: float = 0.4

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("blend", "layer", "pinv_eps", "w_max"):
            check_positive_gain(getattr(self, name), name)
        check_positive_gain(self.hysteresis, "hysteresis", strict=False)


@dataclass(frozen=True)
class SmoothTerms(LawTerms):
    """:class:`~baselines.laws.LawTerms` of the smooth law (``e_e`` is ``e_r = S_r - S_eff``)
    plus the governed reference ``s_r, s_r_dot, s_r_ddot``, ``g_smooth`` (``G_delta``),
    the saturation factor ``c`` and ``rho``."""

    s_r: float
    s_r_dot: float
    s_r_ddot: float
    g_smooth: NDArray[np.float64]
    c: float
    rho: float


def governed_reference(
    s_d: float, s_d_dot: float, s_d_ddot: float, low: float, high: float, blend: float
) -> tuple[float, float, float]:
    """``(S_r, S_r', S_r'')`` of the smooth clamp of ``S_d`` into ``(low, high)``."""
    if not high > low:
        raise ValueError(f"governor band is empty: low={low!r} >= high={high!r}")
    return governed_reference_kernel(
        float(s_d), float(s_d_dot), float(s_d_ddot), float(low), float(high), float(blend)
    )


def mollified_gradient(
    satellite: Any, v_b: NDArray[np.float64], w: NDArray[np.float64], delta: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``G_delta`` (3,) and its exact rate ``G_delta'`` (3,) at flow direction ``v_b``.

    ``G_delta,j = [S(R_j(-delta) v) - S(R_j(delta) v)] / (2 delta)``; see the module
    docstring for the rate.
    """
    entry = satellite.engine_entry
    out = np.empty(6)
    kernel = kernels_for(entry.kind)["mollified_gradient_kernel"]
    v = np.ascontiguousarray(v_b, dtype=np.float64)
    ww = np.ascontiguousarray(w, dtype=np.float64)
    if not kernel(v, ww, float(delta), entry.fgeo, entry.igeo, entry.tol, *entry.scratch(), out):
        raise ValueError(f"v_b must be finite and non-zero, got {v_b}")
    return out[:3], out[3:]


def face_normals(satellite: Any) -> NDArray[np.float64]:
    """Unit normals of the satellite's polygons, one per direction up to sign, (m, 3)."""
    out: list[NDArray[np.float64]] = []
    for poly in satellite.polygons:
        n = np.cross(poly[1] - poly[0], poly[2] - poly[0])
        if np.linalg.norm(n) == 0:
            continue
        n = n / np.linalg.norm(n)
        if all(abs(float(n @ m)) < 1.0 - 1e-9 for m in out):
            out.append(n)
    return np.array(out).reshape(-1, 3)


def crease_rotation(
    v_b: NDArray[np.float64], normals: NDArray[np.float64], pull: float, band: float
) -> NDArray[np.float64]:
    """Rotation ``R`` taking ``v_b`` to the hysteresis stencil centre ``v_c`` (docstring)."""
    return crease_rotation_kernel(
        np.ascontiguousarray(v_b, dtype=np.float64),
        np.ascontiguousarray(normals, dtype=np.float64).reshape(-1, 3),
        float(pull),
        float(band),
    )


@dataclass
class BacksteppingSmooth(BacksteppingTracking):
    """The anti-chattering backstepping law (``backstepping-smooth``; module docstring).

    Same construction and SB3 :meth:`predict` as :class:`BacksteppingTracking`; with
    ``gains.k_s > 0`` and a Sun direction it adds the paper's Sun-pointing term
    (:meth:`from_config` sets ``k_s = 0.1`` for a Sun-pointing environment).

    Parameters
    ----------
    satellite, velocity_inertial, torque_limit
        As for :class:`BacksteppingTracking` (``derivatives``, ``pinv_eps`` and
        ``fd_step`` are not used: the smooth law takes exact derivatives and its own
        ``gains.pinv_eps``).
    gains : SmoothGains
        Gains and shaping.
    sun_inertial, panel_normal : 3-tuple or None
        Sun direction ``k^i`` and panel normal ``n^b`` for the Sun term.
    """

    gains: SmoothGains = field(default_factory=SmoothGains)
    sun_inertial: tuple[float, float, float] = (0.0, 2**-0.5, 2**-0.5)
    panel_normal: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        if not isinstance(self.gains, SmoothGains):
            raise ValueError(f"gains must be SmoothGains, got {type(self.gains).__name__}")
        gn = self.gains
        pn = self.satellite.panel_normal if self.panel_normal is None else self.panel_normal
        law = np.zeros(LAW.size)
        for name in ("k_e", "k_s", "margin_low", "margin_high", "blend", "layer", "hysteresis"):
            law[getattr(LAW, name)] = getattr(gn, name)
        law[LAW.pinv_eps], law[LAW.w_max] = gn.pinv_eps, gn.w_max
        law[LAW.torque_limit] = self.torque_limit
        law[LAW.inertia : LAW.inertia + 9] = self.satellite.require_inertia().reshape(9)
        law[LAW.k_z : LAW.k_z + 9] = gn.k_z_matrix.reshape(9)
        law[LAW.velocity : LAW.velocity + 3] = unit_vector(self.velocity_inertial)
        law[LAW.sun : LAW.sun + 3] = unit_vector(self.sun_inertial)
        law[LAW.panel_normal : LAW.panel_normal + 3] = unit_vector(pn)
        law[LAW.basin_cells] = BASIN_CELLS
        basins = basin_map(self.satellite, BASIN_CELLS)
        entry = self.satellite.engine_entry
        self._law = law
        self._model = (
            face_normals(self.satellite),
            np.ascontiguousarray(basins.floor, dtype=np.float64),
            np.ascontiguousarray(basins.ceiling, dtype=np.float64),
            entry.fgeo,
            entry.igeo,
            entry.tol,
            *entry.scratch(),
        )
        self._kernels = kernels_for(entry.kind)

    def _check(self, status: int) -> None:
        """The ``ValueError`` of a kernel status that is not ``OK``."""
        if status == BAD_STATE:
            raise ValueError("q and w must be finite and q non-zero")
        if status == EMPTY_BAND:
            raise ValueError("governor band is empty at this flow direction (margins too wide)")
        if status == BAD_DIRECTION:
            raise ValueError("the area engine refused a flow direction (not finite)")
        if status != OK:
            raise ValueError(f"smooth law kernel: unknown status {status}")

    def terms(
        self, q: ArrayLike, w: ArrayLike, s_d: float, s_d_dot: float, s_d_ddot: float
    ) -> SmoothTerms:
        """All terms of the smooth law at state ``(q, w)`` (SI): one call of the compiled
        law (:func:`baselines.smooth_kernel.smooth_terms`)."""
        qq = np.array(q, dtype=np.float64).reshape(4)
        ww = np.array(w, dtype=np.float64).reshape(3)
        out = np.empty(TERMS.size)
        self._check(
            self._kernels["smooth_terms"](
                qq, ww, float(s_d), float(s_d_dot), float(s_d_ddot), self._law, *self._model, out
            )
        )
        values = {}
        for name, width in widths(TERMS).items():
            at = getattr(TERMS, name)
            values[name] = out[at : at + 3].copy() if width == 3 else float(out[at])
        return SmoothTerms(**values)

    def predict(
        self,
        observation: ArrayLike,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[NDArray[np.float32], Any]:
        """SB3 policy interface (:meth:`BacksteppingTracking.predict`): the normalised
        action ``clip(tau / torque_limit, -1, 1)`` of one observation or a batch, in one
        call of the compiled law (:func:`baselines.smooth_kernel.smooth_actions`)."""
        o = np.asarray(observation, dtype=np.float64)
        check_reference_features(o)
        batch = np.ascontiguousarray(o.reshape(-1, o.shape[-1]))
        act = np.empty((batch.shape[0], 3), np.float32)
        self._check(self._kernels["smooth_actions"](batch, self._law, *self._model, act))
        return (act[0] if o.ndim == 1 else act.reshape(*o.shape[:-1], 3)), state

    @classmethod
    def _config_kwargs(cls, config: Any) -> dict[str, Any]:
        """The base arguments, the Sun direction and normal, ``k_s = 0.1`` with the Sun."""
        kw = {
            **super()._config_kwargs(config),
            "sun_inertial": tuple(config.sun_inertial),
            "panel_normal": tuple(config.panel_normal_body()),
        }
        if config.sun_pointing:
            kw["gains"] = SmoothGains(k_s=0.1)
        return kw
