"""MuJoCo's model of a udq chain, built from the same URDF by MuJoCo's own importer.

What is changed so that the two describe the same rigid-body system: the meshes are
stripped (visual and collision geometry: no contacts, and no inertia from geometry, so
MuJoCo keeps the URDF's ``<inertial>`` values); every movable joint outside the chain is
made fixed at zero (as udq, which leaves side branches out, and tests/data do); the
chain joints' damping and friction are set to zero (udq's rigid-body functions have
neither; a plant that wants them adds them). MuJoCo keeps the URDF's position limits.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import mujoco
import numpy as np


def chain_model(urdf_text: str, chain_joints: list, timestep: float = 0.001) -> mujoco.MjModel:
    """A MuJoCo model whose movable joints are exactly ``chain_joints``."""
    root = ET.fromstring(urdf_text)
    for link in root.findall("link"):
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                link.remove(el)
    for joint in root.findall("joint"):
        if joint.get("type") == "fixed":
            continue
        if joint.get("name") not in chain_joints:
            joint.set("type", "fixed")
            for tag in ("axis", "limit", "dynamics", "mimic", "safety_controller", "calibration"):
                for el in joint.findall(tag):
                    joint.remove(el)
        else:
            for el in joint.findall("dynamics"):
                joint.remove(el)
    # the importer's options: keep inertias as written, no geometry-derived inertia
    mj = ET.SubElement(root, "mujoco")
    ET.SubElement(
        mj, "compiler", {"discardvisual": "true", "balanceinertia": "false", "fusestatic": "false"}
    )
    model = mujoco.MjModel.from_xml_string(ET.tostring(root, encoding="unicode"))
    model.opt.timestep = timestep
    names = [model.joint(j).name for j in range(model.njnt)]
    assert sorted(names) == sorted(chain_joints), names
    return model


def joint_order(model: mujoco.MjModel, chain_joints: list) -> np.ndarray:
    """The qpos (= dof, hinge and slide joints) index of each chain joint, in chain order."""
    return np.array([model.joint(name).dofadr[0] for name in chain_joints])
