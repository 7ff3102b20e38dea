"""ROS 2 launch file: the rsra-hil node graph with the same parameters as ``rsra run``.

On a real ROS 2 install (launch is not installable from the PyPI wheels, so
``rsra run`` is this project's own launcher; both start the same executables):

    ros2 launch rsra_bringup rsra_hover.launch.py
    ros2 launch rsra_bringup rsra_hover.launch.py params_file:=runs/hover/params.yaml
    ros2 launch rsra_bringup rsra_hover.launch.py duration_s:=10 bag_dir:=runs/launch-hover
    ros2 launch rsra_bringup rsra_hover.launch.py record:=false duration_s:=5
    ros2 launch rsra_bringup rsra_hover.launch.py live:=true live_port:=8765
    sudo ros2 launch rsra_bringup rsra_hover.launch.py hil:=netns duration_s:=5

``params_file`` defaults to the shipped ``share/rsra_bringup/config/params/rsra.yaml``
(the paper's hover case, run until stopped: ``duration_s:=S`` gives a finite run);
``rsra run`` writes a complete one per run (``<run>/params.yaml``). ``record:=false``
leaves the recorder out. ``live:=true`` adds the live view (Foxglove WebSocket on
``live_host:live_port``, default 127.0.0.1:8765, dashboard page on the next port): hosted by
the recorder, which feeds it the messages it records (no extra DDS reader), or with
``record:=false`` the ``rsra_live live_node``, which subscribes best-effort; the simulator
never waits for it. The simulator owns time (/clock) and every node runs on sim time.

The launch ends when the simulator exits (its ``duration_s`` reached, divergence, or
an error): the other nodes then get SIGINT, and the recorder finalizes the bag. With
``record:=true`` the simulator does not start step 0 before the recorder is subscribed
to every topic the simulator publishes (``wait_for_subscribers``), and before it exits
it waits (bounded) until the recorder acknowledged everything. ``ros2 launch`` exits 0
when the simulator finished (or was interrupted) cleanly and 1 when it failed (bad
parameter, divergence, peers not found, killed): launch itself ignores its processes'
exit codes, so the handler raises, which launch logs and turns into exit code 1.

``hil:=netns`` (root: CAP_NET_ADMIN) runs the rig (simulator, recorder) and the flight
computer (SAS, controller) in two network namespaces joined by a veth pair, DDS over UDP
only, as ``rsra run --hil netns`` does (rsra_tools.runs.netns); the namespaces are removed
when the launch shuts down, or by their reaper if it is killed. With ``live:=true`` the
live view's two ports are forwarded from ``live_host`` on the host into the rig's
namespace (rsra_tools.runs.forward), so its URLs work from the host.
"""
import os

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler
from launch.event_handlers import OnProcessExit, OnShutdown
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

from rsra_common import interfaces
from rsra_common.node_common import EXIT_DIVERGED, EXIT_PARAM, EXIT_STARTUP
from rsra_tools.runs.orchestrate import one_host_env

PEERS = (  # (package, executable, node name), started before the simulator
    ("rsra_tool_nodes", "recorder", "rsra_recorder"),
    ("vibration_controller", "controller_node", "vibration_controller"),
    ("rsra_sim", "sas_node", "rsra_sas"),
)
#: With the recorder: matched-subscriber counts the simulator waits for before step 0
#: (recorder + controller on the sensor topics, recorder + SAS on the fuselage state).
#: A params_file's own wait_for_subscribers is replaced by this list when record:=true.
WAIT_WITH_RECORDER = [f"{interfaces.ACCEL}:2", f"{interfaces.ROTOR_STATE}:2", f"{interfaces.FUSELAGE_STATE}:2",
                      f"{interfaces.CMD_APPLIED}:1", f"{interfaces.SIM_STATUS}:1", f"{interfaces.CLOCK}:1"]
#: The recorder in turn subscribes to those topics only once it has matched the SAS's and
#: the controller's publishers (else a slow discovery could leave their topics out).
RECORDER_WAITS_FOR = [f"{interfaces.CMD_SAS}:1", f"{interfaces.CMD_VIBRATION}:1", f"{interfaces.CONTROLLER_STATUS}:1"]


#: The simulator's exit codes, for the error ros2 launch reports.
SIM_EXIT = {EXIT_PARAM: "bad parameter", EXIT_DIVERGED: "diverged",
            EXIT_STARTUP: "peers not found within startup_timeout_s"}


#: The flight computer's nodes under hil:=netns; the others are on the rig.
FLIGHT_COMPUTER = ("vibration_controller", "rsra_sas")


def _hil_netns(bag_dir: str, live=None):
    """hil:=netns: the two namespaces, their reaper and the UDP-only profile; with
    ``live=(host, port)`` the live view's two ports forwarded from the host into the rig
    (rsra_tools.runs.forward, as ``rsra run --live --hil netns``).

    Returns ``(prefix_of(node name) -> str, additional_env, shutdown handler action)``.
    """
    import tempfile
    from pathlib import Path
    from rsra_common.paths import config_dir
    from rsra_tools.runs import netns
    link = netns.create()       # NetnsUnavailable names the reason (no CAP_NET_ADMIN ...)
    reaper = netns.start_reaper(link)
    prof_dir = Path(bag_dir).parent if bag_dir else Path(tempfile.mkdtemp(prefix="rsra-hil-"))
    prof_dir.mkdir(parents=True, exist_ok=True)
    prof = netns.write_profile(link, Path(config_dir()) / netns.PROFILE_TEMPLATE,
                               prof_dir / "fastdds_profile.xml")
    env = {"FASTDDS_DEFAULT_PROFILES_FILE": str(prof), "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}
    fwd = None
    if live is not None:
        from rsra_tools.runs import forward
        host, port = live
        try:
            fwd = forward.start(host, {port: port, port + 1: port + 1},
                                prof_dir / "live_forward.log", netns=link.rig_ns)
        except BaseException:
            link.remove()
            reaper.terminate()
            raise

    def remove(event, context):
        if fwd is not None:
            fwd.stop()
        link.remove()
        reaper.terminate()

    def prefix(name: str) -> str:
        return " ".join(link.exec_prefix("fc" if name in FLIGHT_COMPUTER else "rig"))
    return prefix, env, RegisterEventHandler(OnShutdown(on_shutdown=remove))


class SimulatorFailed(RuntimeError):
    """The simulator exited non-zero: ros2 launch then exits 1 (and stops the others)."""


def _on_sim_exit(event, context):
    """Shut the launch down with the simulator; fail it if the simulator failed."""
    rc = event.returncode
    if rc != 0:
        why = SIM_EXIT.get(rc, f"killed by signal {-rc}" if rc < 0 else "error")
        raise SimulatorFailed(f"the simulator exited with code {rc} ({why})")
    return [EmitEvent(event=Shutdown(reason="the simulator exited"))]


def _graph(context):
    """The nodes, with the launch arguments applied (evaluated once, at launch time)."""
    params = LaunchConfiguration("params_file").perform(context)
    record = LaunchConfiguration("record").perform(context).lower() in ("true", "1", "yes")
    duration = LaunchConfiguration("duration_s").perform(context).strip()
    bag_dir = LaunchConfiguration("bag_dir").perform(context).strip()
    live_on = LaunchConfiguration("live").perform(context).lower() in ("true", "1", "yes")
    hil = LaunchConfiguration("hil").perform(context).strip()
    if hil not in ("none", "netns"):
        raise ValueError(f"hil: unknown mode {hil!r} (none or netns)")
    place = {}
    actions = []
    if hil == "netns":
        prefix, env, on_shutdown = _hil_netns(bag_dir, (
            LaunchConfiguration("live_host").perform(context),
            int(LaunchConfiguration("live_port").perform(context))) if live_on else None)
        actions.append(on_shutdown)
        place = {"prefix": prefix, "env": env}
    else:
        # one host: the shipped one-host Fast DDS profile, as `rsra run` sets it (the writers'
        # heartbeat at 100 ms, so the simulator's end-of-run acknowledgement wait is short)
        place = {"env": one_host_env(os.environ)}
    sim_over = {}
    if duration:
        sim_over["duration_s"] = float(duration)
    if record:
        sim_over["wait_for_subscribers"] = list(WAIT_WITH_RECORDER)
    live = {}
    if live_on:     # on the rig's side under hil:=netns (it watches the rig's topics)
        # under hil:=netns the rig's loopback; the forwarder listens on live_host
        live = {"host": "127.0.0.1" if hil == "netns"
                else LaunchConfiguration("live_host").perform(context),
                "port": int(LaunchConfiguration("live_port").perform(context))}
        if duration:
            live["duration_s"] = float(duration)
        if not record:      # no recorder to host it: the live node subscribes on its own
            actions.append(Node(package="rsra_live", executable="live_node", name="rsra_live",
                                output="screen", parameters=[params, live],
                                **_placed(place, "rsra_live")))
    for pkg, exe, name in PEERS:
        if exe == "recorder" and not record:
            continue
        if exe == "recorder":
            # live:=true: the recorder hosts the live view (rsra_live.attach.PipedLive), fed
            # the messages it records, so the view adds no DDS reader to the graph
            extra = [{"wait_for_publishers": RECORDER_WAITS_FOR,
                      **({"bag_dir": bag_dir} if bag_dir else {}),
                      **{f"live.{k}": v for k, v in live.items()}}]
        else:
            # the peers answer no step before their command topic has matched the simulator
            # and the recorder (DDS matches each side on its own); without a recorder, none
            extra = [{"command_subscribers": 2 if record else 0}]
        actions.append(Node(package=pkg, executable=exe, name=name, output="screen",
                            parameters=[params, *extra], **_placed(place, name)))
    sim = Node(package="rsra_sim", executable="sim_node", name="rsra_simulator",
               output="screen", parameters=[params, sim_over] if sim_over else [params],
               **_placed(place, "rsra_simulator"))
    actions.append(sim)
    # The launch ends with the simulator; Shutdown sends SIGINT to the others (the recorder
    # then finalizes the bag).
    actions.append(RegisterEventHandler(OnProcessExit(target_action=sim, on_exit=_on_sim_exit)))
    return actions


def _placed(place: dict, name: str) -> dict:
    """Node keyword arguments that put ``name`` on its host (hil:=netns), else none."""
    if not place:
        return {}
    placed = {"additional_env": place["env"]} if place["env"] else {}
    if "prefix" in place:
        placed["prefix"] = place["prefix"](name)
    return placed


def generate_launch_description():
    default_params = PathJoinSubstitution(
        [FindPackageShare("rsra_bringup"), "config", "params", "rsra.yaml"])
    return LaunchDescription([
        DeclareLaunchArgument("params_file", default_value=default_params,
                              description="ROS 2 parameters file (rsra run writes one per run)"),
        DeclareLaunchArgument("record", default_value="true", description="start the recorder"),
        DeclareLaunchArgument("duration_s", default_value="",
                              description="simulated duration [s] (default: the params file's; "
                                          "0 = until stopped)"),
        DeclareLaunchArgument("bag_dir", default_value="",
                              description="recorder output directory (default: the params "
                                          "file's, or runs/<time>)"),
        DeclareLaunchArgument("live", default_value="false",
                              description="start the live view node (Foxglove WebSocket)"),
        DeclareLaunchArgument("live_port", default_value="8765",
                              description="live view WebSocket port (dashboard: the next)"),
        DeclareLaunchArgument("live_host", default_value="127.0.0.1",
                              description="live view bind address (others open it deliberately)"),
        DeclareLaunchArgument("hil", default_value="none",
                              description="none | netns: rig and flight computer in two "
                                          "network namespaces, DDS over UDP (root)"),
        OpaqueFunction(function=_graph),
    ])
