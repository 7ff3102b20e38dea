"""One step of an in-process run as the ROS messages the node graph would publish (CDR).

The live view of ``rsra run --inproc --live`` streams these for the newest step; the
message contents are those :func:`rsra_tools.runs.inproc.write_bag` records for the step.
"""
from __future__ import annotations

from rsra_common import interfaces

__all__ = ["StepFrames"]


class StepFrames:
    """Serializes step ``k`` of a :class:`~rsra_tools.runs.inproc.RunArrays` to ``(topic, cdr)``."""

    def __init__(self, run):
        from rsra_tools.bag.typestore import repo_typestore
        self.run = run
        self.store = repo_typestore()
        self.T = self.store.types

    def frame(self, k: int) -> list:
        """Step ``k`` of the run as the ``(topic, cdr)`` messages the node graph would publish.

        Parameters
        ----------
        k : int
            Step index (< ``run.steps``), stamped ``k * period_ns``.

        Returns
        -------
        list of (str, bytes)
            Accel, fuselage and rotor state, [SAS command], [vibration command and controller
            status], applied command, [truth]: the bracketed ones when the run has them.
        """
        run, T, ser = self.run, self.T, self.store.serialize_cdr
        ts = k * run.period_ns
        stamp = T["builtin_interfaces/msg/Time"](sec=ts // 1_000_000_000, nanosec=ts % 1_000_000_000)

        def hdr(frame_id):
            return T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame_id)

        a, f = run.accel[k], run.fuselage[k]
        out = [(interfaces.ACCEL, T[interfaces.TOPICS[interfaces.ACCEL]](
            header=hdr(run.frame_id), step=k, **dict(zip(interfaces.ACCEL_FIELDS, map(float, a))))),
            (interfaces.FUSELAGE_STATE, T[interfaces.TOPICS[interfaces.FUSELAGE_STATE]](
                header=hdr("body"), step=k, **dict(zip(interfaces.FUSELAGE_FIELDS, map(float, f))))),
            (interfaces.ROTOR_STATE, T[interfaces.TOPICS[interfaces.ROTOR_STATE]](
                header=hdr("rotor"), step=k, azimuth=float(run.azimuth[k]),
                omega=float(run.omega[k]), n_blades=run.n_blades,
                blade_flap=run.blade_flap[k].copy(), blade_flap_rate=run.blade_flap_rate[k].copy(),
                mbc=run.mbc[k].copy(), mbc_rate=run.mbc_rate[k].copy()))]

        def cmd(source, u, flags=(False, False, False)):
            return T[interfaces.TOPICS[interfaces.CMD_APPLIED]](
                header=hdr("swashplate"), step=k, source=source,
                **dict(zip(interfaces.COMMAND_FIELDS, map(float, u))), saturated=bool(flags[0]),
                rate_limited=bool(flags[1]), stale_hold=bool(flags[2]))
        if run.sas is not None:
            out.append((interfaces.CMD_SAS, cmd("sas", run.sas[k])))
        if run.vibration is not None:
            fl = run.vib_flags[k]
            out.append((interfaces.CMD_VIBRATION, cmd("vibration_controller", run.vibration[k], fl)))
            out.append((interfaces.CONTROLLER_STATUS, T[interfaces.TOPICS[interfaces.CONTROLLER_STATUS]](
                header=hdr(""), step=k, mode=run.mode, enabled=bool(run.vib_switched_on[k]),
                fade=float(run.vib_fade[k]), filter_names=list(run.filter_names),
                filter_states=run.vib_filters[k].copy(), saturated=bool(fl[0]),
                rate_limited=bool(fl[1]), stale=bool(fl[2]), nonfinite_input=False,
                stale_events=0, nonfinite_events=0, compute_time_us=0.0)))
        out.append((interfaces.CMD_APPLIED, cmd("applied", run.applied[k], run.applied_flags[k])))
        if run.truth_samples is not None:
            s = run.truth_samples[k]
            out.append((interfaces.TRUTH, T[interfaces.TRUTH_TYPE](
                header=hdr(run.frame_id), step=k, sample_period_s=run.period_ns * 1e-9 / s.shape[0],
                points=s.shape[0], **{ax: s[:, i].copy() for i, ax in enumerate(interfaces.ACCEL_FIELDS)},
                mean=run.truth_mean[k].copy(), velocity=run.truth_velocity[k].copy())))
        return [(topic, bytes(ser(m, interfaces.TOPICS[topic]))) for topic, m in out]
