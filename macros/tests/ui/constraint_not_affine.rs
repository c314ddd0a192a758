// A velocity term that is not affine in the joint velocities is rejected at the row.
gendyn::robot! {
    name: Arm,
    urdf: "../../../../robots/urdf/planar2.urdf",
    constraints: {
        roll = [q(0) - 0.1, qd(0) * qd(1)],
    },
}

fn main() {}
