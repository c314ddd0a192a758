// An unknown joint: the error names the closest joint.
gendyn::robot! {
    name: Arm,
    urdf: "../../../../robots/urdf/planar2.urdf",
    constraints: {
        hold = q("joint3") - 0.5,
    },
}

fn main() {}
