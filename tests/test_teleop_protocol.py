"""The teleoperation protocol: round trips, and fuzzing with malformed and hostile messages."""

from __future__ import annotations

import contextlib
import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from samavatar.params import DEFAULT_CONTROL
from samavatar.teleop.mapping import R_BX, TeleopMapper
from samavatar.teleop.protocol import (
    MAX_MESSAGE_BYTES,
    ControllerState,
    InputMessage,
    Pose,
    ProtocolError,
    decode_frame,
    encode_frame,
    input_json,
    parse_operator_message,
)

unit = st.floats(-1.0, 1.0, allow_nan=False)
pos = st.floats(-5.0, 5.0, allow_nan=False)


@st.composite
def poses(draw: st.DrawFn) -> Pose:
    q = np.array([draw(unit) for _ in range(4)])
    if np.linalg.norm(q) < 1e-3:
        q = np.array([1.0, 0.0, 0.0, 0.0])
    q /= np.linalg.norm(q)
    return Pose((draw(pos), draw(pos), draw(pos)), tuple(float(x) for x in q))  # type: ignore[arg-type]


@st.composite
def controllers(draw: st.DrawFn) -> ControllerState:
    return ControllerState(
        draw(st.none() | poses()),
        draw(st.floats(0, 1)),
        draw(st.floats(0, 1)),
        (draw(unit), draw(unit)),
        draw(st.booleans()),
        draw(st.booleans()),
    )


@st.composite
def inputs(draw: st.DrawFn) -> InputMessage:
    return InputMessage(
        draw(st.integers(0, 2**53 - 1)),
        draw(st.floats(0, 1e13)),
        draw(st.none() | poses()),
        draw(st.none() | controllers()),
        draw(st.none() | controllers()),
    )


@given(inputs())
def test_input_round_trip(msg: InputMessage) -> None:
    back = parse_operator_message(input_json(msg)).input
    assert back is not None and back.seq == msg.seq
    for a, b in ((back.head, msg.head), (back.left and back.left.pose, msg.left and msg.left.pose)):
        if b is None:
            assert a is None
        else:
            assert a is not None
            np.testing.assert_allclose(a.p, b.p)
            np.testing.assert_allclose(a.q, b.q, atol=1e-9)


def test_frame_round_trip() -> None:
    data = encode_frame({"seq": 3, "t_capture_s": 1.5}, b"\xff\xd8jpeg")
    header, jpeg = decode_frame(data)
    assert header["seq"] == 3 and header["type"] == "frame" and jpeg == b"\xff\xd8jpeg"


json_values = st.recursive(
    st.none() | st.booleans() | st.floats(allow_nan=True, allow_infinity=True) | st.integers() | st.text(max_size=20),
    lambda children: st.lists(children, max_size=5) | st.dictionaries(st.text(max_size=8), children, max_size=5),
    max_leaves=30,
)


@settings(max_examples=400)
@given(json_values)
def test_any_json_is_accepted_or_rejected_cleanly(value: object) -> None:
    text = json.dumps(value)
    with contextlib.suppress(ProtocolError):
        parse_operator_message(text)


@settings(max_examples=300, suppress_health_check=[HealthCheck.too_slow])  # drawing nested JSON: slow on a busy CPU
@given(
    st.dictionaries(
        st.sampled_from(["v", "type", "seq", "t_client_ms", "head", "left", "right", "role"]), json_values, max_size=8
    )
)
def test_near_miss_messages_are_rejected_cleanly(obj: dict) -> None:  # type: ignore[type-arg]
    obj = {"v": 1, "type": "input", **obj}
    try:
        m = parse_operator_message(json.dumps(obj))
    except ProtocolError:
        return
    if m.input is not None:  # whatever got through is in range
        for c in (m.input.left, m.input.right):
            if c is not None:
                assert 0 <= c.grip <= 1 and 0 <= c.trigger <= 1 and all(abs(s) <= 1 for s in c.stick)


@settings(max_examples=200)
@given(st.text(max_size=300) | st.binary(max_size=300))
def test_garbage_is_rejected(data: str | bytes) -> None:
    with pytest.raises(ProtocolError):
        parse_operator_message(data)


@pytest.mark.parametrize(
    ("text", "code"),
    [
        ('{"v": 1, "type": "input", "seq": 1, "t_client_ms": NaN}', "bad_json"),
        ('{"v": 1, "type": "input", "seq": 1, "t_client_ms": 1e400}', "out_of_range"),
        ('{"v": 2, "type": "input"}', "bad_version"),
        ('{"v": 1, "type": "launch_missiles"}', "bad_type"),
        ('{"v": 1, "type": "input", "seq": -1, "t_client_ms": 0}', "bad_type"),
        ('{"v": 1, "type": "input", "seq": 1, "t_client_ms": 0, "left": {"grip": 7}}', "out_of_range"),
        (
            '{"v": 1, "type": "input", "seq": 1, "t_client_ms": 0, "head": {"p": [0, 0, 99], "q": [1, 0, 0, 0]}}',
            "out_of_range",
        ),
        (
            '{"v": 1, "type": "input", "seq": 1, "t_client_ms": 0, "head": {"p": [0, 0, 0], "q": [2, 0, 0, 0]}}',
            "out_of_range",
        ),
        ("[" * 5000, "too_large"),
        ('{"v": 1, "type": "hello", "role": "god"}', "out_of_range"),
    ],
)
def test_hostile_messages_get_a_clear_code(text: str, code: str) -> None:
    with pytest.raises(ProtocolError) as err:
        parse_operator_message(text)
    assert err.value.code == code


def test_size_limit() -> None:
    pad = "x" * MAX_MESSAGE_BYTES
    with pytest.raises(ProtocolError, match="too_large"):
        parse_operator_message(json.dumps({"v": 1, "type": "hello", "client": pad}))


# --------------------------------------------------------------------- mapping


def _input(seq: int, head_q=(1.0, 0, 0, 0), right_p=(0.2, 1.0, -0.3), grip=0.0, trigger=0.0, stick=(0, 0)):  # type: ignore[no-untyped-def]
    right = ControllerState(Pose(right_p, (1.0, 0, 0, 0)), grip, trigger, stick)
    return InputMessage(seq, 0.0, Pose((0, 1.6, 0), head_q), ControllerState(None), right)


def test_openxr_to_body_frame() -> None:
    np.testing.assert_allclose(R_BX @ [0, 0, -1], [1, 0, 0])  # forward
    np.testing.assert_allclose(R_BX @ [1, 0, 0], [0, -1, 0])  # right
    np.testing.assert_allclose(R_BX @ [0, 1, 0], [0, 0, 1])  # up
    assert np.linalg.det(R_BX) == pytest.approx(1.0)


def test_clutch_moves_the_hand_only_while_gripped_and_never_jumps() -> None:
    start = np.array([[0.2, 0.18, -0.5], [0.2, -0.18, -0.5]])
    m = TeleopMapper(start)
    m.update(_input(0, right_p=(0.2, 1.0, -0.3)), 0.0)
    np.testing.assert_allclose(m.targets_B, start)  # no grip: nothing moves
    m.update(_input(1, right_p=(0.5, 1.5, -0.3)), 0.01)
    np.testing.assert_allclose(m.targets_B, start)  # moving the controller without the grip: still nothing
    m.update(_input(2, right_p=(0.5, 1.5, -0.3), grip=1.0), 0.02)
    np.testing.assert_allclose(m.targets_B, start)  # closing the grip: no jump
    m.update(_input(3, right_p=(0.5, 1.5, -0.4), grip=1.0), 0.03)  # 10 cm forward (-z in OpenXR)
    np.testing.assert_allclose(m.targets_B[1], start[1] + [0.1, 0.0, 0.0], atol=1e-12)
    m.update(_input(4, right_p=(0.5, 1.5, -0.4), grip=0.0), 0.04)
    m.update(_input(5, right_p=(0.0, 1.0, 0.0), grip=0.0), 0.05)  # released: moving does nothing
    np.testing.assert_allclose(m.targets_B[1], start[1] + [0.1, 0.0, 0.0], atol=1e-12)


def test_scaling_and_sticks_and_triggers() -> None:
    m = TeleopMapper(np.zeros((2, 3)), scale=0.5)
    m.update(_input(0, grip=1.0), 0.0)
    m.update(_input(1, right_p=(0.2, 1.2, -0.3), grip=1.0, trigger=0.7, stick=(0.5, 0.0)), 0.01)  # 20 cm up
    np.testing.assert_allclose(m.targets_B[1], [0.0, 0.0, 0.1], atol=1e-12)
    intent = m.intent()
    assert intent is not None and intent.hand_closure is not None
    assert intent.hand_closure[1] == pytest.approx(0.7)
    assert intent.yaw_rate_rad_s < 0.0  # right stick to the right turns right
    assert intent.t_s == 0.01


def test_recenter_and_head_direction() -> None:
    m = TeleopMapper(np.zeros((2, 3)))
    yaw = 0.4  # the operator turns left (about +y in OpenXR)
    q = (math.cos(yaw / 2), 0.0, math.sin(yaw / 2), 0.0)
    m.update(_input(0, head_q=q), 0.0)
    assert m.head_yaw_pitch[0] == pytest.approx(yaw)
    m.recenter()
    m.update(_input(1, head_q=q), 0.01)
    assert m.head_yaw_pitch[0] == pytest.approx(0.0)  # now that pose is neutral
    assert m.head_yaw_pitch[1] == pytest.approx(DEFAULT_CONTROL.planner.neutral_view_pitch_rad)


def test_controller_rotation_turns_the_palm_target() -> None:
    m = TeleopMapper(np.zeros((2, 3)))
    m.orientations_B[1] = np.eye(3)
    yaw = 0.5  # the operator turns the right controller left, about OpenXR +y (= body +z)
    q = (math.cos(yaw / 2), 0.0, math.sin(yaw / 2), 0.0)

    def ctrl_input(seq: int, quat: tuple[float, float, float, float], grip: float) -> InputMessage:
        right = ControllerState(Pose((0.2, 1.0, -0.3), quat), grip)
        return InputMessage(seq, 0.0, None, None, right)

    m.update(ctrl_input(0, (1.0, 0.0, 0.0, 0.0), 1.0), 0.0)
    m.update(ctrl_input(1, q, 1.0), 0.01)
    c, s = math.cos(yaw), math.sin(yaw)
    np.testing.assert_allclose(m.orientations_B[1], [[c, -s, 0], [s, c, 0], [0, 0, 1]], atol=1e-12)
    m.update(ctrl_input(2, q, 0.0), 0.02)  # released
    m.update(ctrl_input(3, (1.0, 0.0, 0.0, 0.0), 0.0), 0.03)
    np.testing.assert_allclose(m.orientations_B[1], [[c, -s, 0], [s, c, 0], [0, 0, 1]], atol=1e-12)
