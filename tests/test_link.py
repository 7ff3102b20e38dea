"""The command path (rsra_sim.link): the link model against hand-computed schedules, the
held command under loss, the command age, the N/rev advance of a missed command, the
configuration's refusals, and the core applying what the link delivers."""
from pathlib import Path
import math

import numpy as np
import pytest

from rsra_common.config import ConfigError, deep_merge, load_yaml
from rsra_common.model import load_model
from rsra_sim.actuation import Actuation, ActuationSpec
from rsra_sim.link import (CommandAge, CommandPath, HeldPredictor, LinkModel, LinkSpec,
                           link_uniform)
from rsra_sim.settings import load_simulator_settings
from rsra_sim.simulation import SimulatorCore

REPO = Path(__file__).resolve().parents[1]
CFG = REPO / "config" / "simulator.yaml"
DT = 0.002
VC = "vibration_controller"


def _draws(table):
    """Uniform draws from a table {(k, stream): value}; 0.5 elsewhere (no loss when loss < .5)."""
    return lambda source, k, stream: table.get((k, stream), 0.5 if stream == 0 else 0.0)


def _schedule(link, n, source=VC):
    """Send command k (value k) at step k, receive at step k: the step each is applied."""
    out = []
    for j in range(n):
        link.send(source, j, [float(j)], now=j)
        got = link.receive(source, j)
        out.append(None if got is None else got[0])
    return out


@pytest.mark.parametrize("latency_ms, expected", [
    (0.0, [0, 1, 2, 3, 4, 5]),
    (1.9, [0, 1, 2, 3, 4, 5]),        # arrives before the step's end: on time
    (2.0, [None, 0, 1, 2, 3, 4]),     # exactly one period: the next step
    (3.0, [None, 0, 1, 2, 3, 4]),
    (4.0, [None, None, 0, 1, 2, 3]),
    (10.0, [None] * 5 + [0]),
])
def test_fixed_latency_schedule(latency_ms, expected):
    link = LinkModel(LinkSpec(latency_s=latency_ms * 1e-3), DT)
    assert _schedule(link, 6) == expected


def test_jitter_in_order_and_newest_wins():
    # jitter 4 ms, draws 0.9, 0.1, 0.6, 0.2, 0.1: delays 3.6, 0.4, 2.4, 0.8, 0.4 ms ->
    # raw due steps 1, 1, 3, 3, 4; command 1 arrives with 0 at step 1 and wins; nothing
    # new at step 2 (the last is held); 2 and 3 both due at 3: 3 wins; 4 at 4.
    u = {(0, 1): 0.9, (1, 1): 0.1, (2, 1): 0.6, (3, 1): 0.2, (4, 1): 0.1}
    link = LinkModel(LinkSpec(jitter_s=0.004), DT, uniform=_draws(u))
    assert _schedule(link, 5) == [None, 1, None, 3, 4]


def test_in_order_a_later_command_never_overtakes():
    # latency 0, jitter 10 ms: command 0 draws 0.99 (9.9 ms: due 4), command 1 draws 0
    # (due 1 on its own): in order it waits for command 0, both due at 4, 1 wins.
    u = {(0, 1): 0.99, (1, 1): 0.0, (2, 1): 0.0, (3, 1): 0.0, (4, 1): 0.0}
    link = LinkModel(LinkSpec(jitter_s=0.010), DT, uniform=_draws(u))
    link.send(VC, 0, [0.0], now=0)
    assert link.due_step(VC, 1) == 4            # held behind command 0, not 1 on its own
    link.reset()
    assert _schedule(link, 6) == [None, None, None, None, 4, 5]


def test_loss_leaves_the_last_command_held():
    # loss 0.3; command 2 draws 0.1 < 0.3 (lost), 3 draws 0.2 (lost), the others 0.5
    spec = LinkSpec(loss=0.3)
    path = CommandPath(spec, DT)
    path.link._uniform = _draws({(2, 0): 0.1, (3, 0): 0.2})
    act = Actuation(ActuationSpec(sources=(VC,), authority_rad=(1, 1, 1, 1),
                                  rate_limit_rad_s=(1e3,) * 4, stale_after_steps=5), DT)
    applied = []
    for j in range(6):
        cmd = np.full(4, 0.01 * (j + 1))
        applied.append(act.mix(j, path.deliver(j, {VC: cmd}))[0])
    assert applied == pytest.approx([0.01, 0.02, 0.02, 0.02, 0.05, 0.06])
    assert path.link.lost == 2 and path.link.sent == 6
    assert path.age.counts == [4, 1, 1]     # steps 2 and 3 applied command 1: ages 1 and 2
    assert act.sources[VC].stale_events == 0


def test_realtime_arrival_offset_adds_to_the_delay():
    # a command arriving 1.5 ms after its tick with 1 ms of link latency: 2.5 ms, one step
    link = LinkModel(LinkSpec(latency_s=0.001), DT)
    assert link.due_step(VC, 10, offset_s=0.0015) == 11
    assert link.due_step(VC, 10, offset_s=0.0005) == 10
    # never due before the step being applied
    link.send(VC, 3, [1.0], offset_s=0.0, now=7)
    assert link.receive(VC, 6) is None and link.receive(VC, 7)[0] == 3


def test_draws_are_a_function_of_seed_source_and_step():
    a = [link_uniform(7, VC, k, 1) for k in range(200)]
    b = [link_uniform(7, VC, k, 1) for k in reversed(range(200))][::-1]
    assert a == b                                           # order-independent
    assert a != [link_uniform(8, VC, k, 1) for k in range(200)]
    assert a != [link_uniform(7, "sas", k, 1) for k in range(200)]
    assert a != [link_uniform(7, VC, k, 0) for k in range(200)]   # loss and jitter streams


def test_loss_rate_and_jitter_distribution():
    n = 40000
    link = LinkModel(LinkSpec(jitter_s=0.002, loss=0.2, seed=3), DT)
    for k in range(n):
        link.send(VC, k, [0.0])
    sigma = math.sqrt(0.2 * 0.8 / n)
    assert abs(link.lost / n - 0.2) < 4 * sigma
    u = np.array([link_uniform(3, VC, k, 1) for k in range(n)])
    assert abs(u.mean() - 0.5) < 4 * math.sqrt(1 / 12 / n)
    assert u.min() >= 0.0 and u.max() < 1.0
    # jitter 2 ms at a 2-ms step: a fraction U >= 1 - offset... here half of them a step late
    link2 = LinkModel(LinkSpec(latency_s=0.001, jitter_s=0.002, seed=3), DT)
    late = sum(link2.due_step(VC, k) - k for k in range(0, n, 2) if link2.due_step(VC, k) > k)
    assert abs(late / (n / 2) - 0.5) < 0.02                  # 1 + 2U ms >= 2 ms when U >= 0.5


def test_command_age_counts():
    age = CommandAge()
    assert age.count(0) == -1 and age.counts == [0, 0, 0]   # nothing delivered yet
    age.delivered("sas", 1)
    age.delivered(VC, 1)
    assert age.count(1) == 0
    age.delivered("sas", 2)                                 # VC missed step 2
    assert age.count(2) == 1
    assert age.count(3) == 2 and age.count(4) == 3
    age.delivered(VC, 5)
    age.delivered("sas", 5)
    assert age.count(5) == 0
    assert age.counts == [2, 1, 2]


def test_missed_command_nrev_phase_advanced():
    w = 5 * 21.94                      # 5/rev [rad/s]
    p = HeldPredictor(w, DT, max_steps=3, tau_s=0.2)
    rng = np.random.default_rng(1)

    def nrev(j):                       # the closed form of the N/rev part
        return 0.01 * math.cos(w * j * DT) - 0.004 * math.sin(w * j * DT)
    noise = 1e-4 * rng.standard_normal(2000)
    for j in range(2000):              # 4 s: 20 tau
        p.delivered(VC, [0.003 + nrev(j) + noise[j]], j)
    amp = math.hypot(0.01, 0.004)
    for m in (1, 2, 3):
        got = p.predict(VC, 1999 + m)[0]
        # the held command (with its noise) plus the N/rev part's change, to 2 % of that
        # change (the demodulator's ripple 6e-4 and the noise it passes)
        want = 0.003 + noise[1999] + nrev(1999 + m)
        assert abs(got - want) < 0.02 * abs(nrev(1999 + m) - nrev(1999))
        # the hold is off by the whole phase step
        assert abs((0.003 + noise[1999] + nrev(1999)) - want) > 0.1 * amp
    assert p.predict(VC, 2003) is None  # at most max_steps, then held
    cold = HeldPredictor(w, DT, max_steps=3, tau_s=0.2)
    cold.delivered(VC, [1.0], 0)
    assert cold.predict(VC, 1) is None  # not warmed up: held


@pytest.mark.parametrize("override, field", [
    ({"latency_s": -0.001}, "actuation.link.latency_s"),
    ({"jitter_s": -1e-4}, "actuation.link.jitter_s"),
    ({"loss": 1.0}, "actuation.link.loss"),
    ({"loss": -0.1}, "actuation.link.loss"),
    ({"seed": -1}, "actuation.link.seed"),
    ({"delay": 0.0}, "actuation.link"),
])
def test_bad_link_refused_by_name(override, field):
    with pytest.raises(ConfigError) as exc:
        load_simulator_settings(CFG, {"actuation": {"link": override}})
    assert exc.value.field.startswith(field)


def test_bad_missed_command_refused():
    with pytest.raises(ConfigError, match="actuation.missed_command"):
        load_simulator_settings(CFG, {"actuation": {"missed_command": "guess"}})
    for bad in (-1, 1001, 2.5):
        with pytest.raises(ConfigError, match="actuation.advance_nrev_max_steps"):
            load_simulator_settings(CFG, {"actuation": {"advance_nrev_max_steps": bad}})


def test_advanced_for_its_own_horizon_then_stale():
    # advance_nrev_max_steps: the vibration controller's command is advanced for that many
    # missed steps (the SAS's goes stale after stale_after_steps as before)
    w = 5 * 21.94
    act = Actuation(ActuationSpec(sources=("sas", VC), authority_rad=(1, 1, 1, 1),
                                  rate_limit_rad_s=(1e3,) * 4, stale_after_steps=5,
                                  missed_command="advance_nrev", advance_nrev_max_steps=25),
                    DT, omega_nrev_rad_s=w)
    for j in range(1000):
        act.mix(j, {VC: np.full(4, 0.01 * math.cos(w * j * DT)), "sas": np.full(4, 1e-3)})
    for j in range(1000, 1025):
        act.mix(j, {})
        assert act.u[0] == pytest.approx(1e-3 * act.decay ** max(0, j - 1004)
                                         + 0.01 * math.cos(w * j * DT), abs=3e-4), j
    assert (act.sources["sas"].stale_events, act.sources[VC].stale_events) == (1, 0)
    act.mix(1025, {})
    assert act.sources[VC].stale_events == 1


def test_core_applies_the_delayed_command():
    model, _ = load_model(REPO / "config" / "rsra_hover_model.yaml")
    ideal = load_yaml(REPO / "config" / "scenarios" / "hover_ideal_sensors.yaml")["simulator"]
    st = load_simulator_settings(CFG, deep_merge(ideal, {
        "sas": {"enabled": False},
        "actuation": {"link": {"latency_s": 0.0041}, "sources": [VC]}}))
    core = SimulatorCore(model, st, seed=0)
    src = core.actuation.sources[VC]
    held = []
    for k in range(8):
        core.sensors(k)
        core.apply(k, {VC: np.full(4, 1e-4 * (k + 1))})
        held.append(src.value_l[0])
    # 4.1 ms = 2.05 steps: command k applied from step k + 2; nothing before step 2
    assert held == pytest.approx([0, 0] + [1e-4 * (k - 1) for k in range(2, 8)])
    assert core.command_path.age.counts == [0, 0, 6]


def test_pipeline_absorbs_one_period_of_lateness():
    # pipeline 1: the command answering k is applied from k + 1, whether it arrived 0.1 ms
    # or 3.9 ms after tick k (the tick applying step k + 1 comes 2 periods after tick k);
    # 4.1 ms late, it misses that tick too
    link = LinkModel(LinkSpec(), DT, min_steps=1)
    assert [link.due_step(VC, 10, off) for off in (0.0, 0.0001, 0.0019, 0.0039, 0.0041)] \
        == [11, 11, 11, 11, 12]
    plain = LinkModel(LinkSpec(), DT)
    assert [plain.due_step(VC, 10, off) for off in (0.0, 0.0019, 0.0021)] == [10, 10, 11]
    path = CommandPath(None, DT, pipeline_steps=1)
    seen = [path.deliver(j, {VC: np.array([float(j)])}).get(VC) for j in range(4)]
    assert seen[0] is None and [float(v[0]) for v in seen[1:]] == [0.0, 1.0, 2.0]
    assert path.age.counts == [3, 0, 0]     # one step old, as scheduled: on time


def test_mixer_advances_missed_commands_then_goes_stale():
    w = 5 * 21.94
    spec = ActuationSpec(sources=(VC,), authority_rad=(1, 1, 1, 1), rate_limit_rad_s=(1e3,) * 4,
                         stale_after_steps=5, missed_command="advance_nrev")
    act = Actuation(spec, DT, omega_nrev_rad_s=w)
    hold = Actuation(ActuationSpec(sources=(VC,), authority_rad=(1, 1, 1, 1),
                                   rate_limit_rad_s=(1e3,) * 4, stale_after_steps=5), DT)

    def u(j):
        return np.full(4, 0.002 + 0.01 * math.cos(w * j * DT + 0.4))
    n = 2000
    for j in range(n):
        act.mix(j, {VC: u(j)})
        hold.mix(j, {VC: u(j)})
    last = u(n - 1)[0]
    for j in range(n, n + 5):                  # five missed steps: advanced, not stale
        a = act.mix(j, {})[0]
        assert a == pytest.approx(u(j)[0], abs=0.02 * abs(u(j)[0] - last))
        assert hold.mix(j, {})[0] == pytest.approx(last, abs=1e-15)
    assert act.sources[VC].stale_events == 0
    # the sixth: stale, the advanced command fading (its N/rev part still moving on in
    # phase); the hold fades a frozen instant of the oscillation, a DC pulse instead
    for m in range(1, 11):
        j = n + 4 + m
        a = act.mix(j, {})[0]
        want = act.decay ** m * u(j)[0]
        assert a == pytest.approx(want, abs=0.02 * 0.01), m
        assert abs(act.decay ** m * last - want) > 1e-4 or m == 1
    assert act.sources[VC].stale_events == 1
    assert act.predictor.predicted == 5
    # a command again: applied as it is, the fade over
    assert act.mix(n + 15, {VC: u(n + 15)})[0] == pytest.approx(u(n + 15)[0], abs=1e-15)


def test_late_command_moved_on_by_the_steps_it_is_late():
    # a stalled controller's backlog: the command answering step k reaches the mixer at
    # step j > k + 1 (pipeline 1); under advance_nrev its N/rev part is moved on by the
    # j - (k + 1) steps it is late, so it lands in phase (the hold applies it as it is)
    w = 5 * 21.94

    def u(k):                         # the command answering step k (meant for k + 1)
        return np.full(4, 0.002 + 0.01 * math.cos(w * (k + 1) * DT + 0.4))
    spec = dict(sources=(VC,), authority_rad=(1, 1, 1, 1), rate_limit_rad_s=(1e3,) * 4,
                stale_after_steps=5, pipeline_steps=1)
    out = {}
    for mode in ("advance_nrev", "hold"):
        act = Actuation(ActuationSpec(missed_command=mode, **spec), DT, omega_nrev_rad_s=w)
        path = CommandPath(None, DT, pipeline_steps=1)
        n = 2000
        for j in range(n):
            act.mix(j, path.deliver(j, {VC: u(j)}, {VC: j}), path.meant)
        # steps n .. n+2 get nothing; at n+3 the answer to step n-1+1 = n arrives (late by
        # n+3 - (n+1) = 2 steps), at n+4 the one to n+3 (on time)
        for j in range(n, n + 3):
            act.mix(j, path.deliver(j, {}), path.meant)
        late = act.mix(n + 3, path.deliver(n + 3, {VC: u(n)}, {VC: n}), path.meant)[0]
        assert path.meant == {VC: n + 1}
        on_time = act.mix(n + 4, path.deliver(n + 4, {VC: u(n + 3)}, {VC: n + 3}),
                          path.meant)[0]
        out[mode] = (late, on_time)
    want = u(n + 2)[0]                 # what step n + 3 was meant to apply
    assert out["advance_nrev"][0] == pytest.approx(want, abs=0.02 * 0.01)
    assert abs(out["hold"][0] - want) > 0.05 * 0.01     # the hold: two steps out of phase
    assert out["advance_nrev"][1] == pytest.approx(u(n + 3)[0], abs=1e-15)


def test_command_path_meant_for_the_scheduled_step():
    # the step a delivered command was meant for: its step + the fixed delay (pipeline or
    # the link's latency, the one the design compensates), never after the step applying it
    path = CommandPath(LinkSpec(latency_s=0.0041), DT, pipeline_steps=1)
    assert path.schedule_steps == 2
    for j in range(3):
        path.deliver(j, {VC: np.zeros(4)}, {VC: j})
    assert path.meant == {VC: 2}       # command 0, due at step 2: on schedule
    plain = CommandPath(None, DT)
    plain.deliver(7, {VC: np.zeros(4)}, {VC: 4})
    assert plain.meant == {VC: 4}      # answering step 4, applied at 7: 3 steps late
