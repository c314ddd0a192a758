#!/usr/bin/env python3
"""Derive the shipped Panda and UR5 URDFs from the `example-robot-data` PyPI package
(pinned in tests/reference/requirements.txt), and the iiwa 14 from Drake's file.

Kept: links, joints, inertials, limits, dynamics. Removed: visual, collision, gazebo,
transmission and material elements (they reference meshes we do not ship). The Panda's two
finger joints are made fixed (fingers locked at q = 0, their mass kept): a 7-DoF arm, the
same structure as the peers' `panda_arm.urdf`.

Also writes dual_panda.urdf (two shipped Pandas on one base) from panda.urdf.

Run: python robots/urdf/derive.py [--iiwa PATH_TO_iiwa14_no_collision.urdf]
     python robots/urdf/derive.py --dual-panda-only   (no example-robot-data needed)
"""
import argparse, os
import xml.etree.ElementTree as ET

HERE = os.path.dirname(os.path.abspath(__file__))


def erd_root():

    import pinocchio as pin
    return os.path.normpath(os.path.join(os.path.dirname(pin.__file__), "..", "..", "..", "..",
                                         "share", "example-robot-data", "robots"))


def strip(src, dst, fixed=(), header=""):
    tree = ET.parse(src)
    root = tree.getroot()
    for tag in ("gazebo", "transmission", "material"):
        for e in root.findall(tag):
            root.remove(e)
    for link in root.findall("link"):
        for tag in ("visual", "collision"):
            for e in link.findall(tag):
                link.remove(e)
    found = set()
    for j in root.findall("joint"):
        if j.get("name") in fixed:
            j.set("type", "fixed")
            for tag in ("limit", "mimic", "axis", "dynamics", "safety_controller", "calibration"):
                for e in j.findall(tag):
                    j.remove(e)
            found.add(j.get("name"))
    assert found == set(fixed), (found, fixed)
    root.insert(0, ET.Comment(" " + header + " "))
    ET.indent(tree, "  ")
    tree.write(dst, xml_declaration=True, encoding="utf-8")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--iiwa", default=os.path.join(HERE, "..", "..", "..", "shared", "urdf", "iiwa14_no_collision.urdf"))
    args = ap.parse_args()
    erd = erd_root()
    strip(os.path.join(erd, "panda_description/urdf/panda.urdf"), os.path.join(HERE, "panda.urdf"),
          fixed=("panda_finger_joint1", "panda_finger_joint2"),
          header="Franka Emika Panda. From example-robot-data 6.0.0 panda_description/urdf/panda.urdf "
                 "(upstream frankaemika/franka_ros franka_description, Apache-2.0). Derived by "
                 "robots/urdf/derive.py: visuals/collisions removed, finger joints fixed (7-DoF).")
    strip(os.path.join(erd, "ur_description/urdf/ur5_robot.urdf"), os.path.join(HERE, "ur5.urdf"),
          header="Universal Robots UR5. From example-robot-data 6.0.0 ur_description/urdf/ur5_robot.urdf "
                 "(upstream ros-industrial/universal_robot ur_description, BSD-3-Clause). Derived by "
                 "robots/urdf/derive.py: visuals/collisions/gazebo/transmissions removed.")
    strip(os.path.join(erd, "solo_description/robots/solo12.urdf"), os.path.join(HERE, "solo12.urdf"),
          header="Solo-12 quadruped (ODRI). From example-robot-data 6.0.0 solo_description/robots/solo12.urdf "
                 "(upstream open-dynamic-robot-initiative/robot_properties_solo, BSD-3-Clause). Derived by "
                 "robots/urdf/derive.py: visuals/collisions removed. A floating-base robot: load it with "
                 "a free-flyer root.")
    strip(os.path.join(erd, "talos_data/robots/talos_full_v2.urdf"), os.path.join(HERE, "talos.urdf"),
          header="PAL Robotics Talos humanoid. From example-robot-data 6.0.0 talos_data/robots/talos_full_v2.urdf "
                 "(upstream pal-robotics/talos_robot, Apache-2.0). Derived by robots/urdf/derive.py: "
                 "visuals/collisions/gazebo/transmissions removed. A floating-base robot: load it with "
                 "a free-flyer root.")
    srdf_states(os.path.join(erd, "solo_description/srdf/solo.srdf"), os.path.join(HERE, "solo12.srdf"),
                "Solo-12 reference poses. From example-robot-data 6.0.0 solo_description/srdf/solo.srdf "
                "(BSD-3-Clause). Derived by robots/urdf/derive.py: group_state elements only.")
    srdf_states(os.path.join(erd, "talos_data/srdf/talos.srdf"), os.path.join(HERE, "talos.srdf"),
                "Talos reference poses. From example-robot-data 6.0.0 talos_data/srdf/talos.srdf "
                "(Apache-2.0). Derived by robots/urdf/derive.py: group_state elements only.")
    if os.path.exists(args.iiwa):
        strip(args.iiwa, os.path.join(HERE, "iiwa14.urdf"),
              header="KUKA LBR iiwa 14. From Drake manipulation/models/iiwa_description/urdf/"
                     "iiwa14_no_collision.urdf (BSD-3-Clause, iiwa_stack TUM / Drake). Derived by "
                     "robots/urdf/derive.py: visual elements removed.")


def srdf_states(src, dst, header):
    """Keep an SRDF's <group_state> elements (the named reference poses) and drop the rest
    (collision pairs, groups) that gendyn does not read."""
    root = ET.parse(src).getroot()
    out = ET.Element("robot", name=root.get("name"))
    out.append(ET.Comment(" " + header + " "))
    for gs in root.findall("group_state"):
        out.append(gs)
    tree = ET.ElementTree(out)
    ET.indent(tree, "  ")
    tree.write(dst, xml_declaration=True, encoding="utf-8")


def dual_panda(src, dst):
    """Two shipped Pandas on one base, 0.8 m apart along y, every link and joint prefixed
    `left_` / `right_`: the two-arm example of McCarthy & Bobrow (14 coordinates)."""
    arm = ET.parse(src).getroot()
    root = ET.Element("robot", name="dual_panda")
    root.append(ET.Comment(" Two Franka Emika Pandas (robots/urdf/panda.urdf, Apache-2.0) on one base, "
                           "0.8 m apart along y. Derived by robots/urdf/derive.py (dual_panda). "))
    ET.SubElement(root, "link", name="world")
    for side, y in (("left", 0.4), ("right", -0.4)):
        mount = ET.SubElement(root, "joint", name=f"{side}_mount", type="fixed")
        ET.SubElement(mount, "parent", link="world")
        ET.SubElement(mount, "child", link=f"{side}_panda_link0")
        ET.SubElement(mount, "origin", xyz=f"0 {y} 0", rpy="0 0 0")
        for e in arm:
            if e.tag not in ("link", "joint"):
                continue
            c = ET.fromstring(ET.tostring(e))
            c.set("name", f"{side}_{c.get('name')}")
            for tag in ("parent", "child"):
                for x in c.findall(tag):
                    x.set("link", f"{side}_{x.get('link')}")
            root.append(c)
    tree = ET.ElementTree(root)
    ET.indent(tree, "  ")
    tree.write(dst, xml_declaration=True, encoding="utf-8")


if __name__ == "__main__":
    import sys
    if sys.argv[1:] == ["--dual-panda-only"]:
        dual_panda(os.path.join(HERE, "panda.urdf"), os.path.join(HERE, "dual_panda.urdf"))
    else:
        main()
        dual_panda(os.path.join(HERE, "panda.urdf"), os.path.join(HERE, "dual_panda.urdf"))
