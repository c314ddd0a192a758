"""The robots shipped with gendyn, each with its generated kernels.

Every function returns a new :class:`gendyn.Model` (its own evaluation buffers: use one per
thread). ``by_name(name)`` takes the names the command-line tool's ``--robot`` takes.
"""

from ._gendyn import SHIPPED_ROBOTS, Model

__all__ = [
    "by_name",
    "names",
    "planar2",
    "planar3",
    "panda",
    "ur5",
    "iiwa14",
    "testbot",
    "solo12",
    "talos",
]


def names() -> list:
    """The shipped robots' names."""
    return list(SHIPPED_ROBOTS)


def by_name(name: str) -> Model:
    """The shipped robot called ``name`` (``ValueError`` lists the names if there is none)."""
    return Model.shipped(name)


def planar2() -> Model:
    """Planar two-link arm (uniform rods 1 m / 1 kg and 0.8 m / 0.5 kg)."""
    return Model.shipped("planar2")


def planar3() -> Model:
    """Planar three-link arm in the horizontal plane."""
    return Model.shipped("planar3")


def panda() -> Model:
    """Franka Emika Panda, 7 joints, fingers fixed (example-robot-data, Apache-2.0)."""
    return Model.shipped("panda")


def ur5() -> Model:
    """Universal Robots UR5, 6 joints."""
    return Model.shipped("ur5")


def iiwa14() -> Model:
    """KUKA LBR iiwa 14, 7 joints."""
    return Model.shipped("iiwa14")


def testbot() -> Model:
    """The URDF edge-case test robot (prismatic, continuous, mimic and fixed joints)."""
    return Model.shipped("testbot")


def solo12() -> Model:
    """Solo-12 quadruped with a free-flyer base (nq = 19, nv = 18)."""
    return Model.shipped("solo12")


def talos() -> Model:
    """Talos humanoid with a free-flyer base."""
    return Model.shipped("talos")
