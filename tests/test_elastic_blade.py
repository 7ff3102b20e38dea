"""Elastic blades in the blade-element kernel (issue 30): modal superposition of the rotating
beam modes, checked against independent results, never against the kernel itself.

- modes off: the rigid kernel's numbers are the ones recorded from the code before the elastic
  path and the term split (a digest), and an ``elastic`` block with no modes is the rigid plant;
- at zero deflection the elastic kernel's rigid-DOF terms are the rigid kernel's closed forms;
- a free decay (fuselage held, aerodynamics and gravity off) rings at the Rayleigh-Ritz
  rotating frequencies of :mod:`.beam_ritz` (an independent solve) within 2 %;
- the Jacobi integral (energy in the rotating frame), computed here from the mode shapes on
  a fine grid with the strain energy ``1/2 int EI w''^2``, is conserved without damping, and
  with structural damping falls by the work of the damping forces.
"""
from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest

from rsra_common.config import ConfigError
from rsra_sim.blade_element import kernel as K
from rsra_sim.blade_element.beam_modes import shapes_at, solve_modes
from rsra_sim.blade_element.beam_ritz import ritz_frequencies
from rsra_sim.blade_element.blade_structure import blade_beams, load_blade_structure
from rsra_sim.blade_element.packing import (_A, _CD0, _CD1, _CD2, _CZ, _DYN, _G, _TW, W_FIXED)
from rsra_sim.blade_element.params import load_blade_element_params

N = 5
#: sha256 of the rigid kernel's numbers (:func:`_rigid_digest`), recorded from the kernel
#: without fastmath (2026-12-22): with fastmath its last bits depended on numba's compile
#: path (a cold compile, a cache load, or the kernel compiled inside the in-process loop),
#: so a digest recorded on one clone failed on another; without it they agree (below).
RIGID_DIGEST = "6e78cc9ed7ffd11d023564d473a94e10e1a1e206c88f43dd579a6aec8587e9d5"
ELASTIC = {"elastic": {"flap_modes": 2, "lag_modes": 1, "damping_ratio": 0.0}}


def _rigid_digest() -> str:
    h = hashlib.sha256()
    for lag in (True, False):
        p = load_blade_element_params(overrides={"rotor": {"lag": {
            "enabled": lag, "damper_blowoff_ft_lb": 3000.0}}})
        for mode in (K.MODE_FREE, K.MODE_FROZEN, K.MODE_PRESCRIBED):
            P, seg, harm = K.pack(p, mode=mode, psi0=0.3)
            ny = K.n_state(N, lag)
            rng = np.random.default_rng(7)
            W, aux, dy = np.zeros(K.scratch_size(N)), np.zeros(K.NAUX), np.zeros(ny)
            bdd = rng.normal(size=2 * N)
            for c in range(40):
                y = rng.normal(size=ny) * 0.05
                y[0:3] = rng.normal(size=3) * 40.0
                y[9 + 2 * N] = 0.05
                uc = np.array([0.01, 0.15, -0.02, 0.1]) + rng.normal(size=4) * 0.01
                K.derivative(0.01 * c, y, uc, P, seg, harm, bdd, dy, aux, W)
                h.update(dy.tobytes())
                h.update(aux.tobytes())
        P, seg, harm = K.pack(p, mode=K.MODE_FREE, psi0=0.0)
        y = np.zeros(ny)
        y[9 + 2 * N], y[0], y[9:9 + N] = 0.06, 20.0, 0.05
        n = 200
        s, a, ys = np.zeros((n, ny)), np.zeros((n, K.NAUX)), np.zeros((n, ny))
        K.march_rev(0.0, y, np.array([0.0, 0.16, 0.0, 0.1]), 0.002, n, P, seg, harm, s, a, W,
                    ys)
        for arr in (s, a, ys):
            h.update(arr.tobytes())
    return h.hexdigest()


def test_rigid_kernel_unchanged():
    """The rigid kernel gives, to the bit, the numbers of the code before the elastic path
    (40 derivative calls on random states in each kernel mode, lag on and off, and a 200-step
    march). Mutation: any change of its arithmetic fails it (tried: the airfoil's cd2 term
    scaled by 1.0000001)."""
    assert _rigid_digest() == RIGID_DIGEST


def _plant_digest() -> str:
    """sha256 of 50 steps of the blade-element plant's truth samples (in process, open loop)."""
    from rsra_tools.runs.inproc import run_inproc
    from rsra_tools.runs.scenario import load_scenario
    run = run_inproc(load_scenario("hover_blade_element_open_loop"), n_steps=50, loop="python")
    return hashlib.sha256(np.ascontiguousarray(run.truth_samples).tobytes()).hexdigest()


def test_the_plant_does_not_depend_on_the_compile_path(tmp_path):
    """50 steps of the blade-element plant give the same bits from the kernels as cached at
    setup and from a cold compile in a fresh process with an empty numba cache. Mutation:
    ``fastmath=True`` back on the blade-element kernels fails it (measured: the truth samples
    then differ in the last bit between a cold compile and a cache load)."""
    import os
    import subprocess
    import sys
    code = ("import sys; sys.path.insert(0, {!r}); import test_elastic_blade as t; "
            "print(t._plant_digest())").format(str(Path(__file__).parent))
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba"))
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, timeout=600, check=True)
    assert out.stdout.strip().splitlines()[-1] == _plant_digest()


def test_elastic_block_without_modes_is_the_rigid_plant():
    """``elastic: {flap_modes: 0, lag_modes: 0}`` packs and marches exactly as the file without
    the block. Mutation: packing the modal block whenever the key is present fails it."""
    p0 = load_blade_element_params()
    p1 = load_blade_element_params(overrides={"elastic": {"flap_modes": 0, "lag_modes": 0,
                                                          "damping_ratio": 0.01}})
    P0, seg, harm = K.pack(p0)
    P1, _, _ = K.pack(p1)
    assert np.array_equal(P0, P1) and K.kernels_of(P1) is K
    assert K.state_size(p1) == K.n_state(N, True)
    with pytest.raises(ConfigError, match="elastic.lag_modes"):
        load_blade_element_params(overrides={"rotor": {"lag": {"enabled": False}},
                                             "elastic": {"flap_modes": 1, "lag_modes": 1,
                                                         "damping_ratio": 0.0}})


def test_zero_deflection_is_the_rigid_blade():
    """At zero modal deflection and rate the elastic kernel's quadrature of the rigid DOFs
    (generalised forces, coupling vectors to the fuselage, blade loads) equals the rigid
    kernel's closed-form integrals over the tapered blade (1e-9). Mutation: the lag direction
    without its cos(beta) (``a_ = se - w sb``) fails it."""
    pe = load_blade_element_params(overrides=ELASTIC)
    p0 = load_blade_element_params()
    Pe, seg, harm = K.pack(pe, mode=K.MODE_FREE, psi0=0.3)
    P0, _, _ = K.pack(p0, mode=K.MODE_FREE, psi0=0.3)
    rng = np.random.default_rng(3)
    y0 = rng.normal(size=K.state_size(p0)) * 0.05
    y0[0:3] = [30.0, 1.0, 2.0]
    y0[9 + 2 * N] = 0.05
    y = np.zeros(K.state_size(pe))
    y[:y0.size] = y0
    uc = np.array([0.01, 0.15, -0.02, 0.1])
    We, W0 = np.zeros(K.scratch_size_of(pe)), np.zeros(K.scratch_size_of(p0))
    K.kernels_of(Pe).derivative(0.1, y, uc, Pe, seg, harm, np.zeros(1), np.zeros(y.size),
                                np.zeros(K.NAUX), We)
    K.derivative(0.1, y0, uc, P0, seg, harm, np.zeros(1), np.zeros(y0.size), np.zeros(K.NAUX),
                 W0)
    E, nb = 3, 5
    bs, wo, o = 6 + nb * nb + 14 * nb, W_FIXED + 3 * E + 3 * nb, W_FIXED
    cvec = W0[o:o + 12 * N].reshape(2 * N, 6)
    Qf = W0[o + 12 * N:o + 14 * N]
    FM0 = np.hstack([W0[o + 16 * N:o + 19 * N].reshape(N, 3),
                     W0[o + 19 * N:o + 22 * N].reshape(N, 3)])
    for i in range(N):
        b = wo + i * bs
        QC = We[b + 6 + nb * nb:b + 6 + nb * nb + 7 * nb].reshape(nb, 7)
        for got, want in ((QC[0, 0], Qf[i]), (QC[1, 0], Qf[N + i]), (QC[0, 1:], cvec[i]),
                          (QC[1, 1:], cvec[N + i]), (We[b:b + 6], FM0[i])):
            np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9 * np.abs(want).max())


def _free_params(damping=0.0):
    p = load_blade_element_params(overrides={"elastic": {"flap_modes": 2, "lag_modes": 1,
                                                         "damping_ratio": damping},
                                             "rotor": {"lag": {"damper_ft_lb_s_rad": 0.0}}})
    P, seg, harm = K.pack(p, mode=K.MODE_FROZEN)
    for k in (_A, _CD0, _CD1, _CD2, _TW, _DYN, _G, _CZ):   # no aerodynamics, gravity, damper
        P[k] = 0.0
    return p, P, seg, harm


def _free_run(p, P, seg, harm, revs, per_rev, amp=1.0):
    ny = K.state_size(p)
    ie = 13 + 4 * N
    y = np.zeros(ny)
    y[9:9 + N] = 0.08 * amp                  # coning, flap and lag rates: Coriolis coupling
    y[9 + N:9 + 2 * N] = 0.3 * amp
    y[13 + 2 * N:13 + 3 * N] = 0.02 * amp
    y[13 + 3 * N:13 + 4 * N] = 0.2 * amp
    for c, a in enumerate((0.3, 0.1, 0.1)):   # ft of tip deflection
        y[ie + c * N:ie + (c + 1) * N] = a * amp
        y[ie + (3 + c) * N:ie + (4 + c) * N] = 5.0 * a * amp
    h = 2 * np.pi / p.omega / per_rev
    n = int(revs * per_rev)
    s, a, ys = np.zeros((n, ny)), np.zeros((n, K.NAUX)), np.zeros((n, ny))
    K.kernels_of(P).march_rev(0.0, y, np.zeros(4), h, n, P, seg, harm, s, a,
                              np.zeros(K.scratch_size_of(p)), ys)
    return ys, h


@pytest.fixture(scope="module")
def beams():
    p = load_blade_element_params(overrides=ELASTIC)
    st = load_blade_structure()
    fb, lb = blade_beams(p, st)
    return p, fb, lb, solve_modes(fb, p.omega, 3, st.n_elements), \
        solve_modes(lb, p.omega, 2, st.n_elements)


def test_free_decay_rings_at_the_rotating_frequencies(beams):
    """Fuselage held, no aerodynamics, gravity or dampers: the FFT peak of every modal
    coordinate (elastic flap 1, 2, lag 1) and of the rigid flap and lag in a 12-revolution
    free vibration is at the independent Rayleigh-Ritz rotating frequency within 2 % (found:
    0.01 %). The centrifugal stiffening is the kernel's own foreshortening kinematics, not the
    FE's tension. Mutation: the foreshortening gradient dropped from the modal directions
    (``g = 0.0`` in ``_point_motion``: no centrifugal stiffening of the bending) fails it."""
    p, fb, lb, _, _ = beams
    P, seg, harm = _free_params()[1:]
    ys, h = _free_run(p, P, seg, harm, revs=12, per_rev=256)
    rf = ritz_frequencies(fb, p.omega, 3) / (2 * np.pi)
    rl = ritz_frequencies(lb, p.omega, 2) / (2 * np.pi)
    ie = 13 + 4 * N
    n = ys.shape[0]
    f = np.fft.rfftfreq(64 * n, h)
    for col, want in ((ie, rf[1]), (ie + N, rf[2]), (ie + 2 * N, rl[1]), (9, rf[0]),
                      (13 + 2 * N, rl[0])):
        x = ys[:, col] - ys[:, col].mean()
        spec = np.abs(np.fft.rfft(x * np.hanning(n), 64 * n))
        lo = f > 0.5 * want
        got = f[lo][np.argmax(spec[lo])]
        assert abs(got / want - 1.0) < 0.02, (col, got, want)


def _jacobi(p, fb, lb, fm, lm, ys, nf=2, nz=1):
    """Jacobi integral of blade 1 [ft lb] along ys: kinetic energy relative to the rotor
    frame minus the centrifugal potential plus the strain energy, on a fine grid."""
    e = p.hinge_offset * p.radius
    nodes = fm.node_r_ft
    xg, wg = np.polynomial.legendre.leggauss(6)
    r = (0.5 * (xg[None, :] + 1) * np.diff(nodes)[:, None] + nodes[:-1, None]).ravel()
    wr = (0.5 * wg[None, :] * np.diff(nodes)[:, None]).ravel()
    m = fb.mass_at(r) * wr
    phi, dphi = shapes_at(fm, r)[1:1 + nf], shapes_at(fm, r, 1)[1:1 + nf]
    psi, dpsi = shapes_at(lm, r)[1:1 + nz], shapes_at(lm, r, 1)[1:1 + nz]
    d2f, d2l = shapes_at(fm, r, 2)[1:1 + nf], shapes_at(lm, r, 2)[1:1 + nz]
    eif, eil = fb.ei_at(r) * wr, lb.ei_at(r) * wr
    order = np.argsort(r)
    ie = 13 + 4 * N

    def position(x):
        be, ze, q, v_ = x[0], x[1], x[2:2 + nf], x[2 + nf:]
        w, v = q @ phi, v_ @ psi
        g = (q @ dphi) ** 2 + (v_ @ dpsi) ** 2
        u = np.zeros_like(r)
        gw = (g * wr)[order]
        u[order] = -0.5 * (np.cumsum(gw) - 0.5 * gw)     # 1/2 int w'^2 (midpoint-corrected)
        s = r - e + u
        eR = np.array([np.cos(ze), -np.sin(ze), 0.0])
        eT = np.array([np.sin(ze), np.cos(ze), 0.0])
        k = np.array([0.0, 0.0, 1.0])
        b = np.cos(be) * eR + np.sin(be) * k
        n = -np.sin(be) * eR + np.cos(be) * k
        return (e * np.array([1.0, 0, 0])[:, None] + s * b[:, None] + w * n[:, None]
                - v * eT[:, None]), w, v

    out = []
    for yk in ys:
        x = np.r_[yk[9], yk[13 + 2 * N], yk[ie:ie + nf * N:N], yk[ie + nf * N:ie + (nf + nz) * N:N]]
        xd = np.r_[yk[9 + N], yk[13 + 3 * N], yk[ie + 3 * N:ie + (3 + nf) * N:N],
                   yk[ie + (3 + nf) * N:ie + (3 + nf + nz) * N:N]]
        eps = 1e-6
        vel = (position(x + eps * xd)[0] - position(x - eps * xd)[0]) / (2 * eps)
        rho, _, _ = position(x)
        kin = 0.5 * np.sum(m * (vel ** 2).sum(axis=0))
        cen = -0.5 * p.omega ** 2 * np.sum(m * (rho[0] ** 2 + rho[1] ** 2))
        strain = 0.5 * np.sum(eif * (x[2:2 + nf] @ d2f) ** 2) + \
            0.5 * np.sum(eil * (x[2 + nf:] @ d2l) ** 2)
        out.append((kin + cen + strain, kin))
    return np.array(out)


def test_free_vibration_conserves_the_jacobi_integral(beams):
    """Without damping the Jacobi integral of each blade (rotor frame: kinetic energy minus
    the centrifugal potential plus the strain energy, computed here on a fine grid from the
    mode shapes) is constant to 2e-5 of the kinetic energy exchanged over a revolution (found: 1e-6) (the
    flap, lag and modal motions exchange energy through the centrifugal and Coriolis
    couplings). Mutations: the Coriolis term of the flap-bending rate dropped
    (``2.0 * wd * n1x`` ...) or the sign of an elastic mode shape flipped in the point
    directions J only (``sh = -P[...]``) fail it."""
    p, fb, lb, fm, lm = beams
    P, seg, harm = _free_params()[1:]
    ys, _ = _free_run(p, P, seg, harm, revs=1, per_rev=512)
    J = _jacobi(p, fb, lb, fm, lm, ys[::16])
    swing = np.ptp(J[:, 1])
    assert swing > 0.0
    assert np.ptp(J[:, 0]) < 2e-5 * swing, (np.ptp(J[:, 0]), swing)


def test_structural_damping_work_balance(beams):
    """With 2 % structural damping the Jacobi integral falls by the work of the modal damping
    forces ``int q_t^T C q_t dt``, ``C = 2 zeta omega_k M_k`` (frequencies and generalised
    masses of the beam solve), to 1 % of that work. Mutation: damping ``zeta omega M``
    instead of ``2 zeta omega M`` fails it."""
    p, fb, lb, fm, lm = beams
    p2, P, seg, harm = _free_params(damping=0.02)
    ys, h = _free_run(p2, P, seg, harm, revs=1, per_rev=512)
    J = _jacobi(p, fb, lb, fm, lm, ys[[0, -1]])
    ie = 13 + 4 * N
    c = 2 * 0.02 * np.r_[fm.frequency_rad_s[1:3] * fm.generalized_mass[1:3],
                         lm.frequency_rad_s[1] * lm.generalized_mass[1]]
    qd = ys[:, ie + 3 * N:ie + 6 * N:N]
    power = (qd ** 2 * c).sum(axis=1)
    work = np.sum(0.5 * (power[1:] + power[:-1])) * h
    assert work > 0.0
    assert abs((J[0, 0] - J[-1, 0]) - work) < 0.01 * work, (J[0, 0] - J[-1, 0], work)


def test_linearisation_names_the_kernel_modal_slots():
    """The linearisation's state names and rotating layout put every modal coordinate and
    rate where the elastic kernel reads them: with mode c of blade i at ``1 + c + 10 i`` and
    its rate at ``-(1 + c + 10 i)``, the slot named ``w{c}_{i}`` / ``v{c}_{i}`` holds that
    value, and the layout's extra groups are those slots in blade order. Mutation: the rate
    block before the coordinate block in ``blade_element_state_names`` fails it."""
    from rsra_sim.linearise import blade_element_layout, blade_element_state_names
    p = load_blade_element_params(overrides=ELASTIC)
    names = blade_element_state_names(N, True, 2, 1)
    assert len(names) == K.state_size(p)
    ie, E = 13 + 4 * N, 3
    y = np.zeros(K.state_size(p))
    for c in range(E):
        for i in range(N):
            y[ie + c * N + i] = 1 + c + 10 * i
            y[ie + E * N + c * N + i] = -(1 + c + 10 * i)
    for c, pre in enumerate(("w1", "w2", "v1")):
        for i in range(N):
            assert y[names.index(f"{pre}_{i + 1}")] == 1 + c + 10 * i
            assert y[names.index(f"{pre}_dot_{i + 1}")] == -(1 + c + 10 * i)
    lay = blade_element_layout(N, True, 2, 1)
    assert [g[2] for g in lay.groups()] == ["beta", "zeta", "w1", "w2", "v1"]
    for c, (ai, ri, _) in enumerate(lay.groups()[2:]):
        assert [y[k] for k in ai] == [1 + c + 10 * i for i in range(N)]
        assert [y[k] for k in ri] == [-(1 + c + 10 * i) for i in range(N)]
