"""Loading the robot for native MuJoCo and MJX, and every name-to-index table of the code.

Nothing else in mjx_digit hard-codes an index: the controller and the environment read qpos/qvel
addresses, actuator ids, foot geoms, hip and toe sites and touch sensors from `indices()`, which is
computed once from the model's names.
"""

from __future__ import annotations

import dataclasses
import functools
import xml.etree.ElementTree as ET

import mujoco
import numpy as np

from mjx_digit.config import ACTUATED, LEG_JOINTS, SIDE_SIGN, SIDES  # noqa: F401 (re-exported)
from mjx_digit.export import ASSET_DIR, MODEL_XML, model_sha256  # noqa: F401 (re-exported, mujoco-free)

GROUNDS = ("flat", "hfield", "boxes")  # see ground.py


def _hfield_xml(cfg) -> str:
    """The model XML with the plane `floor` replaced by a heightfield geom of the terrain grid `cfg`."""
    from mjx_digit import terrain  # terrain owns the grid <-> world-height mapping

    root = ET.fromstring(MODEL_XML.read_text())
    asset = root.find("asset")
    ET.SubElement(
        asset,
        "hfield",
        name="terrain",
        nrow=str(cfg.nrow),
        ncol=str(cfg.ncol),
        size=" ".join(f"{v:.6g}" for v in terrain.hfield_asset_size(cfg)),
    )
    floor = root.find("worldbody/geom[@name='floor']")
    floor.attrib.pop("size", None)
    floor.set("type", "hfield")
    floor.set("hfield", "terrain")
    floor.set("pos", " ".join(f"{v:.6g}" for v in terrain.hfield_geom_pos(cfg)))
    return ET.tostring(root, encoding="unicode")


def _boxes_xml() -> str:
    """The model XML with the plane `floor` replaced by two boxes per foot (ground.BOX_GEOMS), each in an
    explicit contact pair with its foot only (the pairs' contact parameters are the foot-floor pairs').
    The boxes start as the flat landing under the stand pose; ground.window moves them."""
    from mjx_digit import ground

    root = ET.fromstring(MODEL_XML.read_text())
    world = root.find("worldbody")
    floor = world.find("geom[@name='floor']")
    contact = root.find("contact")
    floor_pair = {}  # the foot-floor pairs' contact parameters (solref), which the boxes' pairs take over
    for pair in contact.findall("pair"):
        if pair.get("geom2") == "floor" or pair.get("geom1") == "floor":
            floor_pair = {k: v for k, v in pair.attrib.items() if k not in ("geom1", "geom2")}
            contact.remove(pair)
    at = list(world).index(floor)
    world.remove(floor)
    for side, names in zip(SIDES, ground.BOX_GEOMS):
        for k, name in enumerate(names):
            box = ET.Element("geom", name=name, type="box", size=f"1 1 {ground.BOX_DEPTH / 2}",
                             pos=f"0 0 {-ground.BOX_DEPTH / 2 if k == 0 else ground.PARK_Z}")
            if floor.get("material"):
                box.set("material", floor.get("material"))
            world.insert(at, box)
            ET.SubElement(contact, "pair", geom1=f"{side}_foot", geom2=name, **floor_pair)
    return ET.tostring(root, encoding="unicode")


def load_mj_model(ground: str = "flat", terrain_cfg=None) -> mujoco.MjModel:
    """The robot as a native `mujoco.MjModel`.

    ground: "flat" (a plane), "hfield" (a heightfield laid out by `terrain_cfg`, a
    `config.TerrainConfig`, whose data terrain.py fills per batch member) or "boxes" (two boxes per foot
    that ground.window places under the feet at every control step).
    """
    if ground not in GROUNDS:
        raise ValueError(f"unknown ground {ground!r}; expected one of {', '.join(GROUNDS)}")
    if ground == "flat":
        return mujoco.MjModel.from_xml_path(str(MODEL_XML))
    if ground == "boxes":
        from mjx_digit import ground as ground_lib

        m = mujoco.MjModel.from_xml_string(_boxes_xml())
        ground_lib.free_frames(m)
        return m
    if terrain_cfg is None:
        from mjx_digit.config import TerrainConfig

        terrain_cfg = TerrainConfig()
    return mujoco.MjModel.from_xml_string(_hfield_xml(terrain_cfg))


def mjx():
    """The `mujoco.mjx` module. Its first import prints notices ("Failed to import warp ...") on stdout;
    they go to stderr here, so that a command's stdout holds only what it means to print (--json)."""
    import contextlib
    import sys

    with contextlib.redirect_stdout(sys.stderr):
        from mujoco import mjx as module
    return module


def put_mjx(mj_model: mujoco.MjModel):
    """The same model on the accelerator (`mjx.Model`)."""
    return mjx().put_model(mj_model)


def total_mass(m) -> float:
    """The robot's mass (kg): every body's, the world's (0) included."""
    return float(np.sum(m.body_mass))


@dataclasses.dataclass(frozen=True)
class Indices:
    """Addresses in the model, per side (row 0 left, row 1 right). All numpy int arrays."""

    nq: int
    nv: int
    nu: int
    leg_qpos: np.ndarray  # (2, 8) qpos address of each LEG_JOINTS joint
    leg_qvel: np.ndarray  # (2, 8) qvel address
    act_qpos: np.ndarray  # (2, 6) qpos address of each ACTUATED joint
    act_qvel: np.ndarray  # (2, 6)
    actuator: np.ndarray  # (2, 6) actuator id driving each ACTUATED joint
    ctrl_limit: np.ndarray  # (2, 6) torque limit (N m)
    foot_geom: np.ndarray  # (2,)
    foot_body: np.ndarray  # (2,) the toe-roll body that carries the foot
    hip_roll_body: np.ndarray  # (2,) its origin is the hip-roll joint point
    hip_site: np.ndarray  # (2,) at the hip-pitch joint
    toe_site: np.ndarray  # (2,) at the toe (ankle) joint
    touch_adr: np.ndarray  # (2,) sensordata address of each foot's touch sensor
    torso_body: int
    floor_geom: int
    stand_qpos: np.ndarray  # (nq,) the `stand` keyframe
    side_sign: np.ndarray  # (2,) +1 left, -1 right


def _indices(m: mujoco.MjModel) -> Indices:
    def jid(name):
        return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)

    leg_j = np.array([[jid(f"{s}_{j}") for j in LEG_JOINTS] for s in SIDES])
    act_j = np.array([[jid(f"{s}_{j}") for j in ACTUATED] for s in SIDES])
    if (leg_j < 0).any():
        raise RuntimeError("model is missing a leg joint named in model.LEG_JOINTS")
    actuator = np.array(
        [[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"{s}_{j}") for j in ACTUATED] for s in SIDES]
    )
    if (actuator < 0).any() or (m.actuator_trnid[actuator, 0] != act_j).any():
        raise RuntimeError("model actuators do not match model.ACTUATED")
    key = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "stand")
    touch = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, f"{s}_foot_touch") for s in SIDES]
    return Indices(
        nq=m.nq,
        nv=m.nv,
        nu=m.nu,
        leg_qpos=m.jnt_qposadr[leg_j],
        leg_qvel=m.jnt_dofadr[leg_j],
        act_qpos=m.jnt_qposadr[act_j],
        act_qvel=m.jnt_dofadr[act_j],
        actuator=actuator,
        ctrl_limit=m.actuator_ctrlrange[actuator, 1].copy(),
        foot_geom=np.array([m.geom(f"{s}_foot").id for s in SIDES]),
        foot_body=np.array([m.body(f"{s}_toe_roll").id for s in SIDES]),
        hip_roll_body=np.array([m.body(f"{s}_hip_roll").id for s in SIDES]),
        hip_site=np.array([m.site(f"{s}_hip").id for s in SIDES]),
        toe_site=np.array([m.site(f"{s}_toe").id for s in SIDES]),
        touch_adr=m.sensor_adr[touch],
        torso_body=m.body("torso").id,
        floor_geom=m.geom("floor").id,
        stand_qpos=m.key_qpos[key].copy(),
        side_sign=np.array(SIDE_SIGN),
    )


@functools.cache
def indices() -> Indices:
    """The index tables, computed once from the flat model. Joint, dof, actuator, body, site and sensor
    addresses are the same in every ground variant; geom ids are not (`foot_geom`, `floor_geom` are the
    flat model's; ground.py looks geoms up by name in the model it is given)."""
    return _indices(load_mj_model("flat"))
