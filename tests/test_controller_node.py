"""The controller node's parameters: start-up refusals and validated run-time changes."""
import json
import os
import time

import pytest

import rosproc
from conftest import REPO

EXE = str(rosproc.INSTALL / "vibration_controller" / "lib" / "vibration_controller" / "controller_node")


def _ros_args(**params):
    args = ["--ros-args"]
    for k, v in params.items():
        args += ["-p", f"{k}:={v}"]
    return args


def test_mismatched_gains_file_refused_naming_the_field(tmp_path):
    from vibration_controller.design import design_from_file
    from vibration_controller.gains import Gains
    g = Gains.from_design(design_from_file(REPO / "config" / "rsra_hover_model.yaml"))
    d = g.to_dict()
    d["omega_rad_s"] = 23.0
    bad = tmp_path / "gains.json"
    bad.write_text(json.dumps(d))
    env = rosproc.ros_env()
    for params, needle in (({"gains_file": str(bad)}, "omega_rad_s"),
                           ({"mode": "sideways"}, "mode"),
                           ({"switch_on_time_s": -2.0}, "switch_on_time_s"),
                           ({"step_rate_hz": 333.0}, "step_rate_hz"),
                           ({"authority_rad": "[0.1, 0.1]"}, "authority_rad")):
        with rosproc.running([EXE, *_ros_args(**params)], tmp_path / "c.log", env) as p:
            code = p.wait(30)
        assert code == 2, p.output()
        assert needle in p.output(), p.output()


@pytest.fixture
def node_and_client(tmp_path):
    import rclpy
    from rcl_interfaces.srv import GetParameters, SetParameters
    env = rosproc.ros_env()
    with rosproc.running([EXE], tmp_path / "c.log", env) as proc:
        assert proc.wait_for_output("ready", 30), proc.output()
        ctx = rclpy.Context()
        old = os.environ.get("ROS_DOMAIN_ID")
        os.environ["ROS_DOMAIN_ID"] = env["ROS_DOMAIN_ID"]
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        try:
            rclpy.init(context=ctx)
            node = rclpy.create_node("test_param_client", context=ctx)
            setp = node.create_client(SetParameters, "/vibration_controller/set_parameters")
            getp = node.create_client(GetParameters, "/vibration_controller/get_parameters")
            assert setp.wait_for_service(timeout_sec=20) and getp.wait_for_service(timeout_sec=20)
            yield node, setp, getp, ctx, proc
        finally:
            node.destroy_node()
            rclpy.try_shutdown(context=ctx)
            if old is None:
                os.environ.pop("ROS_DOMAIN_ID", None)
            else:
                os.environ["ROS_DOMAIN_ID"] = old


def _call(node, client, req, ctx):
    from rclpy.executors import SingleThreadedExecutor
    fut = client.call_async(req)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    deadline = time.monotonic() + 20
    while not fut.done() and time.monotonic() < deadline:
        ex.spin_once(timeout_sec=0.1)
    ex.remove_node(node)
    assert fut.done(), "service call timed out"
    return fut.result()


def _set(node, setp, ctx, name, value):
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter
    req = SetParameters.Request()
    req.parameters = [Parameter(name, value=value).to_parameter_msg()]
    return _call(node, setp, req, ctx).results[0]


def _get(node, getp, ctx, name):
    from rcl_interfaces.srv import GetParameters
    from rclpy.parameter import parameter_value_to_python
    req = GetParameters.Request()
    req.names = [name]
    return parameter_value_to_python(_call(node, getp, req, ctx).values[0])


def test_runtime_changes_validated_previous_value_kept(node_and_client):
    node, setp, getp, ctx, proc = node_and_client
    r = _set(node, setp, ctx, "switch_on_time_s", -1.0)
    assert not r.successful and "switch_on_time_s" in r.reason
    assert _get(node, getp, ctx, "switch_on_time_s") == 1.0
    r = _set(node, setp, ctx, "mode", "bogus")
    assert not r.successful and "mode" in r.reason
    r = _set(node, setp, ctx, "step_rate_hz", 1000.0)
    assert not r.successful and "start-up" in r.reason
    r = _set(node, setp, ctx, "fade_time_s", 0.05)
    assert r.successful and _get(node, getp, ctx, "fade_time_s") == 0.05
    assert node.count_subscribers("/rsra/fuselage/state") == 0
    r = _set(node, setp, ctx, "mode", "full_state")
    assert r.successful
    deadline = time.monotonic() + 10
    while node.count_subscribers("/rsra/fuselage/state") < 1 and time.monotonic() < deadline:
        time.sleep(0.1)
    assert node.count_subscribers("/rsra/fuselage/state") == 1   # full_state needs it
    assert "parameters changed: mode=full_state" in proc.output()
