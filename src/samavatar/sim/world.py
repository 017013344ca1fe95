"""Compose robot + tether/compensation + rig or crane into a compiled MuJoCo model.

:func:`build_world` generates the robot and scene MJCF from the parameters, adds the
``hover`` keyframe (robot at its nominal place, arms at ``home``, tether taut, rotors at
hover thrust) and resolves every name the simulator needs to an index once.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from samavatar.compensation import nominal_tether_force
from samavatar.description import ARM_SIDES, FINGERS, rotor_layout
from samavatar.dynamics import RigidBody, hover_equilibrium
from samavatar.geometry import Array, Index
from samavatar.params import DEFAULT_ROBOT, DEFAULT_SIM, POSES, RobotParams, SimParams
from samavatar.sim.autopilot import mixer_matrix
from samavatar.sim.mjcf import (
    SCENES,
    GeneratorKind,
    SceneLayout,
    SceneName,
    robot_xml,
    scene_layout,
    scene_xml,
)


def _id(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str) -> int:
    i = int(mujoco.mj_name2id(model, kind, name))
    if i < 0:
        raise KeyError(f"the model has no {kind.name[6:].lower()} named {name!r}")
    return i


@dataclass(frozen=True)
class Indices:
    """Names resolved to MuJoCo indices once, before any loop."""

    base_body: int
    base_qpos: int  # 7 entries: pos, quat
    base_qvel: int  # 6 entries: linear (world), angular (body)
    arm_qpos: Index  # (10,) left q1..q5, right q1..q5
    arm_qvel: Index
    head_qpos: Index  # (2,)
    head_qvel: Index
    finger_qpos: Index  # (2, 6)
    rotor_act: Index  # (6,) actuator ids
    arm_act: Index  # (10,)
    head_act: Index  # (2,)
    hand_act: Index  # (2,)
    spring_act: int  # -1 without springs
    palm_sites: Index  # (2,)
    grasp_sites: Index  # (2,)
    attach_site: int
    ring_point_site: int  # -1 without rod
    gyro_adr: int
    tether_tension_adr: int  # -1 untethered
    tether_tendon: int
    generator_qpos: int  # -1: none
    generator_qvel: int
    generator_body: int
    crane_mocap: int  # -1: not a crane
    pulley_wrap: int  # wrap index of the adjuster's pulley divisor, -1 untethered
    eye_cameras: Array  # (2,) left, right


@dataclass
class World:
    scene: SceneName
    robot: RobotParams
    sim: SimParams
    generator: GeneratorKind | None
    layout: SceneLayout
    robot_xml: str
    scene_xml: str
    model: mujoco.MjModel
    ids: Indices
    hover_thrust_n: float
    tether_force_n: float


def _resolve(model: mujoco.MjModel, scene: SceneName, generator: GeneratorKind | None) -> Indices:
    J, B, A, S, SE, C = (
        mujoco.mjtObj.mjOBJ_JOINT,
        mujoco.mjtObj.mjOBJ_BODY,
        mujoco.mjtObj.mjOBJ_ACTUATOR,
        mujoco.mjtObj.mjOBJ_SITE,
        mujoco.mjtObj.mjOBJ_SENSOR,
        mujoco.mjtObj.mjOBJ_CAMERA,
    )

    def qpos(name: str) -> int:
        return int(model.jnt_qposadr[_id(model, J, name)])

    def qvel(name: str) -> int:
        return int(model.jnt_dofadr[_id(model, J, name)])

    arm_names = [f"{s}_q{n}" for s in ARM_SIDES for n in range(1, 6)]
    head_names = ["head_q1", "head_q2"]
    tethered = scene != "free"
    gen_joint = None if not tethered else ("counterweight" if generator == "counterweight" else "spring_cart")
    pulley_wrap = -1
    tendon = -1
    if tethered:
        tendon = _id(model, mujoco.mjtObj.mjOBJ_TENDON, "tether")
        adr, num = int(model.tendon_adr[tendon]), int(model.tendon_num[tendon])
        for w in range(adr, adr + num):
            if model.wrap_type[w] == mujoco.mjtWrap.mjWRAP_PULLEY:
                pulley_wrap = w
    ring_site = int(mujoco.mj_name2id(model, S, "rod_ring_point"))
    return Indices(
        base_body=_id(model, B, "base"),
        base_qpos=qpos("base"),
        base_qvel=qvel("base"),
        arm_qpos=np.array([qpos(n) for n in arm_names]),
        arm_qvel=np.array([qvel(n) for n in arm_names]),
        head_qpos=np.array([qpos(n) for n in head_names]),
        head_qvel=np.array([qvel(n) for n in head_names]),
        finger_qpos=np.array([[qpos(f"{s}_{f}_{k}") for f in FINGERS for k in (1, 2)] for s in ARM_SIDES]),
        rotor_act=np.array([_id(model, A, f"rotor{k}") for k in range(len(rotor_layout()))]),
        arm_act=np.array([_id(model, A, n) for n in arm_names]),
        head_act=np.array([_id(model, A, n) for n in head_names]),
        hand_act=np.array([_id(model, A, f"{s}_hand") for s in ARM_SIDES]),
        spring_act=_id(model, A, "springs") if tethered and generator == "springs" else -1,
        palm_sites=np.array([_id(model, S, f"{s}_palm") for s in ARM_SIDES]),
        grasp_sites=np.array([_id(model, S, f"{s}_grasp_site") for s in ARM_SIDES]),
        attach_site=_id(model, S, "tether_attach"),
        ring_point_site=ring_site,
        gyro_adr=int(model.sensor_adr[_id(model, SE, "gyro")]),
        tether_tension_adr=int(model.sensor_adr[_id(model, SE, "tether_tension")]) if tethered else -1,
        tether_tendon=tendon,
        generator_qpos=qpos(gen_joint) if gen_joint else -1,
        generator_qvel=qvel(gen_joint) if gen_joint else -1,
        generator_body=_id(model, B, gen_joint) if gen_joint else -1,
        crane_mocap=int(model.body_mocapid[_id(model, B, "crane")]) if scene == "crane" else -1,
        pulley_wrap=pulley_wrap,
        eye_cameras=np.array([_id(model, C, "left_eye"), _id(model, C, "right_eye")]),
    )


def _compile(scene_text: str, robot_text: str, robot_file: str) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(scene_text, assets={robot_file: robot_text.encode()})


def _hover_key(
    model: mujoco.MjModel,
    ids: Indices,
    lay: SceneLayout,
    robot: RobotParams,
    rotor_n: Array,
    spring_force_n: float,
    qpos: Array | None = None,
) -> str:
    if qpos is None:
        qpos = model.qpos0.copy()
        b = ids.base_qpos
        qpos[b : b + 3] = lay.body_origin_W
        qpos[b + 3 : b + 7] = [1.0, 0.0, 0.0, 0.0]
        home = np.array(POSES["home"])
        qpos[ids.arm_qpos] = home[:10]
        qpos[ids.head_qpos] = home[10:]
    home = np.array(POSES["home"])
    ctrl = np.zeros(model.nu)
    ctrl[ids.rotor_act] = rotor_n
    ctrl[ids.arm_act] = home[:10]
    ctrl[ids.head_act] = home[10:]
    if ids.spring_act >= 0:
        ctrl[ids.spring_act] = spring_force_n
    act = np.zeros(model.na)
    for a, f in zip(ids.rotor_act, rotor_n, strict=True):
        if model.actuator_actadr[a] >= 0:
            act[model.actuator_actadr[a]] = f

    def fmt(v: Array) -> str:
        return " ".join(f"{x:.9g}" for x in v)

    return (
        f'  <keyframe>\n    <key name="hover" qpos="{fmt(qpos)}" ctrl="{fmt(ctrl)}" act="{fmt(act)}"/>\n  </keyframe>\n'
    )


def _static_equilibrium(
    model: mujoco.MjModel, ids: Indices, tether_force_n: float, mixer_pinv: Array
) -> tuple[Array, Array]:
    """qpos and rotor thrusts of the hover keyframe at rest: the elastic arm and neck joints
    sagged under gravity against their actuators' stiffness, the rope stretched until it
    carries F_t, and the rotors' wrench correcting what remains on the base."""
    key = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "hover"))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, key)
    joints = np.concatenate([ids.arm_qpos, ids.head_qpos])
    dofs = np.concatenate([ids.arm_qvel, ids.head_qvel])
    acts = np.concatenate([ids.arm_act, ids.head_act])
    kp = model.actuator_gainprm[acts, 0]
    for _ in range(8):  # q = ctrl - (gravity - passive) / K: converges fast, K dominates
        mujoco.mj_forward(model, data)
        load = data.qfrc_bias[dofs] - data.qfrc_passive[dofs] - data.qfrc_constraint[dofs]
        data.qpos[joints] = data.ctrl[acts] - load / kp
    g = ids.generator_qpos
    if g >= 0 and tether_force_n > 0.0:
        # lower the generator until the rope's tension makes its acceleration vanish (secant)
        def residual(x: float) -> float:
            data.qpos[g] = x
            mujoco.mj_forward(model, data)
            return float(data.qacc[ids.generator_qvel])

        x0, x1 = 0.0, -1e-4
        r0, r1 = residual(x0), residual(x1)
        for _ in range(30):
            if abs(r1) < 1e-9 or r1 == r0:
                break
            x0, x1, r0 = x1, x1 - r1 * (x1 - x0) / (r1 - r0), r1
            r1 = residual(x1)
        data.qpos[g] = x1
    adr = np.array([model.actuator_actadr[a] for a in ids.rotor_act])
    bv = ids.base_qvel
    for _ in range(4):  # what the base still lacks, M(q) qacc on its dofs, from the rotors
        mujoco.mj_forward(model, data)
        need = np.zeros(model.nv)
        mujoco.mj_mulM(model, data, need, data.qacc)
        R = data.xmat[ids.base_body].reshape(3, 3)
        f_B = R.T @ need[bv : bv + 3]
        dw = np.array([f_B[2], need[bv + 3], need[bv + 4], need[bv + 5]])
        rotor = data.act[adr] - mixer_pinv @ dw
        data.act[adr] = rotor
        data.ctrl[ids.rotor_act] = rotor
    return np.array(data.qpos), np.array(data.act[adr])


def design_robot(scene: SceneName) -> RobotParams:
    """The robot as designed for ``scene``: with the test rig's rod on the rig, without it elsewhere."""
    return DEFAULT_ROBOT if scene == "rig" else DEFAULT_ROBOT.without_rod()


def scene_generator(
    scene: SceneName, robot: RobotParams, generator: GeneratorKind | None = None
) -> GeneratorKind | None:
    """The tether's force generator in ``scene``: none when free, else ``generator`` or the robot's own."""
    return None if scene == "free" else (generator or robot.compensation.kind)


def generator_force_n(robot: RobotParams, generator: GeneratorKind | None) -> float:
    """Static tether force F_t of a force generator through the adjuster (0: untethered)."""
    if generator is None:
        return 0.0
    if generator == "counterweight":
        return nominal_tether_force(robot.compensation, robot.g)
    c = robot.compensation
    return c.n_springs * c.spring_force_n * c.adjuster_ratio


def build_world(
    scene: SceneName = "rig",
    robot: RobotParams | None = None,
    sim: SimParams = DEFAULT_SIM,
    generator: GeneratorKind | None = None,
    props_xml: str = "",
    extra_xml: str = "",
) -> World:
    """Generate, compile and index a scene. ``robot`` defaults to the rig robot on ``rig``
    and to the robot without its rod elsewhere; ``generator`` to the robot's compensation kind."""
    if scene not in SCENES:
        raise ValueError(f"scene must be one of {', '.join(SCENES)}; got {scene!r}")
    if robot is None:
        robot = design_robot(scene)
    gen = scene_generator(scene, robot, generator)
    robot_file = "sam_a.xml" if robot.rod is not None else "sam_a_norod.xml"
    r_text = robot_xml(robot, sim)
    s_text = scene_xml(
        scene, robot, sim, generator=gen, robot_file=robot_file, props_xml=props_xml, extra_xml=extra_xml
    )
    model = _compile(s_text, r_text, robot_file)
    ids = _resolve(model, scene, gen)
    lay = scene_layout(scene, robot, sim)
    body = RigidBody.from_robot(POSES["home"], robot)
    f_t = generator_force_n(robot, gen)
    thrust, moment = hover_equilibrium(body, f_t)
    # the rotors carry the hover wrench: thrust and the moment of the CoM's offset
    rotor_n = np.linalg.pinv(mixer_matrix(robot, rotor_layout(robot))) @ np.array([thrust, *moment])
    spring_force = robot.compensation.n_springs * robot.compensation.spring_force_n
    key = _hover_key(model, ids, lay, robot, rotor_n, spring_force)
    model = _compile(s_text.replace("</mujoco>\n", key + "</mujoco>\n"), r_text, robot_file)
    pinv = np.asarray(np.linalg.pinv(mixer_matrix(robot, rotor_layout(robot))), dtype=float)
    qpos, rotor_n = _static_equilibrium(model, _resolve(model, scene, gen), f_t, pinv)
    key = _hover_key(model, ids, lay, robot, rotor_n, spring_force, qpos)
    s_text = s_text.replace("</mujoco>\n", key + "</mujoco>\n")
    model = _compile(s_text, r_text, robot_file)
    return World(scene, robot, sim, gen, lay, r_text, s_text, model, _resolve(model, scene, gen), thrust, f_t)


ASSETS_DIR = Path(__file__).parent / "assets"


def asset_texts(robot: RobotParams = DEFAULT_ROBOT, sim: SimParams = DEFAULT_SIM) -> dict[str, str]:
    """File name -> MJCF text of the robot files and the three scenes (with their keyframes)."""
    rig = build_world("rig", robot, sim)
    crane = build_world("crane", robot.without_rod(), sim)
    free = build_world("free", robot.without_rod(), sim)
    return {
        "sam_a.xml": rig.robot_xml,
        "sam_a_norod.xml": crane.robot_xml,
        "scene_rig.xml": rig.scene_xml,
        "scene_crane.xml": crane.scene_xml,
        "scene_free.xml": free.scene_xml,
    }


def write_assets(directory: str | Path = ASSETS_DIR) -> list[Path]:
    """Write the robot and scene files into ``directory`` (they open in any MuJoCo viewer)."""
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, text in asset_texts().items():
        path = out / name
        path.write_text(text)
        paths.append(path)
    return paths


if __name__ == "__main__":
    import sys

    for written in write_assets(sys.argv[1] if len(sys.argv) > 1 else ASSETS_DIR):
        print(written)
